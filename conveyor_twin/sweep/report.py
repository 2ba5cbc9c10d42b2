"""docs/validation.md from sweep directories: each claim of SPEC §3 beside the twin's number.

Sweeps are grouped by parameter set (parameter_sets.py: Table 1 as shipped, or a separately named
calibrated file). The claims are judged in claims.py, against the paper's figures in paper.py;
this module puts the report together: the claims, the tables of the analysis (report_tables.py,
report_calibration.py), the figures and the commands that regenerate it. The figures are redrawn
from the records into the report's figure directory, so the report and its figures always come
from one set of data.

Besides the report it writes the figures (``figures/`` beside it) and a compact copy of each
sweep (``data/<sweep>/``). An existing one of those files is replaced only when the report at the
same path was made by report and refers to it (a regeneration) or when told to: the figures are
drawn into a temporary directory first, so every file the report writes is known, and checked,
before any is written.
"""

from __future__ import annotations

import datetime as _dt
import os
import re
import shutil
import tempfile
from pathlib import Path

from conveyor_twin.errors import ConfigError
from conveyor_twin.output_files import check_replaceable, check_writable, made_by
from conveyor_twin.params.sim import SIM_PARAMS
from conveyor_twin.params.spec import load_node_params
from conveyor_twin.sweep import summary as S
from conveyor_twin.sweep.claim import coarse
from conveyor_twin.sweep.claims import claims
from conveyor_twin.sweep.markdown import md_table, shown_command, shown_path
from conveyor_twin.sweep.outputs import SUMMARY_FILE, draw_figures, keep_compact
from conveyor_twin.sweep.parameter_sets import load_sweeps
from conveyor_twin.sweep.report_calibration import calibration_section
from conveyor_twin.sweep.report_tables import (
    curve_tables,
    hysteresis_tables,
    modes_section,
    sweep_table,
    unsettled_points,
)
from conveyor_twin.sweep.store import POINTS_FILE

#: what the report's "Generated ... by `conveyor-twin report ...`" line marks it with
REPORT_MARK = "by `conveyor-twin report"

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


def _rel(path: Path, start: Path) -> str:
    return os.path.relpath(path, start).replace(os.sep, "/")


def _figure_block(figs, out_dir: Path, names) -> list[str]:
    lines = []
    for f in figs:
        if any(f.name.startswith(n) for n in names):
            lines += [f"![{f.stem}]({_rel(f, out_dir)})", ""]
    return lines


def data_copies(sets, data_dir: Path) -> list[tuple[Path, Path]]:
    """(sweep directory, its compact copy in ``data_dir``: one directory each, by the sweep's
    name) of every sweep, so that the report regenerates from the repository; a sweep read from
    there is its own copy."""
    copies: list[tuple[Path, Path]] = []
    for ps in sets:
        for d in ps.directories:
            dest = data_dir / d.name
            while dest in (c for _, c in copies):
                dest = dest.with_name(dest.name + "_")
            copies.append((d, dest))
    return copies


def _copied_files(source: Path, dest: Path) -> list[Path]:
    """The files :func:`keep_compact` writes into ``dest`` (none for a sweep that is its copy)."""
    if dest.resolve() == source.resolve():
        return []
    ramps = [dest / r.name for r in sorted(source.glob("ramp_*.json"))]
    return [dest / SUMMARY_FILE, dest / POINTS_FILE, *ramps]


def _check_replaced(out: Path, figures, data, overwrite: bool, how: str) -> None:
    """Refuse a figure or data file of the user's in the way: one the report at ``out`` (if made
    by report) neither links (a figure) nor names in its regenerate command (a data copy)."""
    previous = ""
    if out.is_file() and made_by(out, REPORT_MARK):
        previous = out.read_text(errors="replace")

    def previous_made(path: Path, data_copy: bool) -> bool:
        if data_copy:  # shown relative to the working directory of its day, or as its tail
            tail = re.escape(f"{path.parent.parent.name}/{path.parent.name}")
            return re.search(rf"--sweep (\S*/)?{tail}(\s|$)", previous) is not None
        return f"]({_rel(path, out.parent)})" in previous

    for path, data_copy in [*((f, False) for f in figures), *((f, True) for f in data)]:
        if path.is_dir():
            raise ConfigError(f"'{path}' is a directory where the report writes a file")
        if path.exists() and not overwrite and not previous_made(path, data_copy):
            raise ConfigError(
                f"'{path}' exists and was not written by a report at '{out}'; {how} to replace it"
            )


def generate(
    directories,
    out: str | Path,
    figures_dir: str | Path | None = None,
    calibrated_file: str | None = None,
    command: str = "",
    data_dir: str | Path | None = None,
    overwrite: bool = False,
    how: str = "pass --overwrite",
) -> Path:
    """Write the report ``out`` (figures into ``figures_dir``, default beside it), and keep the
    sweeps' data in ``data_dir`` (default: ``data/`` beside it). ConfigError before anything is
    written if one of those files exists and is not the previous report's (unless
    ``overwrite``; ``how`` says how to ask for it) or cannot be written."""
    out = Path(out)
    out_dir = out.parent
    fig_dir = Path(figures_dir) if figures_dir else out_dir / "figures"
    data_root = Path(data_dir) if data_dir else out_dir / "data"
    check_replaceable(out, overwrite, how, mark=REPORT_MARK)
    check_writable(fig_dir, directory=True)
    sets = load_sweeps(directories)
    if not sets:
        raise ConfigError("give at least one --sweep DIR")
    copies = data_copies(sets, data_root)
    for source, dest in copies:
        if _copied_files(source, dest):  # a sweep read from its copy writes nothing there
            check_writable(dest, directory=True)
    with tempfile.TemporaryDirectory(prefix="conveyor-twin-report-") as staging:
        drawn = {
            ps.label: draw_figures(
                list(ps.records.values()), ps.values, ps.analysis, ps.ramps, Path(staging), ps.tag
            )
            for ps in sets
        }
        figs_by_set = {label: [fig_dir / f.name for f in figs] for label, figs in drawn.items()}
        kept = [dest for _, dest in copies]
        text = _text(sets, out, figs_by_set, kept, calibrated_file, command)
        _check_replaced(
            out,
            [f for figs in figs_by_set.values() for f in figs],
            [f for source, dest in copies for f in _copied_files(source, dest)],
            overwrite,
            how,
        )
        for source, dest in copies:
            if _copied_files(source, dest):
                keep_compact(source, dest)
        fig_dir.mkdir(parents=True, exist_ok=True)
        for f in dict.fromkeys(f for figs in drawn.values() for f in figs):
            shutil.move(f, fig_dir / f.name)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(text)
    return out


def _text(sets, out: Path, figs_by_set, kept, calibrated_file, command) -> str:
    """The report's Markdown (reads parameters files only; writes nothing)."""
    out_dir = out.parent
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
    L += sweep_table(sets)
    L += ["", "## Claims at a glance", ""]
    for ps in sets:
        L += [f"### {ps.label}", ""]
        L += md_table(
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
    L += modes_section(sets)
    for ps in sets:
        figs = figs_by_set[ps.label]
        L += [f"## Transport velocity vs speed ({ps.label})", ""]
        L += _figure_block(figs, out_dir, ("fig3_fig4", "fig5"))
        L += curve_tables(ps)
        L += hysteresis_tables(ps)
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
        L += unsettled_points(ps)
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
    L += calibration_section(sets, table1, calibrated_file)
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
    return "\n".join(L)
