"""conveyor-twin steady: one steady-state run at a synchronous speed and feed mass."""

from __future__ import annotations

from conveyor_twin.cli.common import (
    add_feed_mass_argument,
    add_model_arguments,
    add_steady_arguments,
    emit_json,
    positive_float,
    sim_values,
    steady_keywords,
)


def add_parser(sub) -> None:
    p = sub.add_parser(
        "steady",
        help="one steady-state run (settles until steady, then measures)",
        description="Run the 46-DOF model at a fixed synchronous speed until it is detectably "
        "steady, then measure over whole periods. Starts pre-synchronised.",
    )
    p.add_argument(
        "--omega-ss",
        type=positive_float,
        required=True,
        metavar="W",
        help="synchronous speed of the motors, rad/s",
    )
    add_feed_mass_argument(p)
    add_steady_arguments(p)
    add_model_arguments(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(run=run)


def run(args) -> int:
    from conveyor_twin.physics.steady import run_steady

    values = sim_values(args, feed_mass_kg=args.feed_mass)  # None: the file's
    result = run_steady(values, args.omega_ss, **steady_keywords(args))
    if args.json:
        emit_json(result)
        return 0
    r = result
    print(
        f"omega_ss {r['omega_ss_rad_s']:.3f} rad/s, feed {r['feed_mass_kg']:g} kg, "
        f"{r['excitation_n']} N ({r['integrator']}, dt {r['time_step_s']:g} s, "
        f"{r['contact_substeps']} sub-steps; started pre-synchronised"
        f"{', on the periodic response' if r['periodic_start'] else ''})"
    )
    state = "steady" if r["settled"] else "NOT steady (settle limit reached)"
    print(
        f"  {state} after {r['settle_time_s']:.1f} s; measured over the last "
        f"{r['measure_s']:.3g} s of {r['simulated_s']:.1f} s"
    )
    print(
        f"  speed               {r['speed_rad_s']:.3f} rad/s  "
        f"({'synchronised' if r['synchronised'] else 'NOT synchronised'})"
    )
    print(f"  transport velocity  {r['transport_velocity_m_s']:.4f} m/s")
    print(
        f"  trough amplitude    {r['trough_amplitude_m'] * 1e3:.4f} mm at "
        f"{r['trough_direction_deg']:.2f} deg (minor/major {r['trough_minor_to_major']:.4f})"
    )
    print(f"  eliminator tau      {r['tau_amplitude_m'] * 1e3:.4f} mm")
    return 0
