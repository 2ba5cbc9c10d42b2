"""What the curves say: peaks, values at a speed, and the self-attuning point.

The paper's claim (Figs. 3-4): the velocity-vs-speed curves of different feed masses meet at one
speed (166 rad/s there) at one velocity (0.35 m/s). The twin's resonance sits a few rad/s lower
than the paper's, so its meeting point is searched for, not read off at 166: the speed, within
the speeds every curve covers and where the mean velocity is substantial, at which the velocities
of the masses are closest (smallest max - min).

A curve is one feed mass' points of one continuation (independent, up or down), on the measured
speed axis (the actual vibrator speed, as in the paper), points that failed or did not
synchronise left out.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from conveyor_twin.errors import ConfigError


@dataclass(frozen=True)
class Curve:
    feed_mass_kg: float
    speed_rad_s: np.ndarray  # ascending
    value: np.ndarray

    def at(self, speed: float) -> float:
        """Linear interpolation at ``speed``; NaN outside the measured speeds."""
        if len(self.speed_rad_s) == 0 or not self.speed_rad_s[0] <= speed <= self.speed_rad_s[-1]:
            return math.nan
        return float(np.interp(speed, self.speed_rad_s, self.value))


def curves(
    records, excitation_n: int, continuation: str, quantity: str = "transport_velocity_m_s"
) -> list[Curve]:
    """One curve per feed mass (ascending), from the usable points of one excitation and
    continuation."""
    by_mass: dict[float, list[tuple[float, float]]] = {}
    for r in records:
        if (
            int(r["excitation_n"]) != int(excitation_n)
            or r["continuation"] != continuation
            or r.get("error")
            or not r.get("synchronised")
        ):
            continue
        s, v = r["speed_rad_s"], r[quantity]
        if math.isfinite(s) and math.isfinite(v):
            by_mass.setdefault(float(r["feed_mass_kg"]), []).append((s, v))
    out = []
    for m in sorted(by_mass):
        pts = sorted(by_mass[m])
        out.append(Curve(m, np.array([p[0] for p in pts]), np.array([p[1] for p in pts])))
    return out


@dataclass(frozen=True)
class Peak:
    feed_mass_kg: float
    speed_rad_s: float
    value: float


def peak(curve: Curve) -> Peak:
    """The curve's maximum, refined by a parabola through the top point and its neighbours."""
    s, v = curve.speed_rad_s, curve.value
    if len(s) == 0:
        return Peak(curve.feed_mass_kg, math.nan, math.nan)
    k = int(np.argmax(v))
    if 0 < k < len(s) - 1:
        x0, x1, x2 = s[k - 1 : k + 2]
        y0, y1, y2 = v[k - 1 : k + 2]
        # vertex of the parabola through three (unevenly spaced) points
        d = (x0 - x1) * (x0 - x2) * (x1 - x2)
        a = (x2 * (y1 - y0) + x1 * (y0 - y2) + x0 * (y2 - y1)) / d
        b = (x2 * x2 * (y0 - y1) + x1 * x1 * (y2 - y0) + x0 * x0 * (y1 - y2)) / d
        c = (x1 * x2 * (x1 - x2) * y0 + x2 * x0 * (x2 - x0) * y1 + x0 * x1 * (x0 - x1) * y2) / d
        if a < 0.0:
            xv = -b / (2.0 * a)
            if x0 <= xv <= x2:
                return Peak(curve.feed_mass_kg, float(xv), float(c - b * b / (4.0 * a)))
    return Peak(curve.feed_mass_kg, float(s[k]), float(v[k]))


@dataclass(frozen=True)
class MeetingPoint:
    """Where the curves of the masses are closest."""

    speed_rad_s: float
    #: mean velocity of the masses there
    velocity_m_s: float
    #: max - min of the masses' velocities there
    spread_m_s: float
    #: standard deviation / mean there
    coefficient_of_variation: float
    feed_masses_kg: tuple[float, ...]
    velocities_m_s: tuple[float, ...]
    #: the speeds searched (every curve covers them and the mean velocity is substantial there)
    searched_rad_s: tuple[float, float]


def meeting_point(
    curve_list: list[Curve],
    min_fraction: float = 0.5,
    band: tuple[float, float] | None = None,
    resolution_rad_s: float = 0.01,
) -> MeetingPoint:
    """The speed where the masses' values are closest (smallest max - min).

    Searched on a fine grid over the speeds every curve covers (optionally only within ``band``),
    where the mean over the masses is at least ``min_fraction`` of its own maximum there, so that
    the flat ends where nothing moves do not count as a meeting.
    """
    if len(curve_list) < 2:
        raise ConfigError("the self-attuning point needs the curves of at least two feed masses")
    lo = max(c.speed_rad_s[0] for c in curve_list if len(c.speed_rad_s))
    hi = min(c.speed_rad_s[-1] for c in curve_list if len(c.speed_rad_s))
    if band is not None:
        lo, hi = max(lo, band[0]), min(hi, band[1])
    if not hi > lo:
        raise ConfigError("the curves of the feed masses share no range of speed")
    grid = np.arange(lo, hi + 0.5 * resolution_rad_s, resolution_rad_s)
    grid = grid[grid <= hi]
    vals = np.array([np.interp(grid, c.speed_rad_s, c.value) for c in curve_list])
    mean = vals.mean(axis=0)
    substantial = mean >= min_fraction * mean.max()
    spread = np.where(substantial, vals.max(axis=0) - vals.min(axis=0), np.inf)
    # ties (curves crossing exactly over a stretch): take the middle of the best stretch
    best = np.flatnonzero(spread <= spread.min() + 1e-15)
    k = int(best[len(best) // 2])
    v = vals[:, k]
    cv = float(v.std() / v.mean()) if v.mean() != 0.0 else math.inf
    return MeetingPoint(
        float(grid[k]),
        float(mean[k]),
        float(spread[k]),
        cv,
        tuple(c.feed_mass_kg for c in curve_list),
        tuple(float(x) for x in v),
        (float(grid[substantial][0]), float(grid[substantial][-1])),
    )
