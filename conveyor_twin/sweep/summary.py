"""The numbers a sweep yields for SPEC §3: per excitation and continuation, the self-attuning
point, peaks, velocities at 165 rad/s and at the twin's own point (Fig. 9), synchronisation,
direction, and the Frahm point; plus the linear modes for the same parameters.

Pure functions of the stored records (and the sim parameters), shared by ``conveyor-twin sweep``
(DIR/summary.json) and ``conveyor-twin report``.
"""

from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np

from conveyor_twin.errors import ConfigError
from conveyor_twin.physics.modes import frahm_frequency, natural_modes
from conveyor_twin.physics.simulation import packed_parameters
from conveyor_twin.sweep import paper
from conveyor_twin.sweep.attune import curves, meeting_point, peak
from conveyor_twin.sweep.grid import DOWN, INDEPENDENT, UP

#: the speeds searched for the self-attuning point: around the second resonance
ATTUNE_BAND_RAD_S = (140.0, 190.0)
#: masses counted for the self-attuning claim at 40 N (the paper: "up to a mass exceeding 2 kg")
ATTUNE_MAX_MASS_KG = {40: 3.0, 80: 5.0}
#: fewer speeds than this per mass in the band: the curves are too coarse for a reliable meeting
#: point
COARSE_SPEEDS = 8
#: a point this close to the Frahm frequency counts as "at Frahm"
FRAHM_TOLERANCE_RAD_S = 3.0


def _finite(x) -> float | None:
    return float(x) if x is not None and math.isfinite(x) else None


def linear_modes(values: Mapping[str, Any], masses) -> dict:
    out = {
        "frahm_rad_s": frahm_frequency(packed_parameters(values)),
        "empty_machine": [],
        "by_feed_mass": [],
    }
    empty = natural_modes(packed_parameters(values, 1e-4), "none")
    out["empty_machine"] = [
        {"natural_frequency_rad_s": m.natural_frequency_rad_s, "damping_ratio": m.damping_ratio}
        for m in empty
    ]
    for m in masses:
        modes = natural_modes(packed_parameters(values, m), "vertical")
        rigid = natural_modes(packed_parameters(values, m), "rigid")
        out["by_feed_mass"].append(
            {
                "feed_mass_kg": m,
                "second_resonance_rad_s": modes[-1].natural_frequency_rad_s,
                "second_resonance_rigid_rad_s": rigid[-1].natural_frequency_rad_s,
                "second_damping_ratio": modes[-1].damping_ratio,
                "natural_frequencies_rad_s": [x.natural_frequency_rad_s for x in modes],
            }
        )
    return out


def continuations_present(records, excitation_n: int) -> list[str]:
    have = {r["continuation"] for r in records if int(r["excitation_n"]) == int(excitation_n)}
    return [c for c in (INDEPENDENT, UP, DOWN) if c in have]


