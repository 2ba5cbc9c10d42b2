"""Convergence study of the integration settings (issue: numerical honesty).

At several working points (light and heavy feed, low and high throw) every setting integrates the
same pre-synchronised start for the same simulated time; the mean transport velocity and the
amplitudes over the last ``--measure`` seconds are compared with the finest setting (monolithic
RK4 at dt = 1.25e-6 s). The friction regularisation is checked by halving it twice at the default.

    .venv/bin/python benchmarks/convergence.py [--settle 6 --measure 3] [--out docs/convergence.json]
"""
import argparse
import json
import time

from conveyor_twin.params.sim import SIM_PARAMS
from conveyor_twin.params.spec import load_node_params
from conveyor_twin.physics.simulation import Simulation
from conveyor_twin.physics.steady import Window

POINTS = [  # (label, feed kg, excitation N, omega_ss rad/s)
    ("light, low throw", 0.3, 40, 159.0),
    ("light, high throw", 0.3, 40, 161.0),
    ("mid, working point", 1.0, 40, 160.0),
    ("heavy, low throw", 4.0, 40, 161.0),
    ("heavy, high throw", 4.0, 80, 161.0),
]
SETTINGS = [  # (label, overrides)
    ("monolithic dt=1e-5 (paper)", dict(integrator="monolithic", time_step_s=1e-5, contact_substeps=1)),
    ("monolithic dt=5e-6", dict(integrator="monolithic", time_step_s=5e-6, contact_substeps=1)),
    ("monolithic dt=2.5e-6", dict(integrator="monolithic", time_step_s=2.5e-6, contact_substeps=1)),
    ("monolithic dt=1.25e-6 (reference)", dict(integrator="monolithic", time_step_s=1.25e-6, contact_substeps=1)),
    ("multirate dt=1e-5 x2", dict(integrator="multirate", time_step_s=1e-5, contact_substeps=2)),
    ("multirate dt=1e-5 x4", dict(integrator="multirate", time_step_s=1e-5, contact_substeps=4)),
    ("multirate dt=1e-5 x8", dict(integrator="multirate", time_step_s=1e-5, contact_substeps=8)),
    ("multirate dt=2e-5 x4", dict(integrator="multirate", time_step_s=2e-5, contact_substeps=4)),
    ("multirate dt=2e-5 x8", dict(integrator="multirate", time_step_s=2e-5, contact_substeps=8)),
    ("multirate dt=1e-5 x4, v_reg/2", dict(integrator="multirate", time_step_s=1e-5, contact_substeps=4,
                                           friction_regularisation_m_s=0.5)),
    ("multirate dt=1e-5 x4, v_reg/4", dict(integrator="multirate", time_step_s=1e-5, contact_substeps=4,
                                           friction_regularisation_m_s=0.25)),
]


def run(values, omega_ss, settle, measure):
    sim = Simulation(values)
    sim.presynchronise(omega_ss, 0.9 * omega_ss)
    t0 = time.perf_counter()
    sim.advance(settle, 1e-3)
    w = Window.of(sim.advance(measure, 1e-4))
    return {"transport_velocity_m_s": w.transport_velocity_m_s, "trough_amplitude_m": w.trough.amplitude_m,
            "tau_amplitude_m": w.tau_amplitude_m, "speed_rad_s": w.speed_rad_s,
            "wall_s": time.perf_counter() - t0}


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--settle", type=float, default=6.0)
    ap.add_argument("--measure", type=float, default=3.0)
    ap.add_argument("--out", default="docs/convergence.json")
    args = ap.parse_args()
    base = load_node_params(SIM_PARAMS, "sim_node")
    results = []
    for label, mass, exc, w in POINTS:
        rows = {}
        for s_label, over in SETTINGS:
            over = dict(over)
            if "friction_regularisation_m_s" in over:  # a fraction of the shipped regularisation
                over["friction_regularisation_m_s"] *= base["friction_regularisation_m_s"]
            values = load_node_params(SIM_PARAMS, "sim_node", None,
                                      {"feed_mass_kg": mass, "excitation_n": exc, **over})
            rows[s_label] = run(values, w, args.settle, args.measure)
            print(f"{label:20s} {s_label:34s} v={rows[s_label]['transport_velocity_m_s']:.4f} "
                  f"A={rows[s_label]['trough_amplitude_m'] * 1e3:.4f} mm "
                  f"tau={rows[s_label]['tau_amplitude_m'] * 1e3:.4f} mm wall={rows[s_label]['wall_s']:.1f}s",
                  flush=True)
        ref = rows["monolithic dt=1.25e-6 (reference)"]
        for r in rows.values():
            r["velocity_error"] = r["transport_velocity_m_s"] / ref["transport_velocity_m_s"] - 1.0
            r["amplitude_error"] = r["trough_amplitude_m"] / ref["trough_amplitude_m"] - 1.0
            r["tau_error"] = r["tau_amplitude_m"] / ref["tau_amplitude_m"] - 1.0
        results.append({"point": label, "feed_mass_kg": mass, "excitation_n": exc, "omega_ss_rad_s": w,
                        "settings": rows})
    with open(args.out, "w") as f:
        json.dump({"settle_s": args.settle, "measure_s": args.measure, "defaults": {
            k: base[k] for k in ("integrator", "time_step_s", "contact_substeps", "friction_regularisation_m_s")},
            "results": results}, f, indent=1)
    print("\n| working point | setting | v (m/s) | v error | trough A error | tau A error |")
    print("|---|---|---|---|---|---|")
    for res in results:
        for s_label, r in res["settings"].items():
            print(f"| {res['point']} ({res['feed_mass_kg']:g} kg, {res['excitation_n']} N, {res['omega_ss_rad_s']:g}) "
                  f"| {s_label} | {r['transport_velocity_m_s']:.4f} | {r['velocity_error']:+.1%} "
                  f"| {r['amplitude_error']:+.2%} | {r['tau_error']:+.2%} |")


if __name__ == "__main__":
    main()
