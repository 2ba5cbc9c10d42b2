"""Scenario files: the SPEC §5 keys and the extensions load into dataclasses; a bad file is one
line naming the file, the entry and what is allowed."""

import pytest

from conveyor_twin.errors import ConfigError
from conveyor_twin.runner.scenario import Band, load_scenario, parse_scenario

SPEC_EXAMPLE = """
name: self-attuning load steps
start:
  synchronous_speed_rad_s: 161.5
  feed_mass_kg: 0.3
  excitation_n: 40
duration_s: 100
events:
  - {at_s: 25, feed_mass_kg: 2.0}
  - {at_s: 75, setpoint_rad_s: 111.0}
  - {at_s: 80, drive: stop}
phases:
  - {name: light, from_s: 15, to_s: 25}
expect:
  - {phase: light, transport_velocity_m_s: {min: 0.2, max: 0.35}}
"""


def write(tmp_path, text, name="s.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_the_spec_example_loads_with_every_key():
    sc = parse_scenario(__import__("yaml").safe_load(SPEC_EXAMPLE), "x.yaml")
    assert sc.name == "self-attuning load steps" and sc.duration_s == 100.0
    assert sc.start.synchronous_speed_rad_s == 161.5 and sc.start.feed_mass_kg == 0.3
    assert sc.start.excitation_n == 40 and sc.start.running
    assert [e.actions for e in sc.events] == [
        (("feed_mass_kg", 2.0),),
        (("setpoint_rad_s", 111.0),),
        (("drive", "stop"),),
    ]
    assert sc.phases[0].name == "light" and (sc.phases[0].from_s, sc.phases[0].to_s) == (
        15.0,
        25.0,
    )
    (x,) = sc.expect
    assert x.kind == "phase" and x.target == "light"
    assert x.checks == (("transport_velocity_m_s", Band(0.2, 0.35)),)


def test_extensions_feed_rate_waits_parameters_and_boolean_expectations(tmp_path):
    sc = load_scenario(
        write(
            tmp_path,
            """
name: ext
duration_s: 50
parameters:
  drive_node: {accel_time_s: 5}
  sim_node: {eliminator_stop_enabled: true}
events:
  - {at_s: 0, setpoint_hz: 51.6, drive: start}
  - {at_s: 10, wait: synchronised, timeout_s: 30, name: sync}
  - {at_s: 12, wait: {steady: true, trough_direction_deg: {min: 25, max: 35}}}
  - {at_s: 20, feed_rate_kg_s: 0.1, until_kg: 2.0}
  - {at_s: 30, excitation_n: 80, eliminator_stop_enabled: false}
phases:
  - {name: p, from_s: 12, to_s: 20}
expect:
  - {phase: p, synchronised: true, speed_rad_s: {min: 150}}
  - {wait: sync, met: true, waited_s: {max: 25}}
""",
        )
    )
    assert sc.parameters == {
        "drive_node": {"accel_time_s": 5.0},
        "sim_node": {"eliminator_stop_enabled": True},
    }
    # one event's actions in the documented order: setpoint before the start command
    assert [a for a, _ in sc.events[0].actions] == ["setpoint_hz", "drive"]
    sync, steady = sc.waits
    assert sync.name == "sync" and sync.synchronised and sync.timeout_s == 30.0
    assert steady.name == "wait 2" and steady.steady and steady.timeout_s == 60.0
    assert steady.bands == (("trough_direction_deg", Band(25.0, 35.0)),)
    assert sc.events[3].until_kg == 2.0
    assert sc.expect[0].checks[0] == ("synchronised", Band(equals=True))
    assert sc.expect[1].kind == "wait"


@pytest.mark.parametrize(
    "text, expected",
    [
        ("duration_s: 10", "s.yaml: missing key 'name'"),
        (
            "name: a\nduration_s: -1",
            "s.yaml: duration_s: -1 is out of range; allowed: a finite number > 0",
        ),
        (
            "name: a\nduration_s: 10\nspeed: 3",
            "s.yaml: unknown key 'speed'; allowed: name, description",
        ),
        (
            "name: a\nduration_s: 10\nstart: {drive_hz: 50, synchronous_speed_rad_s: 160}",
            "s.yaml: start: give synchronous_speed_rad_s or drive_hz, not both",
        ),
        (
            "name: a\nduration_s: 10\nstart: {feed_mass_kg: -2}",
            "s.yaml: start.feed_mass_kg: parameter 'feed_mass_kg' = -2.0 is below the minimum; "
            "allowed: a finite double in [0.0001, 50]",
        ),
        (
            "name: a\nduration_s: 10\nevents: [{at_s: 1, drive: go}]",
            "s.yaml: events[0].drive: 'go' is not allowed; allowed: start, stop, reset_fault",
        ),
        (
            "name: a\nduration_s: 10\nevents: [{at_s: 11, drive: stop}]",
            "s.yaml: events[0].at_s: 11 is out of range; allowed: a finite number >= 0 and <= 10",
        ),
        (
            "name: a\nduration_s: 10\nevents: [{at_s: 1, setpoint_hz: .nan}]",
            "s.yaml: events[0].setpoint_hz: nan is not allowed; allowed: a finite number >= 0",
        ),
        (
            "name: a\nduration_s: 10\nevents: [{at_s: 1}]",
            "s.yaml: events[0]: no action; allowed: excitation_n",
        ),
        (
            "name: a\nduration_s: 10\nevents: [{at_s: 1, excitation_n: 60}]",
            "s.yaml: events[0].excitation_n: parameter 'excitation_n' = 60 is not allowed; "
            "allowed: one of 40, 80",
        ),
        (
            "name: a\nduration_s: 10\nevents: [{at_s: 1, feed_rate_kg_s: 0.1}]",
            "s.yaml: events[0]: feed_rate_kg_s needs until_kg",
        ),
        (
            "name: a\nduration_s: 10\nevents: [{at_s: 2, drive: stop}, {at_s: 1, drive: start}]",
            "s.yaml: events[1].at_s: 1 is before events[0] at 2; allowed: events in time order",
        ),
        (
            "name: a\nduration_s: 10\nevents: [{at_s: 1, wait: later}]",
            "s.yaml: events[0].wait: 'later' is not allowed; "
            "allowed: synchronised, steady or a mapping",
        ),
        (
            "name: a\nduration_s: 10\nphases: [{name: p, from_s: 5, to_s: 4}]",
            "s.yaml: phases[0].to_s: 4 is out of range; allowed: a finite number > 5 and <= 10",
        ),
        (
            "name: a\nduration_s: 10\nevents: [{at_s: 5, wait: steady}]\n"
            "phases: [{name: p, from_s: 4, to_s: 6}]",
            "s.yaml: phases[0]: events[0] waits at 5 s inside the phase",
        ),
        (
            "name: a\nduration_s: 10\nphases: [{name: p, from_s: 1, to_s: 2}]\n"
            "expect: [{phase: q, speed_rad_s: {min: 1}}]",
            "s.yaml: expect[0].phase: 'q' is not a phase of this scenario; allowed: p",
        ),
        (
            "name: a\nduration_s: 10\nphases: [{name: p, from_s: 1, to_s: 2}]\n"
            "expect: [{phase: p, velocity: {min: 1}}]",
            "s.yaml: expect[0]: unknown result 'velocity'; "
            "allowed: speed_rad_s, transport_velocity_m_s",
        ),
        (
            "name: a\nduration_s: 10\nphases: [{name: p, from_s: 1, to_s: 2}]\n"
            "expect: [{phase: p, speed_rad_s: {min: 3, max: 1}}]",
            "s.yaml: expect[0].speed_rad_s: min 3 is above max 1",
        ),
        (
            "name: a\nduration_s: 10\nparameters: {drive_node: {accel_time_s: -1.0}}",
            "s.yaml: parameters.drive_node.accel_time_s: parameter 'accel_time_s' = -1.0 is below "
            "the minimum",
        ),
        (
            "name: a\nduration_s: 10\nparameters: {viz: {}}",
            "s.yaml: parameters: unknown key 'viz'; allowed: sim_node",
        ),
        ("name: [a\n", "s.yaml: not valid YAML at line 2"),
    ],
)
def test_a_broken_file_is_one_line_naming_the_file_the_entry_and_what_is_allowed(
    tmp_path, text, expected
):
    with pytest.raises(ConfigError) as info:
        load_scenario(write(tmp_path, text))
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(str(tmp_path / "s.yaml")), message
    assert expected.split("s.yaml", 1)[1] in message, message


def test_a_missing_file_says_so(tmp_path):
    with pytest.raises(ConfigError, match="cannot read scenario file"):
        load_scenario(tmp_path / "nope.yaml")


def test_bands_hold_inside_and_refuse_missing_values():
    assert Band(0.2, 0.35).holds(0.3) and not Band(0.2, 0.35).holds(0.4)
    assert Band(minimum=1.0).holds(5.0) and not Band(maximum=1.0).holds(None)
    assert not Band(0.0, 1.0).holds(float("nan"))
    assert Band(equals=True).holds(True) and not Band(equals=True).holds(False)


def _ramps(events: str, start: str = "{synchronous_speed_rad_s: 160.0, feed_mass_kg: 1.0}"):
    doc = f"name: r\nduration_s: 5.0\nstart: {start}\nevents:\n{events}"
    return parse_scenario(__import__("yaml").safe_load(doc), "r.yaml")


@pytest.mark.parametrize(
    "events, expected",
    [
        (
            # it jumped to 2 kg at once
            "  - {at_s: 0.5, feed_rate_kg_s: -1.0, until_kg: 2.0}",
            "r.yaml: events[0]: feed_rate_kg_s -1 from 1 kg never reaches until_kg 2; allowed: "
            "a rate > 0 to a larger mass, < 0 to a smaller one",
        ),
        (
            # the first ramp has reached its 2 kg by then
            "  - {at_s: 0.5, feed_rate_kg_s: 1.0, until_kg: 2.0}\n"
            "  - {at_s: 2.0, feed_rate_kg_s: 1.0, until_kg: 1.5}",
            "r.yaml: events[1]: feed_rate_kg_s 1 from 2 kg never reaches until_kg 1.5",
        ),
        (
            "  - {at_s: 0.5, feed_mass_kg: 3.0}\n"
            "  - {at_s: 1.0, feed_rate_kg_s: 0.5, until_kg: 3.0}",
            "r.yaml: events[1]: feed_rate_kg_s 0.5 from 3 kg never reaches until_kg 3",
        ),
    ],
)
def test_a_feed_ramp_that_runs_away_from_its_mass_is_refused(events, expected):
    with pytest.raises(ConfigError) as exc:
        _ramps(events)
    assert str(exc.value).startswith(expected)


def test_a_feed_ramp_from_a_mass_the_file_cannot_know_is_left_to_the_run():
    # cut short by the next ramp at 1 s (1.5 kg), or from the parameters file's mass
    _ramps(
        "  - {at_s: 0.5, feed_rate_kg_s: 1.0, until_kg: 2.0}\n"
        "  - {at_s: 1.0, feed_rate_kg_s: -1.0, until_kg: 0.5}\n"
        "  - {at_s: 3.0, feed_rate_kg_s: -1.0, until_kg: 0.6}"
    )
    _ramps("  - {at_s: 0.5, feed_rate_kg_s: -1.0, until_kg: 2.0}", start="{}")


def test_a_run_does_not_jump_to_a_ramps_mass_that_lies_behind_it():
    from conveyor_twin.runner.playback import Playback

    # the file does not know the mass it starts from (the parameters file's, 1 kg)
    sc = _ramps("  - {at_s: 0.1, feed_rate_kg_s: -1.0, until_kg: 2.0}", start="{}")
    series = Playback(sc).run().series
    assert set(series["feed_mass_kg"]) == {1.0}  # it was 2 kg from 0.1 s on


def test_a_key_given_twice_is_refused_naming_it_and_its_line(tmp_path):
    # PyYAML keeps the last of the two: the scenario ran as 'y'
    path = write(tmp_path, "name: x\nduration_s: 3.0\nname: y\n")
    with pytest.raises(ConfigError) as exc:
        load_scenario(path)
    assert str(exc.value) == f"{path}: not valid YAML at line 3: key 'name' given twice"


def test_a_merge_key_is_yaml_and_no_key_given_twice(tmp_path):
    # the duplicate-key check refused <<: *base, which PyYAML's safe loader merges
    path = write(
        tmp_path,
        "defaults: &start {synchronous_speed_rad_s: 160.0, feed_mass_kg: 1.0}\n"
        "name: merged\nduration_s: 3.0\nstart:\n  <<: *start\n  feed_mass_kg: 2.0\n",
    )
    with pytest.raises(ConfigError, match="unknown key 'defaults'"):
        load_scenario(path)  # read as YAML; the scenario format knows no 'defaults'
