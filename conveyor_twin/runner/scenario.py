"""Scenario files: what a test-bench run does and what it checks (ROS-free; docs/scenarios.md).

A scenario is YAML with the SPEC §5 keys (``name``, ``start``, ``duration_s``, ``events``,
``phases``, ``expect``) and a few more (``description``, ``parameters``, the ``feed_rate_kg_s``
and ``wait`` actions, expectations on waits). :func:`load_scenario` turns it into the dataclasses
below or raises :class:`ConfigError` naming the file, the entry and what is allowed, on one line.

Times: ``at_s``, ``from_s``, ``to_s`` and ``duration_s`` are scenario time. It runs with
simulation time, except while a ``wait`` holds it: everything after a wait happens that much later
in simulation time (the summary gives both). Over 350 lines because the whole format and its checks
live here, in one place.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

from conveyor_twin.errors import ConfigError
from conveyor_twin.params.analysis import ANALYSIS_PARAMS
from conveyor_twin.params.drive import DRIVE_PARAMS
from conveyor_twin.params.files import read_yaml
from conveyor_twin.params.sim import SIM_PARAMS
from conveyor_twin.params.spec import validate_value
from conveyor_twin.physics.engineering import FOUNDATION_FORCE_FIELDS
from conveyor_twin.physics.window import WINDOW_FIELDS

DRIVE_COMMANDS = ("start", "stop", "reset_fault")
#: the order in which the actions of one event are applied
ACTIONS = (
    "excitation_n",
    "eliminator_stop_enabled",
    "feed_mass_kg",
    "feed_rate_kg_s",
    "setpoint_hz",
    "setpoint_rad_s",
    "drive",
    "wait",
)
WAIT_CONDITIONS = ("synchronised", "steady")
#: measured phase results that an expectation may require to be true or false ...
BOOLEAN_RESULTS = ("synchronised",)
#: ... or bound (numbers)
NUMERIC_RESULTS = (
    *(f for f in WINDOW_FIELDS if f not in BOOLEAN_RESULTS),
    "drive_output_hz",
    "feed_mass_kg",
    "tau_peak_m",
    "tau_stop_margin_m",
    "trough_peak_m",
    "camera_amplitude_m",
    "camera_frequency_hz",
    "camera_direction_deg",
    "camera_transport_velocity_m_s",
    "throw_number",
    "motor_1_torque_n_m",
    "motor_2_torque_n_m",
    "motor_1_slip",
    "motor_2_slip",
    "motor_1_power_w",
    "motor_2_power_w",
    *FOUNDATION_FORCE_FIELDS,
)
#: what a wait condition can use: the machine's own measurement of one block (no camera, no drive)
WAIT_RESULTS = tuple(f for f in WINDOW_FIELDS if f not in BOOLEAN_RESULTS)
WAIT_RESULT_KEYS = ("met", "waited_s", "at_s", "simulation_time_s")
#: parameter sections a scenario may override, and what each takes
PARAMETER_SECTIONS = {
    "sim_node": SIM_PARAMS,
    "drive_node": DRIVE_PARAMS,
    "analysis_node": ANALYSIS_PARAMS,
}
_SIM_SPECS = {s.name: s for s in SIM_PARAMS}


@dataclass(frozen=True)
class Band:
    """min <= value <= max (either may be absent), or a required truth value."""

    minimum: float | None = None
    maximum: float | None = None
    equals: bool | None = None

    def holds(self, value: Any) -> bool:
        if self.equals is not None:
            return value is self.equals
        if value is None or not isinstance(value, (int, float)) or not math.isfinite(value):
            return False
        return (self.minimum is None or value >= self.minimum) and (
            self.maximum is None or value <= self.maximum
        )

    def describe(self) -> str:
        if self.equals is not None:
            return str(self.equals).lower()
        lo = "-inf" if self.minimum is None else f"{self.minimum:g}"
        hi = "inf" if self.maximum is None else f"{self.maximum:g}"
        return f"[{lo}, {hi}]"


@dataclass(frozen=True)
class Start:
    """``synchronous_speed_rad_s`` / ``drive_hz``: presynchronised with the drive running at that
    reference (None for both: at rest, motors unpowered, drive stopped)."""

    synchronous_speed_rad_s: float | None = None
    drive_hz: float | None = None
    feed_mass_kg: float | None = None
    excitation_n: int | None = None

    @property
    def running(self) -> bool:
        return self.synchronous_speed_rad_s is not None or self.drive_hz is not None


@dataclass(frozen=True)
class Wait:
    """Hold the scenario clock until every condition holds on a 0.5 s block, or ``timeout_s``."""

    name: str
    synchronised: bool = False
    steady: bool = False
    bands: tuple[tuple[str, Band], ...] = ()
    timeout_s: float = 60.0


@dataclass(frozen=True)
class Event:
    at_s: float
    actions: tuple[tuple[str, Any], ...]  # (action, value) in ACTIONS order
    until_kg: float | None = None  # with feed_rate_kg_s: where the loading stops
    index: int = 0

    @property
    def wait(self) -> Wait | None:
        return dict(self.actions).get("wait")


@dataclass(frozen=True)
class Phase:
    name: str
    from_s: float
    to_s: float


@dataclass(frozen=True)
class Expectation:
    """``phase`` (or ``wait``) names what is checked; ``checks`` its result keys and bands."""

    target: str
    kind: str  # "phase" or "wait"
    checks: tuple[tuple[str, Band], ...]


@dataclass(frozen=True)
class Scenario:
    name: str
    duration_s: float
    path: str = ""
    description: str = ""
    start: Start = field(default_factory=Start)
    parameters: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    events: tuple[Event, ...] = ()
    phases: tuple[Phase, ...] = ()
    expect: tuple[Expectation, ...] = ()

    @property
    def waits(self) -> tuple[Wait, ...]:
        return tuple(e.wait for e in self.events if e.wait is not None)


class _Where:
    """Builds the one-line errors: '<file>: <entry>: <problem>'."""

    def __init__(self, path: str):
        self.path = path

    def error(self, entry: str, problem: str) -> ConfigError:
        return ConfigError(
            f"{self.path}: {entry}: {problem}" if entry else f"{self.path}: {problem}"
        )

    def mapping(
        self, value: Any, entry: str, allowed: tuple[str, ...], required: tuple[str, ...] = ()
    ) -> dict:
        if not isinstance(value, dict):
            raise self.error(entry, f"must be a mapping with keys {', '.join(allowed)}")
        unknown = [k for k in value if k not in allowed]
        if unknown:
            raise self.error(entry, f"unknown key {unknown[0]!r}; allowed: {', '.join(allowed)}")
        missing = [k for k in required if k not in value]
        if missing:
            raise self.error(entry, f"missing key {missing[0]!r}")
        return value

    def number(
        self,
        value: Any,
        entry: str,
        minimum: float | None = None,
        maximum: float | None = None,
        above: float | None = None,
    ) -> float:
        if (
            isinstance(value, bool)
            or not isinstance(value, (int, float))
            or not math.isfinite(value)
        ):
            raise self.error(
                entry,
                f"{value!r} is not allowed; allowed: a finite number"
                + _range(minimum, maximum, above),
            )
        if (
            (minimum is not None and value < minimum)
            or (maximum is not None and value > maximum)
            or (above is not None and value <= above)
        ):
            raise self.error(
                entry,
                f"{value!r} is out of range; allowed: a finite number"
                + _range(minimum, maximum, above),
            )
        return float(value)

    def name(self, value: Any, entry: str) -> str:
        if not isinstance(value, str) or not value.strip():
            raise self.error(entry, f"{value!r} is not allowed; allowed: a non-empty string")
        return value

    def parameter(self, spec, value: Any, entry: str) -> Any:
        # YAML writes 2 for 2.0: a scenario is not a ROS parameters file, so take the number
        if spec.kind is float and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        try:
            return validate_value(spec, value)
        except ConfigError as exc:
            raise self.error(entry, str(exc)) from None


def _range(minimum, maximum, above) -> str:
    parts = []
    if above is not None:
        parts.append(f"> {above:g}")
    if minimum is not None:
        parts.append(f">= {minimum:g}")
    if maximum is not None:
        parts.append(f"<= {maximum:g}")
    return (" " + " and ".join(parts)) if parts else ""


def _band(w: _Where, value: Any, entry: str, key: str) -> Band:
    if key in BOOLEAN_RESULTS:
        if not isinstance(value, bool):
            raise w.error(entry, f"{value!r} is not allowed; allowed: true or false")
        return Band(equals=value)
    w.mapping(value, entry, ("min", "max"))
    if not value:
        raise w.error(entry, "give min, max or both")
    lo = w.number(value["min"], f"{entry}.min") if "min" in value else None
    hi = w.number(value["max"], f"{entry}.max") if "max" in value else None
    if lo is not None and hi is not None and lo > hi:
        raise w.error(entry, f"min {lo:g} is above max {hi:g}")
    return Band(lo, hi)


def _start(w: _Where, value: Any) -> Start:
    if value is None:
        return Start()
    w.mapping(
        value, "start", ("synchronous_speed_rad_s", "drive_hz", "feed_mass_kg", "excitation_n")
    )
    if "synchronous_speed_rad_s" in value and "drive_hz" in value:
        raise w.error("start", "give synchronous_speed_rad_s or drive_hz, not both")
    speed = hz = feed = excitation = None
    if "synchronous_speed_rad_s" in value:
        speed = w.number(
            value["synchronous_speed_rad_s"], "start.synchronous_speed_rad_s", above=0.0
        )
    if "drive_hz" in value:
        hz = w.number(value["drive_hz"], "start.drive_hz", above=0.0)
    if "feed_mass_kg" in value:
        feed = w.parameter(_SIM_SPECS["feed_mass_kg"], value["feed_mass_kg"], "start.feed_mass_kg")
    if "excitation_n" in value:
        excitation = w.parameter(
            _SIM_SPECS["excitation_n"], value["excitation_n"], "start.excitation_n"
        )
    return Start(speed, hz, feed, excitation)


def _parameters(w: _Where, value: Any) -> dict[str, dict[str, Any]]:
    if value is None:
        return {}
    w.mapping(value, "parameters", tuple(PARAMETER_SECTIONS))
    out = {}
    for section, params in value.items():
        specs = {s.name: s for s in PARAMETER_SECTIONS[section]}
        w.mapping(params, f"parameters.{section}", tuple(specs))
        out[section] = {
            k: w.parameter(specs[k], v, f"parameters.{section}.{k}") for k, v in params.items()
        }
    return out


def _wait(w: _Where, value: Any, entry: str, timeout: Any, name: Any, index: int) -> Wait:
    name = w.name(name, f"{entry}.name") if name is not None else f"wait {index}"
    timeout_s = w.number(timeout, f"{entry}.timeout_s", above=0.0) if timeout is not None else 60.0
    if isinstance(value, str):
        if value not in WAIT_CONDITIONS:
            raise w.error(
                f"{entry}.wait",
                f"{value!r} is not allowed; allowed: "
                f"{', '.join(WAIT_CONDITIONS)} or a mapping of result bands",
            )
        return Wait(
            name,
            synchronised=value == "synchronised",
            steady=value == "steady",
            timeout_s=timeout_s,
        )
    allowed = WAIT_CONDITIONS + WAIT_RESULTS
    w.mapping(value, f"{entry}.wait", allowed)
    if not value:
        raise w.error(f"{entry}.wait", "give at least one condition")
    bands = []
    for key, band in value.items():
        if key in WAIT_CONDITIONS:
            if band is not True:
                raise w.error(f"{entry}.wait.{key}", f"{band!r} is not allowed; allowed: true")
            continue
        bands.append((key, _band(w, band, f"{entry}.wait.{key}", key)))
    return Wait(
        name,
        synchronised="synchronised" in value,
        steady="steady" in value,
        bands=tuple(bands),
        timeout_s=timeout_s,
    )


def _event(w: _Where, value: Any, i: int, duration_s: float) -> Event:
    entry = f"events[{i}]"
    w.mapping(value, entry, ("at_s",) + ACTIONS + ("until_kg", "timeout_s", "name"), ("at_s",))
    at_s = w.number(value["at_s"], f"{entry}.at_s", minimum=0.0, maximum=duration_s)
    actions = []
    for action in ACTIONS:
        if action not in value:
            continue
        v, where = value[action], f"{entry}.{action}"
        if action == "drive":
            if v not in DRIVE_COMMANDS:
                raise w.error(where, f"{v!r} is not allowed; allowed: {', '.join(DRIVE_COMMANDS)}")
        elif action in ("setpoint_hz", "setpoint_rad_s"):
            v = w.number(v, where, minimum=0.0)
        elif action == "feed_rate_kg_s":
            v = w.number(v, where)
            if v == 0.0:
                raise w.error(
                    where, "0 is not allowed; allowed: a rate > 0 (loading) or < 0 (unloading)"
                )
        elif action == "wait":
            v = _wait(w, v, entry, value.get("timeout_s"), value.get("name"), i)
        else:
            v = w.parameter(_SIM_SPECS[action], v, where)
        actions.append((action, v))
    if not actions:
        raise w.error(entry, f"no action; allowed: {', '.join(ACTIONS)}")
    names = dict(actions)
    if "setpoint_hz" in names and "setpoint_rad_s" in names:
        raise w.error(entry, "give setpoint_hz or setpoint_rad_s, not both")
    if "feed_mass_kg" in names and "feed_rate_kg_s" in names:
        raise w.error(entry, "give feed_mass_kg or feed_rate_kg_s, not both")
    until = None
    if "feed_rate_kg_s" in names:
        if "until_kg" not in value:
            raise w.error(entry, "feed_rate_kg_s needs until_kg (the feed mass where it stops)")
        until = w.parameter(_SIM_SPECS["feed_mass_kg"], value["until_kg"], f"{entry}.until_kg")
    elif "until_kg" in value:
        raise w.error(f"{entry}.until_kg", "only with feed_rate_kg_s")
    if ("timeout_s" in value or "name" in value) and "wait" not in names:
        raise w.error(entry, "timeout_s and name belong to a wait")
    return Event(at_s, tuple(actions), until, i)


def ramp_reaches(rate_kg_s: float, until_kg: float, feed_kg: float) -> bool:
    """Whether a feed ramp at ``rate_kg_s`` from ``feed_kg`` ever reaches ``until_kg``."""
    return (until_kg - feed_kg) * rate_kg_s > 0.0


def _check_feed_ramps(w: _Where, events: tuple[Event, ...], feed_kg: float | None) -> None:
    """Refuse a ``feed_rate_kg_s`` that runs away from its ``until_kg``, wherever the feed mass
    it starts from is known: the start's or the last set, or the end of a ramp that ran to its
    end before the next change (a wait or a later change in the middle leaves it unknown)."""
    ramp_end_s = None  # when the ramp in course reaches its until_kg
    for e in events:
        if ramp_end_s is not None and (e.wait is not None or e.at_s < ramp_end_s):
            feed_kg = None  # a ramp cut short, or held by the wait: its mass depends on the run
        names = dict(e.actions)
        if "feed_mass_kg" in names:
            feed_kg, ramp_end_s = names["feed_mass_kg"], None
        if "feed_rate_kg_s" not in names:
            continue
        rate, until = names["feed_rate_kg_s"], e.until_kg
        if feed_kg is not None and not ramp_reaches(rate, until, feed_kg):
            raise w.error(
                f"events[{e.index}]",
                f"feed_rate_kg_s {rate:g} from {feed_kg:g} kg never reaches until_kg {until:g}; "
                "allowed: a rate > 0 to a larger mass, < 0 to a smaller one",
            )
        # from an unknown mass its end is unknown too, and with it what the next change finds
        ramp_end_s = None if feed_kg is None else e.at_s + (until - feed_kg) / rate
        feed_kg = None if feed_kg is None else until


def _expectation(w: _Where, value: Any, i: int, phases: set[str], waits: set[str]) -> Expectation:
    entry = f"expect[{i}]"
    if not isinstance(value, dict) or ("phase" in value) == ("wait" in value):
        raise w.error(
            entry, "must be a mapping with 'phase: NAME' or 'wait: NAME' and result bands"
        )
    kind = "phase" if "phase" in value else "wait"
    target = value[kind]
    known = phases if kind == "phase" else waits
    if target not in known:
        raise w.error(
            f"{entry}.{kind}",
            f"{target!r} is not a {kind} of this scenario; "
            f"allowed: {', '.join(sorted(known)) or 'none defined'}",
        )
    keys = (NUMERIC_RESULTS + BOOLEAN_RESULTS) if kind == "phase" else ("met", "waited_s")
    checks = []
    for key, band in value.items():
        if key == kind:
            continue
        if key not in keys:
            raise w.error(entry, f"unknown result {key!r}; allowed: {', '.join(keys)}")
        if key == "met":
            if not isinstance(band, bool):
                raise w.error(f"{entry}.met", f"{band!r} is not allowed; allowed: true or false")
            checks.append((key, Band(equals=band)))
        else:
            checks.append((key, _band(w, band, f"{entry}.{key}", key)))
    if not checks:
        raise w.error(entry, f"nothing to check; allowed: {', '.join(keys)}")
    return Expectation(target, kind, tuple(checks))


def parse_scenario(doc: Any, path: str = "<scenario>") -> Scenario:
    """A validated :class:`Scenario` from a parsed YAML document."""
    w = _Where(path)
    w.mapping(
        doc,
        "",
        ("name", "description", "start", "duration_s", "parameters", "events", "phases", "expect"),
        ("name", "duration_s"),
    )
    name = w.name(doc["name"], "name")
    description = doc.get("description", "")
    if not isinstance(description, str):
        raise w.error("description", "must be a string")
    duration_s = w.number(doc["duration_s"], "duration_s", above=0.0)
    start = _start(w, doc.get("start"))
    parameters = _parameters(w, doc.get("parameters"))
    for key, where in (("events", "events"), ("phases", "phases"), ("expect", "expect")):
        if doc.get(key) is not None and not isinstance(doc[key], list):
            raise w.error(where, "must be a list")
    events = tuple(_event(w, e, i, duration_s) for i, e in enumerate(doc.get("events") or []))
    for a, b in zip(events, events[1:]):
        if b.at_s < a.at_s:
            raise w.error(
                f"events[{b.index}].at_s",
                f"{b.at_s:g} is before events[{a.index}] at "
                f"{a.at_s:g}; allowed: events in time order",
            )
    feed_kg = start.feed_mass_kg or parameters.get("sim_node", {}).get("feed_mass_kg")
    _check_feed_ramps(w, events, feed_kg)
    phases = []
    for i, ph in enumerate(doc.get("phases") or []):
        entry = f"phases[{i}]"
        w.mapping(ph, entry, ("name", "from_s", "to_s"), ("name", "from_s", "to_s"))
        p_name = w.name(ph["name"], f"{entry}.name")
        if any(p.name == p_name for p in phases):
            raise w.error(f"{entry}.name", f"{p_name!r} is used twice; allowed: unique names")
        lo = w.number(ph["from_s"], f"{entry}.from_s", minimum=0.0)
        hi = w.number(ph["to_s"], f"{entry}.to_s", maximum=duration_s, above=lo)
        for e in events:
            if e.wait is not None and lo < e.at_s < hi:
                raise w.error(
                    entry,
                    f"events[{e.index}] waits at {e.at_s:g} s inside the phase; "
                    "allowed: phases that do not span a wait",
                )
        phases.append(Phase(p_name, lo, hi))
    wait_names = [e.wait.name for e in events if e.wait is not None]
    if len(set(wait_names)) != len(wait_names):
        raise w.error("events", "two waits share a name; allowed: unique names")
    expect = tuple(
        _expectation(w, x, i, {p.name for p in phases}, set(wait_names))
        for i, x in enumerate(doc.get("expect") or [])
    )
    return Scenario(
        name, duration_s, path, description, start, parameters, events, tuple(phases), expect
    )


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario file; :class:`ConfigError` (one line) if it is not valid."""
    path = Path(path)
    doc = read_yaml(path, f"cannot read scenario file '{path}'", f"{path}: not valid YAML")
    return parse_scenario(doc, str(path))
