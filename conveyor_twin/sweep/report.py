"""docs/validation.md from sweep directories: each claim of SPEC §3 beside the twin's number.

Sweeps are grouped by parameter set (parameter_sets.py: Table 1 as shipped, or a separately named
calibrated file). The claims are judged in claims.py, against the paper's figures in paper.py;
this module renders them and the tables of the analysis (summary.py). The figures are redrawn
from the records into the report's figure directory, so the report and its figures always come
from one set of data.
"""

from __future__ import annotations

import datetime as _dt
import os
from pathlib import Path

from conveyor_twin.errors import ConfigError
from conveyor_twin.params.sim import SIM_PARAMS
from conveyor_twin.params.spec import load_node_params
from conveyor_twin.sweep import paper
from conveyor_twin.sweep import summary as S
from conveyor_twin.sweep.calibration import (
    ResonanceTarget,
    calibrate,
    calibration_note,
    frahm,
    resonance_candidates,
    second_resonance,
)
from conveyor_twin.sweep.claims import claims, coarse, format_value, peak_of
from conveyor_twin.sweep.outputs import draw_figures, keep_compact
from conveyor_twin.sweep.parameter_sets import ParameterSet, load_sweeps
from conveyor_twin.sweep.store import PointStore

#: the sweeps behind a complete report (hours of CPU on 2 cores; minutes on a cluster with --dask)
FULL_RUN = (
    "conveyor-twin sweep --excitation 40 --feed-mass 0.3,1,2,3,4 --omega-ss "
    "100:150:5,151:170:0.5,172 --out sweeps/40N",
    "conveyor-twin sweep --excitation 80 --feed-mass 0.3,1,2,3,4,5 --omega-ss "
    "100:150:5,151:170:0.5,172 --ramp-down 172:100:0.25 --out sweeps/80N",
    "conveyor-twin sweep --excitation 40 --feed-mass 0.3,1,2,3,4 --omega-ss 155:170:0.5 --mode "
    "both --out sweeps/40N_hysteresis",
    "conveyor-twin calibrate --parameter eliminator_stiffness_n_m --target-rad-s 167 --feed-mass "
    "0.3 --out config/calibrated_resonance.yaml",
    "conveyor-twin sweep --params config/calibrated_resonance.yaml --excitation 40 --feed-mass "
    "0.3,1,2,3,4 --omega-ss 100:150:5,151:175:0.5 --out sweeps/40N_calibrated",
    "conveyor-twin report --sweep sweeps/40N --sweep sweeps/80N --sweep sweeps/40N_hysteresis "
    "--sweep sweeps/40N_calibrated --calibrated config/calibrated_resonance.yaml --out "
    "docs/validation.md",
)


def shown_path(path) -> str:
    """A path as the report prints it, never absolute: relative to the working directory when
    inside it, else its last two parts (a sweep directory and its parent, config/FILE)."""
    p = Path(path)
    if not p.is_absolute():
        return p.as_posix()
    try:
        return p.resolve().relative_to(Path.cwd().resolve()).as_posix()
    except ValueError:
        return Path(*p.parts[-2:]).as_posix()


def shown_command(command: str) -> str:
    """``command`` with its absolute paths shown as :func:`shown_path` shows them."""
    return " ".join(shown_path(w) if w.startswith("/") else w for w in command.split(" "))


def _md_table(header, rows) -> list[str]:
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for r in rows:
        out.append(
            "| " + " | ".join(str(c).replace("|", "/").replace("\n", " ") for c in r) + " |"
        )
    return out


def _rel(path: Path, start: Path) -> str:
    return os.path.relpath(path, start).replace(os.sep, "/")


