"""One sweep point: a steady state reached fresh (pre-synchronised) or from a previous end state.

Independent points are exactly ``physics.steady.run_steady`` (what ``conveyor-twin steady``
prints). Continuation points use the same ``physics.steady.settled_point`` on a
Simulation that starts from the previous point's end state, only the supply changed, so that a
chain over speed shows hysteresis the way a slowly turned drive would.
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from conveyor_twin.errors import ConfigError, ConveyorTwinError
from conveyor_twin.params.machine import MODEL_PARAMS
from conveyor_twin.params.sim import NUMERICS_PARAMS
from conveyor_twin.physics.kernel import source_digest
from conveyor_twin.physics.simulation import Simulation
from conveyor_twin.physics.steady import run_steady, settled_point
from conveyor_twin.sweep.grid import INDEPENDENT, PointSpec


@dataclass(frozen=True)
class SteadySettings:
    """How each point is settled and measured (the arguments of ``run_steady``)."""

    breakdown_slip: float = 0.1
    settle_max_s: float = 60.0
    measure_s: float = 2.0
    block_s: float = 0.5
    tolerance: float = 0.005
    record_every_s: float = 1e-4
    periodic_start: bool = True

    def __post_init__(self):
        for name, v, lo in (
            ("settle", self.settle_max_s, 0.0),
            ("measure", self.measure_s, 0.1),
            ("block", self.block_s, 0.05),
            ("tolerance", self.tolerance, 1e-12),
            ("record interval", self.record_every_s, 1e-7),
        ):
            if not (math.isfinite(v) and v >= lo):
                raise ConfigError(
                    f"{name} = {v!r} is not allowed; allowed: a finite value >= {lo:g}"
                )
        if not 0.0 < self.breakdown_slip < 1.0:
            raise ConfigError(
                f"breakdown slip {self.breakdown_slip!r} is not allowed; allowed: 0 < s_k < 1"
            )


def package_code_files(folder: str, module: str) -> list[Path]:
    """Every module of the package's ``folder`` (e.g. ``physics``) and the file ``module``: the
    code a stored result depends on."""
    package = Path(__file__).resolve().parent.parent
    return sorted((package / folder).glob("*.py")) + [Path(module).resolve()]


def files_digest(files: list[Path]) -> str:
    """A short digest of the contents of ``files``, for a fingerprint."""
    return source_digest(files)[:16]


def result_code_files() -> list[Path]:
    """The code that decides a point's result: every module of physics/ and this one."""
    return package_code_files("physics", __file__)


@functools.cache
def code_digest() -> str:
    """Digest of :func:`result_code_files` (their contents): points computed by other code have
    another fingerprint, so a sweep directory of them is refused rather than silently reused."""
    return files_digest(result_code_files())


def physics_fingerprint(values: Mapping[str, Any], **settings: Any) -> str:
    """Short hash of everything that decides a result except its grid coordinates.

    Model and numerics parameters, the run's ``settings`` (plain data) and the code that computes
    it (:func:`code_digest`); feed mass and excitation are grid coordinates, and the node-only
    parameters (rates, real-time factor) change nothing.
    """
    physics = {s.name: values[s.name] for s in MODEL_PARAMS + NUMERICS_PARAMS}
    text = json.dumps(
        {"physics": physics, "code": code_digest(), **settings}, sort_keys=True, default=str
    )
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def continue_steady(sim, omega_ss: float, settings: SteadySettings, presynchronise: bool) -> dict:
    """Set the supply to ``omega_ss`` (pre-synchronising first if asked), settle, measure.

    With ``presynchronise`` this is ``run_steady`` on a Simulation the caller keeps (for its end
    state).
    """
    wall0 = time.perf_counter()
    omega_ut = (1.0 - settings.breakdown_slip) * omega_ss
    if presynchronise:
        sim.presynchronise(omega_ss, omega_ut)
    else:
        sim.set_supply(omega_ss, omega_ut)
    result = settled_point(
        sim,
        presynchronise and settings.periodic_start,
        settings.settle_max_s,
        settings.measure_s,
        settings.block_s,
        settings.tolerance,
        settings.record_every_s,
    )
    result["presynchronised"] = presynchronise
    result["periodic_start"] = presynchronise and settings.periodic_start
    result["wall_time_s"] = time.perf_counter() - wall0
    return result


@dataclass(frozen=True)
class PointJob:
    """Everything a worker needs for one point (plain data, so it pickles to any worker)."""

    values: dict
    settings: SteadySettings
    spec: PointSpec
    fingerprint: str
    #: end state of the chain's previous point: {"state", "q_feed", "time_s"}; None = start fresh
    start: dict | None = None


def run_point(job: PointJob) -> dict:
    """One point's record: the operating point, the point's identity, and (chains) the end state.

    A typed core error (divergence, refused input) becomes a record with ``error`` set, so one bad
    point does not end the sweep; anything else is a bug and propagates.
    """
    spec, s = job.spec, job.settings
    values = dict(
        job.values, feed_mass_kg=float(spec.feed_mass_kg), excitation_n=int(spec.excitation_n)
    )
    record = {
        "key": spec.key,
        "fingerprint": job.fingerprint,
        "continuation": spec.continuation,
        "previous_omega_ss_rad_s": spec.previous_omega_ss_rad_s,
        "error": "",
    }
    wall0 = time.perf_counter()
    try:
        if spec.continuation == INDEPENDENT:
            result = run_steady(
                values,
                spec.omega_ss_rad_s,
                s.breakdown_slip,
                settle_max_s=s.settle_max_s,
                measure_s=s.measure_s,
                block_s=s.block_s,
                tolerance=s.tolerance,
                record_every_s=s.record_every_s,
                periodic_start=s.periodic_start,
            )
        else:
            sim = Simulation(values)
            if job.start is not None:
                sim.state = np.array(job.start["state"], dtype=float)
                sim.q_feed = np.array(job.start["q_feed"], dtype=float)
                sim.time_s = float(job.start["time_s"])
            result = continue_steady(sim, spec.omega_ss_rad_s, s, presynchronise=job.start is None)
            record["end_state"] = {
                "state": sim.state.tolist(),
                "q_feed": sim.q_feed.tolist(),
                "time_s": sim.time_s,
            }
    except ConveyorTwinError as exc:
        nan = math.nan
        result = {
            "omega_ss_rad_s": spec.omega_ss_rad_s,
            "feed_mass_kg": spec.feed_mass_kg,
            "excitation_n": spec.excitation_n,
            "speed_rad_s": nan,
            "transport_velocity_m_s": nan,
            "trough_amplitude_m": nan,
            "trough_direction_deg": nan,
            "tau_amplitude_m": nan,
            "synchronised": False,
            "settled": False,
            "settle_time_s": nan,
            "presynchronised": job.start is None,
            "periodic_start": job.start is None and s.periodic_start,
            "wall_time_s": time.perf_counter() - wall0,
        }
        record["error"] = str(exc)
    record.update(result)
    # the grid coordinates exactly as named (the simulation reports the feed mass via 20 particles)
    record.update(
        feed_mass_kg=spec.feed_mass_kg,
        excitation_n=spec.excitation_n,
        omega_ss_rad_s=spec.omega_ss_rad_s,
    )
    return record
