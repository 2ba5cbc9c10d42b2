"""Where a machine step of the default (multirate) physics spends its time, and how often the feed
flies: the figures that decide which speed-up can pay.

From a pre-synchronised start at the supply given, settled for --settle simulated s:

* **parts**: each piece of one machine step of ``integrator.run_multirate``, timed alone in a
  compiled loop on the settled state (ns per machine step, the best of --repeats): the machine's
  RK4 step, cos/sin of its angles (carried as the integrator carries them) and the surface under
  the columns, the surface heights across the step, their rates (contact steps only), the
  feed's ``contact_substeps`` RK4 sub-steps (contact steps only) and the test whether every
  contact rests (``feed_rests``); and the three parts that depend on the sub-steps again with the
  resting feed's fewer (``Simulation.n_rest``, contact_resolution.py), as ``resting_part``.
* **resting**: over the machine steps of the flight share's --window (the same steps, run one at
  a time from the same state), the share that start with every contact resting (0 where the
  resting feed takes as many sub-steps as any other). A flying step does not rest, so flight and
  resting shares add up to at most one.
* **whole**: the integrator itself (``Simulation.advance``) over --window simulated s, ns per
  machine step (the best of --repeats); ``parts_share_of_whole`` is the estimate below over it:
  what the parts timed alone leave out (their code and data together, the evolving state, the
  integrator's bookkeeping).
* **flight**: over --window simulated s recorded at every step, the share of steps in which the
  whole feed is apart from the trough and from itself at both ends of the step (then the step can
  be exact free flight), and the same share per column. Judged from positions only, without the
  margin ``feed_step.clear_of_trough_at_samples`` adds, so it is an upper bound of the
  exact-flight steps.

A step then costs about machine + trig_surface + (1 - flight) rest_check + contact (heights +
rates + feed_substeps) + resting (the resting parts), contact = 1 - flight - resting: the rest
test is skipped after a flying step. A flying step takes the free-flight tests and the flight
itself, which are not timed (a few ns); its surface heights are formed only where its feed is near
the trough (``feed_step.clear_of_trough_throughout``), and not counted either.
``substep_budget`` says what a real-time factor of --target-rtf leaves of that for the feed's
sub-steps, with every other part as timed, and how much faster they would then have to be
(null: the other parts alone exceed it).

    .venv/bin/python benchmarks/physics_breakdown.py --feed-mass 1 --omega-ss 160
    .venv/bin/python benchmarks/physics_breakdown.py --feed-mass 4 --omega-ss 150   # resting feed
"""

from __future__ import annotations

import argparse
import copy
import json
import os
import sys
import time
from pathlib import Path

import numpy as np
from numba import njit

from conveyor_twin.cli.common import positive_float, positive_int
from conveyor_twin.physics import layout as L
from conveyor_twin.physics import contact_resolution
from conveyor_twin.physics.feed import (
    feed_constants,
    feed_workspace,
    surface_from_trig,
)
from conveyor_twin.physics.feed_step import feed_rests, feed_rk4
from conveyor_twin.physics.machine_step import machine_rk4
from conveyor_twin.physics.kernel import KERNEL_OPTIONS
from conveyor_twin.physics.machine import machine_constants, machine_parameters
from conveyor_twin.physics.surface import bodies_below, surface_under_columns
from conveyor_twin.physics.surface_interpolation import (
    hermite_table,
    interpolate_heights,
    interpolate_rates,
)
from conveyor_twin.physics.trig import exact_trig, next_trig
from conveyor_twin.physics.workspace import (
    N_FEED,
    N_SURF,
    N_TRIG,
    TRIG_C_ALPHA,
    TRIG_S_ALPHA,
    W_Y,
)

sys.path.insert(0, str(Path(__file__).resolve().parent))
import operating_point  # noqa: E402  (the settled point, shared with the other benchmarks)

PARTS = ("machine", "trig_surface", "heights", "rates", "feed_substeps", "rest_check")
#: the parts that depend on the number of sub-steps, timed again with the resting feed's
RESTING_PARTS = ("heights", "rates", "feed_substeps")
_OPTIONS = {k: v for k, v in KERNEL_OPTIONS.items() if k != "inline"}


