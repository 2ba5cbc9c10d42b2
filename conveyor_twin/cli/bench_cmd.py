"""conveyor-twin bench: physics-only speed of the full 46-DOF model on one core."""

from __future__ import annotations

import argparse

from conveyor_twin.cli.common import (
    add_model_arguments,
    emit_json,
    positive_float,
    positive_int,
    sim_values,
)


def add_parser(sub) -> None:
    p = sub.add_parser(
        "bench",
        help="physics-only speed (real-time factor, steps per second)",
        description="Integrates the full model (20 particles, 1 kg feed, near the working point) "
        "after JIT warm-up, several times, and reports medians for the default "
        "settings and for the paper's plain setting.",
    )
    p.add_argument(
        "--duration", type=positive_float, default=2.0, metavar="S", help="simulated s per run"
    )
    p.add_argument(
        "--repeats", type=positive_int, default=5, help="runs per setting (median reported)"
    )
    p.add_argument(
        "--omega-ss", type=positive_float, default=160.0, metavar="W", help="synchronous speed"
    )
    p.add_argument(
        "--feed-mass", type=positive_float, default=1.0, metavar="M", help="feed mass, kg"
    )
    add_model_arguments(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(run=run)


def run(args) -> int:
    from pathlib import Path

    import conveyor_twin
    from conveyor_twin.physics.benchmark import measure

    default = sim_values(args, feed_mass_kg=args.feed_mass)
    # beside it, the paper's plain numerics on the same machine and feed
    paper = {"plain": True, "dt": None, "substeps": None, "integrator": None}
    plain = sim_values(argparse.Namespace(**{**vars(args), **paper}), feed_mass_kg=args.feed_mass)
    result = measure(default, args.omega_ss, args.duration, args.repeats)
    result["plain"] = measure(plain, args.omega_ss, args.duration, args.repeats)
    # which code ran: `python -m` from inside a checkout imports that checkout, whatever
    # PYTHONPATH says, and an A/B comparison can then time one version twice
    result["package_dir"] = str(Path(conveyor_twin.__file__).resolve().parent)
    if args.json:
        emit_json(result)
        return 0
    for label, r in (("default", result), ("plain (paper)", result["plain"])):
        print(
            f"{label:14s} {r['integrator']}, dt {r['time_step_s']:g} s, {r['contact_substeps']} "
            f"sub-steps ({r['resting_substeps']} where the feed rests): real-time factor "
            f"{r['real_time_factor']:.2f} (min {r['real_time_factor_min']:.2f}, max "
            f"{r['real_time_factor_max']:.2f}), {r['steps_per_second']:.3g} steps/s"
        )
    print(f"code: {result['package_dir']}, compiled for {result['cpu']}")
    return 0