def _sweep_table(sets) -> list[str]:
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
                    f"{num['integrator']}, dt {num['time_step_s']:g} s, {num['contact_substeps']} "
                    "sub-steps",
                    doc["points"],
                    f"{_compute_time(d):.0f} s",
                )
            )
    return _md_table(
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


def _modes_section(sets) -> list[str]:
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
        lines += _md_table(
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


def _curve_tables(ps: ParameterSet) -> list[str]:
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
            lines += _md_table(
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


def _hysteresis(ps: ParameterSet) -> list[str]:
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
            lines += _md_table(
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


def _unsettled(ps: ParameterSet) -> list[str]:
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
    lines += _md_table(("N", "feed kg", "omega_ss", "continuation", "state"), rows)
    if len(bad) > 40:
        lines.append(f"... and {len(bad) - 40} more (sweep.csv: settled = false).")
    return lines


def _calibration_section(sets, table1_values, calibrated_file: str | None) -> list[str]:
    t = ResonanceTarget(0.3, paper.PEAK_LIGHT_RAD_S)
    lines = [
        "Table 1 stays the default. To see what it would take to put the twin's resonance where "
        f"the paper's curves peak ({paper.PEAK_LIGHT_RAD_S:g} rad/s at light feed), each "
        "candidate parameter alone is solved for on the linear model "
        "(`conveyor_twin.sweep.calibration`):",
        "",
    ]
    rows = [
        (
            c["parameter"],
            f"{c['table1']:.6g}",
            f"{c['value']:.6g}",
            f"{c['change_percent']:+.2f} %",
            f"{c['frahm_rad_s']:.2f}",
            f"{c['second_resonance_at_check_rad_s']:.2f}",
        )
        for c in resonance_candidates(table1_values, t)
    ]
    lines += _md_table(
        (
            "parameter",
            "Table 1",
            "value for 167 rad/s at 0.3 kg",
            "change",
            "Frahm rad/s",
            "2nd resonance at 4 kg",
        ),
        rows,
    )
    both = calibrate(
        table1_values,
        ["eliminator_stiffness_n_m", "trough_mass_kg"],
        [t, ResonanceTarget(paper.PEAK_HEAVY_FEED_KG, paper.PEAK_HEAVY_RAD_S)],
    )
    lines += [
        "",
        "Fitting both of the paper's resonance positions (167 rad/s at 0.3 kg and 163 rad/s at 4 "
        "kg) needs "
        + both.describe()
        + ": far from the built machine, so the paper's 4 rad/s shift is not what "
        "the linear model with 1/4 of the feed joining gives; the twin does not try to reproduce "
        "it by tuning.",
        "",
    ]
    cal = [ps for ps in sets if ps.label != "Table 1"]
    if calibrated_file and not any(ps.params_file == calibrated_file for ps in cal):
        values = load_node_params(SIM_PARAMS, "sim_node", calibrated_file)
        note = calibration_note(calibrated_file)
        lines += [
            f"Alternative parameter set `{calibrated_file}`"
            + (f" ({note})" if note else "")
            + ": Frahm "
            f"{frahm(values):.2f} rad/s, linear 2nd resonance {second_resonance(values, 0.3):.2f} "
            f"rad/s at 0.3 kg, {second_resonance(values, 4.0):.2f} at 4 kg. No sweep of it was "
            "given to this report.",
            "",
        ]
    for ps in cal:
        lines += [
            f"Alternative parameter set **{ps.label}** (`{shown_path(ps.params_file)}`)"
            + (f": {ps.note}" if ps.note else "")
            + ". Its claims table and figures are in its own section below.",
            "",
        ]
    lines += [
        "Make one: `conveyor-twin calibrate --parameter eliminator_stiffness_n_m --target-rad-s "
        "167 --feed-mass 0.3 --out config/calibrated_resonance.yaml` (or with `--points FILE` of "
        "measured amplitude-frequency points); then sweep with `--params "
        "config/calibrated_resonance.yaml`."
    ]
    return lines


def _figure_block(figs, out_dir: Path, names) -> list[str]:
    lines = []
    for f in figs:
        if any(f.name.startswith(n) for n in names):
            lines += [f"![{f.stem}]({_rel(f, out_dir)})", ""]
    return lines


def keep_data(sets, data_dir: Path) -> list[Path]:
    """Compact copies of the sweeps in ``data_dir`` (one directory each, by the sweep's name), so
    that the report regenerates from the repository; a sweep read from there stays as it is."""
    kept = []
    for ps in sets:
        for d in ps.directories:
            dest = data_dir / d.name
            while dest in kept:
                dest = dest.with_name(dest.name + "_")
            if dest.resolve() != d.resolve():
                keep_compact(d, dest)
            kept.append(dest)
    return kept


def generate(
    directories,
    out: str | Path,
    figures_dir: str | Path | None = None,
    calibrated_file: str | None = None,
    command: str = "",
    data_dir: str | Path | None = None,
) -> Path:
    """Write the report ``out`` (figures into ``figures_dir``, default beside it), and keep the
    sweeps' data in ``data_dir`` (default: ``data/`` beside it)."""
    out = Path(out)
    out_dir = out.parent
    fig_dir = Path(figures_dir) if figures_dir else out_dir / "figures"
    sets = load_sweeps(directories)
    if not sets:
        raise ConfigError("give at least one --sweep DIR")
    kept = keep_data(sets, Path(data_dir) if data_dir else out_dir / "data")
    table1 = next((ps.values for ps in sets if ps.label == "Table 1"), None)
    if table1 is None:
        table1 = load_node_params(SIM_PARAMS, "sim_node")
    now = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="minutes")
    L = [
        "# Validation: the twin against the paper",
        "",
        f"Generated {now} by `{shown_command(command) or 'conveyor-twin report'}` from the stored "
        "points of the sweeps below; regenerate rather than edit. Paper: *Transport features of "
        "a new, self-attuned conveyor*, §4-5; the claims as SPEC §3 lists them.",
        "",
        "Every point is a steady state: the model runs at a fixed synchronous speed until the "
        "change still to come (Aitken extrapolation of block-to-block changes of trough "
        "amplitude, eliminator amplitude and speed) is below the tolerance, then is measured "
        "over whole vibration periods. The x-axis is the measured speed of the synchronised "
        "vibrators, as in the paper. Transport velocity = mean horizontal velocity of the 20 "
        "particles.",
        "",
    ]
    coarse_sets = [
        f"{ps.label} {exc} N {cont} ({a['band_speeds_per_mass']} per mass)"
        for ps in sets
        for exc, per in ps.analysis["excitations"].items()
        for cont, a in per.items()
        if coarse(a)
    ]
    if coarse_sets:
        L += [
            "> **Preliminary.** These sweeps sample the resonance zone "
            f"({S.ATTUNE_BAND_RAD_S[0]:g}-{S.ATTUNE_BAND_RAD_S[1]:g} rad/s) too coarsely for the "
            "self-attuning point and the peaks: "
            + ", ".join(coarse_sets)
            + f" (at least {S.COARSE_SPEEDS} needed). Run the sweeps listed under "
            "*Regenerate* with the grids given there and regenerate this report.",
            "",
        ]
    L += ["## Sweeps", ""]
    L += _sweep_table(sets)
    L += ["", "## Claims at a glance", ""]
    figs_by_set = {}
    for ps in sets:
        figs_by_set[ps.label] = draw_figures(
            list(ps.records.values()), ps.values, ps.analysis, ps.ramps, fig_dir, ps.tag
        )
        L += [f"### {ps.label}", ""]
        L += _md_table(
            (
                "claim (SPEC §3 / paper)",
                "paper",
                "twin",
                "difference",
                "verdict",
                "why they differ / remark",
            ),
            [
                (c.statement, c.paper, c.twin, c.difference, c.verdict, c.reason)
                for c in claims(ps)
            ],
        )
        L.append("")
    L += [
        "## Linear modal analysis",
        "",
        "Machine linearised about static equilibrium (x, y, alpha, tau); dampers at each mode's "
        "own frequency; feed coupled vertically only (the paper's 1/4 rule) unless noted.",
        "",
    ]
    L += _modes_section(sets)
    for ps in sets:
        figs = figs_by_set[ps.label]
        L += [f"## Transport velocity vs speed ({ps.label})", ""]
        L += _figure_block(figs, out_dir, ("fig3_fig4", "fig5"))
        L += _curve_tables(ps)
        L += _hysteresis(ps)
        L += [f"### Amplitudes ({ps.label})", ""]
        L += _figure_block(figs, out_dir, ("amplitude_",))
        L += [
            f"### Fig. 9: velocity vs load ({ps.label})",
            "",
            "Velocities interpolated along each mass' curve at the measured speed 165 rad/s (the "
            "paper's nominal speed, set with a stroboscope) and at the twin's own self-attuning "
            "speed.",
            "",
        ]
        L += _figure_block(figs, out_dir, ("fig9",))
        if ps.ramps:
            L += [f"### Fig. 8: ramp-down characteristic ({ps.label})", ""]
            L += _figure_block(figs, out_dir, ("fig8",))
        L += [f"### Points that did not settle ({ps.label})", ""]
        L += _unsettled(ps)
        L.append("")
    if not any(ps.ramps for ps in sets):
        L += [
            "## Fig. 8",
            "",
            "No ramp-down in these sweeps: run `conveyor-twin sweep --excitation 80 --feed-mass "
            "0.3 --ramp-down 172:100 ...` to add the camera-measured characteristic.",
            "",
        ]
    L += ["## Calibration (explicit, optional)", ""]
    L += _calibration_section(sets, table1, calibrated_file)
    L += ["", "## Regenerate", "", "```"]
    for ps in sets:
        for doc in ps.sweeps:
            L.append(shown_command(doc.get("command", "conveyor-twin sweep ...")))
    L += [
        shown_command(command) or "conveyor-twin report --sweep DIR ... --out docs/validation.md",
        "```",
        "",
        "From the data kept with this report (no sweep needed):",
        "",
        "```",
        "conveyor-twin report "
        + " ".join(f"--sweep {shown_path(k.resolve())}" for k in kept)
        + (f" --calibrated {shown_path(calibrated_file)}" if calibrated_file else "")
        + f" --out {shown_path(out.resolve())}",
        "```",
        "",
        "The complete validation run (every claim, hysteresis, Fig. 8 and the calibrated set):",
        "",
        "```",
        *FULL_RUN,
        "```",
        "",
    ]
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text("\n".join(L))
    return out
