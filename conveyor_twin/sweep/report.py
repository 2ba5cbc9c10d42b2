"""docs/validation.md from sweep directories: each claim of SPEC §3 beside the twin's number.

Sweeps are grouped by parameter set (Table 1 as shipped, or a separately named calibrated file);
within a set, the sweeps of both excitations are merged. The figures are redrawn from the records
into the report's figure directory, so the report and its figures always come from one set of
data. Every number in the report is computed here from the stored points; the reasons given for
differences name the measured cause (resonance position, settling, range of the sweep).
"""
from __future__ import annotations

import datetime as _dt
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path

from conveyor_twin.errors import ConfigError
from conveyor_twin.sweep import summary as S
from conveyor_twin.sweep.calibration import (ResonanceTarget, calibrate, calibration_note, frahm,
                                             resonance_candidates, second_resonance)
from conveyor_twin.sweep.outputs import SUMMARY_FILE, draw_figures, load_ramps, ramp_summary
from conveyor_twin.sweep.store import PointStore

#: the paper's resonance positions (Fig. 4 text): light feed, and 4 kg
PAPER_PEAK_LIGHT_RAD_S = 167.0
PAPER_PEAK_4KG_RAD_S = 163.0
#: SPEC §3: the linear analysis of Table 1 for the empty machine
SPEC_LINEAR_EMPTY_RAD_S = 162.5
#: the sweeps behind a complete report (hours of CPU on 2 cores; minutes on a cluster with --dask)
FULL_RUN = (
    "conveyor-twin sweep --excitation 40 --feed-mass 0.3,1,2,3,4 --omega-ss 100:150:5,151:170:0.5,172 --out sweeps/40N",
    "conveyor-twin sweep --excitation 80 --feed-mass 0.3,1,2,3,4,5 --omega-ss 100:150:5,151:170:0.5,172 "
    "--ramp-down 172:100:0.25 --out sweeps/80N",
    "conveyor-twin sweep --excitation 40 --feed-mass 0.3,1,2,3,4 --omega-ss 155:170:0.5 --mode both "
    "--out sweeps/40N_hysteresis",
    "conveyor-twin calibrate --parameter eliminator_stiffness_n_m --target-rad-s 167 --feed-mass 0.3 "
    "--out config/calibrated_resonance.yaml",
    "conveyor-twin sweep --params config/calibrated_resonance.yaml --excitation 40 --feed-mass 0.3,1,2,3,4 "
    "--omega-ss 100:150:5,151:175:0.5 --out sweeps/40N_calibrated",
    "conveyor-twin report --sweep sweeps/40N --sweep sweeps/80N --sweep sweeps/40N_hysteresis "
    "--sweep sweeps/40N_calibrated --calibrated config/calibrated_resonance.yaml --out docs/validation.md",
)


@dataclass
class ParameterSet:
    label: str                     # "Table 1" or the calibrated file's name
    tag: str                       # file-name tag of its figures ('' for Table 1)
    values: dict
    params_file: str
    note: str
    sweeps: list[dict] = field(default_factory=list)     # summary.json of each sweep
    directories: list[Path] = field(default_factory=list)
    records: dict = field(default_factory=dict)
    ramps: list[dict] = field(default_factory=list)
    analysis: dict | None = None


def load_sweeps(directories) -> list[ParameterSet]:
    sets: dict[str, ParameterSet] = {}
    for d in directories:
        d = Path(d)
        try:
            doc = json.loads((d / SUMMARY_FILE).read_text())
        except (OSError, json.JSONDecodeError):
            raise ConfigError(f"{d} is not a finished sweep directory (no readable {SUMMARY_FILE}); "
                              "run `conveyor-twin sweep --out DIR` first") from None
        table1 = doc["parameter_set"]["table1"]
        label = "Table 1" if table1 else Path(doc["params_file"]).stem
        if not table1 and Path(doc["params_file"]).name == "conveyor_twin.yaml":
            # the shipped file with options changed on the command line (e.g. --eliminator-stop)
            changed = doc["parameter_set"].get("differences", {})
            label = "Table 1 with " + ", ".join(f"{k} = {v['value']}" for k, v in changed.items())
        if label not in sets:
            sets[label] = ParameterSet(label, "" if table1 else _tag(label), dict(doc["sim_values"]),
                                       doc["params_file"], doc.get("calibration_note", ""))
        ps = sets[label]
        ps.sweeps.append(doc)
        ps.directories.append(d)
        ps.records.update(PointStore(d).records)
        ps.ramps.extend(load_ramps(d))
    out = sorted(sets.values(), key=lambda p: (p.label != "Table 1", p.label))
    for ps in out:
        ps.analysis = S.analyse(ps.records.values(), ps.values)
    return out


