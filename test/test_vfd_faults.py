"""The VFD core's faults (conveyor_twin.drive.vfd, drive/faults.py): stall and setpoint
supervision, trips, resets, the fault history and the counters."""

import math

import pytest

from conveyor_twin.drive.faults import Fault
from conveyor_twin.drive.setpoint import SetpointError
from conveyor_twin.drive.vfd import DriveState, Vfd
from conveyor_twin.drive.vfd_config import VfdConfig
from vfd_helpers import DT, run_until, running_drive


def stalling_drive(**config):
    config = {"accel_time_s": 1.0, "stall_trip_time_s": 2.0, "skip_bands_hz": (), **config}
    vfd = running_drive(50.0, **config)
    run_until(vfd, lambda v: v.state is DriveState.AT_REFERENCE)
    return vfd


def test_motor_stall_trips_after_the_trip_time_and_coasts():
    vfd = stalling_drive()
    w_ss = vfd.synchronous_speed_rad_s
    t = 0.0
    while vfd.fault is None:
        assert t < 10.0
        vfd.measure_speed(0.8 * w_ss)  # slip 0.2 > breakdown slip 0.1
        vfd.step(DT)
        t += DT
    assert t == pytest.approx(2.0, abs=DT)
    assert vfd.fault is Fault.MOTOR_STALLED and vfd.fault.value == "motor stalled"
    assert vfd.state is DriveState.FAULT
    assert vfd.output_frequency_hz == 0.0
    assert vfd.synchronous_speed_rad_s == 0.0 and vfd.breakdown_speed_rad_s == 0.0
    assert "slip 0.200" in vfd.fault_detail


def test_no_stall_trip_below_breakdown_slip_or_without_speed_measurement():
    vfd = stalling_drive()
    w_ss = vfd.synchronous_speed_rad_s
    for _ in range(500):
        vfd.measure_speed(0.95 * w_ss)  # slip 0.05: normal load
        vfd.step(DT)
    assert vfd.fault is None
    for _ in range(500):  # no simulation feeding speeds: supervision suspended, not a stall
        vfd.step(DT)
    assert vfd.fault is None and vfd.measured_speed_rad_s is None


def test_short_slip_excursion_does_not_trip():
    vfd = stalling_drive()
    w_ss = vfd.synchronous_speed_rad_s
    for i in range(1000):  # 1.5 s high slip, 0.5 s normal, repeatedly
        vfd.measure_speed((0.5 if i % 200 < 150 else 0.99) * w_ss)
        vfd.step(DT)
    assert vfd.fault is None


def test_stall_supervision_is_off_with_zero_trip_time():
    vfd = stalling_drive(stall_trip_time_s=0.0)
    for _ in range(1000):
        vfd.measure_speed(0.0)
        vfd.step(DT)
    assert vfd.fault is None


def test_fault_refuses_start_and_reset_returns_to_stopped():
    vfd = stalling_drive()
    while vfd.fault is None:
        vfd.measure_speed(0.0)
        vfd.step(DT)
    refused = vfd.start()
    assert not refused.success and "motor stalled" in refused.message
    assert vfd.state is DriveState.FAULT
    reset = vfd.reset_fault()
    assert reset.success
    assert vfd.state is DriveState.STOPPED and vfd.fault is None
    assert vfd.start().success
    assert vfd.state is DriveState.ACCELERATING  # the reference was kept


def test_setpoint_watchdog_trips_and_reset_needs_a_fresh_setpoint():
    vfd = running_drive(20.0, accel_time_s=1.0, setpoint_timeout_s=0.5)
    t = 0.0
    while vfd.fault is None:
        assert t < 10.0
        vfd.step(DT)
        t += DT
    assert t == pytest.approx(0.5, abs=2 * DT)
    assert vfd.fault is Fault.SETPOINT_TIMEOUT and vfd.output_frequency_hz == 0.0
    refused = vfd.reset_fault()
    assert not refused.success and "publish a frequency setpoint" in refused.message
    assert vfd.state is DriveState.FAULT
    vfd.set_reference(20.0)
    assert vfd.reset_fault().success and vfd.state is DriveState.STOPPED


def test_watchdog_is_fed_by_valid_setpoints_only_and_sleeps_while_stopped():
    vfd = running_drive(20.0, accel_time_s=1.0, setpoint_timeout_s=0.5)
    for _ in range(300):
        vfd.set_reference(20.0)
        vfd.step(DT)
    assert vfd.fault is None
    for _ in range(60):
        with pytest.raises(SetpointError):
            vfd.set_reference(math.nan)
        vfd.step(DT)
    assert vfd.fault is Fault.SETPOINT_TIMEOUT
    idle = Vfd(VfdConfig(setpoint_timeout_s=0.5))
    idle.step(10.0)
    assert idle.fault is None


def test_faults_are_remembered_newest_first_and_counted_with_the_starts_and_the_run_time():
    vfd = running_drive(30.0, accel_time_s=1.0, skip_bands_hz=(), stall_trip_time_s=0.1)
    run_until(vfd, lambda v: v.state is DriveState.AT_REFERENCE)
    for _ in range(20):  # slip 0.5 for 0.2 s: stalled
        vfd.measure_speed(0.5 * vfd.synchronous_speed_rad_s)
        vfd.step(DT)
    assert vfd.fault is Fault.MOTOR_STALLED
    run_time = vfd.run_time_s
    vfd.step(1.0)  # output off: no run time
    assert vfd.run_time_s == run_time
    vfd.trip(Fault.COMMUNICATION_TIMEOUT, "a second fault while one is active")
    assert (
        vfd.fault is Fault.MOTOR_STALLED and vfd.fault_count == 1
    )  # the first one explains the stop
    assert vfd.reset_fault().success and vfd.start().success and vfd.start().success  # one start
    vfd.step(DT)  # from 0 Hz: the output comes on in this step
    vfd.step(0.5)
    assert vfd.run_time_s == pytest.approx(run_time + 0.5, abs=1e-12)
    vfd.trip(Fault.COMMUNICATION_TIMEOUT, "fieldbus silent")
    assert vfd.output_frequency_hz == 0.0 and not vfd.running
    assert vfd.fault_history == (Fault.COMMUNICATION_TIMEOUT, Fault.MOTOR_STALLED)
    assert vfd.fault_count == 2 and vfd.start_count == 2