@njit(**_OPTIONS)
def _time_part(part, s, p, rest, dt, n_sub, n):
    """``n`` repetitions of one part of a machine step on the state ``s`` (its machine states
    restored before each machine step); a checksum, so that nothing is optimised away."""
    trig0 = np.empty(N_TRIG)
    surf0 = np.empty((N_SURF, L.N_COLUMNS))
    surf1 = np.empty((N_SURF, L.N_COLUMNS))
    samples = np.empty((2 * n_sub + 1, N_SURF, L.N_COLUMNS))
    table = hermite_table(dt, n_sub)
    W = feed_workspace()
    mp = machine_parameters(p)
    mc = machine_constants(p)
    fc = feed_constants(p)
    q_feed = np.zeros(3)
    exact_trig(s, trig0)
    age = 0
    ca, sa = trig0[TRIG_C_ALPHA], trig0[TRIG_S_ALPHA]
    surface_from_trig(s[L.X], s[L.Y], ca, sa, s[L.V_X], s[L.V_Y], s[L.V_ALPHA], p, surf0)
    surf1[:] = surf0
    interpolate_heights(surf0, surf1, table, n_sub, samples)
    interpolate_rates(surf0, surf1, table, n_sub, samples)
    start = s.copy()
    f = s[L.XI :]
    total = 0.0
    for _ in range(n):
        if part == 0:
            s[: L.N_MACHINE] = start[: L.N_MACHINE]
            machine_rk4(s, mp, mc, q_feed, dt, trig0)
        elif part == 1:
            # as the integrator carries them: angle addition, exact every RESYNC_STEPS steps
            age = next_trig(s, s[L.ALPHA], s[L.PHI1], s[L.PHI2], age, trig0)
            ca, sa = trig0[TRIG_C_ALPHA], trig0[TRIG_S_ALPHA]
            surface_from_trig(s[L.X], s[L.Y], ca, sa, s[L.V_X], s[L.V_Y], s[L.V_ALPHA], p, surf1)
        elif part == 2:
            interpolate_heights(surf0, surf1, table, n_sub, samples)
        elif part == 3:
            interpolate_rates(surf0, surf1, table, n_sub, samples)
        elif part == 4:
            for i in range(N_FEED):
                W[W_Y + i] = f[i]
            for sub in range(n_sub):
                feed_rk4(W, samples, 2 * sub, fc, dt / n_sub)
        else:
            total += feed_rests(f, surf0, rest)
        total += s[0] + surf1[1, 1] + samples[1, 1, 1] + W[W_Y]
    return total


def part_times_ns(sim, n_sub: int, parts, n: int, repeats: int) -> dict:
    """ns per machine step of each of ``parts`` (of :data:`PARTS`) with ``n_sub`` sub-steps (the
    best of ``repeats`` runs of ``n``)."""
    out = {}
    rest = contact_resolution.rest_limits(sim.p)
    for name in parts:
        part = PARTS.index(name)
        _time_part(part, sim.state.copy(), sim.p, rest, sim.dt, n_sub, 10)  # compile, warm up
        best = float("inf")
        for _ in range(repeats):
            t0 = time.perf_counter()
            _time_part(part, sim.state.copy(), sim.p, rest, sim.dt, n_sub, n)
            best = min(best, time.perf_counter() - t0)
        out[name] = best / n * 1e9
    return out


def whole_step_ns(sim, window_s: float, repeats: int) -> float:
    """ns per machine step of ``Simulation.advance`` itself over ``window_s`` (recorded every
    1e-3 s, as the bench records), the best of ``repeats`` runs; ``sim`` moves on by them."""
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        sim.advance(window_s, 1e-3)
        best = min(best, time.perf_counter() - t0)
    return best / window_s * sim.dt * 1e9


