"""Argument helpers shared by the subcommands: parameters file, numeric checks, namespace, JSON
output."""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import sys
from typing import Any

from conveyor_twin.errors import ConfigError


def finite_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not finite")
    return value


def positive_float(text: str) -> float:
    value = finite_float(text)
    if value <= 0.0:
        raise argparse.ArgumentTypeError(f"{text!r} must be > 0")
    return value


def positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text!r} must be >= 1")
    return value


def non_negative_float(text: str) -> float:
    value = finite_float(text)
    if value < 0.0:
        raise argparse.ArgumentTypeError(f"{text!r} must be >= 0")
    return value


#: a ROS 2 namespace: tokens of letters, digits and underscores, none starting with a digit
_NAMESPACE = re.compile(r"(/[A-Za-z_][A-Za-z0-9_]*)+")


def ros_namespace(text: str) -> str:
    """``line2`` or ``/line2`` -> ``/line2``; '' or '/' -> '' (the root)."""
    if text.strip("/") == "":
        return ""
    ns = "/" + text.strip("/")
    if not _NAMESPACE.fullmatch(ns):
        raise argparse.ArgumentTypeError(
            f"{text!r} is not a ROS namespace; allowed: tokens of letters, digits and '_' "
            "separated by '/', none starting with a digit (e.g. /line2)"
        )
    return ns


def add_namespace_argument(p: argparse.ArgumentParser) -> None:
    # a string default goes through `type` too: a bad $ROS_NAMESPACE is a usage error
    p.add_argument(
        "--namespace",
        type=ros_namespace,
        default=os.environ.get("ROS_NAMESPACE", ""),
        metavar="NS",
        help="namespace of the twin (default: $ROS_NAMESPACE, else the root)",
    )


def add_model_arguments(p: argparse.ArgumentParser) -> None:
    """Options that select the machine and the numerics (defaults: the parameters file)."""
    p.add_argument(
        "--params", metavar="FILE", help="ROS 2 parameters file (default: the shipped config)"
    )
    p.add_argument(
        "--excitation", type=int, choices=(40, 80), help="nominal excitation, N (default: file)"
    )
    p.add_argument(
        "--dt", type=positive_float, metavar="S", help="machine time step, s (default: file)"
    )
    p.add_argument(
        "--substeps",
        type=int,
        metavar="N",
        help="particle sub-steps in every machine step, resting feed or not (default: file)",
    )
    p.add_argument("--integrator", choices=("multirate", "monolithic"), help="integration scheme")
    p.add_argument(
        "--plain",
        action="store_true",
        help="the paper's plain setting: one monolithic RK4 at dt = 1e-5 s, no sub-steps",
    )


def add_feed_mass_argument(p: argparse.ArgumentParser) -> None:
    """``--feed-mass M``: the feed mass instead of the file's (None without it: pass it to
    :func:`sim_values` as ``feed_mass_kg``)."""
    p.add_argument(
        "--feed-mass", type=positive_float, metavar="M", help="feed mass, kg (default: file)"
    )


def _measure_s(text: str) -> float:
    value = finite_float(text)
    if value < 0.1:  # physics.steady.run_steady's own floor, said in the option's terms
        raise argparse.ArgumentTypeError(f"{text!r} must be >= 0.1")
    return value


def add_steady_arguments(p: argparse.ArgumentParser, scope: str = "") -> None:
    """How a steady state is reached and measured, and the end stop (``steady``, ``sweep``).

    ``scope`` names what the settling and window apply to in the help (e.g. " of a point").
    """
    p.add_argument(
        "--settle",
        type=non_negative_float,
        default=60.0,
        metavar="S",
        help=f"longest settling time{scope} before measuring, simulated s (default 60)",
    )
    p.add_argument(
        "--measure",
        type=_measure_s,
        default=2.0,
        metavar="S",
        help=f"measurement window{scope}, simulated s, >= 0.1 (default 2)",
    )
    p.add_argument(
        "--tolerance",
        type=positive_float,
        default=0.005,
        help="relative change still to come that counts as steady (default 0.005)",
    )
    p.add_argument(
        "--harmonic-start",
        action="store_true",
        help="start on the linear harmonic response only, without first shooting the free "
        "transient off (slower to settle; how steady runs started before the periodic start)",
    )
    p.add_argument(
        "--eliminator-stop", action="store_true", help="model the eliminator's end stops"
    )


def steady_keywords(args: argparse.Namespace) -> dict[str, float | bool]:
    """The options of :func:`add_steady_arguments` and the drive's break-down slip, as the keywords
    of ``run_steady`` (the fields of a sweep's ``SteadySettings``)."""
    return {
        "breakdown_slip": breakdown_slip(args),
        "settle_max_s": args.settle,
        "measure_s": args.measure,
        "tolerance": args.tolerance,
        "periodic_start": not args.harmonic_start,
    }


def sim_values(args: argparse.Namespace, **overrides: Any) -> dict[str, Any]:
    """Validated sim_node parameters: file, then the command-line options, then ``overrides``."""
    from conveyor_twin.params.sim import SIM_PARAMS
    from conveyor_twin.params.spec import load_node_params

    given = {
        "excitation_n": args.excitation,
        "time_step_s": args.dt,
        "contact_substeps": args.substeps,
        "integrator": args.integrator,
        "eliminator_stop_enabled": True if getattr(args, "eliminator_stop", False) else None,
    }
    if args.substeps is not None:  # N everywhere: what a convergence check asks for
        given["contact_steps_per_period"] = 0.0
    if args.plain:
        numerics = [f"--{o}" for o in ("dt", "substeps", "integrator") if getattr(args, o)]
        if numerics:
            raise ConfigError(
                f"--plain is the paper's plain setting (monolithic RK4, dt = 1e-5 s, no "
                f"sub-steps) and cannot be combined with {', '.join(numerics)}"
            )
        given.update(time_step_s=1.0e-5, contact_substeps=1, integrator="monolithic")
    given.update(overrides)
    return load_node_params(
        SIM_PARAMS, "sim_node", args.params, {k: v for k, v in given.items() if v is not None}
    )


def breakdown_slip(args: argparse.Namespace) -> float:
    """The drive's break-down slip (drive_node section of the same parameters file)."""
    from conveyor_twin.params.drive import DRIVE_PARAMS
    from conveyor_twin.params.spec import load_node_params

    values = load_node_params(DRIVE_PARAMS, "drive_node", args.params)
    return values["breakdown_slip"]


def emit_json(obj: Any) -> None:
    json.dump(obj, sys.stdout, indent=None, sort_keys=False)
    sys.stdout.write("\n")
