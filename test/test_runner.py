"""The ROS-free runner: sampling plan, pacing, requests between chunks, drive and camera in
loop."""

import math
import re
import threading
import time

import numpy as np
import pytest
from polling import wait_until

from conveyor_twin.analysis.pipeline import AnalysisConfig, AnalysisPipeline
from conveyor_twin.drive.vfd import Vfd
from conveyor_twin.drive.vfd_config import VfdConfig
from conveyor_twin.params.sim import SIM_PARAMS
from conveyor_twin.params.spec import load_node_params
from conveyor_twin.physics import layout as L
from conveyor_twin.physics.simulation import Record, Simulation
from conveyor_twin.runner.pacing import Pacer, SamplingPlan
from conveyor_twin.runner.twin import TwinRunner, static_equilibrium

SHIPPED = load_node_params(SIM_PARAMS, "sim_node")


def plan(**overrides):
    return SamplingPlan({**load_node_params(SIM_PARAMS, "sim_node"), **overrides})


def test_sampling_plan_records_on_the_fastest_grid_and_each_stream_keeps_its_average_rate():
    p = plan(
        time_step_s=1e-5,
        displacement_rate_hz=1000.0,
        joint_state_rate_hz=300.0,
        particles_rate_hz=200.0,
        clock_rate_hz=1000.0,
        chunk_duration_s=0.01,
    )
    assert p.decimation == 100 and p.chunk_s == pytest.approx(0.01)
    t = np.arange(1, 1001) * 1e-3  # one second of grid samples
    assert len(p.select("displacement", t)) == 1000
    assert len(p.select("joint_state", t)) == 300  # 3.33 grid periods apart on average
    assert np.all(np.diff(t[p.select("particles", t)]) == pytest.approx(5e-3))
    # a chunk shorter than the grid period is one grid period: no simulated time between chunks
    assert plan(chunk_duration_s=1e-4).chunk_s == pytest.approx(1e-3)


def test_pacer_keeps_the_schedule_counts_overruns_and_moves_the_schedule_when_far_behind():
    pacer = Pacer(0.5)
    assert pacer.delay_s(0.01, now=100.0) == 0.0  # no schedule before the first chunk
    pacer.chunk_done(
        0.01, 0.01, started=99.0, now=100.0
    )  # the first chunk (JIT compile) sets the schedule
    assert pacer.delay_s(0.02, now=100.0) == pytest.approx(
        0.02
    )  # 0.01 s simulated = 0.02 s wall at 0.5
    pacer.chunk_done(0.01, 0.02, started=100.02, now=100.05)  # took 0.03 s of a 0.02 s budget
    assert pacer.overruns == 1 and pacer.lag_s == pytest.approx(0.03)
    pacer.chunk_done(0.01, 0.03, started=100.05, now=100.05 + 1.0)  # a stall: 1 s late
    assert pacer.slipped_s == pytest.approx(1.01) and pacer.lag_s == 0.0
    assert pacer.delay_s(0.04, now=101.05) == pytest.approx(
        0.02
    )  # the new schedule starts from here


def test_static_equilibrium_is_the_sag_under_the_feed():
    sim = Simulation(load_node_params(SIM_PARAMS, "sim_node", overrides={"feed_mass_kg": 2.0}))
    x, y, alpha, tau = static_equilibrium(sim.p)
    assert y == pytest.approx(-2.0 * sim.p[L.P_G] / (2 * sim.p[L.P_K_Y]), rel=1e-12)
    assert (
        x == pytest.approx(0.0, abs=1e-15)
        and alpha == pytest.approx(0.0, abs=1e-15)
        and tau == 0.0
    )


def runner(**overrides):
    return TwinRunner({**SHIPPED, **overrides})


def run_for(r, seconds):
    records = []
    while r.time_s < seconds - 1e-9:
        records.append(r.chunk())
    return Record.concatenate(records)


