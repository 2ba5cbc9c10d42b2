"""How far the feed's contacts stay from their static load: the figures behind the resting limits
of ``physics/contact_resolution.py`` (REST_FACTOR), and the share of steps that count as resting.

From a pre-synchronised start, settled for --settle simulated s, the model is advanced step by step
over --steps machine steps. At the start of each step every contact's compression and the rate of
it are divided by its static compression and by that times its angular frequency (the units the
limits are in), and the step is judged as ``run_multirate`` judges it (``feed_rests``). Prints one
JSON object: the share of resting steps and the median, 99th percentile and largest ratio over
all contacts and steps.

    .venv/bin/python benchmarks/resting_contacts.py --feed-mass 4 --omega-ss 150   # feed resting
    .venv/bin/python benchmarks/resting_contacts.py --feed-mass 1 --omega-ss 160   # working point
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from conveyor_twin.cli.common import positive_int
from conveyor_twin.physics import contact_resolution as cr
from conveyor_twin.physics import layout as L
from conveyor_twin.physics.feed import surface_kinematics
from conveyor_twin.physics.feed_step import feed_rests
from conveyor_twin.physics.surface import bodies_below
from conveyor_twin.physics.workspace import (
    FEED_ETA,
    FEED_ETA_D,
    N_SURF,
    REST_DELTA,
    REST_RATE,
    SURF_ETA,
    SURF_ETA_D,
)

sys.path.insert(0, str(Path(__file__).resolve().parent))
import operating_point  # noqa: E402  (the settled point, shared with the other benchmarks)


def _ratios(f, surf, unit_delta, unit_rate):
    """Every contact's compression and its rate, in units of its static compression and rate."""
    eta = f[FEED_ETA : FEED_ETA + L.N_PARTICLES]
    eta_d = f[FEED_ETA_D : FEED_ETA_D + L.N_PARTICLES]
    delta = bodies_below(surf[SURF_ETA], eta) - eta
    rate = bodies_below(surf[SURF_ETA_D], eta_d) - eta_d
    return delta / unit_delta, np.abs(rate) / unit_rate


def _summary(values: np.ndarray) -> dict:
    return {
        "median": round(float(np.median(values)), 3),
        "p99": round(float(np.percentile(values, 99)), 3),
        "max": round(float(values.max()), 3),
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    operating_point.add_arguments(ap, 4.0, 150.0)
    ap.add_argument("--steps", type=positive_int, default=4000, help="machine steps judged")
    args = ap.parse_args(argv)
    sim = operating_point.settled(args, ap)
    limits = cr.rest_limits(sim.p)
    layer = np.arange(L.N_PARTICLES) // L.N_COLUMNS
    unit_delta = limits[REST_DELTA, layer] / cr.REST_FACTOR
    unit_rate = limits[REST_RATE, layer] / cr.REST_FACTOR
    surf = np.zeros((N_SURF, L.N_COLUMNS))
    resting = 0
    deltas, rates = [], []
    for _ in range(args.steps):
        s, p = sim.state, sim.p
        surface_kinematics(s[L.X], s[L.Y], s[L.ALPHA], s[L.V_X], s[L.V_Y], s[L.V_ALPHA], p, surf)
        f = s[L.XI :]
        resting += bool(feed_rests(f, surf, limits))
        d, r = _ratios(f, surf, unit_delta, unit_rate)
        deltas.append(d)
        rates.append(r)
        sim.advance(sim.dt)
    print(
        json.dumps(
            {
                "feed_mass_kg": args.feed_mass,
                "omega_ss_rad_s": args.omega_ss,
                "steps": args.steps,
                "resting_share": round(resting / args.steps, 3),
                "resting_substeps": sim.n_rest,
                "rest_factor": cr.REST_FACTOR,
                "compression_over_static": _summary(np.array(deltas)),
                "rate_over_static_rate": _summary(np.array(rates)),
            }
        )
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
