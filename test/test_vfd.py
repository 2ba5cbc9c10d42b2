"""The VFD core's state machine (conveyor_twin.drive.vfd): ramps, limits, skip bands, run/stop,
bad setpoints."""

import math

import pytest

from conveyor_twin.drive.setpoint import SetpointError
from conveyor_twin.drive.vfd import DriveState, Vfd
from conveyor_twin.drive.vfd_config import VfdConfig
from vfd_helpers import DT, run_until, running_drive


def test_acceleration_0_to_50_hz_takes_50_over_60_of_the_accel_time():
    vfd = running_drive(50.0, accel_time_s=10.0, max_frequency_hz=60.0)
    t = run_until(vfd, lambda v: v.output_frequency_hz >= 50.0)
    assert t == pytest.approx(50.0 / 60.0 * 10.0, abs=DT)  # 8.333 s, +-1 step
    assert vfd.output_frequency_hz == 50.0
    assert vfd.state is DriveState.AT_REFERENCE


def test_deceleration_50_to_20_hz_follows_the_decel_time():
    vfd = running_drive(
        50.0, accel_time_s=1.0, decel_time_s=5.0, max_frequency_hz=60.0, skip_bands_hz=()
    )
    run_until(vfd, lambda v: v.state is DriveState.AT_REFERENCE)
    vfd.set_reference(20.0)
    assert vfd.state is DriveState.DECELERATING
    t = run_until(vfd, lambda v: v.output_frequency_hz <= 20.0)
    assert t == pytest.approx(30.0 / 60.0 * 5.0, abs=DT)  # 2.5 s
    assert vfd.output_frequency_hz == 20.0


def test_output_is_linear_in_time_during_the_ramp():
    vfd = running_drive(60.0, accel_time_s=6.0, max_frequency_hz=60.0)
    for _ in range(300):
        vfd.step(DT)
    assert vfd.output_frequency_hz == pytest.approx(30.0, abs=1e-9)  # 10 Hz/s for 3 s


def test_one_large_step_gives_the_same_output_as_many_small_ones():
    a = running_drive(40.0, accel_time_s=6.0)
    b = running_drive(40.0, accel_time_s=6.0)
    a.step(2.5)
    for _ in range(250):
        b.step(DT)
    assert a.output_frequency_hz == pytest.approx(b.output_frequency_hz, abs=1e-9)  # both 25 Hz


def test_synchronous_and_breakdown_speed_follow_pole_pairs_and_breakdown_slip():
    vfd = running_drive(50.0, accel_time_s=1.0, pole_pairs=2, breakdown_slip=0.1)
    run_until(vfd, lambda v: v.state is DriveState.AT_REFERENCE)
    assert vfd.synchronous_speed_rad_s == pytest.approx(
        2 * math.pi * 50.0 / 2, rel=1e-12
    )  # 157.08 rad/s
    assert vfd.breakdown_speed_rad_s == pytest.approx(0.9 * 2 * math.pi * 50.0 / 2, rel=1e-12)
    three = running_drive(50.0, accel_time_s=1.0, pole_pairs=3)
    run_until(three, lambda v: v.state is DriveState.AT_REFERENCE)
    assert three.synchronous_speed_rad_s == pytest.approx(2 * math.pi * 50.0 / 3, rel=1e-12)


def test_reference_above_maximum_is_clamped_and_reported():
    vfd = running_drive(10.0, accel_time_s=1.0, max_frequency_hz=60.0)
    result = vfd.set_reference(75.0)
    assert result.clamped and result.requested_hz == 75.0 and result.reference_hz == 60.0
    run_until(vfd, lambda v: v.state is DriveState.AT_REFERENCE)
    assert vfd.output_frequency_hz == 60.0
    assert not vfd.set_reference(60.0).clamped


def test_raising_the_maximum_lets_a_clamped_reference_through():
    vfd = running_drive(75.0, accel_time_s=1.0, max_frequency_hz=60.0)
    run_until(vfd, lambda v: v.state is DriveState.AT_REFERENCE)
    vfd.reconfigure(max_frequency_hz=80.0)
    run_until(vfd, lambda v: v.state is DriveState.AT_REFERENCE)
    assert vfd.output_frequency_hz == 75.0


def test_reference_below_minimum_runs_at_minimum_and_stop_goes_below_it_to_zero():
    vfd = running_drive(2.0, accel_time_s=1.0, min_frequency_hz=5.0, skip_bands_hz=())
    run_until(vfd, lambda v: v.state is DriveState.AT_REFERENCE)
    assert vfd.output_frequency_hz == 5.0
    vfd.stop()
    run_until(vfd, lambda v: v.state is DriveState.STOPPED)
    assert vfd.output_frequency_hz == 0.0


