"""What a sweep directory holds besides points.jsonl:
sweep.csv, summary.json, the figures, the ramps.

``write_outputs`` regenerates all of it from the stored records, so it is the same after a fresh
run, a resumed one, or a run that only added points.
"""

from __future__ import annotations

import datetime as _dt
import json
import math
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from conveyor_twin.params.machine import MODEL_PARAMS
from conveyor_twin.params.sim import NUMERICS_PARAMS
from conveyor_twin.sweep import figures, paper, summary
from conveyor_twin.sweep.attune import curves
from conveyor_twin.sweep.calibration import linear_trough_amplitude
from conveyor_twin.sweep.store import CSV_FILE, POINTS_FILE, PointStore, write_csv

SUMMARY_FILE = "summary.json"
PAPER_FIGURE = {40: "fig3_fig4", 80: "fig5"}


def ramp_file(excitation_n: int, feed_mass_kg: float) -> str:
    return f"ramp_{int(excitation_n)}N_{feed_mass_kg:g}kg.json"


def parameter_set(values: Mapping[str, Any]) -> dict:
    """How ``values`` differ from Table 1 (the ParamSpec defaults) in the model, and the numerics
    used."""
    diff = {
        s.name: {"table1": s.default, "value": values[s.name]}
        for s in MODEL_PARAMS
        if values[s.name] != s.default
    }
    return {
        "table1": not diff,
        "differences": diff,
        "numerics": {s.name: values[s.name] for s in NUMERICS_PARAMS},
    }


