"""Two attractors at 4 kg, 80 N, 161 rad/s: which one each integration setting lands in.

The convergence study found this point either steady at a ~4.0 mm trough amplitude or still
unsteady after the settling limit at ~3.0 mm, and a 1 nm change of the start switches between them.
This runs every setting from several starts (moved by multiples of 1 nm, as the convergence study
moves them) and tabulates the outcome, so that a difference between settings is read as the
attractor it fell into, not as a discretisation error.

    .venv/bin/python benchmarks/bistable_80N.py [--starts 6] [--settle 30] [--settle-min 12]
        [--measure 5]
"""

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from convergence import MIN_SETTLE_S, run  # noqa: E402  (the study's settle-and-measure)

from conveyor_twin.cli.common import non_negative_float, positive_float, positive_int  # noqa: E402
from conveyor_twin.params.sim import SIM_PARAMS  # noqa: E402
from conveyor_twin.params.spec import load_node_params  # noqa: E402

SETTINGS = [
    (
        "monolithic dt=1e-5 (paper's plain setting)",
        dict(integrator="monolithic", contact_substeps=1),
    ),
    # both with the same sub-steps in every step (as when docs/convergence.md's table was made)
    ("multirate x4 (default)", dict(contact_steps_per_period=0.0)),
    ("multirate x8 (reference)", dict(contact_substeps=8, contact_steps_per_period=0.0)),
]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--starts",
        type=positive_int,
        default=6,
        help="starts per setting (0, +1, -1, +2, -2, ... nm)",
    )
    ap.add_argument(
        "--settle", type=positive_float, default=30.0, help="longest settling time, simulated s"
    )
    ap.add_argument(
        "--settle-min",
        type=non_negative_float,
        default=MIN_SETTLE_S,
        help=f"simulated s before the settling criterion is asked (default {MIN_SETTLE_S:g}, "
        "as the study)",
    )
    ap.add_argument(
        "--measure", type=positive_float, default=5.0, help="measurement window, simulated s"
    )
    args = ap.parse_args(argv)
    if args.settle_min > args.settle:
        ap.error(f"--settle-min {args.settle_min:g} is not allowed; allowed: <= --settle")
    offsets = [0.0] + [sign * n * 1e-9 for n in range(1, args.starts) for sign in (1, -1)][
        : args.starts - 1
    ]
    print("| setting | start offset | steady | trough A (mm) | v (m/s) |")
    print("|---|---|---|---|---|")
    for label, over in SETTINGS:
        values = load_node_params(
            SIM_PARAMS, "sim_node", None, {"feed_mass_kg": 4.0, "excitation_n": 80, **over}
        )
        for off in offsets:
            r = run(values, 161.0, args.settle_min, args.settle, args.measure, off)
            print(
                f"| {label} | {off * 1e9:+.0f} nm | {'yes' if r['settled'] else 'no'} "
                f"| {r['trough_amplitude_m'] * 1e3:.3f} | {r['transport_velocity_m_s']:.4f} |",
                flush=True,
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
