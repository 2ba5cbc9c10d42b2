"""The twin's nodes and their parameters, for the checks of a parameters file (ROS-free)."""

from __future__ import annotations

from pathlib import Path
from typing import Iterable

from conveyor_twin.errors import ConfigError
from conveyor_twin.params import files
from conveyor_twin.params.analysis import ANALYSIS_PARAMS
from conveyor_twin.params.drive import DRIVE_PARAMS
from conveyor_twin.params.sim import SIM_PARAMS
from conveyor_twin.params.spec import ParamSpec, validate
from conveyor_twin.params.viz import VIZ_PARAMS

#: node name -> its parameters (one entry per node executable)
TWIN_PARAMS: dict[str, tuple[ParamSpec, ...]] = {
    "sim_node": tuple(SIM_PARAMS),
    "drive_node": tuple(DRIVE_PARAMS),
    "analysis_node": tuple(ANALYSIS_PARAMS),
    "viz_node": tuple(VIZ_PARAMS),
}


def parameter_names() -> dict[str, list[str]]:
    return {node: [s.name for s in specs] for node, specs in TWIN_PARAMS.items()}


def check_twin_file(path: str | Path, namespace: str, nodes: Iterable[str]) -> None:
    """A file given to one twin (``up``): every section must apply to one of ``nodes`` in
    ``namespace``, and every value each node gets must be allowed (ConfigError naming it)."""
    sections = files.read_sections(path)
    files.check_names(path, sections, parameter_names())
    fqns = {node: files.node_fqn(namespace, node) for node in nodes}
    for section in sections:
        if not any(section.applies_to(fqn) for fqn in fqns.values()):
            raise ConfigError(
                f"{Path(path).name}: section '{section.key}' applies to no node of this twin "
                f"({', '.join(fqns.values())}); by rclpy's rules 'sim_node' is /sim_node "
                "only, '/**/sim_node' is sim_node in every namespace"
            )
    for node, fqn in fqns.items():
        own = {s.name for s in TWIN_PARAMS[node]}
        values = {k: v for k, v in files.node_values(sections, fqn).items() if k in own}
        validate(TWIN_PARAMS[node], values, where=f"{Path(path).name}: {node}: ")
