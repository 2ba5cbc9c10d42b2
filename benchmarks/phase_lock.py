"""Where is the vibrators' phase lock along beta stable? Pull-in rate of a 0.3 rad offset vs speed.

.venv/bin/python benchmarks/phase_lock.py [--feed-mass 1.0] [--speeds 100,120,150:165:5,...]
"""

import argparse
import json
import sys

from conveyor_twin.cli.common import finite_float, positive_float
from conveyor_twin.errors import ConfigError
from conveyor_twin.params.sim import SIM_PARAMS
from conveyor_twin.params.spec import load_node_params
from conveyor_twin.physics.synchronisation import phase_drift
from conveyor_twin.sweep.grid import parse_speeds


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--feed-mass", type=finite_float, default=1.0, help="feed mass, kg")
    ap.add_argument("--excitation", type=int, choices=(40, 80), default=40, help="N")
    ap.add_argument(
        "--speeds",
        default="60,90,105,115,130,145,155,158,160:163:1,165,170,180",
        help="synchronous speeds, rad/s, as the sweep takes them: numbers and START:STOP:STEP, "
        "comma-separated (run in ascending order)",
    )
    ap.add_argument("--duration", type=positive_float, default=5.0, help="simulated s per speed")
    args = ap.parse_args(argv)
    try:
        speeds = parse_speeds(args.speeds)
    except ConfigError as e:
        ap.error(f"argument --speeds: {e}")
    try:  # the model's own checks of the feed mass
        values = load_node_params(
            SIM_PARAMS,
            "sim_node",
            None,
            {"feed_mass_kg": args.feed_mass, "excitation_n": args.excitation},
        )
    except ConfigError as e:
        ap.error(str(e))
    rows = []
    print(f"{'omega_ss':>9} {'speed':>9} {'rate 1/s':>10} {'time const s':>13} stable")
    for w in speeds:
        d = phase_drift(values, w, duration_s=args.duration)
        rows.append(
            {
                "omega_ss_rad_s": w,
                "speed_rad_s": d.speed_rad_s,
                "rate_per_s": d.rate_per_s,
                "stable": d.stable,
            }
        )
        print(
            f"{w:9.2f} {d.speed_rad_s:9.3f} {d.rate_per_s:10.5f} {d.time_constant_s:13.1f} "
            f"{d.stable}",
            flush=True,
        )
    print(json.dumps(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
