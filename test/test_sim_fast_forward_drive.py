"""sim_node fast-forwarding with a drive that falls silent, as a real process over DDS: it holds
within half the supply timeout of the drive's last supply, publishes the time it holds at (so a
drive on /clock can answer it), and after the timeout of wall time runs on with the motors
unpowered (runner/drive_lead.py)."""

import numpy as np
import pytest
from sensor_msgs.msg import JointState

from sim_probe import CHUNK_S, _SHIPPED, started_sim
from ros_graph import latched
from conveyor_twin.nodes import interface as I

TIMEOUT_S = _SHIPPED["supply_timeout_s"]
LEAD_S = 0.5 * TIMEOUT_S


@pytest.fixture(scope="module")
def sim(graph, tmp_path_factory):
    with started_sim(graph, tmp_path_factory.mktemp("sim")) as probe:
        yield probe


def test_fast_forwarding_it_holds_for_a_silent_drive_then_runs_on_unpowered(sim):
    drive = sim.node.create_publisher(JointState, "drive/motor_supply", latched())
    sim.spin_until(lambda: drive.get_subscription_count() > 0, what="sim_node to meet the drive")
    reply = sim.trigger("pause")
    assert reply.success, reply.message
    paused_at = float(reply.message.split("t = ")[1].split()[0])
    assert sim.set("real_time_factor", 0.0).successful
    supply = JointState(name=list(I.SUPPLY_NAMES), velocity=[160.0, 144.0])
    I.stamp(supply.header.stamp, paused_at)
    drive.publish(supply)  # the drive's last word: stamped at the sim's time
    sim.spin_for(0.05)  # delivered by then; the wall time it waits counts from here
    heard = len(sim.clock)
    reply = sim.trigger("resume")
    assert reply.success, reply.message
    sim.spin_until(
        lambda: sim.diagnostics and sim.diagnostics[-1][3]["motor_supply"] == "none",
        what="the motors to lose the silent drive's supply",
    )
    # and then it runs on, fast-forwarding: how far it gets in a given wall time is the host's
    # speed, so the test waits for the sim time it needs rather than for a wall time
    ran_on = paused_at + 10 * TIMEOUT_S
    sim.spin_until(lambda: sim.sim_time() > ran_on, what="the sim to run on")
    after = [c for c in sim.clock[heard:] if c[1] > paused_at + 1e-9]
    wall, t = (np.array(column) for column in zip(*after))
    # the longest wait between two /clock messages is the hold; its time is the last chunk
    # that ends within the lead, published then (not the batch before it)
    i = int(np.argmax(np.diff(wall)))
    print(f"held at {t[i]:.6f} s for {wall[i + 1] - wall[i]:.3f} s; supply at {paused_at:.6f} s")
    assert paused_at + LEAD_S - CHUNK_S < t[i] <= paused_at + LEAD_S + 1e-6
    assert 0.2 < wall[i + 1] - wall[i] < TIMEOUT_S + 0.3
    values = sim.diagnostics[-1][3]
    assert int(values["drive_waits"]) == 1 and float(values["drive_wait_s"]) > 0.2
    assert int(values["motor_supply_losses"]) == 1
    assert float(values["synchronous_speed_rad_s"]) == 0.0