def _tag(label: str) -> str:
    return "".join(ch if ch.isalnum() else "_" for ch in label)


def _f(x, fmt=".2f", unit="") -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "n/a"
    return f"{x:{fmt}}{(' ' + unit) if unit else ''}"


def _pct(a, b) -> str:
    if a is None or b is None or not (math.isfinite(a) and math.isfinite(b)) or b == 0:
        return "n/a"
    return f"{(a / b - 1.0) * 100:+.0f} %"


def _main(ps: ParameterSet, exc: int) -> tuple[str | None, dict | None]:
    per = ps.analysis["excitations"].get(str(exc), {})
    c = S.preferred_continuation(per)
    return c, (per[c] if c else None)


def _peak_of(a: dict, mass: float) -> dict | None:
    for p in a["peaks"]:
        if abs(p["feed_mass_kg"] - mass) < 1e-9:
            return p
    return None


def _coarse(a: dict) -> bool:
    return a["band_speeds_per_mass"] < S.COARSE_SPEEDS


def _coarse_note(a: dict) -> str:
    n = a["band_speeds_per_mass"]
    return (f"— COARSE: only {n} speed{'s' if n != 1 else ''} per mass in {S.ATTUNE_BAND_RAD_S[0]:g}-"
            f"{S.ATTUNE_BAND_RAD_S[1]:g} rad/s, indicative only")


def _linear_w2(ps: ParameterSet, mass: float) -> float:
    return second_resonance(ps.values, mass)


