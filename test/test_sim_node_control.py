"""sim_node changed while it runs, as a real process driven over DDS: pacing to
real_time_factor, feed mass and refused parameters, pause/step/resume, divergence and reset.

One node for the module (``sim_probe.started_sim``); each test starts from the state the module
started it in (the ``running`` fixture), so the tests do not depend on their order.
"""

import math

import numpy as np
import pytest

from sim_probe import CHUNK_S, FEED_KG, started_sim


@pytest.fixture(scope="module")
def sim(graph, tmp_path_factory):
    log_dir = tmp_path_factory.mktemp("sim")
    # the feed's sub-steps fixed at 4 (the default gives a 0.1 g feed 214 and it stays finite),
    # so that the divergence test can make the node diverge
    with started_sim(graph, log_dir, params=["contact_steps_per_period:=0.0"]) as probe:
        probe.log = log_dir / "sim_node.log"
        yield probe


@pytest.fixture
def running(sim):
    """The running node as the module started it, whatever an earlier test left (so the tests
    that change it do not depend on their order): running at real time with FEED_KG."""
    state = sim.next_diagnostics()[3]["state"]
    if state == "diverged":
        assert sim.set("feed_mass_kg", FEED_KG).successful
        assert sim.trigger("reset").success
    elif state == "paused":
        assert sim.trigger("resume").success
    assert sim.set("real_time_factor", 1.0).successful
    assert sim.set("feed_mass_kg", FEED_KG).successful
    t = sim.sim_time()
    sim.spin_until(lambda: sim.sim_time() > t + 0.05, what="the simulation to run")


def pacing(sim, seconds=3.0):
    """Simulation seconds per wall second over ``seconds`` and the diagnostics seen meanwhile."""
    first_diag = len(sim.diagnostics)
    start = len(sim.clock)
    sim.spin_for(seconds)
    (w0, t0), (w1, t1) = sim.clock[start], sim.clock[-1]
    return (
        (t1 - t0) / (w1 - w0),
        sim.diagnostics[first_diag:],
        np.array([c[1] for c in sim.clock[start:]]),
    )


def at_real_time_factor(sim, factor):
    """Pacing over 3 wall seconds at ``factor``, from the next chunk on; then back to real time."""
    assert sim.set("real_time_factor", factor).successful
    try:
        sim.spin_for(1.0)  # the new schedule starts at the next chunk
        ratio, diags, clock = pacing(sim)
    finally:
        assert sim.set("real_time_factor", 1.0).successful
    print(
        f"real_time_factor {factor}: /clock advanced {ratio:.4f} s per wall s; diagnostics "
        f"{[d[2] for d in diags]}"
    )
    # continuous whatever the pace: no simulation time is ever dropped
    assert np.all(np.diff(clock) > 0) and np.diff(clock).max() <= CHUNK_S + 1e-9
    return ratio, diags


@pytest.mark.usefixtures("running")
def test_clock_follows_the_wall_clock_at_a_reachable_real_time_factor(sim):
    # a quarter of real time costs this node a fifth of a core: any machine that runs the suite
    # keeps it, so the pace itself is checked
    ratio, diags = at_real_time_factor(sim, 0.25)
    assert ratio == pytest.approx(0.25, rel=0.05)
    assert diags and all(d[1] == 0 for d in diags), diags


@pytest.mark.usefixtures("running")
def test_an_unreachable_real_time_factor_runs_flat_out_and_says_it_cannot_keep_pace(sim):
    ratio, diags = at_real_time_factor(sim, 1000.0)
    assert 0.25 < ratio < 1000.0  # faster than the paced run above, whatever the machine's load
    assert any(d[1] == 1 and "cannot keep pace" in d[2] for d in diags), diags


@pytest.mark.usefixtures("running")
def test_feed_mass_changes_at_run_time_and_bad_values_are_refused_with_the_reason(sim):
    result = sim.set("feed_mass_kg", 2.0)
    assert result.successful, result.reason
    sim.spin_until(
        lambda: sim.diagnostics and float(sim.diagnostics[-1][3]["feed_mass_kg"]) == 2.0,
        what="diagnostics with 2 kg",
    )
    assert sim.client.get_parameters("sim_node", ["feed_mass_kg"])["feed_mass_kg"] == 2.0
    for bad, shown in ((-1.0, "-1.0"), (math.nan, "nan")):
        result = sim.set("feed_mass_kg", bad)
        assert not result.successful
        assert (
            "feed_mass_kg" in result.reason
            and shown in result.reason
            and "allowed" in result.reason
        )
    result = sim.set("excitation_n", 50)
    assert not result.successful and "excitation_n" in result.reason and "40, 80" in result.reason
    result = sim.set("time_step_s", 1e-6)
    assert (
        not result.successful and "read-only" in result.reason and "time_step_s" in result.reason
    )
    assert sim.client.get_parameters("sim_node", ["feed_mass_kg"])["feed_mass_kg"] == 2.0
    t_before = sim.sim_time()
    sim.spin_until(lambda: sim.sim_time() > t_before + 0.1, what="the simulation to keep running")
    assert float(sim.next_diagnostics()[3]["feed_mass_kg"]) == 2.0
    assert sim.set("feed_mass_kg", FEED_KG).successful