def test_chunks_of_the_runner_repeat_the_unsplit_simulation_bit_for_bit():
    r = runner(initial_synchronous_speed_rad_s=160.0, feed_mass_kg=1.0)
    record = run_for(r, 0.2)
    sim = Simulation({**SHIPPED, "feed_mass_kg": 1.0})
    sim.presynchronise(160.0, 0.9 * 160.0)
    whole = sim.advance(0.2, r.plan.period_s)
    assert np.array_equal(record.data, whole.data)
    assert np.array_equal(r.sim.state, sim.state)


def test_supplies_are_judged_at_the_next_chunk_and_a_bad_one_keeps_the_last_good():
    r = runner()
    warnings = []
    r.on_warning = warnings.append
    r.set_supply(100.0, 90.0, 0.0)
    r.set_supply(120.0, 130.0, 0.0)  # break-down above synchronous: refused
    assert r.sim.omega_ss == 0.0  # nothing before the chunk
    r.chunk()
    assert r.supply_state.source == "drive" and r.sim.omega_ss == 100.0
    assert len(warnings) == 1 and "refused" in warnings[0]


def test_a_supply_stamped_after_the_sims_time_or_too_old_never_powers_the_motors():
    r = runner()
    warnings = []
    r.on_warning = warnings.append
    r.set_supply(100.0, 90.0, 5.0)  # from a drive of an earlier run (latched)
    r.chunk()
    assert r.supply_state.source == "none" and r.sim.omega_ss == 0.0
    assert "ahead of simulation time" in warnings[0]


def test_pause_step_resume_and_reset_answer_like_the_services():
    r = runner(initial_synchronous_speed_rad_s=160.0)
    seen = []
    r.on_record = seen.append
    ok, message = r.step()
    assert not ok and "sim/pause" in message
    assert r.pause()[0]
    ok, message = r.step()
    assert ok and len(seen) == 1 and r.time_s == pytest.approx(r.plan.chunk_s)
    r.set_supply(150.0, 135.0, r.time_s)
    r.chunk()
    assert r.sim.omega_ss == 150.0
    ok, message = r.reset()
    assert ok and "presynchronised" in message and "still paused" in message
    # neither the drive's supply from before the reset nor the start's: the drive must speak again
    assert "motors unpowered" in message
    assert r.time_s == 0.0 and r.sim.omega_ss == 0.0
    assert r.resume() == (True, "resumed at t = 0.000000 s")


def test_worker_runs_requests_between_chunks_and_stops_when_asked():
    r = runner(real_time_factor=0.0, initial_synchronous_speed_rad_s=160.0)
    stopping = threading.Event()
    seen = []
    r.on_record = seen.append
    worker = threading.Thread(target=r.work, args=(stopping,))
    worker.start()
    try:
        ok, message = r.ask(
            lambda: r.apply_changes({"feed_mass_kg": 2.0, "eliminator_stop_enabled": True})
        )
        assert ok and "feed_mass_kg = 2.0" in message
        assert r.sim.feed_mass_kg == pytest.approx(2.0) and r.sim.p[L.P_STOP_ON] == 1.0
        assert r.equilibrium[1] == pytest.approx(-2.0 * 9.81 / (2 * 71040.0), rel=1e-9)
        ok, message = r.ask(lambda: r.apply_changes({"feed_mass_kg": -1.0}))
        assert not ok and "feed_mass_kg" in message and "allowed" in message
        assert r.ask(r.pause)[0]
    finally:
        stopping.set()
        r.wake()
        worker.join(10.0)
    assert not worker.is_alive() and len(seen) >= 1


