"""What a headless run leaves behind: summary.json, the CSV time series and the PNG of it."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from conveyor_twin.errors import ConfigError
from conveyor_twin.output_files import check_writable
from conveyor_twin.runner.playback import RunResult

SUMMARY = "summary.json"
SERIES = "series.csv"
FIGURE = "signals.png"


def prepare_directory(out: str | Path, overwrite: bool) -> Path:
    """The output directory, created; an existing non-empty one only with ``overwrite``."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out {out}: exists and is not a directory")
    if out.is_dir() and any(out.iterdir()) and not overwrite:
        raise ConfigError(
            f"--out {out}: the directory is not empty; pass --overwrite to replace its run files"
        )
    check_writable(out, directory=True)  # before the run, whose results are saved at its end
    out.mkdir(parents=True, exist_ok=True)
    return out


def _clean(value: Any) -> Any:
    """JSON without NaN: a number that is not finite is null."""
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    if isinstance(value, (np.floating, float)):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.bool_):
        return bool(value)
    return value


def summary(result: RunResult, command: list[str]) -> dict:
    sc = result.scenario
    return _clean(
        {
            "scenario": sc.name,
            "file": sc.path,
            "description": sc.description,
            "passed": result.passed,
            "error": result.error or None,
            "command": command,
            "phases": result.phases,
            "waits": result.waits,
            "expectations": result.expectations,
            "simulated_s": result.simulated_s,
            "wall_time_s": result.wall_s,
            "real_time_factor": result.simulated_s / result.wall_s if result.wall_s > 0 else None,
            "settings": result.settings,
            "files": {"series": SERIES, "figure": FIGURE},
        }
    )


def write_all(result: RunResult, out: Path, command: list[str]) -> dict:
    doc = summary(result, command)
    (out / SUMMARY).write_text(json.dumps(doc, indent=2) + "\n")
    write_series(result.series, out / SERIES)
    plot(result, out / FIGURE)
    return doc


def write_series(series: dict[str, np.ndarray], path: Path) -> None:
    keys = list(series)
    with open(path, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(keys)
        if keys:
            for row in zip(*(series[k] for k in keys)):
                writer.writerow([f"{v:.9g}" for v in row])


def plot(result: RunResult, path: Path) -> None:
    """The standard signals against simulation time, one panel each, phases shaded."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    s = result.series
    panels = [
        ("drive output, Hz", [("drive_output_hz", "output frequency")]),
        (
            "vibrator speed, rad/s",
            [
                ("vibrator_1_speed_rad_s", "vibrator 1"),
                ("vibrator_2_speed_rad_s", "vibrator 2"),
                ("synchronous_speed_rad_s", "synchronous"),
            ],
        ),
        (
            "trough amplitude, mm",
            [("trough_amplitude_m", "whole periods"), ("camera_amplitude_m", "camera")],
        ),
        (
            "trough direction, deg",
            [("trough_direction_deg", "whole periods"), ("camera_direction_deg", "camera")],
        ),
        ("eliminator tau, mm", [("tau_m", "tau")]),
        (
            "transport velocity, m/s",
            [
                ("transport_velocity_m_s", "whole periods"),
                ("camera_transport_velocity_m_s", "camera"),
            ],
        ),
        ("feed mass, kg", [("feed_mass_kg", "feed mass")]),
    ]
    fig, axes = plt.subplots(len(panels), 1, figsize=(10, 2.0 * len(panels)), sharex=True)
    t = s.get("t_s", np.empty(0))
    stroke = result.settings.get("eliminator_stroke_m")
    for ax, (label, lines) in zip(axes, panels):
        for key, name in lines:
            if key in s:
                scale = 1e3 if label.endswith("mm") else 1.0
                ax.plot(t, s[key] * scale, lw=0.8, label=name)
        if label.startswith("eliminator") and stroke:
            for sign in (1, -1):
                ax.axhline(sign * stroke * 1e3, color="red", lw=0.8, ls="--")
        for ph in result.phases:
            ax.axvspan(ph["simulation_from_s"], ph["simulation_to_s"], color="0.9", zorder=0)
        ax.set_ylabel(label, fontsize=8)
        ax.grid(True, lw=0.3)
        if len(lines) > 1:
            ax.legend(fontsize=7, loc="upper right")
    axes[-1].set_xlabel("simulation time, s")
    verdict = "passed" if result.passed else "FAILED"
    fig.suptitle(f"{result.scenario.name} ({verdict}); shaded: phases", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