@pytest.mark.usefixtures("running")
def test_pause_step_and_resume(sim):
    reply = sim.trigger("step")
    assert not reply.success and "sim/pause" in reply.message
    reply = sim.trigger("pause")
    assert reply.success and "paused at t =" in reply.message
    paused_at = float(reply.message.split("t = ")[1].split()[0])
    sim.spin_for(0.5)
    assert sim.sim_time() == pytest.approx(paused_at, abs=1e-9)
    assert sim.next_diagnostics()[3]["state"] == "paused"
    sim.record_streams(["displacement"])
    seen = len(sim.displacement)
    for n in (1, 2):
        reply = sim.trigger("step")
        assert reply.success, reply.message
        sim.spin_until(lambda: sim.sim_time() >= paused_at + n * CHUNK_S - 1e-9, what=f"step {n}")
        sim.spin_for(0.2)
        assert sim.sim_time() == pytest.approx(paused_at + n * CHUNK_S, abs=1e-9)
    stamps = sorted(s[0] for s in sim.displacement[seen:])
    assert stamps[-1] == pytest.approx(paused_at + 2 * CHUNK_S, abs=1e-9)
    assert len(stamps) >= 18  # 10 a step at 1 kHz, sensor-data QoS
    sim.stop_streams()
    reply = sim.trigger("resume")
    assert reply.success, reply.message
    sim.spin_until(lambda: sim.sim_time() > paused_at + 0.2, what="time to run on after resume")


@pytest.mark.usefixtures("running")
def test_divergence_stops_integration_with_an_error_and_reset_recovers(sim):
    # 0.1 g of feed is allowed but far too light for 4 sub-steps (this node's fixed numerics):
    # the particles' contact frequency is beyond the stability of the RK4 sub-steps.
    subscribed_at = sim.sim_time()
    sim.record_streams(["displacement"])
    sim.spin_until(
        lambda: sim.displacement and sim.displacement[-1][0] > subscribed_at,
        what="displacement again",
    )
    seen = len(sim.displacement)
    # at least one sample after the snapshot, so the finiteness check below has something to check
    sim.spin_until(
        lambda: len(sim.displacement) > seen, what="a displacement sample before the change"
    )
    assert sim.set("feed_mass_kg", 1e-4).successful
    sim.spin_until(
        lambda: sim.diagnostics and sim.diagnostics[-1][1] == 2, what="ERROR diagnostics"
    )
    _, level, message, values = sim.diagnostics[-1]
    assert "diverged" in message and values["state"] == "diverged"
    last_good = float(values["last_good_time_s"])
    assert last_good > 0
    # and once in the node's log, as an error that names the state it diverged from
    logged = [line for line in sim.log.read_text().splitlines() if "diverged after" in line]
    assert len(logged) == 1 and "[ERROR]" in logged[0] and "feed 0.0001 kg" in logged[0], logged
    sim.spin_for(0.5)
    stopped_at = sim.sim_time()
    sim.spin_for(0.5)
    assert (
        sim.sim_time() == stopped_at and stopped_at <= last_good + CHUNK_S
    )  # integration stopped
    sim.stop_streams()
    published = np.array([s[1:3] for s in sim.displacement[seen:]])
    assert len(published) > 0 and np.isfinite(published).all()  # nothing non-finite was handed on
    reply = sim.trigger("resume")
    assert not reply.success and "sim/reset" in reply.message
    assert sim.set("feed_mass_kg", FEED_KG).successful
    reply = sim.trigger("reset")
    assert reply.success and "divergence cleared" in reply.message, reply.message
    sim.spin_until(lambda: 0.0 < sim.sim_time() < stopped_at, what="the clock to restart from 0")
    restarted = sim.sim_time()
    sim.spin_until(lambda: sim.sim_time() > restarted + 0.1, what="time to run after the reset")
    _, level, message, values = sim.next_diagnostics()
    assert level != 2 and values["state"] == "running" and values["last_good_time_s"] == "", (
        message
    )