def test_a_worker_that_has_ended_answers_waiting_and_later_requests_at_once():
    # a signal shuts sim_node's context down: the worker's next publish raises and ends it, while
    # a service callback waits in ask; a wait of REQUEST_TIMEOUT_S there kept the node from
    # stopping (`up` killed it after 10 s)
    r = runner(real_time_factor=0.0, initial_synchronous_speed_rad_s=160.0)
    publishing, release = threading.Event(), threading.Event()

    def publish(record):
        publishing.set()
        release.wait(10.0)
        raise RuntimeError("publisher's context is invalid")

    r.on_record = publish
    ended = []

    def work():
        try:
            r.work(threading.Event())
        except RuntimeError as exc:
            ended.append(str(exc))

    worker = threading.Thread(target=work)
    worker.start()
    assert publishing.wait(30.0)
    answers = []
    waiting = threading.Thread(target=lambda: answers.append(r.ask(r.pause, timeout_s=20.0)))
    waiting.start()  # queued behind the chunk being handed on, or made after the worker ended
    release.set()
    worker.join(10.0)
    waiting.join(5.0)  # 20 s if it waited out its time-out
    assert not worker.is_alive() and not waiting.is_alive()
    assert ended == ["publisher's context is invalid"]
    why = "RuntimeError: publisher's context is invalid"
    stopped = (False, f"the simulation worker stopped: {why}")
    assert answers == [stopped]
    assert r.ask(r.pause, timeout_s=20.0) == stopped


def test_a_request_waits_out_the_physics_preparation_and_its_time_out_counts_from_then():
    # a first run compiles for 20-30 s, longer than a request's time-out, on a slow host
    r = runner(real_time_factor=0.0, initial_synchronous_speed_rad_s=160.0, start_paused=True)
    prepare = r.sim.prepare_kernels

    def slow_compile():
        time.sleep(0.6)
        return prepare()

    r.sim.prepare_kernels = slow_compile
    stopping = threading.Event()
    worker = threading.Thread(target=r.work, args=(stopping,))
    worker.start()
    try:
        assert r.ask(lambda: (True, "served"), timeout_s=0.2) == (True, "served")
    finally:
        stopping.set()
        r.wake()
        worker.join(10.0)


def test_a_request_is_given_up_when_its_caller_shuts_down_and_times_out_without_a_worker():
    r = runner(real_time_factor=0.0)  # no worker: nothing would ever answer
    shutting_down = threading.Event()
    threading.Timer(0.2, shutting_down.set).start()
    reply = r.ask(lambda: (True, ""), timeout_s=20.0, give_up=shutting_down.is_set)
    assert reply == (False, "the simulation is shutting down")
    # no worker preparing its physics: the time-out counts from the call
    assert r.ask(lambda: (True, ""), timeout_s=0.2) == (
        False,
        "the simulation worker did not answer within 0.2 s",
    )


def test_the_worker_says_it_prepares_the_physics_before_its_first_chunk_and_moves_nothing():
    r = runner(real_time_factor=0.0, initial_synchronous_speed_rad_s=160.0)
    start = r.sim.state.copy()
    stopping = threading.Event()
    said = []
    r.on_info = said.append

    def first(record):
        said.append(f"chunk at {r.sim.time_s:g} s")
        stopping.set()

    r.on_record = first
    r.work(stopping)
    assert said[0].startswith("preparing the physics")
    assert re.fullmatch(r"physics ready in \d+\.\d s; simulation time starts now", said[1])
    # the preparation ran on a copy: the first chunk starts from the start state at t = 0
    assert said[2] == f"chunk at {r.plan.chunk_s:g} s"
    fresh = runner(real_time_factor=0.0, initial_synchronous_speed_rad_s=160.0)
    np.testing.assert_array_equal(fresh.sim.state, start)
    fresh.chunk()
    np.testing.assert_array_equal(fresh.sim.state, r.sim.state)


def test_preparing_the_physics_of_a_diverging_state_leaves_the_divergence_to_the_run():
    r = runner(real_time_factor=0.0)
    r.sim.state[L.X] = math.nan
    said = []
    r.prepare_physics(said.append)
    assert said[1].startswith("physics ready in")
    assert math.isnan(r.sim.state[L.X]) and r.sim.time_s == 0.0
    assert r.chunk() is None and r.diverged_at == 0.0


