"""The report's tables of one or more parameter sets: the sweeps, the linear modes, the curves'
peaks, the hysteresis and the points that did not settle (from the analysis of summary.py)."""

from __future__ import annotations

from pathlib import Path

from conveyor_twin.physics import contact_resolution
from conveyor_twin.sweep.calibration import second_resonance
from conveyor_twin.sweep.claim import format_value, peak_of
from conveyor_twin.sweep.markdown import md_table, shown_path
from conveyor_twin.sweep.parameter_sets import ParameterSet
from conveyor_twin.sweep.store import PointStore


def sweep_table(sets) -> list[str]:
    rows = []
    for ps in sets:
        for d, doc in zip(ps.directories, ps.sweeps):
            g, st = doc["grid"], doc["settings"]
            sp = g["omega_ss_rad_s"]
            num = doc["parameter_set"]["numerics"]
            rows.append(
                (
                    ps.label,
                    f"`{shown_path(d)}`",
                    g["excitation_n"],
                    ", ".join(f"{m:g}" for m in g["feed_masses_kg"]),
                    f"{min(sp):g}-{max(sp):g} ({len(sp)})",
                    doc["mode"],
                    f"{st['settle_max_s']:g} / {st['measure_s']:g} / {st['tolerance']:g}",
                    f"{num['integrator']}, dt {num['time_step_s']:g} s, "
                    + contact_resolution.describe(
                        num["contact_substeps"], num.get("contact_steps_per_period")
                    ),
                    doc["points"],
                    f"{_compute_time(d):.0f} s",
                )
            )
    return md_table(
        (
            "parameters",
            "directory",
            "N",
            "feed masses kg",
            "omega_ss rad/s (points)",
            "mode",
            "settle max / measure s / tol",
            "numerics",
            "points",
            "compute time (sum over points)",
        ),
        rows,
    )


def _compute_time(d: Path) -> float:
    return sum(r.get("wall_time_s") or 0.0 for r in PointStore(d).records.values())


def modes_section(sets) -> list[str]:
    lines = []
    for ps in sets:
        lin = ps.analysis["linear"]
        lines.append(
            f"**{ps.label}** (`{shown_path(ps.params_file)}`): Frahm frequency sqrt(k_tau/m_e) = "
            f"{lin['frahm_rad_s']:.2f} rad/s; empty machine: "
            + ", ".join(f"{m['natural_frequency_rad_s']:.2f}" for m in lin["empty_machine"])
            + " rad/s (damping ratios "
            + ", ".join(f"{m['damping_ratio']:.4f}" for m in lin["empty_machine"])
            + ")."
        )
        lines.append("")
        rows = [
            (
                f"{m['feed_mass_kg']:g}",
                ", ".join(f"{w:.2f}" for w in m["natural_frequencies_rad_s"]),
                f"{m['second_resonance_rad_s']:.2f}",
                f"{m['second_resonance_rigid_rad_s']:.2f}",
                f"{m['second_damping_ratio']:.4f}",
            )
            for m in lin["by_feed_mass"]
        ]
        lines += md_table(
            (
                "feed kg",
                "natural frequencies rad/s (feed coupled vertically)",
                "2nd resonance",
                "2nd, feed rigid",
                "2nd damping ratio",
            ),
            rows,
        )
        lines.append("")
    return lines


def curve_tables(ps: ParameterSet) -> list[str]:
    lines = []
    for exc_s, per in ps.analysis["excitations"].items():
        for cont, a in per.items():
            twin_v = (a.get("at_twin_speed") or {}).get("velocity_m_s", [None] * len(a["peaks"]))
            rows = []
            for p, v165, vt in zip(a["peaks"], a["at_paper_speed"]["velocity_m_s"], twin_v):
                rows.append(
                    (
                        f"{p['feed_mass_kg']:g}",
                        f"{p['velocity_peak_speed_rad_s']:.2f}",
                        f"{p['velocity_peak_m_s']:.3f}",
                        f"{p['amplitude_peak_speed_rad_s']:.2f}",
                        f"{p['amplitude_peak_m'] * 1e3:.3f}",
                        f"{p['tau_peak_m'] * 1e3:.3f}",
                        format_value(v165, ".3f"),
                        format_value(vt, ".3f"),
                        f"{second_resonance(ps.values, p['feed_mass_kg']):.2f}",
                    )
                )
            mp = a.get("meeting_point")
            title = (
                f"{exc_s} N, {cont}: {a['points']} points, {a['synchronised']} synchronised, "
                f"{a['settled']} settled"
            )
            if mp:
                title += (
                    f"; self-attuning point {mp['speed_rad_s']:.2f} rad/s (searched "
                    f"{mp['searched_rad_s'][0]:.1f}-{mp['searched_rad_s'][1]:.1f})"
                )
            lines += [f"*{title}*", ""]
            lines += md_table(
                (
                    "feed kg",
                    "v peak at rad/s",
                    "v peak m/s",
                    "A peak at rad/s",
                    "A peak mm",
                    "tau peak mm",
                    "v at 165 rad/s",
                    "v at twin's point",
                    "linear 2nd res.",
                ),
                rows,
            )
            lines.append("")
    return lines


def hysteresis_tables(ps: ParameterSet) -> list[str]:
    lines = []
    for exc_s, per in ps.analysis["excitations"].items():
        if "up" in per and "down" in per:
            rows = []
            for pu in per["up"]["peaks"]:
                pd = peak_of(per["down"], pu["feed_mass_kg"])
                if pd:
                    rows.append(
                        (
                            f"{pu['feed_mass_kg']:g}",
                            f"{pu['velocity_peak_speed_rad_s']:.2f}",
                            f"{pu['velocity_peak_m_s']:.3f}",
                            f"{pd['velocity_peak_speed_rad_s']:.2f}",
                            f"{pd['velocity_peak_m_s']:.3f}",
                        )
                    )
            lines += [
                f"Hysteresis at {exc_s} N (continuation up vs down, each from the previous "
                "point's state):",
                "",
            ]
            lines += md_table(
                (
                    "feed kg",
                    "up: peak rad/s",
                    "up: peak m/s",
                    "down: peak rad/s",
                    "down: peak m/s",
                ),
                rows,
            )
            lines.append("")
    return lines


def unsettled_points(ps: ParameterSet) -> list[str]:
    bad = [
        r
        for r in ps.records.values()
        if r.get("error") or not r.get("settled") or not r.get("synchronised")
    ]
    if not bad:
        return ["Every point settled (by the steadiness test) and synchronised."]
    bad.sort(key=lambda r: (r["excitation_n"], r["feed_mass_kg"], r["omega_ss_rad_s"]))
    rows = [
        (
            r["excitation_n"],
            f"{r['feed_mass_kg']:g}",
            f"{r['omega_ss_rad_s']:g}",
            r["continuation"],
            "error: " + r["error"]
            if r.get("error")
            else (
                "not synchronised"
                if not r.get("synchronised")
                else f"not settled after {r['settle_time_s']:.1f} s"
            ),
        )
        for r in bad[:40]
    ]
    lines = [
        f"{len(bad)} of {len(ps.records)} points did not settle or synchronise (shown hollow or "
        "as crosses in the figures); their values are the state at the settle limit:",
        "",
    ]
    lines += md_table(("N", "feed kg", "omega_ss", "continuation", "state"), rows)
    if len(bad) > 40:
        lines.append(f"... and {len(bad) - 40} more (sweep.csv: settled = false).")
    return lines