def test_stop_ramps_down_at_the_decel_rate_and_ends_stopped():
    vfd = running_drive(30.0, accel_time_s=1.0, decel_time_s=12.0, max_frequency_hz=60.0)
    run_until(vfd, lambda v: v.state is DriveState.AT_REFERENCE)
    outcome = vfd.stop()
    assert outcome.success
    assert vfd.state is DriveState.DECELERATING
    t = run_until(vfd, lambda v: v.state is DriveState.STOPPED)
    assert t == pytest.approx(30.0 / 60.0 * 12.0, abs=DT)  # 6 s
    assert vfd.output_frequency_hz == 0.0 and vfd.synchronous_speed_rad_s == 0.0
    assert not vfd.running


def test_states_through_a_run():
    vfd = Vfd(VfdConfig(accel_time_s=1.0, decel_time_s=1.0))
    assert vfd.state is DriveState.STOPPED
    vfd.set_reference(30.0)
    assert vfd.state is DriveState.STOPPED  # a reference alone does not run the drive
    vfd.start()
    seen = [vfd.state]
    for _ in range(200):
        vfd.step(DT)
        seen.append(vfd.state)
    vfd.stop()
    for _ in range(200):
        vfd.step(DT)
        seen.append(vfd.state)
    order = [s for i, s in enumerate(seen) if i == 0 or s is not seen[i - 1]]
    assert order == [
        DriveState.ACCELERATING,
        DriveState.AT_REFERENCE,
        DriveState.DECELERATING,
        DriveState.STOPPED,
    ]


def time_inside(vfd, lo, hi, t_total, dt=DT):
    inside = 0.0
    for _ in range(round(t_total / dt)):
        vfd.step(dt)
        if lo < vfd.output_frequency_hz < hi:
            inside += dt
    return inside


def test_skip_band_is_crossed_at_the_ramp_rate_without_dwelling():
    lo, hi = 11.4, 16.3
    vfd = running_drive(
        30.0, accel_time_s=6.0, decel_time_s=3.0, max_frequency_hz=60.0, skip_bands_hz=(lo, hi)
    )
    up = time_inside(vfd, lo, hi, 5.0)
    assert vfd.output_frequency_hz == 30.0
    assert up <= (hi - lo) / 10.0 + DT  # 0.49 s at 10 Hz/s
    vfd.set_reference(0.0)
    down = time_inside(vfd, lo, hi, 5.0)
    assert vfd.output_frequency_hz == 0.0
    assert down <= (hi - lo) / 20.0 + DT  # 0.245 s at 20 Hz/s


def test_reference_inside_a_skip_band_is_held_at_the_edge_of_the_approach_side():
    lo, hi = 11.4, 16.3
    vfd = running_drive(14.0, accel_time_s=6.0, skip_bands_hz=(lo, hi))
    run_until(vfd, lambda v: v.state is DriveState.AT_REFERENCE)
    assert vfd.output_frequency_hz == lo  # approached from below
    assert vfd.held_at_skip_band
    vfd.set_reference(30.0)
    run_until(vfd, lambda v: v.state is DriveState.AT_REFERENCE)
    vfd.set_reference(14.0)
    run_until(vfd, lambda v: v.state is DriveState.AT_REFERENCE)
    assert vfd.output_frequency_hz == hi  # approached from above
    for _ in range(1000):  # and it stays there
        vfd.step(DT)
    assert vfd.output_frequency_hz == hi


def test_reference_moved_into_a_band_while_crossing_it_finishes_the_crossing():
    lo, hi = 11.4, 16.3
    vfd = running_drive(30.0, accel_time_s=6.0, skip_bands_hz=(lo, hi))
    run_until(vfd, lambda v: v.output_frequency_hz > 13.0)
    vfd.set_reference(12.0)
    run_until(vfd, lambda v: v.state is DriveState.AT_REFERENCE)
    assert vfd.output_frequency_hz == hi


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, -1.0, -1e-9, "20", None, True])
def test_bad_setpoint_is_refused_naming_it_and_the_last_reference_stays(bad):
    vfd = running_drive(20.0, accel_time_s=1.0)
    run_until(vfd, lambda v: v.state is DriveState.AT_REFERENCE)
    with pytest.raises(SetpointError) as info:
        vfd.set_reference(bad)
    assert repr(bad) in str(info.value) and info.value.value is bad
    assert "keeping 20 Hz" in str(info.value)
    assert vfd.reference_hz == 20.0
    for _ in range(100):
        vfd.step(DT)
    assert vfd.output_frequency_hz == 20.0 and vfd.state is DriveState.AT_REFERENCE


def test_zero_and_negative_zero_are_valid_setpoints():
    vfd = Vfd()
    assert vfd.set_reference(-0.0).reference_hz == 0.0
    assert vfd.set_reference(0).reference_hz == 0.0


def test_reset_without_fault_and_repeated_commands_are_harmless():
    vfd = Vfd()
    assert vfd.reset_fault().success
    assert vfd.stop().message == "already stopped"
    assert vfd.start().success and vfd.start().message == "already running"


def test_step_refuses_negative_or_non_finite_dt():
    vfd = Vfd()
    for bad in (-DT, math.nan, math.inf):
        with pytest.raises(ValueError):
            vfd.step(bad)