def _claims(ps: ParameterSet) -> list[tuple[str, str, str, str, str]]:
    """(claim, paper, twin, difference, why) rows for one parameter set."""
    rows = []
    w2_light = _linear_w2(ps, 0.3)
    offset = w2_light - PAPER_PEAK_LIGHT_RAD_S
    resonance_reason = (f"the twin's linear second resonance is {w2_light:.1f} rad/s at 0.3 kg, "
                        f"{offset:+.1f} rad/s from the paper's light-feed peak ({PAPER_PEAK_LIGHT_RAD_S:g}); "
                        "the whole resonance zone, and the point where the curves meet, moves with it")
    for exc, claim, masses_text in ((40, "40 N: ~0.35 m/s at ~166 rad/s, nearly independent of feed mass up to > 2 kg "
                                         "(Figs. 3, 4)", "<= 3 kg"),
                                    (80, "80 N: ~0.35 m/s held up to ~5 kg (Fig. 5)", "<= 5 kg")):
        cont, a = _main(ps, exc)
        if a is None:
            rows.append((claim, "166 rad/s, 0.35 m/s", f"not swept at {exc} N", "", ""))
            continue
        mp = a.get("meeting_point")
        if not mp:
            rows.append((claim, "166 rad/s, 0.35 m/s", f"no meeting point ({a.get('meeting_point_error', '')})",
                         "", ""))
            continue
        twin = (f"curves of {', '.join(f'{m:g}' for m in mp['feed_masses_kg'])} kg closest at "
                f"**{mp['speed_rad_s']:.2f} rad/s**: **{mp['velocity_m_s']:.3f} m/s**, spread (max-min) "
                f"{mp['spread_m_s']:.3f} m/s, CV {mp['coefficient_of_variation'] * 100:.1f} % ({cont})")
        diff = (f"{mp['speed_rad_s'] - S.PAPER_ATTUNE_SPEED_RAD_S:+.2f} rad/s; velocity "
                f"{_pct(mp['velocity_m_s'], S.PAPER_ATTUNE_VELOCITY_M_S)}")
        if _coarse(a):
            twin += " " + _coarse_note(a)
            why = "the sweep is too coarse near the resonance to locate the meeting point"
        else:
            why = resonance_reason if abs(mp["speed_rad_s"] - S.PAPER_ATTUNE_SPEED_RAD_S) > 1.0 else "agrees in speed"
            if abs(mp["velocity_m_s"] / S.PAPER_ATTUNE_VELOCITY_M_S - 1.0) > 0.15:
                why += ("; the common velocity follows the trough amplitude there, which Table 1's damping and "
                        "the feed model set (nothing was tuned to 0.35 m/s)")
        rows.append((claim + f" [masses {masses_text}]", "166 rad/s, 0.35 m/s", twin, diff, why))
    cont, a = _main(ps, 40)
    if a is not None and len(a["peaks"]) >= 2:
        light = min(a["peaks"], key=lambda p: p["feed_mass_kg"])
        heavy = _peak_of(a, 4.0) or max(a["peaks"], key=lambda p: p["feed_mass_kg"])
        twin = (f"velocity peak {light['velocity_peak_speed_rad_s']:.2f} rad/s at {light['feed_mass_kg']:g} kg, "
                f"{heavy['velocity_peak_speed_rad_s']:.2f} rad/s at {heavy['feed_mass_kg']:g} kg "
                f"(linear: {_linear_w2(ps, light['feed_mass_kg']):.2f} / {_linear_w2(ps, heavy['feed_mass_kg']):.2f})")
        shift = light["velocity_peak_speed_rad_s"] - heavy["velocity_peak_speed_rad_s"]
        diff = (f"light {light['velocity_peak_speed_rad_s'] - PAPER_PEAK_LIGHT_RAD_S:+.2f} rad/s; "
                f"shift {shift:.2f} rad/s vs the paper's {PAPER_PEAK_LIGHT_RAD_S - PAPER_PEAK_4KG_RAD_S:g}")
        why = (resonance_reason + "; with 1/4 of the feed joining the resonating mass (SPEC §2 coupling) Table 1 "
               f"moves the linear resonance by only {_linear_w2(ps, 0.3) - _linear_w2(ps, 4.0):.2f} rad/s from "
               "0.3 to 4 kg, so the paper's 4 rad/s shift is larger than the model's mass ratios give "
               "(see the calibration section)")
        stroke = ps.values["eliminator_stroke_m"]
        if light["tau_peak_m"] > stroke and not ps.values["eliminator_stop_enabled"]:
            why += (f"; at the peak the eliminator swings {light['tau_peak_m'] * 1e3:.1f} mm, beyond the real "
                    f"{stroke * 1e3:g} mm stroke: the end stop (sweep --eliminator-stop) is off here, and the paper "
                    "notes that the stop flattens the light-feed resonance")
        if _coarse(a):
            twin += " " + _coarse_note(a)
        rows.append(("Peak at ~167 rad/s for small feed, moving down to ~163 rad/s at 4 kg (Fig. 4)",
                     "167 -> 163 rad/s", twin, diff, why))
    lin = ps.analysis["linear"]
    empty = lin["empty_machine"][-1]["natural_frequency_rad_s"]
    rows.append(("Linear analysis of Table 1: second natural frequency of the empty machine ~162.5 rad/s",
                 f"{SPEC_LINEAR_EMPTY_RAD_S:g} rad/s", f"{empty:.2f} rad/s (damping ratio "
                 f"{lin['empty_machine'][-1]['damping_ratio']:.4f})", f"{empty - SPEC_LINEAR_EMPTY_RAD_S:+.2f} rad/s",
                 "same model" if abs(empty - SPEC_LINEAR_EMPTY_RAD_S) < 0.5 else "parameters differ from Table 1"))
    fig9 = []
    for exc in (40, 80):
        cont, a = _main(ps, exc)
        if a is None:
            continue
        v = [x for x in a["at_paper_speed"]["velocity_m_s"] if x is not None]
        if v:
            fig9.append(f"{exc} N: {min(v):.3f}-{max(v):.3f} m/s over {len(v)} masses")
        else:
            fig9.append(f"{exc} N: 165 rad/s outside the measured speeds")
    if fig9:
        rows.append(("Fig. 9: velocity vs load at 165 rad/s, both excitations", "~0.35 m/s, nearly constant",
                     "; ".join(fig9), "see Fig. 9 below",
                     "165 rad/s is above the twin's resonance for light feed" if w2_light < 165.0 else ""))
    sync = []
    for exc in (40, 80):
        per = ps.analysis["excitations"].get(str(exc), {})
        for cont, a in per.items():
            ok = a["points"] - a["errors"]
            d = a.get("direction_deg") or {}
            sync.append(f"{exc} N {cont}: {a['synchronised']}/{ok} synchronised, direction "
                        f"{_f(d.get('min'), '.1f')}-{_f(d.get('max'), '.1f')} deg "
                        f"(median {_f(d.get('median'), '.1f')}), "
                        f"minor/major <= {_f(a.get('max_minor_to_major'), '.3f')}")
    if sync:
        rows.append(("The vibrators self-synchronise; the trough moves rectilinearly at ~30 deg (§5)",
                     "synchronised, 30 deg, rectilinear", "; ".join(sync), "", "runs start pre-synchronised "
                     "(SPEC: from rest the motors take minutes to lock); synchronisation is checked, not assumed"))
    fr = lin["frahm_rad_s"]
    frahm_txt = []
    for exc in (40, 80):
        per = ps.analysis["excitations"].get(str(exc), {})
        for cont, a in per.items():
            f = a.get("frahm")
            if f:
                frahm_txt.append(f"{exc} N {cont}: at {f['speed_rad_s']:.1f} rad/s trough "
                                 f"{f['trough_amplitude_m'] * 1e3:.4f} mm (max of the sweep "
                                 f"{f['max_trough_amplitude_m'] * 1e3:.3f} mm), velocity "
                                 f"{f['transport_velocity_m_s']:.4f} m/s")
    rows.append(("At ~110.9 rad/s (Frahm) trough amplitude and transport velocity fall to ~0", "110.9 rad/s, ~0",
                 f"Frahm sqrt(k_tau/m_e) = {fr:.2f} rad/s; " + ("; ".join(frahm_txt) if frahm_txt else
                                                                  "no swept point within 3 rad/s of it"),
                 f"{fr - 110.9:+.2f} rad/s", "" if frahm_txt else "extend the sweep's speeds to include ~111 rad/s"))
    for ramp in ps.ramps:
        rsum = ramp_summary(ramp)
        s = ramp["settings"]
        cont, a = _main(ps, s["excitation_n"])
        steady = _peak_of(a, s["feed_mass_kg"]) if a else None
        twin = (f"ramp {s['start_rad_s']:g} -> {s['stop_rad_s']:g} rad/s at {s['rate_rad_s2']:g} rad/s^2: camera peak "
                f"{_f(rsum.get('peak_amplitude_m', math.nan) * 1e3, '.2f', 'mm')} at "
                f"{_f(rsum.get('peak_speed_rad_s'), '.2f', 'rad/s')}")
        diff = ""
        if steady:
            twin += (f"; steady-state peak {steady['amplitude_peak_m'] * 1e3:.2f} mm at "
                     f"{steady['amplitude_peak_speed_rad_s']:.2f} rad/s")
            dw = rsum.get("peak_speed_rad_s", math.nan) - steady["amplitude_peak_speed_rad_s"]
            diff = (f"ramp vs steady: {_f(dw, '+.2f')} rad/s, amplitude "
                    f"{_pct(rsum.get('peak_amplitude_m'), steady['amplitude_peak_m'])}")
        why = (f"the frequency moves {rsum['sweep_per_window_hz']:.3f} Hz per FFT window against a resolution of "
               f"{rsum['fft_resolution_hz']:.2f} Hz; a ramp faster than the resonance's time constant lags and "
               "lowers the peak. The lab's amplitude was limited to 3 mm")
        rows.append((f"Fig. 8: characteristic of the nearly empty conveyor ({s['feed_mass_kg']:g} kg, "
                     f"{s['excitation_n']} N) from a slow ramp-down, camera at 100 Hz",
                     "agrees with the simulation near the second resonance", twin, diff, why))
    return rows


