"""Physics-only speed: simulated seconds per wall second of the full model, after JIT warm-up."""

from __future__ import annotations

import os
import statistics
import time

from conveyor_twin.physics.kernel import compile_target
from conveyor_twin.physics.simulation import presynchronised


def measure(
    values: dict, omega_ss: float, duration_s: float, repeats: int, breakdown_slip: float = 0.1
) -> dict:
    sim = presynchronised(values, omega_ss, breakdown_slip)
    sim.advance(0.01, 1e-3)  # JIT warm-up (or cache load)
    factors = []
    for _ in range(max(1, repeats)):
        t0 = time.perf_counter()
        sim.advance(duration_s, 1e-3)
        factors.append(duration_s / (time.perf_counter() - t0))
    rtf = statistics.median(factors)
    return {
        "real_time_factor": rtf,
        "real_time_factor_min": min(factors),
        "real_time_factor_max": max(factors),
        "steps_per_second": rtf / sim.dt,
        "particle_substeps_per_second": rtf
        / sim.dt
        * (sim.n_impact if sim.scheme == "multirate" else 1),
        "repeats": len(factors),
        "duration_s": duration_s,
        "integrator": sim.scheme,
        "time_step_s": sim.dt,
        "contact_substeps": sim.n_impact,
        "resting_substeps": sim.n_rest,
        "feed_mass_kg": sim.feed_mass_kg,
        "omega_ss_rad_s": omega_ss,
        "load_average_1min": os.getloadavg()[0],
        # the figures of one CPU model are not those of another (vector units, clock)
        "cpu": compile_target()[1],
    }
