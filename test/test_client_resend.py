"""TwinClient and viz_node's SimParameters against a server that loses the answer to the first
request of each service (what rmw_fastrtps does to a client it has not matched yet): a repeatable
request is sent again and answered; sim/step, sim/reset and drive/reset_fault are sent once
only."""

import signal
import subprocess
import sys
import threading
import time
from array import array

import pytest

from conveyor_twin import lifetime
from conveyor_twin.nodes.client import (
    RESEND_AFTER_S,
    ClientStopped,
    TwinClient,
    TwinUnreachable,
    same_parameter_value,
)
from conveyor_twin.nodes.sim_parameters import SimParameters
from lossy_trigger_server import NOT_REPEATABLE, SIM_FQN
from processes import ROOT
from ros_graph import GraphNode

TIMEOUT_S = 4.0


@pytest.fixture(scope="module")
def server(graph, tmp_path_factory):
    log_path = tmp_path_factory.mktemp("lossy") / "server.log"
    with open(log_path, "w") as log:
        proc = subprocess.Popen(
            lifetime.command([sys.executable, str(ROOT / "test" / "lossy_trigger_server.py")]),
            cwd=ROOT,
            env=graph,
            stdout=log,
            stderr=subprocess.STDOUT,
        )
        try:
            yield proc, log_path
        finally:
            if proc.poll() is None:
                proc.send_signal(signal.SIGINT)
                proc.wait(timeout=20)


@pytest.fixture(scope="module")
def probe(graph, server):
    probe = GraphNode("resend_probe", timeout_s=TIMEOUT_S)
    try:
        yield probe
    finally:
        probe.node.destroy_node()


@pytest.fixture(scope="module")
def client(probe):
    return probe.client


def server_counts(server) -> dict[str, int]:
    proc, log_path = server
    proc.send_signal(signal.SIGINT)
    assert proc.wait(timeout=20) == 0
    lines = [line.split() for line in log_path.read_text().splitlines()]
    return {words[0]: int(words[1]) for words in lines if len(words) == 2}


def test_a_lost_answer_to_a_repeatable_trigger_is_asked_for_again(client):
    started = time.monotonic()
    reply = client.trigger("drive/start")
    took = time.monotonic() - started
    assert reply.success and reply.message == "request 2"
    # the second request goes out RESEND_AFTER_S after the first (discovery comes before it)
    assert took >= RESEND_AFTER_S
    # the kept client is matched on both sides now: the next call is answered at its first try
    assert client.trigger("drive/start").message == "request 3"
    # the first request, never answered, is not left pending in the client (rclpy's own table;
    # an answered one leaves it in a done-callback the executor runs at its next spin)
    client.spin_until(lambda: False, 0.2)
    assert client._trigger_clients["drive/start"]._pending_requests == {}


def test_viz_asks_the_sim_parameters_again_until_answered(probe):
    answers, feed = [], []
    SimParameters(
        probe.node, SIM_FQN, ["trough_length_m"], answers.append, feed.append, lambda what, f: f
    )
    probe.spin_until(lambda: answers, timeout_s=10.0, what="the sim parameters")
    assert answers == [{"trough_length_m": 0.25}] and feed == [1.5]


def test_a_set_whose_answer_is_lost_is_sent_once_and_its_value_read_back(client):
    # get_parameters lost its first answer to the viz test above: it answers the read-back now
    result = client.set_parameter(SIM_FQN, "feed_mass_kg", 2.5)
    assert result.successful
    assert client.get_parameters(SIM_FQN, ["feed_mass_kg"]) == {"feed_mass_kg": 2.5}
    # the set's service answers from now on: the next set needs no read-back (counted below)
    assert client.set_parameter(SIM_FQN, "feed_mass_kg", 3.0).successful


@pytest.mark.parametrize(
    "held, value, same",
    [
        (2.5, 2.5, True),
        (2.0, 2, False),  # an int refused for a double parameter, whose value is 2.0
        (1, True, False),
        (array("d", [11.4, 16.3]), [11.4, 16.3], True),
        (array("d", [11.4]), [11.4, 16.3], False),
        ("11.4", [11.4], False),
    ],
)
def test_a_value_read_back_stands_for_the_set_only_if_equal_in_type_too(held, value, same):
    assert same_parameter_value(held, value) is same


@pytest.mark.parametrize("service", NOT_REPEATABLE)
def test_a_request_that_must_not_be_repeated_is_sent_once_even_when_its_answer_is_lost(
    client, service
):
    with pytest.raises(TwinUnreachable, match=f"{service} did not answer within {TIMEOUT_S:g} s"):
        client.trigger(service)
    assert client.trigger(service).message == "request 2"


def test_a_client_whose_owner_stops_ends_its_wait_at_once_not_at_its_timeout(probe):
    # `up`'s scenario player waits up to 60 s for the sim, which compiles on a first run; `up`
    # joins the player before it stops the nodes, and used to wait 10 s for it
    stopping = threading.Event()
    client = TwinClient(probe.node, probe.executor, timeout_s=5.0, stopping=stopping.is_set)
    threading.Timer(0.3, stopping.set).start()
    # a timeout would be TwinUnreachable("... within 5 s")
    with pytest.raises(ClientStopped, match="stopped while waiting for the twin"):
        client.trigger("sim/nobody_serves_this")


def test_the_server_counts_each_request_as_sent(server):
    assert server_counts(server) == {
        "drive/start": 3,
        # each of the two calls sent once
        **{service: 2 for service in NOT_REPEATABLE},
        # the viz test's two asks, then the read-back and the check after each set
        f"{SIM_FQN}/get_parameters": 4,
        # each set sent once
        f"{SIM_FQN}/set_parameters": 2,
    }