def _md_table(header, rows) -> list[str]:
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for r in rows:
        out.append("| " + " | ".join(str(c).replace("|", "/").replace("\n", " ") for c in r) + " |")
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
            rows.append((ps.label, f"`{d}`", g["excitation_n"], ", ".join(f"{m:g}" for m in g["feed_masses_kg"]),
                         f"{min(sp):g}-{max(sp):g} ({len(sp)})", doc["mode"],
                         f"{st['settle_max_s']:g} / {st['measure_s']:g} / {st['tolerance']:g}",
                         f"{num['integrator']}, dt {num['time_step_s']:g} s, {num['contact_substeps']} sub-steps",
                         doc["points"], f"{_compute_time(d):.0f} s"))
    return _md_table(("parameters", "directory", "N", "feed masses kg", "omega_ss rad/s (points)", "mode",
                      "settle max / measure s / tol", "numerics", "points", "compute time (sum over points)"), rows)


def _compute_time(d: Path) -> float:
    return sum(r.get("wall_time_s") or 0.0 for r in PointStore(d).records.values())


def _modes_section(sets) -> list[str]:
    lines = []
    for ps in sets:
        lin = ps.analysis["linear"]
        lines.append(f"**{ps.label}** (`{ps.params_file}`): Frahm frequency sqrt(k_tau/m_e) = "
                     f"{lin['frahm_rad_s']:.2f} rad/s; empty machine: "
                     + ", ".join(f"{m['natural_frequency_rad_s']:.2f}" for m in lin["empty_machine"])
                     + " rad/s (damping ratios " + ", ".join(f"{m['damping_ratio']:.4f}" for m in lin["empty_machine"])
                     + ").")
        lines.append("")
        rows = [(f"{m['feed_mass_kg']:g}", ", ".join(f"{w:.2f}" for w in m["natural_frequencies_rad_s"]),
                 f"{m['second_resonance_rad_s']:.2f}", f"{m['second_resonance_rigid_rad_s']:.2f}",
                 f"{m['second_damping_ratio']:.4f}") for m in lin["by_feed_mass"]]
        lines += _md_table(("feed kg", "natural frequencies rad/s (feed coupled vertically)", "2nd resonance",
                            "2nd, feed rigid", "2nd damping ratio"), rows)
        lines.append("")
    return lines


