"""Continuation points: settle-and-measure on a Simulation the sweep keeps, from any state."""

import math

import numpy as np
import pytest

from conveyor_twin.physics.simulation import Simulation
from conveyor_twin.physics.steady import run_steady
from conveyor_twin.sweep.continuation import (
    PointJob,
    SteadySettings,
    continue_steady,
    physics_fingerprint,
    run_point,
)
from conveyor_twin.sweep.grid import PointSpec

SETTINGS = SteadySettings(settle_max_s=0.5, measure_s=0.3)


def test_a_presynchronised_continuation_point_is_exactly_run_steady():
    values = {"feed_mass_kg": 1.0}
    ref = run_steady(values, 150.0, 0.1, settle_max_s=0.5, measure_s=0.3)
    got = continue_steady(Simulation(values), 150.0, SETTINGS, presynchronise=True)
    for k, v in ref.items():
        if k != "wall_time_s":
            assert got[k] == v, k


def test_a_chain_point_starts_from_the_given_end_state_not_from_rest():
    spec0 = PointSpec(40, 1.0, 150.0, "up")
    fp = physics_fingerprint(Simulation().values, steady={})
    first = run_point(PointJob(Simulation().values, SETTINGS, spec0, fp))
    end = first["end_state"]
    assert len(end["state"]) == 92 and len(end["q_feed"]) == 3
    assert end["time_s"] == pytest.approx(first["settle_time_s"] + 0.3, abs=0.02)
    second = run_point(
        PointJob(Simulation().values, SETTINGS, PointSpec(40, 1.0, 151.0, "up", 150.0), fp, end)
    )
    assert second["presynchronised"] is False and second["error"] == ""
    assert second["end_state"]["time_s"] > end["time_s"]  # the chain's clock runs on
    # vibrator angles continue from the stored state (a fresh start would begin near 0)
    assert second["end_state"]["state"][3] > end["state"][3] > 10.0
    assert second["speed_rad_s"] == pytest.approx(151.0, abs=1.0)


def test_a_typed_core_error_becomes_a_record_with_the_reason_not_a_crash(monkeypatch):
    from conveyor_twin.errors import DivergenceError
    from conveyor_twin.sweep import continuation

    def diverge(*_args, **_kw):
        raise DivergenceError(
            "the simulation diverged (non-finite state) after t = 1.000000 s", 1.0
        )

    monkeypatch.setattr(continuation, "continue_steady", diverge)
    rec = run_point(PointJob(Simulation().values, SETTINGS, PointSpec(40, 1.0, 150.0, "up"), "fp"))
    assert "diverged" in rec["error"]
    assert math.isnan(rec["transport_velocity_m_s"]) and rec["synchronised"] is False
    assert "end_state" not in rec  # the chain's next point starts afresh
    assert (rec["feed_mass_kg"], rec["omega_ss_rad_s"], rec["key"]) == (
        1.0,
        150.0,
        "40N/1kg/150/up",
    )


def test_the_fingerprint_ignores_grid_coordinates_and_node_rates_but_not_physics_or_settings():
    base = Simulation().values
    fp = physics_fingerprint(base, steady={"settle": 1})
    assert (
        physics_fingerprint(
            {**base, "feed_mass_kg": 3.0, "excitation_n": 80, "clock_rate_hz": 10.0},
            steady={"settle": 1},
        )
        == fp
    )
    assert (
        physics_fingerprint({**base, "eliminator_stiffness_n_m": 1.0}, steady={"settle": 1}) != fp
    )
    assert physics_fingerprint(base, steady={"settle": 2}) != fp
    assert np.all(np.isfinite(Simulation().state))


def test_the_fingerprint_changes_with_the_code_that_computes_a_point(monkeypatch):
    from conveyor_twin.sweep import continuation

    files = {p.name for p in continuation.result_code_files()}
    assert {"integrator.py", "feed.py", "settling.py", "steady.py", "continuation.py"} <= files
    base = Simulation().values
    fp = physics_fingerprint(base, steady={"settle": 1})
    monkeypatch.setattr(continuation, "code_digest", lambda: "other code")
    assert physics_fingerprint(base, steady={"settle": 1}) != fp
