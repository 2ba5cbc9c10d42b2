"""Wall time of the paper's Fig. 3 sweep on this machine: 5 feed masses x 51 speeds at 40 N.

Every point settles until detectably steady (at most --settle simulated s) and is measured over
--measure s, on all cores, exactly as `conveyor-twin sweep` does it (this script calls it). The
51 speeds are dense in the resonance zone and sparse below it, down past the Frahm frequency:

    100:145:5 (10) + 111 (Frahm) + 146:158:1 (13) + 158.5:166:0.5 (16) + 167:175:1 (9) + 177.5, 180

Prints the sweep's own summary lines, then one JSON line: wall time, points, simulated seconds,
the throughput, the machine's load, and whether the target (TARGET_S) was met: judged only for
the whole default sweep computed in this run on all cores (``no_verdict_because`` says why not).
``host_bench_rtf`` is `conveyor-twin bench`'s figure (the working point, one process) measured
just before and just after the sweep, outside its wall time: this host's speed moves by 30-40 %
between hours, so a sweep's wall time means little without the speed the host had then.
``floor_wall_time_s`` is the wall time at the same throughput if every point had settled as fast
as the fastest one (the settling criterion's fewest blocks) and then been measured: what no
settling rule can beat without faster physics.

    python benchmarks/fig3_sweep.py                   # the full sweep (minutes to tens of minutes)
    python benchmarks/fig3_sweep.py --smoke           # 2 points, to check that it runs
    python benchmarks/fig3_sweep.py --mode down --out /tmp/fig3_down

An existing --out directory is resumed (then the wall time covers only the points still missing);
the default is a fresh temporary directory. Whether the points still agree with the sweep as the
code at 864d6d9 computed it: ``python benchmarks/compare_sweep.py OUT/sweep.csv``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

FIG3_SPEEDS = "100:145:5,111,146:158:1,158.5:166:0.5,167:175:1,177.5,180"
FIG3_MASSES = "0.3,1,2,3,4"
#: wall time on 2 cores asked for by issue 12 (it was 300 s before)
TARGET_S = 45.0


def host_bench_rtf(repeats: int = 3) -> float:
    """`conveyor-twin bench`'s default real-time factor now (the median of ``repeats`` runs), in a
    process of its own: run in this one, it would load the kernels that the sweep's own wall time
    must include."""
    import conveyor_twin

    # started in the checkout the sweep imports: `python -m` takes the package of its directory
    root = Path(conveyor_twin.__file__).resolve().parents[1]
    run = subprocess.run(
        [sys.executable, "-m", "conveyor_twin.cli.main", "bench", "--json"]
        + ["--repeats", str(repeats)],
        cwd=root,
        capture_output=True,
        text=True,
    )
    if run.returncode != 0:
        last = (run.stderr.strip().splitlines() or ["no message"])[-1]
        raise SystemExit(
            f"fig3_sweep: error: the host bench failed ({last}); --no-host-bench skips it"
        )
    return json.loads(run.stdout)["real_time_factor"]


#: the options that define the sweep the target asks for (their defaults are that sweep)
GRID_OPTIONS = ("--speeds", "--masses", "--mode", "--settle", "--measure")


def _why_no_verdict(
    ap: argparse.ArgumentParser, args: argparse.Namespace, reused: int
) -> str | None:
    """Why this run's wall time says nothing about the target (None: it does). The target is the
    whole Fig. 3 sweep (``ap``'s defaults) computed in this run, on the machine's cores."""
    if args.smoke:
        return "a smoke run"
    if reused:
        return f"points taken over from an earlier run in --out ({reused})"
    changed = [
        option
        for option in GRID_OPTIONS
        if getattr(args, option[2:]) != ap.get_default(option[2:])
    ]
    if args.jobs and args.jobs != os.cpu_count():
        changed.append("--jobs")
    if changed:
        return "not the Fig. 3 sweep as the target asks it (" + ", ".join(changed) + " given)"
    return None


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", help="sweep directory (default: a new temporary directory)")
    ap.add_argument(
        "--speeds", default=FIG3_SPEEDS, help=f"synchronous speeds (default {FIG3_SPEEDS})"
    )
    ap.add_argument("--masses", default=FIG3_MASSES, help=f"feed masses (default {FIG3_MASSES})")
    ap.add_argument("--mode", default="independent", choices=("independent", "up", "down", "both"))
    ap.add_argument(
        "--settle", default="60", help="longest settling time per point, s (default 60)"
    )
    ap.add_argument("--measure", default="2", help="measurement window per point, s (default 2)")
    ap.add_argument("-j", "--jobs", type=int, help="worker processes (default: all cores)")
    ap.add_argument(
        "--smoke", action="store_true", help="2 points with short settling: checks that it runs"
    )
    ap.add_argument(
        "--no-host-bench",
        action="store_true",
        help="skip the bench before and after the sweep (host_bench_rtf: null)",
    )
    args = ap.parse_args(argv)
    if args.smoke:
        args.speeds, args.masses, args.settle, args.measure = "160", "0.3,1", "1", "0.5"
    out = Path(args.out) if args.out else Path(tempfile.mkdtemp(prefix="fig3_sweep_"))

    from conveyor_twin.cli.main import main as cli

    cmd = [
        "sweep",
        "--excitation",
        "40",
        "--feed-mass",
        args.masses,
        "--omega-ss",
        args.speeds,
        "--mode",
        args.mode,
        "--settle",
        args.settle,
        "--measure",
        args.measure,
        "--out",
        str(out),
    ]
    if args.jobs:
        cmd += ["-j", str(args.jobs)]
    bench_before = None if args.no_host_bench else host_bench_rtf()
    load0 = os.getloadavg()
    t0 = time.perf_counter()
    rc = cli(cmd)
    wall = time.perf_counter() - t0
    if rc != 0:
        return rc
    bench_after = None if args.no_host_bench else host_bench_rtf()
    # imported only now: importing it (and numba with it) before the sweep would take that import
    # out of the timed wall time, which a user's `conveyor-twin sweep` pays
    from conveyor_twin.physics.kernel import compile_target

    summary = json.loads((out / "summary.json").read_text())
    records = [
        json.loads(line)
        for line in (out / "points.jsonl").read_text().splitlines()
        if line.strip()
    ]
    simulated = sum(r.get("simulated_s") or 0.0 for r in records)
    # what no settling rule can go below at this run's throughput: every point settled as fast as
    # the fastest one did (the criterion's fewest blocks), then measured
    fastest = min(r.get("simulated_s") or 0.0 for r in records)
    floor_s = wall * len(records) * fastest / simulated if simulated > 0 else None
    run = summary["run"]
    why_no_verdict = _why_no_verdict(ap, args, run["reused"])
    result = {
        "wall_time_s": wall,
        "sweep_wall_time_s": run["wall_time_s"],
        "points": summary["points"],
        "computed": run["computed"],
        "reused": run["reused"],
        "settled": sum(bool(r.get("settled")) for r in records),
        "simulated_s": simulated,
        "simulated_s_per_point": simulated / max(1, len(records)),
        "simulated_s_per_wall_s": simulated / wall if run["reused"] == 0 else None,
        "floor_wall_time_s": floor_s if run["reused"] == 0 else None,
        "workers": run["workers"],
        "cpu_count": os.cpu_count(),
        "cpu": compile_target()[1],
        "load_average_before": load0[0],
        "load_average_after": os.getloadavg()[0],
        "host_bench_rtf": None if args.no_host_bench else [bench_before, bench_after],
        "target_s": TARGET_S,
        "target_met": None if why_no_verdict else wall < TARGET_S,
        "no_verdict_because": why_no_verdict,
        "out": str(out),
    }
    verdict = why_no_verdict or (
        ("meets" if result["target_met"] else "misses") + f" the {TARGET_S:.0f} s target"
    )
    print(
        f"fig3 sweep: {result['points']} points in {wall:.1f} s wall ({verdict}), "
        f"{simulated:.0f} simulated s, load {load0[0]:.1f} -> {result['load_average_after']:.1f}",
        file=sys.stderr,
    )
    json.dump(result, sys.stdout)
    sys.stdout.write("\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
