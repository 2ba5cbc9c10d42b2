"""The points of a sweep: feed masses x synchronous speeds, run independently or as chains.

A point is fixed by excitation, feed mass, synchronous speed and how it is started:
``independent`` (pre-synchronised, then shot onto the periodic response, as ``conveyor-twin
steady``), or as part of a continuation chain ``up`` / ``down`` in speed, started from the previous
point's end state so that hysteresis near the resonance shows. A chain point also names its
predecessor: a stored point only counts as done when it was reached from the same predecessor.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from conveyor_twin.errors import ConfigError

INDEPENDENT, UP, DOWN = "independent", "up", "down"
MODES = {"independent": (INDEPENDENT,), "up": (UP,), "down": (DOWN,), "both": (UP, DOWN)}

#: speeds and masses are rounded to this many decimals, so 0.1 + 0.2 names the same point as 0.3
_DECIMALS = 9


def _number(text: str, what: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise ConfigError(f"{what} {text!r} is not a number") from None
    if not math.isfinite(v):
        raise ConfigError(f"{what} {text!r} is not finite")
    return v


def parse_speeds(text: str) -> list[float]:
    """``START:STOP:STEP`` (STOP included), a number, or a comma list of both; sorted, unique,
    rad/s."""
    speeds: set[float] = set()
    for item in text.split(","):
        item = item.strip()
        if not item:
            raise ConfigError(f"empty item in the speed list {text!r}")
        parts = item.split(":")
        if len(parts) == 1:
            speeds.add(round(_number(parts[0], "speed"), _DECIMALS))
            continue
        if len(parts) != 3:
            raise ConfigError(f"speed range {item!r} must be START:STOP:STEP")
        start, stop, step = (_number(p, "speed range value") for p in parts)
        if step <= 0.0 or stop < start:
            raise ConfigError(f"speed range {item!r} needs STEP > 0 and STOP >= START")
        n = int(math.floor((stop - start) / step + 1e-9))
        if n > 100000:
            raise ConfigError(
                f"speed range {item!r} has {n + 1} points; at most 100001 are allowed"
            )
        speeds.update(round(start + i * step, _DECIMALS) for i in range(n + 1))
    out = sorted(speeds)
    if out[0] <= 0.0:
        raise ConfigError(f"synchronous speeds must be > 0 rad/s, got {out[0]:g}")
    return out


def parse_masses(text: str) -> list[float]:
    """A comma list of feed masses, kg (> 0); sorted, unique."""
    items = [t.strip() for t in text.split(",")]
    if not any(items):
        raise ConfigError(f"no feed mass in {text!r}")
    if not all(items):
        raise ConfigError(f"empty item in the feed mass list {text!r}")
    masses = sorted({round(_number(t, "feed mass"), _DECIMALS) for t in items})
    if masses[0] <= 0.0:
        raise ConfigError(f"feed masses must be > 0 kg, got {masses[0]:g}")
    return masses


@dataclass(frozen=True)
class PointSpec:
    excitation_n: int
    feed_mass_kg: float
    omega_ss_rad_s: float
    continuation: str = INDEPENDENT
    #: synchronous speed of the chain's previous point (None: the chain's first point, or
    #: independent)
    previous_omega_ss_rad_s: float | None = None

    @property
    def key(self) -> str:
        return point_key(
            self.excitation_n, self.feed_mass_kg, self.omega_ss_rad_s, self.continuation
        )


def point_key(
    excitation_n: int, feed_mass_kg: float, omega_ss_rad_s: float, continuation: str
) -> str:
    m, w = round(feed_mass_kg, _DECIMALS), round(omega_ss_rad_s, _DECIMALS)
    return f"{int(excitation_n)}N/{m:g}kg/{w:.9g}/{continuation}"


def build_chains(excitations, masses, speeds, mode: str) -> list[list[PointSpec]]:
    """The grid as chains: one single-point chain per independent point, or one chain per
    (excitation, mass, direction) in the order the speed is changed."""
    if mode not in MODES:
        raise ConfigError(f"sweep mode {mode!r}; allowed: {', '.join(MODES)}")
    chains: list[list[PointSpec]] = []
    for exc in excitations:
        for m in masses:
            for cont in MODES[mode]:
                if cont == INDEPENDENT:
                    chains.extend([PointSpec(exc, m, w)] for w in speeds)
                    continue
                order = speeds if cont == UP else list(reversed(speeds))
                chain, prev = [], None
                for w in order:
                    chain.append(PointSpec(exc, m, w, cont, prev))
                    prev = w
                chains.append(chain)
    return chains
