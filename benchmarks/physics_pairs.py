"""Physics speed of this checkout against another, chunk by chunk on the same workload.

On this project's shared 2-core VMs the same code's `conveyor-twin bench` moves by 30 % within
minutes (the host switches between a fast and a slow mode), so two versions benched in turn, or
even alternated whole run by whole run, compare their hours more than their code. Here two worker
processes, one per checkout, run alternately, never at once: for each of --chunks snapshots of
one trajectory (state, feed reaction and trig carry after a settled start, taken by the first
worker) each worker starts from that snapshot and advances --chunk simulated s, timed inside
the worker. A pair of chunks is thus the same work milliseconds apart, and at a hopping point,
whose trajectories part after a fraction of a second, both versions still integrate the same
motion. The ratio quoted is the other checkout's total time over this one's (> 1: this checkout
is faster), with the median of the chunk-pair ratios beside it.

    .venv/bin/python benchmarks/physics_pairs.py --against /path/to/other/checkout \
        [--feed-mass 1 --omega-ss 160] [--json]

The other checkout must have the same state layout (the snapshots are exchanged as arrays). Each
worker imports its own checkout: it runs with PYTHONPATH set to it, from a directory outside both.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import operating_point  # noqa: E402  (the settled point, shared with the other benchmarks)


BENCHMARKS = Path(__file__).resolve().parent
REPO = BENCHMARKS.parent

#: a worker: reads commands on stdin, one per line, answers one line each on stdout
_WORKER = r"""
import argparse, sys, time
import numpy as np
import conveyor_twin

sys.path.insert(0, sys.argv[6])
import operating_point  # this checkout's settled start, run on the worker's own conveyor_twin

feed_mass, omega_ss, settle, chunk = (float(a) for a in sys.argv[1:5])
sim = operating_point.settled(
    argparse.Namespace(feed_mass=feed_mass, omega_ss=omega_ss, settle=settle)
)
print(conveyor_twin.__file__, flush=True)
snapshots = None
for line in sys.stdin:
    command, arg = line.split()
    if command == "snapshots":  # take them along one trajectory, write them to file arg
        taken = []
        for _ in range(int(sys.argv[5])):
            sim.advance(chunk, 1e-3)
            taken.append(np.concatenate([sim.state, sim.q_feed, sim.trig_carry]))
        np.save(arg, np.array(taken))
        print("ok", flush=True)
    elif command == "load":
        snapshots = np.load(arg)
        print("ok", flush=True)
    else:  # "chunk K": advance from snapshot K, answer the seconds it took and where it ended
        snap = snapshots[int(arg)]
        n, q = len(sim.state), len(sim.q_feed)
        sim.state[:] = snap[:n]
        sim.q_feed[:] = snap[n : n + q]
        sim.trig_carry[:] = snap[n + q :]
        t0 = time.perf_counter()
        sim.advance(chunk, 1e-3)
        print(time.perf_counter() - t0, " ".join(map(repr, sim.state.tolist())), flush=True)
"""


class Worker:
    """One checkout's worker process, spoken to line by line."""

    def __init__(self, checkout: Path, args, cwd: str):
        env = dict(os.environ, PYTHONPATH=str(checkout))
        argv = [args.feed_mass, args.omega_ss, args.settle, args.chunk, args.chunks, BENCHMARKS]
        self.proc = subprocess.Popen(
            [sys.executable, "-c", _WORKER, *map(str, argv)],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
            env=env,
            cwd=cwd,
        )
        self.package = self._reply()

    def _reply(self) -> str:
        line = self.proc.stdout.readline()
        if not line:
            raise SystemExit(f"physics_pairs: error: a worker exited (status {self.proc.wait()})")
        return line.strip()

    def ask(self, command: str, arg) -> str:
        self.proc.stdin.write(f"{command} {arg}\n")
        self.proc.stdin.flush()
        return self._reply()

    def close(self) -> None:
        self.proc.stdin.close()
        self.proc.wait()


