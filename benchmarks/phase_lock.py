"""Where is the vibrators' phase lock along beta stable? Pull-in rate of a 0.3 rad offset vs speed.

.venv/bin/python benchmarks/phase_lock.py [--feed-mass 1.0] [--speeds 100,120,...]
"""

import argparse
import json

from conveyor_twin.params.sim import SIM_PARAMS
from conveyor_twin.params.spec import load_node_params
from conveyor_twin.physics.synchronisation import phase_drift


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--feed-mass", type=float, default=1.0)
    ap.add_argument("--excitation", type=int, default=40)
    ap.add_argument(
        "--speeds", default="60,90,105,115,130,145,155,158,160,161,162,163,165,170,180"
    )
    ap.add_argument("--duration", type=float, default=5.0)
    args = ap.parse_args()
    values = load_node_params(
        SIM_PARAMS,
        "sim_node",
        None,
        {"feed_mass_kg": args.feed_mass, "excitation_n": args.excitation},
    )
    rows = []
    print(f"{'omega_ss':>9} {'speed':>9} {'rate 1/s':>10} {'time const s':>13} stable")
    for w in (float(s) for s in args.speeds.split(",")):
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


if __name__ == "__main__":
    main()