def _curve_tables(ps: ParameterSet) -> list[str]:
    lines = []
    for exc_s, per in ps.analysis["excitations"].items():
        for cont, a in per.items():
            twin_v = (a.get("at_twin_speed") or {}).get("velocity_m_s", [None] * len(a["peaks"]))
            rows = []
            for p, v165, vt in zip(a["peaks"], a["at_paper_speed"]["velocity_m_s"], twin_v):
                rows.append((f"{p['feed_mass_kg']:g}", f"{p['velocity_peak_speed_rad_s']:.2f}",
                             f"{p['velocity_peak_m_s']:.3f}", f"{p['amplitude_peak_speed_rad_s']:.2f}",
                             f"{p['amplitude_peak_m'] * 1e3:.3f}", f"{p['tau_peak_m'] * 1e3:.3f}",
                             _f(v165, ".3f"), _f(vt, ".3f"),
                             f"{_linear_w2(ps, p['feed_mass_kg']):.2f}"))
            mp = a.get("meeting_point")
            title = f"{exc_s} N, {cont}: {a['points']} points, {a['synchronised']} synchronised, {a['settled']} settled"
            if mp:
                title += (f"; self-attuning point {mp['speed_rad_s']:.2f} rad/s (searched "
                          f"{mp['searched_rad_s'][0]:.1f}-{mp['searched_rad_s'][1]:.1f})")
            lines += [f"*{title}*", ""]
            lines += _md_table(("feed kg", "v peak at rad/s", "v peak m/s", "A peak at rad/s", "A peak mm",
                                "tau peak mm", "v at 165 rad/s", "v at twin's point", "linear 2nd res."), rows)
            lines.append("")
    return lines


def _hysteresis(ps: ParameterSet) -> list[str]:
    lines = []
    for exc_s, per in ps.analysis["excitations"].items():
        if "up" in per and "down" in per:
            rows = []
            for pu in per["up"]["peaks"]:
                pd = _peak_of(per["down"], pu["feed_mass_kg"])
                if pd:
                    rows.append((f"{pu['feed_mass_kg']:g}", f"{pu['velocity_peak_speed_rad_s']:.2f}",
                                 f"{pu['velocity_peak_m_s']:.3f}", f"{pd['velocity_peak_speed_rad_s']:.2f}",
                                 f"{pd['velocity_peak_m_s']:.3f}"))
            lines += [f"Hysteresis at {exc_s} N (continuation up vs down, each from the previous point's state):", ""]
            lines += _md_table(("feed kg", "up: peak rad/s", "up: peak m/s", "down: peak rad/s", "down: peak m/s"),
                               rows)
            lines.append("")
    return lines


