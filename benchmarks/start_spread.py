"""How far the hopping points of a sweep depend on their start: each point run again, exactly as
the sweep ran it, from starts that differ by a few nm.

The sweep's settings and model values come from its summary.json, its hopping points (throw number
>= 1, independent points) from its points.jsonl. Each is run from --offsets: the first particle's
start moved by that much along and across the trough (``physics.steady.run_steady``'s
``start_offset_m``), then pre-synchronised, the periodic start, settled until detectably steady
and measured, as in the sweep. At a regular point every start gives the same result; at a chaotic
one they differ, and the range of the starts and the sweep's own run is the point's spread: the
yardstick of issue 12 for chaotic points. ``benchmarks/compare_sweep.py NEW/sweep.csv --spread
OUT`` judges each hopping point of another sweep against it.

    python benchmarks/start_spread.py SWEEP_DIR --out spread.json
    python benchmarks/start_spread.py SWEEP_DIR --out spread.json --points 0.3/163.5,1/162.5
"""

from __future__ import annotations

import argparse
import json
import math
import multiprocessing
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

#: the sweep's results a spread is taken of (compare_sweep.QUANTITIES)
QUANTITIES = ("trough_amplitude_m", "tau_amplitude_m", "transport_velocity_m_s", "speed_rad_s")
#: above this throw number the feed leaves the trough every period (compare_sweep.HOPPING_THROW)
HOPPING_THROW = 1.0
DEFAULT_OFFSETS = "-2e-9,-1e-9,1e-9,2e-9"


class SpreadError(Exception):
    """A sweep directory or an option this benchmark cannot use."""


def hopping_points(sweep: Path, chosen: set[tuple[float, float]] | None) -> list[dict]:
    """The independent points of ``sweep`` with hopping feed, or those ``chosen`` (kg, rad/s)."""
    try:
        records = [
            json.loads(line) for line in (sweep / "points.jsonl").read_text().splitlines() if line
        ]
    except (OSError, ValueError) as exc:
        raise SpreadError(f"cannot read the points of {sweep}: {exc}") from None
    found = [
        r
        for r in records
        if r.get("continuation") == "independent"
        and not r.get("error")
        and (
            (r["feed_mass_kg"], r["omega_ss_rad_s"]) in chosen
            if chosen is not None
            else r["throw_number"] >= HOPPING_THROW
        )
    ]
    if chosen is not None:
        missing = chosen - {(r["feed_mass_kg"], r["omega_ss_rad_s"]) for r in found}
        if missing:
            names = ", ".join(f"{m:g}/{w:g}" for m, w in sorted(missing))
            raise SpreadError(f"not independent points of {sweep}: {names}")
    return found


def _run(task: tuple) -> dict:
    values, settings, point, offset = task
    from conveyor_twin.physics.steady import run_steady

    r = run_steady(
        dict(values, feed_mass_kg=point["feed_mass_kg"], excitation_n=point["excitation_n"]),
        point["omega_ss_rad_s"],
        settings["breakdown_slip"],
        settle_max_s=settings["settle_max_s"],
        measure_s=settings["measure_s"],
        block_s=settings["block_s"],
        tolerance=settings["tolerance"],
        record_every_s=settings["record_every_s"],
        periodic_start=settings["periodic_start"],
        start_offset_m=offset,
    )
    start = {q: r[q] for q in QUANTITIES}
    start.update(
        offset_m=offset,
        settled=r["settled"],
        settle_time_s=r["settle_time_s"],
        simulated_s=r["simulated_s"],
    )
    return start


def spread(sweep: Path, offsets: list[float], chosen, jobs: int) -> dict:
    try:
        summary = json.loads((sweep / "summary.json").read_text())
        settings, values = summary["settings"], summary["sim_values"]
    except (OSError, ValueError, KeyError) as exc:
        raise SpreadError(f"cannot read the settings of {sweep}: {exc}") from None
    points = hopping_points(sweep, chosen)
    tasks = [(values, settings, p, o) for p in points for o in offsets]
    t0 = time.perf_counter()
    with ProcessPoolExecutor(jobs, mp_context=multiprocessing.get_context("spawn")) as pool:
        runs = list(pool.map(_run, tasks))
    out = []
    for i, p in enumerate(points):
        starts = runs[i * len(offsets) : (i + 1) * len(offsets)]
        own = {q: p[q] for q in QUANTITIES}
        out.append(
            {
                "excitation_n": p["excitation_n"],
                "feed_mass_kg": p["feed_mass_kg"],
                "omega_ss_rad_s": p["omega_ss_rad_s"],
                "throw_number": p["throw_number"],
                "sweep": own,
                "starts": starts,
                "range": {
                    q: [min(s[q] for s in [own, *starts]), max(s[q] for s in [own, *starts])]
                    for q in QUANTITIES
                },
            }
        )
    return {
        "sweep": str(sweep),
        "command": summary.get("command"),
        "settings": settings,
        "offsets_m": offsets,
        "points": out,
        "wall_time_s": time.perf_counter() - t0,
        "simulated_s": sum(s["simulated_s"] for s in runs),
    }


def _point(text: str) -> tuple[float, float]:
    try:
        m, w = text.split("/")
        return float(m), float(w)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not KG/RAD_S, e.g. 0.3/163.5") from None


def _offsets(text: str) -> list[float]:
    try:
        offsets = [float(o) for o in text.split(",")]
    except ValueError:
        offsets = []
    if not offsets or not all(math.isfinite(o) and abs(o) <= 1e-6 for o in offsets):
        raise argparse.ArgumentTypeError(
            f"{text!r}: allowed: a comma list of offsets, m, each within 1e-6 (0: the sweep's run)"
        )
    return offsets


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sweep", type=Path, help="a sweep directory (summary.json, points.jsonl)")
    ap.add_argument("--out", type=Path, required=True, help="the spread's JSON (not overwritten)")
    ap.add_argument(
        "--offsets", type=_offsets, default=DEFAULT_OFFSETS, help=f"m (default {DEFAULT_OFFSETS})"
    )
    ap.add_argument(
        "--points",
        type=lambda s: {_point(p) for p in s.split(",")},
        help="KG/RAD_S,... instead of every hopping point",
    )
    ap.add_argument("-j", "--jobs", type=int, default=os.cpu_count(), help="runs at once")
    args = ap.parse_args(argv)
    if args.jobs < 1:
        ap.error(f"--jobs {args.jobs} is not allowed; allowed: >= 1")
    if args.out.exists():
        ap.error(f"{args.out} exists; remove it or name another --out")
    try:
        result = spread(args.sweep, args.offsets, args.points, args.jobs)
    except SpreadError as exc:
        print(f"start_spread: {exc}", file=sys.stderr)
        return 2
    args.out.write_text(json.dumps(result, indent=1) + "\n")
    wide = [
        p
        for p in result["points"]
        if (lambda lo, hi: hi - lo > 0.01 * max(abs(hi), 1e-3))(
            *p["range"]["transport_velocity_m_s"]
        )
    ]
    print(
        f"start_spread: {len(result['points'])} hopping points x {len(args.offsets)} starts in "
        f"{result['wall_time_s']:.0f} s; {len(wide)} spread by more than 1 % in transport "
        f"velocity; written to {args.out}",
        file=sys.stderr,
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