def test_the_drive_in_the_loop_ramps_the_motors_through_the_skip_band_and_feeds_the_camera():
    vfd = Vfd(VfdConfig(accel_time_s=2.0))
    camera = AnalysisPipeline(AnalysisConfig(window_s=0.5))
    r = TwinRunner(SHIPPED, drive=vfd, analysis=camera)
    vfd.set_reference(20.0)
    vfd.start()
    record = run_for(r, 1.0)
    # 60 Hz in 2 s: 20 Hz after 0.667 s, the band 11.4-16.3 Hz crossed on the way
    assert vfd.output_frequency_hz == pytest.approx(20.0)
    assert r.sim.omega_ss == pytest.approx(2 * math.pi * 20.0 / 2)
    assert r.sim.p[L.P_OMEGA_UT] == pytest.approx(0.9 * r.sim.omega_ss)
    assert record.qd[-1, L.PHI1] > 20.0  # the motors run up
    assert vfd.measured_speed_rad_s == pytest.approx(
        min(abs(r.sim.state[L.V_PHI1]), abs(r.sim.state[L.V_PHI2])), rel=1e-9
    )
    assert camera.trough.camera.frames_taken == 100  # 100 Hz for 1 s
    assert camera.last_vibration is not None and camera.last_transport is not None


def test_loads_are_the_kloss_torques_the_spring_force_and_the_suspension_reaction():
    from conveyor_twin.physics import engineering
    from conveyor_twin.physics.machine import motor_torque

    r = runner(initial_synchronous_speed_rad_s=160.0, feed_mass_kg=1.0)
    record = run_for(r, 0.05)
    effort, force = r.loads(record)
    p = r.sim.p
    assert np.isnan(effort[:, :3]).all()
    assert effort[-1, L.PHI1] == motor_torque(p[L.P_M_UT], 160.0, 144.0, record.qd[-1, L.PHI1])
    assert np.allclose(effort[:, L.TAU], -p[L.P_K_TAU] * record.q[:, L.TAU], rtol=1e-15)
    # at rest in the static equilibrium the springs carry the feed's weight, nothing else
    rest = runner(feed_mass_kg=2.0)
    fx, fz = engineering.foundation_force(
        Record(
            np.zeros(1),
            np.concatenate([rest.sim.state[: L.N_MACHINE], np.zeros(L.N_REC - L.N_MACHINE)])[None],
        ),
        rest.sim.p,
    )
    assert fz[0] == pytest.approx(-2.0 * 9.81, rel=1e-9) and fx[0] == pytest.approx(0.0, abs=1e-9)
    assert force.shape == (len(record.t), 2)


def test_throw_number_is_the_vertical_acceleration_over_g():
    from conveyor_twin.physics.engineering import throw_number

    # 2 mm vertical at 162 rad/s: 52.5 m/s^2, 5.35 g: the feed flies (the README's high throw)
    assert throw_number(2e-3, 162.0, 9.81) == pytest.approx(5.35, abs=0.01)


def test_a_runner_started_paused_holds_t_0_until_resumed():
    r = runner(real_time_factor=0.0, initial_synchronous_speed_rad_s=160.0, start_paused=True)
    stopping = threading.Event()
    worker = threading.Thread(target=r.work, args=(stopping,))
    worker.start()
    try:
        assert r.ask(lambda: (True, ""))[0]  # the worker serves requests (its physics ready)
        assert r.paused and r.time_s == 0.0
        assert r.ask(r.resume) == (True, "resumed at t = 0.000000 s")
        wait_until(lambda: r.time_s >= 0.1, "simulation time to run after resume")
    finally:
        stopping.set()
        r.wake()
        worker.join(10.0)
    assert not worker.is_alive()