def _unsettled(ps: ParameterSet) -> list[str]:
    bad = [r for r in ps.records.values() if r.get("error") or not r.get("settled") or not r.get("synchronised")]
    if not bad:
        return ["Every point settled (by the steadiness test) and synchronised."]
    bad.sort(key=lambda r: (r["excitation_n"], r["feed_mass_kg"], r["omega_ss_rad_s"]))
    rows = [(r["excitation_n"], f"{r['feed_mass_kg']:g}", f"{r['omega_ss_rad_s']:g}", r["continuation"],
             "error: " + r["error"] if r.get("error") else
             ("not synchronised" if not r.get("synchronised") else f"not settled after {r['settle_time_s']:.1f} s"))
            for r in bad[:40]]
    lines = [f"{len(bad)} of {len(ps.records)} points did not settle or synchronise (shown hollow or as crosses "
             "in the figures); their values are the state at the settle limit:", ""]
    lines += _md_table(("N", "feed kg", "omega_ss", "continuation", "state"), rows)
    if len(bad) > 40:
        lines.append(f"... and {len(bad) - 40} more (sweep.csv: settled = false).")
    return lines


def _calibration_section(sets, table1_values, calibrated_file: str | None) -> list[str]:
    t = ResonanceTarget(0.3, PAPER_PEAK_LIGHT_RAD_S)
    lines = ["Table 1 stays the default. To see what it would take to put the twin's resonance where the paper's "
             f"curves peak ({PAPER_PEAK_LIGHT_RAD_S:g} rad/s at light feed), each candidate parameter alone is "
             "solved for on the linear model (`conveyor_twin.sweep.calibration`):", ""]
    rows = [(c["parameter"], f"{c['table1']:.6g}", f"{c['value']:.6g}", f"{c['change_percent']:+.2f} %",
             f"{c['frahm_rad_s']:.2f}", f"{c['second_resonance_at_check_rad_s']:.2f}")
            for c in resonance_candidates(table1_values, t)]
    lines += _md_table(("parameter", "Table 1", "value for 167 rad/s at 0.3 kg", "change", "Frahm rad/s",
                        "2nd resonance at 4 kg"), rows)
    both = calibrate(table1_values, ["eliminator_stiffness_n_m", "trough_mass_kg"],
                     [t, ResonanceTarget(4.0, PAPER_PEAK_4KG_RAD_S)])
    lines += ["", "Fitting both of the paper's resonance positions (167 rad/s at 0.3 kg and 163 rad/s at 4 kg) needs "
              + both.describe() + ": far from the built machine, so the paper's 4 rad/s shift is not what "
              "the linear model with 1/4 of the feed joining gives; the twin does not try to reproduce it by "
              "tuning.", ""]
    cal = [ps for ps in sets if ps.label != "Table 1"]
    if calibrated_file and not any(ps.params_file == calibrated_file for ps in cal):
        from conveyor_twin.params.sim import SIM_PARAMS
        from conveyor_twin.params.spec import load_node_params

        values = load_node_params(SIM_PARAMS, "sim_node", calibrated_file)
        note = calibration_note(calibrated_file)
        lines += [f"Alternative parameter set `{calibrated_file}`" + (f" ({note})" if note else "") + ": Frahm "
                  f"{frahm(values):.2f} rad/s, linear 2nd resonance {second_resonance(values, 0.3):.2f} rad/s "
                  "at 0.3 kg, "
                  f"{second_resonance(values, 4.0):.2f} at 4 kg. No sweep of it was given to this report.", ""]
    for ps in cal:
        lines += [f"Alternative parameter set **{ps.label}** (`{ps.params_file}`)"
                  + (f": {ps.note}" if ps.note else "")
                  + ". Its claims table and figures are in its own section below.",
                  ""]
    lines += ["Make one: `conveyor-twin calibrate --parameter eliminator_stiffness_n_m --target-rad-s 167 "
              "--feed-mass 0.3 --out config/calibrated_resonance.yaml` (or with `--points FILE` of measured "
              "amplitude-frequency points); then sweep with `--params config/calibrated_resonance.yaml`."]
    return lines


def _figure_block(figs, out_dir: Path, names) -> list[str]:
    lines = []
    for f in figs:
        if any(f.name.startswith(n) for n in names):
            lines += [f"![{f.stem}]({_rel(f, out_dir)})", ""]
    return lines


