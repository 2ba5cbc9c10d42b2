"""States after a fixed number of steps at a few working points: the physics' bit-for-bit fixture.

    python tools/physics_reference.py --out test/data/physics_reference.npz [--overwrite]

test/test_physics_reference.py advances the same working points with the current kernels and
compares every number exactly with the stored ones where it runs on the CPU the fixture was
written for (its ``compile_target`` entry: physics/kernel.compile_target), and within a stated
tolerance with the earlier fixtures kept beside it. A deliberate change of the numerics
regenerates the fixture with this command, keeps the previous one for such a comparison, and says
so in its commit. An existing --out is refused (before any run) unless --overwrite is given: the
fixture it would replace is the comparison's reference.
"""

import argparse
import sys
from pathlib import Path

import numpy as np

#: name -> (sim values, feed on, synchronous speed rad/s, seconds); each exercises another path
WORKING_POINTS = {
    # default numerics: multirate, 4 contact sub-steps, exact free flight, at the working speed
    "multirate_1kg_40N_160": ({"feed_mass_kg": 1.0}, True, 160.0, 0.05),
    # light feed that flies, at 80 N; sub-steps only (the free-flight step switched off)
    "multirate_substeps_0.3kg_80N_165": (
        {"feed_mass_kg": 0.3, "excitation_n": 80, "exact_free_flight": False},
        True,
        165.0,
        0.05,
    ),
    # heavy feed, non-linear contact law (pow branch), eliminator end stop engaged
    "multirate_4kg_pow_stop_160": (
        {
            "feed_mass_kg": 4.0,
            "contact_exponent": 1.5,
            "eliminator_stop_enabled": True,
            "eliminator_stroke_m": 0.0015,
            "spring_depth_h_m": 0.03,
        },
        True,
        160.0,
        0.05,
    ),
    # the paper's plain scheme: one RK4 over all 92 states
    "monolithic_1kg_40N_160": (
        {"feed_mass_kg": 1.0, "integrator": "monolithic", "contact_substeps": 1},
        True,
        160.0,
        0.02,
    ),
    # the empty machine (feed switched off), multirate
    "multirate_no_feed_40N_150": ({}, False, 150.0, 0.05),
    # heavy feed resting on the trough: every step on the fewer sub-steps of a resting feed
    "multirate_resting_4kg_40N_150": (
        {"feed_mass_kg": 4.0, "contact_steps_per_period": 30.0},
        True,
        150.0,
        0.05,
    ),
}
#: one record every this many seconds
RECORD_EVERY_S = 1e-3


def run(name: str) -> dict:
    """Final state, feed reaction and the records of one working point."""
    from conveyor_twin.physics.simulation import Simulation

    values, feed, omega_ss, seconds = WORKING_POINTS[name]
    # fewer sub-steps where the feed rests came after the first points were written: they run
    # without, and "multirate_resting_4kg_40N_150" with them
    sim = Simulation({"contact_steps_per_period": 0.0, **values}, feed=feed)
    sim.presynchronise(omega_ss, 0.9 * omega_ss)
    record = sim.advance(seconds, RECORD_EVERY_S)
    return {"state": sim.state.copy(), "q_feed": sim.q_feed.copy(), "record": record.data.copy()}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, required=True, help="the .npz file to write")
    ap.add_argument("--overwrite", action="store_true", help="replace an existing --out")
    args = ap.parse_args(argv)
    from conveyor_twin.errors import ConfigError
    from conveyor_twin.output_files import check_replaceable

    # numpy writes NAME.npz for a NAME without that suffix: the check is of the file written
    out = args.out if args.out.suffix == ".npz" else args.out.with_name(args.out.name + ".npz")
    try:
        check_replaceable(out, args.overwrite, "pass --overwrite")
    except ConfigError as exc:
        print(f"physics_reference: error: {exc}", file=sys.stderr)
        return 2
    from conveyor_twin.physics.kernel import compile_target

    arrays = {"compile_target": np.array(compile_target())}
    for name in WORKING_POINTS:
        for key, value in run(name).items():
            arrays[f"{name}/{key}"] = value
    np.savez_compressed(out, **arrays)
    print(f"wrote {out} ({len(WORKING_POINTS)} working points)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
