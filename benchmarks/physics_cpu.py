"""CPU seconds the physics takes per simulated second: `conveyor-twin bench` in process CPU time.

`conveyor-twin bench` divides by wall time; on a machine shared with other work a process waits
for a core, and the wall time measures the load. The process's own CPU time does not count those
waits, so two versions run in turn compare better. Pre-synchronised start at the supply given,
--settle simulated s (default none), JIT warm-up, then one run of --duration simulated seconds
with the default numerics.

``--paced`` integrates as sim_node does at real time instead: chunks of --chunk simulated s, each
started on a wall-clock schedule (real-time factor 1) with the process asleep in between. The CPU
time per simulated second then includes what the host charges for work that comes in short bursts
(on this project's 2-core machine about twice the continuous figure: the core runs slower after
sleeping), which is what the live twin pays.

    .venv/bin/python benchmarks/physics_cpu.py --feed-mass 1 --omega-ss 160 --duration 30
    .venv/bin/python benchmarks/physics_cpu.py --duration 10 --paced
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import operating_point  # noqa: E402  (the benchmarks' start of the point)

from conveyor_twin.cli.common import positive_float  # noqa: E402
from conveyor_twin.params.sim import SIM_PARAMS  # noqa: E402
from conveyor_twin.params.spec import load_node_params  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    operating_point.add_arguments(ap, 1.0, 160.0, settle_s=0.0)
    ap.add_argument(
        "--duration", type=positive_float, default=30.0, help="simulated s (default 30)"
    )
    ap.add_argument(
        "--paced", action="store_true", help="in chunks on a real-time schedule, as sim_node"
    )
    shipped_chunk_s = load_node_params(SIM_PARAMS, "sim_node")["chunk_duration_s"]
    ap.add_argument(
        "--chunk",
        type=positive_float,
        default=shipped_chunk_s,
        help=f"simulated s per paced chunk (default: sim_node's {shipped_chunk_s:g})",
    )
    args = ap.parse_args(argv)
    sim = operating_point.settled(args, ap)
    sim.advance(0.01, 1e-3)  # JIT warm-up (or cache load)
    cpu0, wall0 = time.process_time(), time.perf_counter()
    if args.paced:
        for n in range(1, int(round(args.duration / args.chunk)) + 1):
            sim.advance(args.chunk, 1e-3)
            time.sleep(max(0.0, wall0 + n * args.chunk - time.perf_counter()))
    else:
        sim.advance(args.duration, 1e-3)
    cpu, wall = time.process_time() - cpu0, time.perf_counter() - wall0
    print(
        json.dumps(
            {
                "feed_mass_kg": args.feed_mass,
                "omega_ss_rad_s": args.omega_ss,
                "settle_s": args.settle,
                "duration_s": args.duration,
                "paced_chunk_s": args.chunk if args.paced else None,
                "cpu_s": cpu,
                "wall_s": wall,
                "cpu_real_time_factor": args.duration / cpu,
                "real_time_factor": args.duration / wall,
                "end_time_s": sim.time_s,  # settle + 0.01 s of warm-up + duration
                "load_average_1min": os.getloadavg()[0],
            }
        )
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
