"""conveyor-twin modes: linear natural frequencies of the machine and the Frahm frequency."""

from __future__ import annotations

from conveyor_twin.cli.common import (
    add_feed_mass_argument,
    add_model_arguments,
    emit_json,
    sim_values,
)


def add_parser(sub) -> None:
    p = sub.add_parser(
        "modes",
        help="linear natural frequencies and the Frahm frequency",
        description="Natural frequencies and damping ratios of the machine linearised about "
        "static equilibrium (x, y, alpha, tau), and the Frahm frequency sqrt(k_tau/m_e).",
    )
    add_feed_mass_argument(p)
    p.add_argument(
        "--feed-coupling",
        choices=("vertical", "rigid", "none"),
        default="vertical",
        help="how the feed joins the machine: vertically only (the paper's 1/4 rule, default), "
        "rigidly, or not at all (empty machine)",
    )
    add_model_arguments(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(run=run)


def run(args) -> int:
    from conveyor_twin.physics.modes import frahm_frequency, natural_modes
    from conveyor_twin.physics.simulation import pack_parameters

    values = sim_values(args, feed_mass_kg=args.feed_mass)  # None: the file's
    p = pack_parameters(values)
    modes = natural_modes(p, args.feed_coupling)
    result = {
        "feed_mass_kg": values["feed_mass_kg"],
        "feed_coupling": args.feed_coupling,
        "excitation_n": values["excitation_n"],
        "natural_frequencies_rad_s": [m.natural_frequency_rad_s for m in modes],
        "damping_ratios": [m.damping_ratio for m in modes],
        "mode_shapes_x_y_alpha_tau": [m.shape.tolist() for m in modes],
        "frahm_frequency_rad_s": frahm_frequency(p),
        "second_resonance_rad_s": modes[-1].natural_frequency_rad_s,
    }
    if args.json:
        emit_json(result)
        return 0
    print(f"linear modes, feed {values['feed_mass_kg']:g} kg coupled {args.feed_coupling}:")
    for m in modes:
        x, y, a, t = m.shape
        print(
            f"  {m.natural_frequency_rad_s:8.3f} rad/s  zeta {m.damping_ratio:.5f}  shape x "
            f"{x:+.3f} y {y:+.3f} alpha {a:+.3f} tau {t:+.3f}"
        )
    print(f"Frahm frequency sqrt(k_tau/m_e) = {result['frahm_frequency_rad_s']:.3f} rad/s")
    return 0