def generate(directories, out: str | Path, figures_dir: str | Path | None = None,
             calibrated_file: str | None = None, command: str = "") -> Path:
    out = Path(out)
    out_dir = out.parent
    fig_dir = Path(figures_dir) if figures_dir else out_dir / "figures"
    sets = load_sweeps(directories)
    if not sets:
        raise ConfigError("give at least one --sweep DIR")
    table1 = next((ps.values for ps in sets if ps.label == "Table 1"), None)
    if table1 is None:
        from conveyor_twin.params.sim import SIM_PARAMS
        from conveyor_twin.params.spec import load_node_params

        table1 = load_node_params(SIM_PARAMS, "sim_node")
    now = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="minutes")
    L = ["# Validation: the twin against the paper", "",
         f"Generated {now} by `{command or 'conveyor-twin report'}` from the stored points of the sweeps below; "
         "regenerate rather than edit. Paper: *Transport features of a new, self-attuned conveyor*, §4-5; the "
         "claims as SPEC §3 lists them.", "",
         "Every point is a steady state: the model runs at a fixed synchronous speed until the change still to come "
         "(Aitken extrapolation of block-to-block changes of trough amplitude, eliminator amplitude and speed) is "
         "below the tolerance, then is measured over whole vibration periods. The x-axis is the measured speed of "
         "the synchronised vibrators, as in the paper. Transport velocity = mean horizontal velocity of the 20 "
         "particles.", ""]
    coarse = [f"{ps.label} {exc} N {cont} ({a['band_speeds_per_mass']} per mass)" for ps in sets
              for exc, per in ps.analysis["excitations"].items() for cont, a in per.items() if _coarse(a)]
    if coarse:
        L += [f"> **Preliminary.** These sweeps sample the resonance zone ({S.ATTUNE_BAND_RAD_S[0]:g}-"
              f"{S.ATTUNE_BAND_RAD_S[1]:g} rad/s) too coarsely for the self-attuning point and the peaks: "
              + ", ".join(coarse) + f" (at least {S.COARSE_SPEEDS} needed). Run the sweeps listed under "
              "*Regenerate* with the grids given there and regenerate this report.", ""]
    L += ["## Sweeps", ""]
    L += _sweep_table(sets)
    L += ["", "## Claims at a glance", ""]
    figs_by_set = {}
    for ps in sets:
        figs_by_set[ps.label] = draw_figures(list(ps.records.values()), ps.values, ps.analysis, ps.ramps, fig_dir,
                                             ps.tag)
        L += [f"### {ps.label}", ""]
        L += _md_table(("claim (SPEC §3 / paper)", "paper", "twin", "difference", "why they differ / remark"),
                       _claims(ps))
        L.append("")
    L += ["## Linear modal analysis", "",
          "Machine linearised about static equilibrium (x, y, alpha, tau); dampers at each mode's own frequency; "
          "feed coupled vertically only (the paper's 1/4 rule) unless noted.", ""]
    L += _modes_section(sets)
    for ps in sets:
        figs = figs_by_set[ps.label]
        L += [f"## Transport velocity vs speed ({ps.label})", ""]
        L += _figure_block(figs, out_dir, ("fig3_fig4", "fig5"))
        L += _curve_tables(ps)
        L += _hysteresis(ps)
        L += [f"### Amplitudes ({ps.label})", ""]
        L += _figure_block(figs, out_dir, ("amplitude_",))
        L += [f"### Fig. 9: velocity vs load ({ps.label})", "",
              "Velocities interpolated along each mass' curve at the measured speed 165 rad/s (the paper's nominal "
              "speed, set with a stroboscope) and at the twin's own self-attuning speed.", ""]
        L += _figure_block(figs, out_dir, ("fig9",))
        if ps.ramps:
            L += [f"### Fig. 8: ramp-down characteristic ({ps.label})", ""]
            L += _figure_block(figs, out_dir, ("fig8",))
        L += [f"### Points that did not settle ({ps.label})", ""]
        L += _unsettled(ps)
        L.append("")
    if not any(ps.ramps for ps in sets):
        L += ["## Fig. 8", "", "No ramp-down in these sweeps: run `conveyor-twin sweep --excitation 80 --feed-mass 0.3 "
              "--ramp-down 172:100 ...` to add the camera-measured characteristic.", ""]
    L += ["## Calibration (explicit, optional)", ""]
    L += _calibration_section(sets, table1, calibrated_file)
    L += ["", "## Regenerate", "", "```"]
    for ps in sets:
        for doc in ps.sweeps:
            L.append(doc.get("command", "conveyor-twin sweep ..."))
    L += [command or "conveyor-twin report --sweep DIR ... --out docs/validation.md", "```", "",
          "The complete validation run (every claim, hysteresis, Fig. 8 and the calibrated set):", "", "```",
          *FULL_RUN, "```", ""]
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text("\n".join(L))
    return out