def analyse_continuation(
    records, excitation_n: int, continuation: str, frahm_rad_s: float
) -> dict:
    sel = [
        r
        for r in records
        if int(r["excitation_n"]) == excitation_n and r["continuation"] == continuation
    ]
    ok = [r for r in sel if not r.get("error")]
    vel = curves(records, excitation_n, continuation)
    amp = curves(records, excitation_n, continuation, "trough_amplitude_m")
    tau = curves(records, excitation_n, continuation, "tau_amplitude_m")
    out: dict[str, Any] = {
        "points": len(sel),
        "errors": len(sel) - len(ok),
        "synchronised": sum(bool(r.get("synchronised")) for r in ok),
        "settled": sum(bool(r.get("settled")) for r in ok),
        "feed_masses_kg": [c.feed_mass_kg for c in vel],
        # how finely the resonance zone was sampled: the fewest speeds any mass has in the band
        "band_speeds_per_mass": min(
            (
                int(
                    np.sum(
                        (c.speed_rad_s >= ATTUNE_BAND_RAD_S[0])
                        & (c.speed_rad_s <= ATTUNE_BAND_RAD_S[1])
                    )
                )
                for c in vel
            ),
            default=0,
        ),
        "peaks": [],
        "meeting_point": None,
        "meeting_point_error": "",
        "at_paper_speed": {
            "speed_rad_s": paper.FIG9_SPEED_RAD_S,
            "velocity_m_s": [_finite(c.at(paper.FIG9_SPEED_RAD_S)) for c in vel],
        },
    }
    for cv, ca, ct in zip(vel, amp, tau):
        pv, pa, pt = peak(cv), peak(ca), peak(ct)
        out["peaks"].append(
            {
                "feed_mass_kg": cv.feed_mass_kg,
                "velocity_peak_speed_rad_s": pv.speed_rad_s,
                "velocity_peak_m_s": pv.value,
                "amplitude_peak_speed_rad_s": pa.speed_rad_s,
                "amplitude_peak_m": pa.value,
                "tau_peak_m": pt.value,
                "speed_range_rad_s": [float(cv.speed_rad_s[0]), float(cv.speed_rad_s[-1])],
            }
        )
    max_mass = ATTUNE_MAX_MASS_KG.get(excitation_n, math.inf)
    chosen = [c for c in vel if c.feed_mass_kg <= max_mass + 1e-9]
    for label, subset in (("meeting_point", chosen), ("meeting_point_all_masses", vel)):
        try:
            mp = meeting_point(subset, band=ATTUNE_BAND_RAD_S)
        except ConfigError as exc:
            out[label] = None
            out[label + "_error"] = str(exc)
            continue
        out[label] = {
            "speed_rad_s": mp.speed_rad_s,
            "velocity_m_s": mp.velocity_m_s,
            "spread_m_s": mp.spread_m_s,
            "coefficient_of_variation": mp.coefficient_of_variation,
            "feed_masses_kg": list(mp.feed_masses_kg),
            "velocities_m_s": list(mp.velocities_m_s),
            "searched_rad_s": list(mp.searched_rad_s),
        }
    if out["meeting_point"]:
        w = out["meeting_point"]["speed_rad_s"]
        out["at_twin_speed"] = {"speed_rad_s": w, "velocity_m_s": [_finite(c.at(w)) for c in vel]}
    # the motion's direction and shape wherever the trough visibly moves
    if ok:
        dirs = [
            r["trough_direction_deg"]
            for r in ok
            if r.get("synchronised") and r["trough_amplitude_m"] > 1e-5
        ]
        ratios = [
            r["trough_minor_to_major"]
            for r in ok
            if r.get("synchronised")
            and r["trough_amplitude_m"] > 1e-5
            and "trough_minor_to_major" in r
        ]
        out["direction_deg"] = (
            {
                "min": _finite(min(dirs)),
                "max": _finite(max(dirs)),
                "median": _finite(float(np.median(dirs))),
            }
            if dirs
            else {}
        )
        out["max_minor_to_major"] = _finite(max(ratios)) if ratios else None
        near = [r for r in ok if abs(r["speed_rad_s"] - frahm_rad_s) <= FRAHM_TOLERANCE_RAD_S]
        if near:
            r = min(near, key=lambda r: abs(r["speed_rad_s"] - frahm_rad_s))
            top = max(ok, key=lambda r: r["trough_amplitude_m"])
            out["frahm"] = {
                "speed_rad_s": r["speed_rad_s"],
                "feed_mass_kg": r["feed_mass_kg"],
                "trough_amplitude_m": r["trough_amplitude_m"],
                "transport_velocity_m_s": r["transport_velocity_m_s"],
                "tau_amplitude_m": r["tau_amplitude_m"],
                "max_trough_amplitude_m": top["trough_amplitude_m"],
            }
    return out


def analyse(records, values: Mapping[str, Any]) -> dict:
    """Everything per excitation and continuation, plus the linear modes of the masses swept."""
    records = list(records)
    masses = sorted({float(r["feed_mass_kg"]) for r in records})
    lin = linear_modes(values, masses or [0.3])
    out = {"linear": lin, "excitations": {}}
    for exc in sorted({int(r["excitation_n"]) for r in records}):
        out["excitations"][str(exc)] = {
            c: analyse_continuation(records, exc, c, lin["frahm_rad_s"])
            for c in continuations_present(records, exc)
        }
    return out


def preferred_continuation(per_exc: Mapping[str, Any]) -> str | None:
    """Which continuation speaks for an excitation: independent (as `steady`), else down, else
    up."""
    for c in (INDEPENDENT, DOWN, UP):
        if c in per_exc:
            return c
    return None
