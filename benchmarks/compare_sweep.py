"""Compare a sweep's sweep.csv with a reference one, point by point; print the worst deviations.

A point is matched by (excitation, feed mass, synchronous speed, continuation). For each of
:data:`QUANTITIES` the deviation is |new - ref| / max(|ref|, floor): relative, except where the
reference value is below the quantity's floor (a trough at rest, no transport), where it is
absolute in units of the floor. Points are judged in two classes by the reference's throw number:

* resting feed (throw number < 1): the feed never leaves the trough, the motion is regular; every
  deviation must be within ``--tolerance`` (default 1 %), else the exit status is 1.
* hopping feed (throw number >= 1): may be chaotic, where runs from starts 1 nm apart differ by up
  to +-17 % in transport velocity and +-2.8 % in amplitude (docs/convergence.md, "chaotic spread");
  their deviations are printed, with the number beyond the tolerance, and do not fail. With
  ``--spread`` (benchmarks/start_spread.py: each run again from starts a few nm apart) each is
  judged against its own spread instead: within it if every quantity lies in the range of the
  starts and the reference's run, widened by the tolerance.

    python benchmarks/compare_sweep.py NEW/sweep.csv [--reference REF/sweep.csv] [--spread S.json]

benchmarks/data/fig3_sweep_864d6d9.csv is the Fig. 3 sweep (benchmarks/fig3_sweep.py) as the code
at 864d6d9 computed it, before the speed-ups of issue 12.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
from pathlib import Path

from conveyor_twin.cli.common import non_negative_float, positive_int

REFERENCE = Path(__file__).with_name("data") / "fig3_sweep_864d6d9.csv"
#: compared quantity -> floor below which a reference value counts as zero (its unit)
QUANTITIES = {
    "trough_amplitude_m": 1e-6,
    "tau_amplitude_m": 1e-6,
    "transport_velocity_m_s": 1e-3,
    "speed_rad_s": 1.0,
}
KEY = ("excitation_n", "feed_mass_kg", "omega_ss_rad_s", "continuation")
#: above this throw number the feed leaves the trough every period (physics/engineering.py)
HOPPING_THROW = 1.0


def read_points(path: Path) -> dict[tuple, dict]:
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    needed = set(KEY) | set(QUANTITIES) | {"throw_number"}
    if not rows or not needed <= set(rows[0]):
        raise ValueError(f"{path} is not a sweep's sweep.csv (no rows with {', '.join(KEY)}, ...)")
    return {tuple(float(r[k]) if k != "continuation" else r[k] for k in KEY): r for r in rows}


def deviation(new: str, ref: str, floor: float) -> float:
    a, b = float(new), float(ref)
    if math.isnan(a) or math.isnan(b):
        return math.inf
    return abs(a - b) / max(abs(b), floor)


def compare(new: dict[tuple, dict], ref: dict[tuple, dict]) -> dict:
    """Per class ("resting", "hopping"): the points' worst deviation and which quantity gave it."""
    classes: dict[str, list] = {"resting": [], "hopping": []}
    for key, r in ref.items():
        if key not in new:
            raise ValueError(f"point {key} of the reference is missing from the new sweep")
        devs = {q: deviation(new[key][q], r[q], floor) for q, floor in QUANTITIES.items()}
        worst = max(devs, key=devs.get)
        cls = "hopping" if float(r["throw_number"]) >= HOPPING_THROW else "resting"
        classes[cls].append((devs[worst], worst, key, devs))
    for points in classes.values():
        points.sort(key=lambda p: p[0], reverse=True)
    return classes


def read_spread(path: Path) -> dict[tuple, dict]:
    """The ranges of benchmarks/start_spread.py's output, by point key."""
    doc = json.loads(path.read_text())
    return {
        (
            float(p["excitation_n"]),
            float(p["feed_mass_kg"]),
            float(p["omega_ss_rad_s"]),
            "independent",
        ): p["range"]
        for p in doc["points"]
    }


def outside_spread(row: dict, ranges: dict, tolerance: float) -> dict[str, float]:
    """The quantities of ``row`` outside their range widened by ``tolerance`` (relative to the
    range's larger end, or the quantity's floor), each with how far outside, in that unit."""
    out = {}
    for q, floor in QUANTITIES.items():
        lo, hi = ranges[q]
        scale = max(abs(lo), abs(hi), floor)
        v = float(row[q])
        beyond = max(lo - v, v - hi, 0.0) / scale if not math.isnan(v) else math.inf
        if beyond > tolerance:
            out[q] = beyond
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("new", type=Path, help="the sweep.csv to check")
    ap.add_argument("--reference", type=Path, default=REFERENCE, help=f"default {REFERENCE}")
    ap.add_argument(
        "--tolerance",
        type=non_negative_float,
        default=0.01,
        help="allowed deviation, relative (default 0.01)",
    )
    ap.add_argument("--show", type=positive_int, default=5, help="worst points to list per class")
    ap.add_argument(
        "--spread", type=Path, help="judge the hopping points by this start_spread.py output"
    )
    args = ap.parse_args(argv)
    try:
        new = read_points(args.new)
        classes = compare(new, read_points(args.reference))
        ranges = read_spread(args.spread) if args.spread else None
    except (OSError, KeyError, ValueError) as exc:
        print(f"compare_sweep: {exc}", file=sys.stderr)
        return 2
    failed = False
    for cls, points in classes.items():
        beyond = [p for p in points if p[0] > args.tolerance]
        worst = points[0][0] if points else 0.0
        print(
            f"{cls} feed: {len(points)} points, worst deviation {worst:.3%}, "
            f"{len(beyond)} beyond {args.tolerance:.1%}"
        )
        for dev, q, key, devs in points[: args.show]:
            others = ", ".join(f"{k} {v:.2%}" for k, v in devs.items() if k != q)
            print(f"  {key[0]:g} N, {key[1]:g} kg, {key[2]:g} rad/s: {q} {dev:.3%} ({others})")
        failed |= cls == "resting" and bool(beyond)
    if ranges is not None:
        judged = [key for *_, key, _ in classes["hopping"] if key in ranges]
        outside = {}
        for key in judged:
            off = outside_spread(new[key], ranges[key], args.tolerance)
            if off:
                outside[key] = off
        print(
            f"hopping feed against the start spread of {args.spread}: {len(judged)} points, "
            f"{len(judged) - len(outside)} within it, {len(outside)} outside"
        )
        for key, off in list(outside.items())[: args.show]:
            said = ", ".join(f"{q} {v:.2%} beyond" for q, v in off.items())
            print(f"  {key[0]:g} N, {key[1]:g} kg, {key[2]:g} rad/s: {said}")
    print(
        "regular (resting-feed) points "
        + ("DIFFER beyond" if failed else "all within")
        + f" {args.tolerance:.1%} of the reference"
    )
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
