"""Convergence study of the integration settings (issue: numerical honesty).

At several working points (light and heavy feed, low and high throw) every setting starts from the
same pre-synchronised state, settles until detectably steady, and is measured over ``--measure``
seconds; its mean transport velocity and amplitudes are compared with the reference (particle step
h = 1.25e-6 s; the multirate scheme at a given h matches monolithic RK4 at dt = h, see the table).
Where the hopping feed is chaotic a trajectory cannot converge, only its statistics: the reference
is therefore repeated from starts perturbed by 1 nm, and the spread of those runs is the yardstick
("chaotic spread") that discretisation errors are to be read against. The friction regularisation
is checked by halving it twice at the default, and the exact free-flight step by switching it off.

    .venv/bin/python benchmarks/convergence.py [--settle 6 --measure 3]
        [--out docs/convergence.json --overwrite]
"""

import argparse
import json
import os
import time
from concurrent.futures import ProcessPoolExecutor

from conveyor_twin.cli.common import non_negative_float, positive_float, positive_int
from conveyor_twin.errors import ConfigError
from conveyor_twin.output_files import check_replaceable
from conveyor_twin.params.sim import SIM_PARAMS
from conveyor_twin.params.spec import load_node_params
from conveyor_twin.physics.simulation import Simulation
from conveyor_twin.physics.layout import ETA, XI
from conveyor_twin.physics.steady import measurement, settle
from conveyor_twin.physics.window import Window

POINTS = [  # (label, feed kg, excitation N, omega_ss rad/s)
    ("light, moderate throw", 0.3, 40, 159.0),
    ("light, high throw", 0.3, 40, 161.0),
    ("mid, working point", 1.0, 40, 160.0),
    ("heavy, near resonance", 4.0, 40, 161.0),
    ("heavy, high throw", 4.0, 80, 161.0),
    ("heavy, resting feed", 4.0, 40, 150.0),
]
REFERENCE = "multirate dt=1e-5 x8 (reference, h=1.25e-6)"
DEFAULT = "default: x4, fewer where the feed rests"
#: the same sub-steps in every step, resting feed or not
EVERYWHERE = dict(contact_steps_per_period=0.0)
SETTINGS = [  # (label, overrides, perturbation of the start in m)
    (
        "monolithic dt=1e-5 (paper's plain setting)",
        dict(integrator="monolithic", time_step_s=1e-5, contact_substeps=1),
        0.0,
    ),
    (
        "multirate dt=1e-5 x2 (h=5e-6)",
        dict(integrator="multirate", time_step_s=1e-5, contact_substeps=2, **EVERYWHERE),
        0.0,
    ),
    (
        "multirate dt=1e-5 x4 everywhere (h=2.5e-6, the default before)",
        dict(integrator="multirate", time_step_s=1e-5, contact_substeps=4, **EVERYWHERE),
        0.0,
    ),
    (DEFAULT, dict(), 0.0),
    ("default without the exact free-flight step", dict(exact_free_flight=False), 0.0),
    (
        REFERENCE,
        dict(integrator="multirate", time_step_s=1e-5, contact_substeps=8, **EVERYWHERE),
        0.0,
    ),
    (
        "reference, start +1 nm",
        dict(integrator="multirate", time_step_s=1e-5, contact_substeps=8, **EVERYWHERE),
        1e-9,
    ),
    (
        "reference, start -1 nm",
        dict(integrator="multirate", time_step_s=1e-5, contact_substeps=8, **EVERYWHERE),
        -1e-9,
    ),
    # the resting feed's resolution one step coarser (contact_resolution.py): what it costs
    (
        "default, 20 sub-steps per contact period where the feed rests",
        dict(contact_steps_per_period=20.0),
        0.0,
    ),
    ("default, v_reg/2", dict(friction_regularisation_m_s=0.5), 0.0),
    ("default, v_reg/4", dict(friction_regularisation_m_s=0.25), 0.0),
]


#: Settling before the criterion is asked, simulated s. At 4 kg, 40 N, 161 rad/s the feed's
#: hopping pattern drifts for about 10 s after the start (transport velocity 199 -> 173 mm/s over
#: 4-10 s) while the machine's amplitudes and speed, which the criterion watches, pause; asked from
#: the start, it called two of the reference's three runs steady at 7 s, mid-drift, 7 % above the
#: others, and the table then compared every setting with an unfinished reference.
MIN_SETTLE_S = 12.0


