"""The settled operating point that the physics benchmarks look at: its options and its run."""

from __future__ import annotations

import argparse

from conveyor_twin.physics.simulation import Simulation, presynchronised


def add_arguments(ap: argparse.ArgumentParser, feed_mass_kg: float, omega_ss: float) -> None:
    """``--feed-mass``, ``--omega-ss`` and ``--settle``, with the defaults given."""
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
    ap.add_argument("--settle", type=float, default=3.0, help="simulated s before measuring")


def settled(args: argparse.Namespace) -> Simulation:
    """The shipped model started pre-synchronised at ``args``' point and run for --settle s."""
    sim = presynchronised({"feed_mass_kg": args.feed_mass}, args.omega_ss, 0.1)
    sim.advance(args.settle, 1e-3)
    return sim
