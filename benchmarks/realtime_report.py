"""benchmarks/realtime.py's report: which code it measured, the report as lines of text (without
--json), and the medians of several runs (--runs)."""

from __future__ import annotations

import statistics
import subprocess
from pathlib import Path

#: the figures whose median over runs is reported (from each run's report)
MEDIAN_FIGURES = ("real_time_factor", "twin_cpu_cores")
#: the estimates whose median over runs is reported (each run's own median)
MEDIAN_ESTIMATES = ("frequency_hz", "amplitude_m", "direction_deg", "transport_velocity_m_s")


def code_ran(root: Path, children: dict) -> dict:
    """Which code the nodes (psutil processes by name) ran: started with ``python -m`` in
    ``root``, they import conveyor_twin from there whatever PYTHONPATH says (their working
    directories show it), at this commit."""
    described = subprocess.run(
        ["git", "-C", str(root), "describe", "--always", "--dirty"],
        capture_output=True,
        text=True,
        check=False,
    )
    return {
        "package_dir": str(root / "conveyor_twin"),
        "nodes_cwd": sorted({p.cwd() for p in children.values()}),
        "commit": described.stdout.strip() or None,
    }


def print_report(r: dict) -> None:
    """Print the report ``r`` of realtime.main (its JSON object) as six lines."""
    print(
        f"{r['duration_s']:.0f} s wall, {r['sim_time_advanced_s']:.2f} s simulated: "
        f"real-time factor {r['real_time_factor']:.4f} (per 10 s: "
        f"{', '.join(f'{v:.3f}' for v in r['real_time_factor_per_10s'])})"
    )
    print(
        f"lag behind the wall clock: {r['lag_end_s']:+.3f} s at the end, "
        f"trend {r['lag_trend_s_per_s']:+.5f} s/s; "
        f"sim_node: {r['sim_chunk_overruns']} chunk overruns, "
        f"schedule slipped {r['sim_schedule_slipped_s']:.2f} s"
    )
    print(
        f"camera record restarts in the window: {r['camera_record_restarts']}; motor supply "
        f"losses {r['motor_supply_losses']} (the sim waited for the drive "
        f"{r['sim_drive_waits']} times, {r['sim_drive_wait_s']:.3f} s); estimates "
        f"{r['estimates_after_s']} s after the "
        f"setpoint (median, std): frequency "
        f"{r['frequency_hz']}, amplitude {r['amplitude_m']}, direction {r['direction_deg']}, "
        f"transport velocity {r['transport_velocity_m_s']}"
    )
    print(
        f"CPU (cores): twin {r['twin_cpu_cores']:.2f}: "
        + ", ".join(f"{k} {v:.2f}" for k, v in r["cpu_cores"].items())
        + f"; machine {r['machine_cores']} cores, load average {r['load_average_1min']}"
    )
    print(f"CPU core-seconds per simulated second: {r['cpu_core_s_per_sim_s']}")
    code = r["code"]
    print(f"code: {code['package_dir']} at {code['commit']} (nodes in {code['nodes_cwd']})")


def median_of(reports: list[dict]) -> dict:
    """The medians over ``reports`` (one per run) of the real-time factor, the CPU of the twin and
    of each node, and the estimates, with the range of the first two; the camera restarts of all
    runs together (None if a run had no camera report)."""
    out = {"runs": len(reports)}
    for key in MEDIAN_FIGURES:
        values = [r[key] for r in reports]
        out[key] = statistics.median(values)
        out[f"{key}_range"] = [min(values), max(values)]
    out["cpu_cores"] = {
        name: statistics.median(r["cpu_cores"][name] for r in reports)
        for name in reports[0]["cpu_cores"]
    }
    for key in MEDIAN_ESTIMATES:
        values = [r[key]["median"] for r in reports if r[key] is not None]
        out[key] = statistics.median(values) if values else None
    restarts = [r["camera_record_restarts"] for r in reports]
    out["camera_record_restarts"] = None if None in restarts else sum(restarts)
    return out


def _figure(value: float | None) -> str:
    return "none" if value is None else f"{value:.6g}"


def print_median(m: dict) -> None:
    """Print the medians ``m`` (:func:`median_of`) as one line."""
    lo, hi = m["real_time_factor_range"]
    c_lo, c_hi = m["twin_cpu_cores_range"]
    print(
        f"median of {m['runs']} runs: real-time factor {m['real_time_factor']:.4f} "
        f"({lo:.4f}-{hi:.4f}), twin {m['twin_cpu_cores']:.3f} cores ({c_lo:.3f}-{c_hi:.3f}): "
        + ", ".join(f"{k} {v:.3f}" for k, v in m["cpu_cores"].items())
        + f"; camera record restarts {m['camera_record_restarts']}; amplitude "
        f"{_figure(m['amplitude_m'])} m, transport velocity "
        f"{_figure(m['transport_velocity_m_s'])} m/s"
    )
