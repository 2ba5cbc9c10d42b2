"""One claim of SPEC §3 as a record (statement, figures, verdict, reason), and what its texts use:
the numbers as shown, and the lookups in a parameter set's analysis (summary.py)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from conveyor_twin.sweep import summary as S
from conveyor_twin.sweep.parameter_sets import ParameterSet


@dataclass(frozen=True)
class Claim:
    statement: str  # the claim, as SPEC §3 / the paper states it
    paper: str  # the paper's figure
    twin: str  # the twin's figure
    difference: str  # twin minus paper, where a number can say it
    verdict: str  # AGREES, DIFFERS, INDICATIVE (too coarse a sweep) or NOT_MEASURED
    reason: str  # why they differ, or a remark


def format_value(x, fmt=".2f", unit="") -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "n/a"
    return f"{x:{fmt}}{(' ' + unit) if unit else ''}"


def percent_difference(a, b) -> str:
    if a is None or b is None or not (math.isfinite(a) and math.isfinite(b)) or b == 0:
        return "n/a"
    return f"{(a / b - 1.0) * 100:+.0f} %"


def main_continuation(ps: ParameterSet, exc: int) -> tuple[str | None, dict | None]:
    """The continuation that speaks for excitation ``exc`` and its analysis (None: not swept)."""
    per = ps.analysis["excitations"].get(str(exc), {})
    c = S.preferred_continuation(per)
    return c, (per[c] if c else None)


def peak_of(a: dict, mass: float) -> dict | None:
    for p in a["peaks"]:
        if abs(p["feed_mass_kg"] - mass) < 1e-9:
            return p
    return None


def coarse(a: dict) -> bool:
    """Too few speeds per mass in the resonance band for a reliable meeting point or peak."""
    return a["band_speeds_per_mass"] < S.COARSE_SPEEDS


def coarse_note(a: dict) -> str:
    n = a["band_speeds_per_mass"]
    return (
        f"— COARSE: only {n} speed{'s' if n != 1 else ''} per mass in "
        f"{S.ATTUNE_BAND_RAD_S[0]:g}-{S.ATTUNE_BAND_RAD_S[1]:g} rad/s, indicative only"
    )
