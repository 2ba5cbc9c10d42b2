"""ScenarioPlayer makes the service clients its events call when it is made, not at the events'
times: a client made at its event waits for its match, and a request sent once
(drive/reset_fault, a parameter set) waits FIRST_REQUEST_DELAY_S more, which would put the event
late on a live twin. An event cut short by a stop says which of its actions were taken."""

from types import SimpleNamespace

import pytest

from conveyor_twin.nodes.client import ClientStopped
from conveyor_twin.nodes.scenario_player import ScenarioPlayer
from conveyor_twin.physics.simulation import Simulation
from conveyor_twin.runner.scenario import parse_scenario


class _Node:
    def create_subscription(self, *args, **kwargs):
        return None


class _Client:
    """What ScenarioPlayer calls of a TwinClient, recording which clients it asked for."""

    namespace = ""

    def __init__(self):
        self.node = _Node()
        self.prepared: list[str] = []

    def prepare_trigger(self, service: str) -> None:
        self.prepared.append(service)

    def prepare_parameters(self, node_name: str) -> None:
        self.prepared.append(f"{node_name} parameters")


def _player(events, client=None, report=lambda text: None):
    scenario = parse_scenario({"name": "clients", "duration_s": 5.0, "events": events})
    client = client or _Client()
    player = ScenarioPlayer(scenario, Simulation().values, 2, client, report)
    return client, player


def test_the_player_makes_the_clients_of_its_events_before_it_plays():
    client, _ = _player(
        [
            {"at_s": 1.0, "drive": "reset_fault"},
            {"at_s": 2.0, "feed_mass_kg": 2.0},
            {"at_s": 3.0, "drive": "start"},
        ]
    )
    assert client.prepared == ["drive/reset_fault", "sim_node parameters", "drive/start"]


def test_a_setpoint_event_needs_no_service_client():
    assert _player([{"at_s": 1.0, "setpoint_hz": 40.0}])[0].prepared == []


class _StoppingClient(_Client):
    """Sets parameters, and is stopped while it waits for a drive service."""

    def set_parameter(self, node_name, name, value):
        return SimpleNamespace(successful=True, reason="")

    def trigger(self, service):
        raise ClientStopped(f"stopped while waiting for {service}")


def test_an_event_cut_short_by_a_stop_reports_the_action_it_did_not_take():
    lines: list[str] = []
    _, player = _player(
        [{"at_s": 1.0, "feed_mass_kg": 2.0, "drive": "start"}], _StoppingClient(), lines.append
    )
    player.clock_s = 1.0
    with pytest.raises(ClientStopped):
        player._apply(player.scenario.events[0])
    assert lines == [
        "t = 1.00 s: feed_mass_kg 2.0",
        "t = 1.00 s: drive 'start' cut short: the playback stopped",
    ]
