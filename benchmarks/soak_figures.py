"""The figures of benchmarks/soak.py from what its probe collected: memory growth, real-time
factor per minute, and the drive's output against its ramps (the shipped drive's)."""

from __future__ import annotations

import math

import numpy as np

POLE_PAIRS = 2
MAX_HZ, ACCEL_S, DECEL_S = 60.0, 10.0, 10.0  # the shipped drive
#: slack on the ramp check: stamps are rounded to the ns and the drive steps on whole ticks
RAMP_TOLERANCE = 1e-6


def rss_slopes(samples: dict[str, list[tuple[float, float]]]) -> dict[str, dict[str, float]]:
    """Each node's last RSS and the slope of a straight line through its (s, bytes) samples."""
    out = {}
    for name, pts in samples.items():
        pts = pts[len(pts) // 5 :]  # after the start-up (JIT, first allocations)
        if len(pts) < 3:
            continue
        t, rss = np.array(pts).T
        slope = np.polyfit(t / 60.0, rss / 1024.0, 1)[0]
        out[name] = {
            "rss_mib_end": round(float(rss[-1]) / 2**20, 1),
            "rss_slope_kib_per_min": round(float(slope), 1),
        }
    return out


def rtf_per_minute(clock: list[tuple[float, float]], t0: float, t1: float) -> list[float]:
    """Simulated over wall time in each whole minute of (wall s, sim s) samples in [t0, t1]."""
    out = []
    pts = np.array([c for c in clock if t0 <= c[0] <= t1])
    start = t0
    while start + 60.0 <= t1 + 1e-9 and len(pts):
        seg = pts[(pts[:, 0] >= start) & (pts[:, 0] <= start + 60.0)]
        if len(seg) > 1:
            out.append(round(float((seg[-1, 1] - seg[0, 1]) / (seg[-1, 0] - seg[0, 0])), 4))
        start += 60.0
    if not out and len(pts) > 1:  # a run shorter than a minute: its one figure
        out.append(round(float((pts[-1, 1] - pts[0, 1]) / (pts[-1, 0] - pts[0, 0])), 4))
    return out


def ramp_check(supply: list[tuple[float, float]]) -> dict[str, float]:
    """Largest output-frequency rate between consecutive supply samples, against the ramps."""
    s = sorted(set(supply))
    t = np.array([p[0] for p in s])
    f = np.array([p[1] for p in s]) * POLE_PAIRS / (2 * math.pi)
    dt, df = np.diff(t), np.diff(f)
    limit_up, limit_down = MAX_HZ / ACCEL_S, MAX_HZ / DECEL_S
    ok = dt > 0
    rising = df[ok] / dt[ok]
    worst_up = float(rising.max()) if rising.size else 0.0
    worst_down = float(-rising.min()) if rising.size else 0.0
    broken = int(
        np.sum(df[ok] > limit_up * dt[ok] * (1 + RAMP_TOLERANCE) + 1e-9)
        + np.sum(-df[ok] > limit_down * dt[ok] * (1 + RAMP_TOLERANCE) + 1e-9)
        + np.sum(np.abs(df[~ok]) > 1e-9)
    )  # a change without simulation time passing
    return {
        "samples": int(len(s)),
        "max_rise_hz_s": round(worst_up, 4),
        "max_fall_hz_s": round(worst_down, 4),
        "limit_rise_hz_s": limit_up,
        "limit_fall_hz_s": limit_down,
        "violations": broken,
    }
