"""Phase measurement and expectations: what a stretch of simulation shows, and whether it holds.

Phases and waits are measured the way ``conveyor-twin steady`` measures
(``physics.window.Window``, ``window_values`` and, for a phase's engineering outputs,
``engineering_figures``, as ``operating_point`` does), so a phase and a steady state at the same
point agree; the headless player and the live one use the same functions.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from conveyor_twin.physics import layout as L
from conveyor_twin.physics.simulation import Record, Simulation
from conveyor_twin.physics.steady import engineering_figures
from conveyor_twin.physics.window import Window, holds_a_period, window_values
from conveyor_twin.runner.scenario import BOOLEAN_RESULTS, WAIT_RESULTS, Scenario

#: the keys of ``steady``'s operating point that a phase reports as measured: those a wait may
#: bound, and ``synchronised``
WINDOW_KEYS = WAIT_RESULTS + BOOLEAN_RESULTS


def window_results(sim: Simulation, record: Record) -> dict[str, Any]:
    """``steady``'s measurement of a stretch, or only the speed if it holds no whole period."""
    if not holds_a_period(record):
        speed = float(np.mean(record.qd[:, L.PHI1])) if len(record.t) else 0.0
        out: dict[str, Any] = {k: None for k in WINDOW_KEYS}
        out.update(speed_rad_s=speed, synchronised=False)
        return out
    values = window_values(Window.of(record))
    return {k: values[k] for k in WINDOW_KEYS}


def engineering_results(
    sim: Simulation, record: Record, omega_ss: np.ndarray, omega_ut: np.ndarray
) -> dict[str, float]:
    """A phase's engineering outputs: ``steady``'s (``physics.steady.engineering_figures``) over
    the same whole periods, at the supply in force at each sample."""
    return engineering_figures(sim.p, record, omega_ss, omega_ut)


def evaluate(sc: Scenario, phases: dict[str, dict], waits: list[dict]) -> list[dict]:
    """Each check of each expectation with its value and result; a wait that timed out fails
    unless the scenario says what it expects of it."""
    out = []
    by_wait = {w["name"]: w for w in waits}
    explicit = {
        x.target for x in sc.expect if x.kind == "wait" and any(k == "met" for k, _ in x.checks)
    }
    for wait in sc.waits:
        if wait.name not in explicit:
            w = by_wait.get(wait.name)
            out.append(
                {
                    "wait": wait.name,
                    "result": "met",
                    "value": None if w is None else w["met"],
                    "allowed": "true",
                    "passed": bool(w and w["met"]),
                }
            )
    for x in sc.expect:
        target = (phases if x.kind == "phase" else by_wait).get(x.target)
        for key, band in x.checks:
            value = None if target is None else target.get(key)
            out.append(
                {
                    x.kind: x.target,
                    "result": key,
                    "value": value,
                    "allowed": band.describe(),
                    "min": band.minimum,
                    "max": band.maximum,
                    "passed": band.holds(value),
                }
            )
    return out