def flight_shares(sim, window_s: float) -> dict:
    """Share of the steps of ``window_s`` in which the whole feed, and each column, is apart at
    both ends of the step (positions only)."""
    record = sim.advance(window_s, sim.dt)
    surface, _ = surface_under_columns(record, sim.p)
    apart = record.eta - bodies_below(surface, record.eta) > 0.0
    column = np.stack([apart[:, k :: L.N_COLUMNS].all(axis=1) for k in range(L.N_COLUMNS)], axis=1)
    step = column[1:] & column[:-1]
    return {
        "whole_feed": float(step.all(axis=1).mean()),
        "per_column": [float(v) for v in step.mean(axis=0)],
    }


def resting_share(sim, steps: int) -> float:
    """Share of ``steps`` machine steps that start with every contact resting
    (``Simulation.feed_rests``, as the integrator judges it; 0 where the resting feed takes as
    many sub-steps as any other)."""
    if sim.n_rest == sim.n_impact:
        return 0.0
    resting = 0
    for _ in range(steps):
        resting += sim.feed_rests()
        sim.advance(sim.dt)
    return resting / steps


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    operating_point.add_arguments(ap, 1.0, 160.0)
    ap.add_argument(
        "--window",
        type=positive_float,
        default=0.3,
        help="simulated s for the whole step and the flight and resting shares",
    )
    ap.add_argument(
        "--steps", type=positive_int, default=200_000, help="repetitions per timed part"
    )
    ap.add_argument(
        "--repeats", type=positive_int, default=3, help="timed runs per part (best taken)"
    )
    ap.add_argument(
        "--target-rtf",
        type=positive_float,
        default=20.0,
        help="real-time factor whose budget for the feed's sub-steps is reported (default 20)",
    )
    args = ap.parse_args(argv)
    sim = operating_point.settled(args, ap)
    parts = part_times_ns(sim, sim.n_impact, PARTS, args.steps, args.repeats)
    resting_parts = part_times_ns(sim, sim.n_rest, RESTING_PARTS, args.steps, args.repeats)
    whole_ns = whole_step_ns(sim, args.window, args.repeats)
    # both shares over the same steps: judged over different ones, the estimate below mixed
    # phases of the hopping (at 1 kg/160 rad/s: 0.42 flying and 1.0 resting)
    same_start = copy.deepcopy(sim)
    resting = resting_share(sim, round(args.window / sim.dt))
    flight = flight_shares(same_start, args.window)
    # a resting feed does not fly, so the three shares add up to one
    contact = max(0.0, 1.0 - flight["whole_feed"] - resting)
    rest_check = parts["rest_check"] if sim.n_rest < sim.n_impact else 0.0
    step_ns = (
        parts["machine"]
        + parts["trig_surface"]
        + (1.0 - flight["whole_feed"]) * rest_check
        + contact * (parts["heights"] + parts["rates"] + parts["feed_substeps"])
        + resting * sum(resting_parts.values())
    )
    substeps_ns = contact * parts["feed_substeps"] + resting * resting_parts["feed_substeps"]
    allowed_ns = sim.dt / args.target_rtf * 1e9 - (step_ns - substeps_ns)
    print(
        json.dumps(
            {
                "feed_mass_kg": args.feed_mass,
                "omega_ss_rad_s": args.omega_ss,
                "contact_substeps": sim.n_impact,
                "resting_substeps": sim.n_rest,
                "part_ns_per_step": {k: round(v, 1) for k, v in parts.items()},
                "resting_part_ns_per_step": {k: round(v, 1) for k, v in resting_parts.items()},
                "flight_share": flight,
                "resting_share": resting,
                "step_ns_estimate": round(step_ns, 1),
                "real_time_factor_estimate": round(1e9 / step_ns * sim.dt, 2),
                "whole_step_ns": round(whole_ns, 1),
                "parts_share_of_whole": round(step_ns / whole_ns, 3),
                "substeps_per_step": round(contact * sim.n_impact + resting * sim.n_rest, 3),
                # what the target leaves for the feed's sub-steps with every other part as timed
                "substep_budget": {
                    "target_rtf": args.target_rtf,
                    "substeps_ns_per_step": round(substeps_ns, 1),
                    "allowed_ns_per_step": round(allowed_ns, 1),
                    "speed_up_needed": round(substeps_ns / allowed_ns, 2)
                    if allowed_ns > 0.0
                    else None,
                },
                "load_average_1min": os.getloadavg()[0],
            }
        )
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
