"""Modbus against the live twin: the drive's motor-speed registers agree with the sim's vibrators.

The drive (wall clock, its own free Modbus port) is run up to 50.93 Hz (160 rad/s synchronous)
over Modbus first; then sim_node starts pre-synchronised at 160 rad/s, so the vibrators are at the
working point from the start and no ramp through the resonances has to be simulated.
"""

import time

import pytest

from conveyor_twin.drive import modbus_map as M
from modbus_helpers import free_port, status, wait_listening
from test_drive_node import start_drive, stop_drive
from sim_probe import Probe
from processes import start_node, stop_process

SPEED_RAD_S = 160.0
#: the speed registers hold 0.1 rad/s: half a step of rounding
QUANTUM = 0.05 + 1e-9
#: joint_states samples (200 Hz, simulation time) a register value is compared with: the drive's
#: copy is one of the latest few the probe has seen too
RECENT = 40


def test_input_register_3_is_the_sims_vibrator_1_speed(graph, tmp_path):
    port = free_port()
    drive, drive_log = start_drive(tmp_path, "accel_time_s:=0.5", f"modbus_port:={port}")
    nodes = []
    probe = None
    try:
        c = wait_listening(port, alive=lambda: drive.poll() is None)
        assert c.write_multiple_registers(0, [1, 5093])
        deadline = time.monotonic() + 30.0
        while not status(c) & M.Status.AT_REFERENCE:
            assert time.monotonic() < deadline, "the drive did not reach 50.93 Hz"
            time.sleep(0.05)
        nodes.append(
            start_node(
                "sim_node", tmp_path, graph, f"initial_synchronous_speed_rad_s:={SPEED_RAD_S}"
            )
        )
        probe = Probe()
        probe.record_streams(["joints"])
        probe.spin_until(
            lambda: len(probe.joints) > RECENT and status(c) & M.Status.SPEED_VALID,
            timeout_s=120.0,
            what="vibrator speeds at the probe and at the drive",
        )
        for _ in range(10):
            words = c.read_input_registers(3, 3)
            probe.spin_for(0.05)
            recent = probe.joints[-RECENT:]
            for register, joint in ((0, "vibrator_1"), (1, "vibrator_2")):
                speeds = [abs(v[names.index(joint)]) for _, names, _, v in recent]
                assert min(speeds) - QUANTUM <= words[register] / 10 <= max(speeds) + QUANTUM, (
                    joint,
                    words[register],
                    min(speeds),
                    max(speeds),
                )
            # at the working point, within the slip
            assert words[0] / 10 == pytest.approx(159.77, abs=0.5)
            assert words[2] == 1600  # synchronous speed 160.0 rad/s
    finally:
        if probe is not None:
            probe.close()
        for name, proc, log in nodes:
            stop_process(proc)
            log.close()
            assert "Traceback" not in (tmp_path / f"{name}.log").read_text()
        text = stop_drive(drive, drive_log, tmp_path)
        assert "Traceback" not in text, text
