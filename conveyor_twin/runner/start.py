"""The twin a scenario starts with: the nodes' parameters and, headless, the TwinRunner.

Both ``conveyor-twin run`` and ``conveyor-twin up --scenario`` start from :func:`node_parameters`,
so a headless and a live run begin in the same state.
"""

from __future__ import annotations

import math

from conveyor_twin.analysis.pipeline import AnalysisConfig, AnalysisPipeline
from conveyor_twin.drive.vfd import Vfd
from conveyor_twin.drive.vfd_config import VfdConfig
from conveyor_twin.errors import ConfigError
from conveyor_twin.params.analysis import ANALYSIS_PARAMS
from conveyor_twin.params.drive import DRIVE_PARAMS
from conveyor_twin.params.sim import SIM_PARAMS
from conveyor_twin.params.spec import load_node_params
from conveyor_twin.runner.scenario import Scenario
from conveyor_twin.runner.twin import TwinRunner


def node_parameters(scenario: Scenario, params_file: str | None = None) -> dict[str, dict]:
    """Validated parameters of sim_node, drive_node and analysis_node that the scenario starts
    with: the parameters file, the scenario's overrides, and its start (as parameters the live
    nodes take: ``initial_synchronous_speed_rad_s``, ``initial_frequency_hz``)."""
    sections = scenario.parameters
    drive = load_node_params(DRIVE_PARAMS, "drive_node", params_file, sections.get("drive_node"))
    start = scenario.start
    hz = start.drive_hz
    if start.synchronous_speed_rad_s is not None:
        hz = start.synchronous_speed_rad_s * drive["pole_pairs"] / (2.0 * math.pi)
    sim_over = dict(sections.get("sim_node", {}))
    for key in ("feed_mass_kg", "excitation_n"):
        if getattr(start, key) is not None:
            sim_over[key] = getattr(start, key)
    if hz is not None:
        vfd = Vfd(VfdConfig.from_params(drive))
        try:
            vfd.start_at(hz)
        except ConfigError as exc:
            raise ConfigError(f"{scenario.path}: start: {exc}") from None
        drive["initial_frequency_hz"] = hz
        sim_over["initial_synchronous_speed_rad_s"] = vfd.synchronous_speed_rad_s
    else:
        drive["initial_frequency_hz"] = 0.0
        sim_over["initial_synchronous_speed_rad_s"] = 0.0
    return {
        "sim_node": load_node_params(SIM_PARAMS, "sim_node", params_file, sim_over),
        "drive_node": drive,
        "analysis_node": load_node_params(
            ANALYSIS_PARAMS, "analysis_node", params_file, sections.get("analysis_node")
        ),
    }


def build_runner(
    scenario: Scenario, params_file: str | None = None, real_time_factor: float = 0.0
) -> TwinRunner:
    """The twin the scenario starts with, headless: the VFD core and the camera inside."""
    values = node_parameters(scenario, params_file)
    vfd = Vfd(VfdConfig.from_params(values["drive_node"]))
    if values["drive_node"]["initial_frequency_hz"] > 0.0:
        vfd.start_at(values["drive_node"]["initial_frequency_hz"])
    sim_values = {**values["sim_node"], "real_time_factor": float(real_time_factor)}
    camera = AnalysisPipeline(AnalysisConfig.from_params(values["analysis_node"]))
    return TwinRunner(
        sim_values, drive=vfd, analysis=camera, breakdown_slip=vfd.config.breakdown_slip
    )
