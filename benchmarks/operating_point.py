"""The settled operating point that the physics benchmarks look at: its options and its run."""

from __future__ import annotations

import argparse

from conveyor_twin.cli.common import non_negative_float
from conveyor_twin.errors import ConfigError
from conveyor_twin.physics.simulation import Simulation, presynchronised

#: the drive's break-down slip the benchmarks' supply is started with
BREAKDOWN_SLIP = 0.1


def add_arguments(
    ap: argparse.ArgumentParser, feed_mass_kg: float, omega_ss: float, settle_s: float = 3.0
) -> None:
    """``--feed-mass``, ``--omega-ss`` and ``--settle``, with the defaults given (the point's
    values are the model's to check: :func:`started`)."""
    ap.add_argument(
        "--feed-mass",
        type=float,
        default=feed_mass_kg,
        help=f"feed mass, kg (default {feed_mass_kg:g})",
    )
    ap.add_argument(
        "--omega-ss",
        type=float,
        default=omega_ss,
        help=f"synchronous speed, rad/s (default {omega_ss:g})",
    )
    ap.add_argument(
        "--settle",
        type=non_negative_float,
        default=settle_s,
        help=f"simulated s before measuring (default {settle_s:g})",
    )


def started(args: argparse.Namespace, ap: argparse.ArgumentParser | None = None) -> Simulation:
    """The shipped model started pre-synchronised at ``args``' point. A point the model refuses
    (the feed mass's range, the supply) is a usage error of ``ap`` (one line, exit status 2,
    before anything runs), or the ConfigError itself without one."""
    try:
        return presynchronised({"feed_mass_kg": args.feed_mass}, args.omega_ss, BREAKDOWN_SLIP)
    except ConfigError as e:
        if ap is None:
            raise
        ap.error(str(e))


def settled(args: argparse.Namespace, ap: argparse.ArgumentParser | None = None) -> Simulation:
    """:func:`started`, run for --settle s."""
    sim = started(args, ap)
    sim.advance(args.settle, 1e-3)
    return sim