def _json_safe(obj):
    if isinstance(obj, dict):
        return {str(k): _json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_json_safe(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, np.generic):
        return _json_safe(obj.item())
    return obj


def steady_amplitude_curve(
    records, excitation_n: int, feed_mass_kg: float, analysis: Mapping[str, Any]
):
    per_exc = analysis["excitations"].get(str(excitation_n), {})
    cont = summary.preferred_continuation(per_exc)
    if cont is None:
        return None
    for c in curves(records, excitation_n, cont, "trough_amplitude_m"):
        if abs(c.feed_mass_kg - feed_mass_kg) < 1e-9:
            return c.speed_rad_s, c.value
    return None


def linear_amplitude_curve(
    values, excitation_n: int, feed_mass_kg: float, lo: float, hi: float, n: int = 600
):
    w = np.linspace(max(lo, 1.0), hi, n)
    return w, np.array([linear_trough_amplitude(values, x, feed_mass_kg, excitation_n) for x in w])


def draw_figures(records, values, analysis, ramps, fig_dir: Path, label: str = "") -> list[Path]:
    """Every figure the records support, into ``fig_dir``; ``label`` tags titles and file names."""
    out = []
    tag = f"_{label}" if label else ""
    suffix = f" [{label}]" if label else ""
    lin = analysis["linear"]
    frahm_w = lin["frahm_rad_s"]
    load_series = []
    for exc_s, per_exc in analysis["excitations"].items():
        exc = int(exc_s)
        cont = summary.preferred_continuation(per_exc)
        # a meeting point of curves too coarse near the resonance is no point to mark
        meeting = (
            per_exc[cont].get("meeting_point")
            if cont and per_exc[cont]["band_speeds_per_mass"] >= summary.COARSE_SPEEDS
            else None
        )
        w2 = lin["by_feed_mass"][0]["second_resonance_rad_s"] if lin["by_feed_mass"] else math.nan
        marks = [
            (frahm_w, "Frahm", ":"),
            (
                w2,
                f"linear 2nd resonance ({lin['by_feed_mass'][0]['feed_mass_kg']:g} kg)"
                if lin["by_feed_mass"]
                else "",
                "--",
            ),
            (paper.ATTUNE_SPEED_RAD_S, "paper 166", "-."),
        ]
        name = PAPER_FIGURE.get(exc, "velocity")
        out.append(
            figures.velocity_figure(
                records,
                exc,
                fig_dir / f"{name}_velocity_{exc}N{tag}.png",
                f"Transport velocity vs speed, {exc} N (paper Fig. "
                f"{'3/4' if exc == 40 else '5'}){suffix}",
                marks,
                meeting,
            )
        )
        out.append(
            figures.amplitude_figure(
                records,
                exc,
                fig_dir / f"amplitude_{exc}N{tag}.png",
                f"Trough and eliminator amplitude vs speed, {exc} N{suffix}",
                marks,
            )
        )
        if cont:
            a = per_exc[cont]
            load_series.append(
                (
                    f"{exc} N at {paper.FIG9_SPEED_RAD_S:g} rad/s (paper's speed)",
                    a["feed_masses_kg"],
                    a["at_paper_speed"]["velocity_m_s"],
                    "-",
                )
            )
            if a.get("at_twin_speed"):
                load_series.append(
                    (
                        f"{exc} N at {a['at_twin_speed']['speed_rad_s']:.2f} rad/s (twin's "
                        "self-attuning)",
                        a["feed_masses_kg"],
                        a["at_twin_speed"]["velocity_m_s"],
                        "--",
                    )
                )
    if load_series:
        out.append(
            figures.load_figure(
                load_series,
                fig_dir / f"fig9_velocity_vs_load{tag}.png",
                f"Transport velocity vs load at fixed speed (paper Fig. 9){suffix}",
            )
        )
    for ramp in ramps:
        s = ramp["settings"]
        steady = steady_amplitude_curve(records, s["excitation_n"], s["feed_mass_kg"], analysis)
        # the linear response over everything shown: the ramp's range and the steady curve's
        speeds = [
            s["stop_rad_s"],
            s["start_rad_s"],
            *ramp["characteristic"]["speed_rad_s"],
            *(steady[0] if steady is not None else []),
        ]
        lo, hi = min(speeds), max(speeds)
        linear = linear_amplitude_curve(values, s["excitation_n"], s["feed_mass_kg"], lo, hi)
        where = f"{s['excitation_n']}N_{s['feed_mass_kg']:g}kg"
        out.append(
            figures.characteristic_figure(
                ramp,
                steady,
                linear,
                fig_dir / f"fig8_characteristic_{where}{tag}.png",
                f"Amplitude-frequency characteristic, {s['excitation_n']} N, "
                f"{s['feed_mass_kg']:g} kg (paper Fig. 8){suffix}",
            )
        )
    return out


def ramp_summary(ramp: dict) -> dict:
    ch = ramp["characteristic"]
    out = {
        k: ramp[k]
        for k in (
            "settings",
            "settled_before_ramp",
            "duration_s",
            "sweep_per_window_hz",
            "fft_resolution_hz",
            "wall_time_s",
        )
    }
    out["windows"] = len(ramp["windows"])
    out["accepted_windows"] = sum(w["accepted"] for w in ramp["windows"])
    if ch["speed_rad_s"]:
        k = int(np.argmax(ch["amplitude_m"]))
        out["peak_speed_rad_s"] = ch["speed_rad_s"][k]
        out["peak_amplitude_m"] = ch["amplitude_m"][k]
    return out


def keep_compact(directory: Path, dest: Path) -> None:
    """A compact copy of sweep ``directory`` in ``dest``: what a report needs to redraw every table
    and figure (summary.json, the points without the chains' end states, the ramps without their
    time traces), small enough to keep in the repository."""
    dest.mkdir(parents=True, exist_ok=True)
    (dest / SUMMARY_FILE).write_text((directory / SUMMARY_FILE).read_text())
    records = [
        {k: v for k, v in r.items() if k != "end_state"}
        for r in PointStore(directory).sorted_records()
    ]
    (dest / POINTS_FILE).write_text("".join(json.dumps(r) + "\n" for r in records))
    for p, doc in _readable_ramps(directory):
        ramp = {k: v for k, v in doc.items() if k != "trace"}
        (dest / p.name).write_text(json.dumps(ramp) + "\n")


def _readable_ramps(directory: Path) -> list[tuple[Path, dict]]:
    """The ramp files of ``directory`` that read as JSON (one cut short or not UTF-8 is none of a
    finished ramp's: the ramp is run again by a resumed sweep)."""
    out = []
    for p in sorted(directory.glob("ramp_*.json")):
        try:
            out.append((p, json.loads(p.read_bytes().decode("utf-8"))))
        except (OSError, ValueError):  # JSONDecodeError and UnicodeDecodeError are ValueErrors
            continue
    return out


def load_ramps(directory: Path) -> list[dict]:
    return [doc for _, doc in _readable_ramps(directory)]


def write_outputs(
    directory: str | Path, records, values, meta: Mapping[str, Any], draw: bool = True
) -> dict:
    """sweep.csv, summary.json and the figures of ``directory`` from ``records``; returns the
    summary."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    records = list(records)
    write_csv(records, directory / CSV_FILE)
    analysis = summary.analyse(records, values)
    ramps = load_ramps(directory)
    figs = draw_figures(records, values, analysis, ramps, directory) if draw and records else []
    doc = {
        "generated": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        **meta,
        "parameter_set": parameter_set(values),
        "sim_values": {s.name: values[s.name] for s in MODEL_PARAMS + NUMERICS_PARAMS},
        "points": len(records),
        "analysis": analysis,
        "ramps": [ramp_summary(r) for r in ramps],
        "figures": [p.name for p in figs],
    }
    doc = _json_safe(doc)
    (directory / SUMMARY_FILE).write_text(json.dumps(doc, indent=1) + "\n")
    return doc
