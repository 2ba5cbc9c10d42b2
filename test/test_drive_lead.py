"""Faster than real time the sim waits for its drive, within the supply timeout of wall time, and
runs on (the motors then unpowered) once the drive is silent that long (runner/drive_lead.py)."""

import threading
import time

import pytest
from polling import wait_until

from conveyor_twin.params.sim import SIM_PARAMS
from conveyor_twin.params.spec import load_node_params
from conveyor_twin.runner.drive_lead import DriveLead
from conveyor_twin.runner.twin import TwinRunner

SHIPPED = load_node_params(SIM_PARAMS, "sim_node")


def test_the_sim_waits_only_faster_than_real_time_and_while_the_drive_was_heard_lately():
    lead = DriveLead(0.5)
    assert (lead.lead_s, lead.grace_s) == (0.25, 0.5)
    assert lead.wait_s(10.0, 0.0, now_wall_s=100.0) == 0.0  # no drive has spoken
    lead.heard(1.0, wall_s=100.0)
    assert lead.wait_s(1.25, 0.0, now_wall_s=100.1) == 0.0  # within the lead
    assert lead.wait_s(1.3, 0.0, now_wall_s=100.1) == pytest.approx(0.4, abs=1e-12)
    assert lead.wait_s(1.3, 20.0, now_wall_s=100.1) == pytest.approx(0.4, abs=1e-12)
    for factor in (1.0, 0.5):  # at real time the supply's age is the drive's silence
        assert lead.wait_s(1.3, factor, now_wall_s=100.1) == 0.0
    assert lead.wait_s(1.3, 0.0, now_wall_s=100.5) == 0.0  # silent for the timeout: run on
    lead.heard(0.9, wall_s=100.6)  # a late, older supply: a sign of life, not a newer stamp
    assert lead.wait_s(1.3, 0.0, now_wall_s=100.7) == pytest.approx(0.4, abs=1e-12)
    lead.restart(0.0, wall_s=101.0)  # a reset: waited for from t = 0
    assert lead.wait_s(0.2, 0.0, now_wall_s=101.0) == 0.0
    assert lead.wait_s(0.3, 0.0, now_wall_s=101.0) == pytest.approx(0.5, abs=1e-12)


def test_a_reset_before_the_drive_has_spoken_waits_for_nothing():
    lead = DriveLead(0.5)
    lead.restart(0.0, wall_s=100.0)
    assert lead.wait_s(5.0, 0.0, now_wall_s=100.0) == 0.0


def test_fast_forwarding_the_worker_keeps_the_lead_of_a_slow_drive_and_runs_on_when_it_dies():
    r = TwinRunner({**SHIPPED, "real_time_factor": 0.0, "initial_synchronous_speed_rad_s": 160.0})
    chunk, lead = r.plan.chunk_s, r.drive_lead.lead_s
    flushed = []
    r.on_drive_wait = lambda: flushed.append(r.time_s)
    ready = threading.Event()
    r.on_info = lambda text: ready.set() if text.startswith("physics ready") else None
    stopping = threading.Event()
    worker = threading.Thread(target=r.work, args=(stopping,))
    worker.start()
    try:
        assert ready.wait(60.0)
        # the drive speaks with the sim's time (a chunk or two after 0 if the worker has already
        # run on: until the drive has spoken nothing holds it)
        first = r.time_s
        r.set_supply(160.0, 144.0, first)
        wait_until(lambda: r.drive_lead.waits == 1, "the first hold")
        # it stops at the last chunk that ends within the lead of the supply, not 1e-9 s later
        assert first + lead - chunk < r.time_s <= first + lead + 1e-9
        assert flushed and flushed[0] == pytest.approx(r.time_s, abs=1e-12)
        time.sleep(0.1)
        assert r.time_s <= first + lead + 1e-9 and r.supply_state.source == "drive"
        stamp = r.time_s
        r.set_supply(160.0, 144.0, stamp)  # the drive catches up: as far again, no further
        wait_until(lambda: r.drive_lead.waits == 2, "the second hold")
        held_at, heard_at = r.time_s, time.monotonic()
        assert stamp + lead - chunk < held_at <= stamp + lead + 1e-9
        # the drive says no more: after the timeout of wall time the sim runs on, unpowered
        wait_until(lambda: r.supply_state.source == "none", "the supply to lapse")
        assert time.monotonic() - heard_at > 0.4
        assert r.supply.losses == 1 and r.drive_lead.waits == 2
        assert r.drive_lead.waited_s > 0.4
        assert r.supply_state.age_s > r.supply.timeout_s
    finally:
        stopping.set()
        r.wake()
        worker.join(10.0)
    assert not worker.is_alive()


def test_at_real_time_a_silent_drive_never_holds_the_sim():
    r = TwinRunner({**SHIPPED, "real_time_factor": 1.0, "initial_synchronous_speed_rad_s": 160.0})
    r.set_supply(160.0, 144.0, 0.0)
    r.chunk()
    assert not r.drive_lead.hold(10.0, r.pacer.real_time_factor, lambda: None)
    assert r.drive_lead.waits == 0
