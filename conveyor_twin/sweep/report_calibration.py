"""The report's calibration section: what single parameters would put the twin's resonance where
the paper's curves peak, what fitting both peaks needs, and the alternative parameter sets."""

from __future__ import annotations

from conveyor_twin.params.sim import SIM_PARAMS
from conveyor_twin.params.spec import load_node_params
from conveyor_twin.sweep import paper
from conveyor_twin.sweep.calibrated_params import calibration_note
from conveyor_twin.sweep.calibration import (
    ResonanceTarget,
    calibrate,
    frahm,
    resonance_candidates,
    second_resonance,
)
from conveyor_twin.sweep.markdown import md_table, shown_path


def calibration_section(sets, table1_values, calibrated_file: str | None) -> list[str]:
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
    lines += md_table(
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
