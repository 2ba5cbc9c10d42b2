"""The supply watchdog: the motors run only on a fresh drive supply (ROS-free)."""

import pytest

from conveyor_twin.errors import ConfigError
from conveyor_twin.watchdog.supply import SupplyWatchdog

TIMEOUT_S = 0.25
W_SS, W_UT = 160.0, 144.0


def test_a_fresh_drive_supply_powers_the_motors_until_it_is_older_than_the_timeout():
    w = SupplyWatchdog(TIMEOUT_S)
    w.offer(1.00, W_SS, W_UT, now_s=1.01)
    s = w.state(1.20)
    assert (s.source, s.omega_ss_rad_s, s.omega_ut_rad_s) == ("drive", W_SS, W_UT)
    assert s.age_s == pytest.approx(0.20, abs=1e-12)
    s = w.state(1.26)  # 0.26 s after the stamp
    assert (s.source, s.omega_ss_rad_s, s.omega_ut_rad_s) == ("none", 0.0, 0.0)
    assert "no motor supply from the drive for 0.26 s" in s.describe(TIMEOUT_S)
    assert "motors unpowered" in s.describe(TIMEOUT_S)
    assert w.losses == 1
    w.offer(1.30, W_SS, W_UT, now_s=1.30)  # a restarted drive takes over
    assert w.state(1.31).source == "drive"
    assert w.losses == 1


def test_without_any_supply_the_motors_are_unpowered_from_the_start():
    w = SupplyWatchdog(TIMEOUT_S)
    s = w.state(0.5)
    assert (s.source, s.omega_ss_rad_s) == ("none", 0.0) and s.age_s == pytest.approx(0.5)
    assert w.losses == 0  # never powered: nothing was lost


@pytest.mark.parametrize(
    "stamp_s, now_s, words",
    [
        (
            5.0,
            0.01,
            "ahead of simulation time",
        ),  # sent before a reset, or a drive of an earlier run
        (1.7e9, 3.0, "use_sim_time"),  # a drive on the wall clock
        (0.0, 0.30, "0.300 s old"),  # delayed past the timeout
    ],
)
def test_a_stale_or_foreign_supply_is_refused_with_the_reason_and_powers_nothing(
    stamp_s, now_s, words
):
    w = SupplyWatchdog(TIMEOUT_S)
    with pytest.raises(ConfigError, match=words):
        w.offer(stamp_s, W_SS, W_UT, now_s)
    assert w.state(now_s).source == "none"


@pytest.mark.parametrize("supply", [(float("nan"), 0.0), (-1.0, 0.0), (100.0, 120.0)])
def test_impossible_supply_values_are_refused_and_the_supply_in_force_kept(supply):
    w = SupplyWatchdog(TIMEOUT_S)
    w.offer(1.0, W_SS, W_UT, 1.0)
    with pytest.raises(ConfigError):
        w.offer(1.05, *supply, 1.05)
    assert w.state(1.1).omega_ss_rad_s == W_SS


def test_an_older_supply_arriving_late_does_not_replace_a_newer_one():
    w = SupplyWatchdog(TIMEOUT_S)
    w.offer(1.10, W_SS, W_UT, 1.10)
    w.offer(1.05, 50.0, 45.0, 1.10)
    assert w.state(1.11).omega_ss_rad_s == W_SS


def test_reset_forgets_the_supplies_taken_before_it():
    w = SupplyWatchdog(TIMEOUT_S)
    w.offer(0.10, W_SS, W_UT, 0.10)
    w.restart(0.0)  # sim/reset to t = 0: the supply stamped 0.10 s must not carry over
    s = w.state(0.0)
    assert s.source == "none" and s.omega_ss_rad_s == 0.0
    assert w.losses == 0  # a reset is not a loss of supply


def test_the_pre_synchronised_start_stands_in_until_the_drive_speaks_and_never_after():
    w = SupplyWatchdog(TIMEOUT_S, initial=(W_SS, W_UT))
    assert w.state(10.0).source == "initial"  # the sim on its own at its working point
    w.restart(0.0)
    assert w.state(0.0).source == "initial"
    w.offer(0.01, 0.0, 0.0, 0.01)  # the drive speaks (stopped: supplies nothing)
    s = w.state(0.02)
    assert (s.source, s.omega_ss_rad_s) == ("drive", 0.0)
    assert w.state(0.3).source == "none"
    assert w.losses == 1
    w.restart(0.0)  # reset with the drive dead: unpowered, the start supply does not come back
    assert w.state(0.0).source == "none"


def test_a_timeout_that_is_not_positive_is_refused():
    with pytest.raises(ConfigError, match="supply timeout"):
        SupplyWatchdog(0.0)
