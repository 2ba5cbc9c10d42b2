"""Phase measurement and expectations: what a stretch of simulation shows, and whether it holds.

Phases and waits are measured the way ``conveyor-twin steady`` measures
(``physics.steady.Window`` through ``operating_point``), so a phase and a steady state at the same
point agree; the headless player and the live one use the same functions.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from conveyor_twin.physics import layout as L
from conveyor_twin.physics.simulation import Record, Simulation
from conveyor_twin.physics.steady import Window, operating_point
from conveyor_twin.runner.scenario import BOOLEAN_RESULTS, WAIT_RESULTS, Scenario

#: the keys of ``steady``'s operating point that a phase reports as measured: those a wait may
#: bound, and ``synchronised``
WINDOW_KEYS = WAIT_RESULTS + BOOLEAN_RESULTS


def window_results(sim: Simulation, record: Record) -> dict[str, Any]:
    """``steady``'s measurement of a stretch, or only the speed if it holds no whole period."""
    speed = float(np.mean(record.qd[:, L.PHI1])) if len(record.t) else 0.0
    span = float(record.t[-1] - record.t[0]) if len(record.t) > 1 else 0.0
    if abs(speed) * span < 2.0 * math.pi * 1.01:
        out: dict[str, Any] = {k: None for k in WINDOW_KEYS}
        out.update(speed_rad_s=speed, synchronised=False)
        return out
    point = operating_point(sim, Window.of(record), False, 0.0)
    return {k: point[k] for k in WINDOW_KEYS}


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
