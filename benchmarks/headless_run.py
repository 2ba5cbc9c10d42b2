"""How much faster than real time does `conveyor-twin run` play a scenario, camera included?

    .venv/bin/python benchmarks/headless_run.py [--duration 30] [--feed-mass 1.0] [--json]

Plays a scenario pre-synchronised at the plateau (162.1 rad/s synchronous, 40 N) for
``--duration`` simulated seconds with one phase over its second half, exactly as `run` does
(TwinRunner + VFD core + camera pipeline + time series + phase measurement), after a short
warm-up run that loads the JIT cache. Then the same stretch with the runner alone (physics and
drive, no camera, no series) to show what the measurement costs. Prints the real-time factors
and the load average: on a shared machine the figures are preliminary.
"""

from __future__ import annotations

import argparse
import json
import os
import time

from conveyor_twin.cli.common import positive_float
from conveyor_twin.errors import ConfigError
from conveyor_twin.runner.playback import Playback
from conveyor_twin.runner.start import build_runner
from conveyor_twin.runner.scenario import parse_scenario


def scenario(duration_s: float, feed_mass_kg: float):
    return parse_scenario(
        {
            "name": "benchmark",
            "duration_s": duration_s,
            "start": {
                "synchronous_speed_rad_s": 162.1,
                "feed_mass_kg": feed_mass_kg,
                "excitation_n": 40,
            },
            "phases": [{"name": "second half", "from_s": duration_s / 2, "to_s": duration_s}],
        },
        "benchmark",
    )


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--duration", type=positive_float, default=30.0, help="simulated seconds (default 30)"
    )
    ap.add_argument(
        "--feed-mass", type=positive_float, default=1.0, help="feed mass, kg (default 1)"
    )
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    try:  # the scenario's and the model's own checks
        scenario(args.duration, args.feed_mass)
        Playback(scenario(1.0, args.feed_mass)).run()  # warm-up: JIT cache, imports
    except ConfigError as exc:
        ap.error(str(exc))
    load_before = os.getloadavg()
    result = Playback(scenario(args.duration, args.feed_mass)).run()
    if not result.phases:
        ap.error(f"--duration {args.duration:g} s is too short for its second half to be measured")
    full = result.simulated_s / result.wall_s
    runner = build_runner(scenario(args.duration, args.feed_mass))
    runner.analysis = None
    wall0 = time.perf_counter()
    while runner.time_s < args.duration - 1e-9:
        runner.chunk()
    bare = runner.time_s / (time.perf_counter() - wall0)
    out = {
        "simulated_s": result.simulated_s,
        "wall_s": result.wall_s,
        "real_time_factor_run": full,
        "real_time_factor_runner_only": bare,
        "load_average_before": load_before,
        "load_average_after": os.getloadavg(),
        "phase_transport_velocity_m_s": result.phases[0]["transport_velocity_m_s"],
    }
    if args.json:
        print(json.dumps(out))
        return
    print(
        f"conveyor-twin run (camera, series, phases): real-time factor {full:.2f} "
        f"({result.simulated_s:.1f} simulated s in {result.wall_s:.1f} s)"
    )
    print(f"runner alone (physics + drive):            real-time factor {bare:.2f}")
    print(
        f"load average before {load_before[0]:.2f}, after {os.getloadavg()[0]:.2f} "
        "(shared machine: preliminary)"
    )


if __name__ == "__main__":
    main()