def run(values, omega_ss, settle_min, settle_max, measure, perturbation):
    sim = Simulation(values)
    sim.presynchronise(omega_ss, 0.9 * omega_ss)
    sim.state[XI] += perturbation
    sim.state[ETA] += perturbation
    t0 = time.perf_counter()
    sim.advance(settle_min, 1e-3)
    settled = settle(sim, settle_max - settle_min)
    settle_time = sim.time_s
    w = Window.of(measurement(sim, settled, measure, 1e-4))
    return {
        "contact_substeps": sim.n_impact,
        "resting_substeps": sim.n_rest,
        "transport_velocity_m_s": w.transport_velocity_m_s,
        "trough_amplitude_m": w.trough.amplitude_m,
        "tau_amplitude_m": w.tau_amplitude_m,
        "speed_rad_s": w.speed_rad_s,
        "settled": settled.steady,
        "settle_time_s": settle_time,
        "wall_s": time.perf_counter() - t0,
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument(
        "--settle", type=positive_float, default=30.0, help="longest settling time, simulated s"
    )
    ap.add_argument(
        "--settle-min",
        type=non_negative_float,
        default=MIN_SETTLE_S,
        help=f"simulated s before the settling criterion is asked (default {MIN_SETTLE_S:g})",
    )
    ap.add_argument(
        "--measure", type=positive_float, default=5.0, help="measurement window, simulated s"
    )
    ap.add_argument("--out", default="docs/convergence.json", help="the study's JSON file")
    ap.add_argument("--overwrite", action="store_true", help="replace an existing --out file")
    ap.add_argument(
        "-j",
        "--jobs",
        type=positive_int,
        default=os.cpu_count(),
        help="runs at once (default: all cores)",
    )
    ap.add_argument(
        "--table", action="store_true", help="only print the table of an existing --out file"
    )
    args = ap.parse_args()
    if args.settle_min > args.settle:
        ap.error(f"--settle-min {args.settle_min:g} is not allowed; allowed: <= --settle")
    if not args.table:
        try:  # before the study, not after its minutes
            check_replaceable(args.out, args.overwrite, "pass --overwrite")
        except ConfigError as exc:
            ap.error(str(exc))
        study(args)
    try:
        with open(args.out) as f:
            doc = json.load(f)
    except (OSError, ValueError) as exc:
        ap.error(f"--out {args.out} cannot be read as the study's JSON: {exc}")
    print_table(doc)


def _runs(base):
    """(point, setting label, values, omega_ss, perturbation) of every run of the study."""
    for label, mass, exc, w in POINTS:
        for s_label, over, perturbation in SETTINGS:
            over = dict(over)
            if "friction_regularisation_m_s" in over:  # a fraction of the shipped regularisation
                over["friction_regularisation_m_s"] *= base["friction_regularisation_m_s"]
            values = load_node_params(
                SIM_PARAMS, "sim_node", None, {"feed_mass_kg": mass, "excitation_n": exc, **over}
            )
            yield label, s_label, values, w, perturbation


def study(args):
    base = load_node_params(SIM_PARAMS, "sim_node")
    runs = list(_runs(base))
    # independent runs, one per core: each is a separate process, so the results do not depend on
    # how many run at once
    with ProcessPoolExecutor(args.jobs) as pool:
        futures = [
            pool.submit(run, values, w, args.settle_min, args.settle, args.measure, perturbation)
            for _, _, values, w, perturbation in runs
        ]
        rows_of = {label: {} for label, *_ in POINTS}
        for (label, s_label, *_), future in zip(runs, futures):
            r = rows_of[label][s_label] = future.result()
            print(
                f"{label:22s} {s_label:48s} x{_substeps(r, s_label)} "
                f"v={r['transport_velocity_m_s']:.4f} "
                f"A={r['trough_amplitude_m'] * 1e3:.4f} mm tau={r['tau_amplitude_m'] * 1e3:.4f} "
                f"mm settled={r['settled']} at {r['settle_time_s']:.1f} s wall={r['wall_s']:.1f}s",
                flush=True,
            )
    results = []
    for label, mass, exc, w in POINTS:
        rows = rows_of[label]
        ref = rows[REFERENCE]
        for r in rows.values():
            r["velocity_error"] = r["transport_velocity_m_s"] / ref["transport_velocity_m_s"] - 1.0
            r["amplitude_error"] = r["trough_amplitude_m"] / ref["trough_amplitude_m"] - 1.0
            r["tau_error"] = r["tau_amplitude_m"] / ref["tau_amplitude_m"] - 1.0
        refs = [rows[k] for k in (REFERENCE, "reference, start +1 nm", "reference, start -1 nm")]
        spread = {q: max(abs(r[q]) for r in refs) for q in ("velocity_error", "amplitude_error")}
        results.append(
            {
                "point": label,
                "feed_mass_kg": mass,
                "excitation_n": exc,
                "omega_ss_rad_s": w,
                "chaotic_spread": spread,
                "settings": rows,
            }
        )
    with open(args.out, "w") as f:
        json.dump(
            {
                "settle_min_s": args.settle_min,
                "settle_max_s": args.settle,
                "measure_s": args.measure,
                "defaults": {
                    k: base[k]
                    for k in (
                        "integrator",
                        "time_step_s",
                        "contact_substeps",
                        "contact_steps_per_period",
                        "exact_free_flight",
                        "friction_regularisation_m_s",
                    )
                },
                "results": results,
            },
            f,
            indent=1,
        )


def _substeps(r, s_label):
    """The sub-steps a run took (and where the feed rested, if fewer); studies before the resting
    feed's sub-steps did not record them."""
    if "contact_substeps" in r:
        n, rest = r["contact_substeps"], r.get("resting_substeps", r["contact_substeps"])
        return str(n) if rest == n else f"{n}, resting {rest}"
    return "1" if s_label.startswith("monolithic") else ""


def print_table(doc):
    """The markdown table of docs/convergence.md; a run that did not become steady is marked."""
    print(
        "| working point | setting | sub-steps | v (m/s) | v error | trough A (mm) | A error | "
        "tau A error | steady |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for res in doc["results"]:
        for s_label, r in res["settings"].items():
            steady = "yes" if r["settled"] else f"**no** ({doc['settle_max_s']:g} s)"
            print(
                f"| {res['point']} ({res['feed_mass_kg']:g} kg, {res['excitation_n']} N, "
                f"{res['omega_ss_rad_s']:g} rad/s) | {s_label} | {_substeps(r, s_label)} | "
                f"{r['transport_velocity_m_s']:.4f} | {r['velocity_error']:+.1%} | "
                f"{r['trough_amplitude_m'] * 1e3:.3f} | {r['amplitude_error']:+.2%} | "
                f"{r['tau_error']:+.2%} | {steady} |"
            )
        s = res["chaotic_spread"]
        print(
            f"| {res['point']} | chaotic spread of the reference (1 nm starts) | | | "
            f"±{s['velocity_error']:.1%} | | ±{s['amplitude_error']:.2%} | | |"
        )


if __name__ == "__main__":
    main()