def compare(args) -> dict:
    with tempfile.TemporaryDirectory(prefix="physics_pairs_") as tmp:
        this = Worker(REPO, args, tmp)
        other = Worker(Path(args.against).resolve(), args, tmp)
        try:
            snapshots = str(Path(tmp) / "snapshots.npy")
            this.ask("snapshots", snapshots)
            other.ask("load", snapshots)
            this.ask("load", snapshots)
            times = {"this": [], "other": []}
            difference = 0.0
            first_end = {}  # (worker, snapshot): the state its first chunk from there ended in
            repeatable = True
            for _ in range(args.rounds):
                for k in range(args.chunks):
                    ends = []
                    for name, worker in (("this", this), ("other", other)):
                        seconds, *state = worker.ask("chunk", k).split()
                        times[name].append(float(seconds))
                        end = np.array(state, dtype=float)
                        ends.append(end)
                        repeatable &= np.array_equal(first_end.setdefault((name, k), end), end)
                    difference = max(difference, float(np.max(np.abs(ends[0] - ends[1]))))
        finally:
            this.close()
            other.close()
    simulated = args.chunk * len(times["this"])
    pair_ratios = [o / t for t, o in zip(times["this"], times["other"])]
    return {
        "feed_mass_kg": args.feed_mass,
        "omega_ss_rad_s": args.omega_ss,
        "this": this.package,
        "other": other.package,
        "chunks": len(pair_ratios),
        "chunk_s": args.chunk,
        "real_time_factor_this": simulated / sum(times["this"]),
        "real_time_factor_other": simulated / sum(times["other"]),
        "speed_up": sum(times["other"]) / sum(times["this"]),
        "median_pair_speed_up": statistics.median(pair_ratios),
        # 0.0 for code that computes the same bits; at a hopping point a rounding-level change
        # already shows as a difference of microns or more after one chunk
        "largest_state_difference": difference,
        # every chunk from a snapshot ended in the same bits in every round: the snapshot restores
        # all the integrator's state, so each round times the same work
        "repeatable": bool(repeatable),
        "load_average_1min": os.getloadavg()[0],
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--against", required=True, help="the other checkout (its repository root)")
    operating_point.add_arguments(ap, 1.0, 160.0)
    ap.add_argument("--chunk", type=float, default=0.05, help="simulated s per chunk")
    ap.add_argument("--chunks", type=int, default=40, help="snapshots, 1 chunk apart")
    ap.add_argument("--rounds", type=int, default=2, help="times every snapshot is run")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    args = ap.parse_args(argv)
    if not (Path(args.against) / "conveyor_twin").is_dir():
        ap.error(f"--against {args.against}: no conveyor_twin package there")
    for name, value, ok, allowed in (
        ("--chunk", args.chunk, args.chunk > 0.0, "> 0 simulated s"),
        ("--chunks", args.chunks, args.chunks >= 1, "a whole number >= 1"),
        ("--rounds", args.rounds, args.rounds >= 1, "a whole number >= 1"),
    ):
        if not (ok and math.isfinite(value)):
            ap.error(f"{name} {value!r} is not allowed; allowed: {allowed}")
    operating_point.started(args, ap)  # the point checked before any worker starts
    r = compare(args)
    if args.json:
        print(json.dumps(r))
    else:
        print(
            f"{r['feed_mass_kg']:g} kg, {r['omega_ss_rad_s']:g} rad/s, {r['chunks']} chunk pairs "
            f"of {r['chunk_s']:g} s: this checkout RTF {r['real_time_factor_this']:.2f}, the "
            f"other {r['real_time_factor_other']:.2f}; speed-up {r['speed_up']:.3f} "
            f"(median pair {r['median_pair_speed_up']:.3f}); largest state difference after a "
            f"chunk {r['largest_state_difference']:.3g}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
