"""Clients of a running twin that drive it: the drive's setpoint and services, the simulation's
world control, its real-time factor and feed mass (client_session.py: their session and
replies)."""

from __future__ import annotations

import math

from conveyor_twin.cli.client_session import add_client_command, refused, usage_error
from conveyor_twin.cli.common import non_negative_float, positive_float
from conveyor_twin.cli.param_cmd import spec_refusal, twin_spec
from conveyor_twin.nodes import interface as I
from conveyor_twin.nodes.client import TwinClient

_COMMANDS = {**I.DRIVE_SERVICES, **I.SIM_SERVICES}


def add_parser(sub) -> None:
    p = add_client_command(
        sub,
        "set-frequency",
        "send the drive a frequency setpoint",
        _set_frequency,
        "Publish drive/frequency_setpoint. With --unit rad_s the value is the synchronous speed, "
        "converted with the drive's pole_pairs (read from drive_node).",
    )
    p.add_argument(
        "value", type=non_negative_float, help="setpoint (Hz, or rad/s with --unit rad_s)"
    )
    p.add_argument(
        "--unit", choices=("hz", "rad_s"), default="hz", help="unit of VALUE (default hz)"
    )
    for name, service in I.DRIVE_SERVICES.items():
        add_client_command(sub, name, f"call {service} on the drive", _trigger)
    for name, service in I.SIM_SERVICES.items():
        if name != "step":
            add_client_command(sub, name, f"call {service} on the simulation", _trigger)
    p = add_client_command(
        sub,
        "step",
        "advance the paused simulation",
        _step,
        "Call sim/step: one chunk (chunk_duration_s), or as many chunks as fill --duration.",
    )
    p.add_argument(
        "--duration",
        type=positive_float,
        metavar="S",
        help="simulated seconds to advance (rounded to whole chunks; default one chunk)",
    )
    p = add_client_command(
        sub,
        "set-rtf",
        "set the simulation's real-time factor",
        _set_rtf,
        "Set sim_node's real_time_factor (0 = as fast as possible).",
    )
    p.add_argument("factor", type=non_negative_float, help="target real-time factor")
    p = add_client_command(
        sub,
        "set-feed-mass",
        "change the feed mass of the running simulation",
        _set_feed_mass,
        "Set sim_node's feed_mass_kg through the parameter service; a refusal prints the reason "
        "and exits 2.",
    )
    p.add_argument("kg", type=float, help="total feed mass, kg (the sim node judges the value)")


def _set_frequency(args, client: TwinClient) -> int:
    drive = client.get_parameters(I.DRIVE_NODE, ["pole_pairs", "max_frequency_hz"])
    pole_pairs, max_hz = drive["pole_pairs"], drive["max_frequency_hz"]
    if args.unit == "rad_s":
        frequency_hz = args.value * pole_pairs / (2.0 * math.pi)
    else:
        frequency_hz = args.value
    client.send_setpoint(frequency_hz)
    speed = 2.0 * math.pi * frequency_hz / pole_pairs
    note = (
        f"; the drive clamps it to max_frequency_hz {max_hz:g} Hz" if frequency_hz > max_hz else ""
    )
    print(
        f"frequency setpoint {frequency_hz:.6g} Hz sent (synchronous speed {speed:.6g} rad/s with "
        f"{pole_pairs} pole pairs){note}"
    )
    return 0


def _trigger(args, client: TwinClient) -> int:
    response = client.trigger(_COMMANDS[args.command])
    if not response.success:
        return refused(args, response.message)
    print(response.message)
    return 0


#: the most chunks one `step --duration` asks for, one service call each (60 s of 20 ms chunks)
MAX_STEP_CHUNKS = 3000


def _step(args, client: TwinClient) -> int:
    if args.duration is None:
        response = client.trigger(I.SIM_SERVICES["step"])
        if not response.success:
            return refused(args, response.message)
        print(response.message)
        return 0
    chunk_s = client.get_parameters(I.SIM_NODE, ["chunk_duration_s"])["chunk_duration_s"]
    chunks = max(1, round(args.duration / chunk_s))
    if chunks > MAX_STEP_CHUNKS:
        return usage_error(
            args,
            f"--duration {args.duration:g} s is {chunks} chunks of {chunk_s:g} s; allowed: at "
            f"most {MAX_STEP_CHUNKS} ({MAX_STEP_CHUNKS * chunk_s:g} s); to run longer, resume "
            "(set-rtf 0 fast-forwards)",
        )
    for _ in range(chunks):
        response = client.trigger(I.SIM_SERVICES["step"])
        if not response.success:
            return refused(args, response.message)
    # the sim's answer tells the last chunk's step; the command's is the whole stretch
    end = response.message.partition(" to ")[2]
    rounded = abs(chunks * chunk_s - args.duration) > 1e-9
    print(
        f"stepped {chunks * chunk_s:g} s ({chunks} chunk{'s' if chunks > 1 else ''} of "
        f"{chunk_s:g} s{', --duration rounded to whole chunks' if rounded else ''}) to {end}"
    )
    return 0


def _set_sim_parameter(args, client: TwinClient, name: str, value: float, unit: str = "") -> int:
    # judged here first, by the spec the node judges it with: a bad value needs no twin
    reason = spec_refusal(twin_spec(I.SIM_NODE, name), value)
    if reason is not None:
        return refused(args, reason)
    result = client.set_parameter(I.SIM_NODE, name, value)
    if not result.successful:
        return refused(args, result.reason)
    print(f"{name} = {value:g}{unit} set on {client.fqn(I.SIM_NODE)} (applied at its next chunk)")
    return 0


def _set_rtf(args, client: TwinClient) -> int:
    return _set_sim_parameter(args, client, "real_time_factor", float(args.factor))


def _set_feed_mass(args, client: TwinClient) -> int:
    return _set_sim_parameter(args, client, "feed_mass_kg", float(args.kg), " kg")
