"""The verdicts on SPEC §3's claims: twin against paper, with the thresholds named below.

test_claims.py checks each verdict at its threshold's edge; claims.py states the claims and their
reasons around these verdicts, report.py renders them.
"""

from __future__ import annotations

from conveyor_twin.sweep import paper

AGREES, DIFFERS, INDICATIVE, NOT_MEASURED = "agrees", "differs", "indicative", "not measured"
#: the self-attuning point agrees in speed within this
ATTUNE_SPEED_TOLERANCE_RAD_S = 1.0
#: ... and in velocity within this fraction of the paper's 0.35 m/s
ATTUNE_VELOCITY_TOLERANCE = 0.15
#: the resonance peaks (light feed, and its shift to 4 kg) agree within this
PEAK_TOLERANCE_RAD_S = 1.0
#: the linear analysis of Table 1 is "the same model" within this
LINEAR_TOLERANCE_RAD_S = 0.5
#: the trough "falls to ~0" at Frahm: below this fraction of the sweep's largest amplitude
FRAHM_AMPLITUDE_FRACTION = 0.01
#: "at ~30 deg": every synchronised point's direction within this of the paper's
DIRECTION_TOLERANCE_DEG = 3.0
#: "rectilinear": the motion ellipse's minor/major axis ratio at most this
RECTILINEAR_MAX_MINOR_TO_MAJOR = 0.05
#: the ramp-down's camera peak agrees with the steady-state peak within this
RAMP_PEAK_TOLERANCE_RAD_S = 1.0


def attune_verdict(speed_rad_s: float, velocity_m_s: float) -> str:
    speed_ok = abs(speed_rad_s - paper.ATTUNE_SPEED_RAD_S) <= ATTUNE_SPEED_TOLERANCE_RAD_S
    velocity_ok = abs(velocity_m_s / paper.ATTUNE_VELOCITY_M_S - 1.0) <= ATTUNE_VELOCITY_TOLERANCE
    return AGREES if speed_ok and velocity_ok else DIFFERS


def peak_verdict(light_rad_s: float, shift_rad_s: float) -> str:
    paper_shift = paper.PEAK_LIGHT_RAD_S - paper.PEAK_HEAVY_RAD_S
    ok = (
        abs(light_rad_s - paper.PEAK_LIGHT_RAD_S) <= PEAK_TOLERANCE_RAD_S
        and abs(shift_rad_s - paper_shift) <= PEAK_TOLERANCE_RAD_S
    )
    return AGREES if ok else DIFFERS


def linear_verdict(empty_rad_s: float) -> str:
    ok = abs(empty_rad_s - paper.SPEC_LINEAR_EMPTY_RAD_S) < LINEAR_TOLERANCE_RAD_S
    return AGREES if ok else DIFFERS


def fig9_verdict(velocities_m_s: list[float]) -> str:
    if not velocities_m_s:
        return NOT_MEASURED
    ok = all(
        abs(v / paper.ATTUNE_VELOCITY_M_S - 1.0) <= ATTUNE_VELOCITY_TOLERANCE
        for v in velocities_m_s
    )
    return AGREES if ok else DIFFERS


def synchronisation_verdict(analyses: list[dict]) -> str:
    """Every point synchronised, along ~30 deg and rectilinear, in every continuation given."""
    if not analyses:
        return NOT_MEASURED
    for a in analyses:
        d = a.get("direction_deg") or {}
        ratio = a.get("max_minor_to_major")
        if (
            a["synchronised"] < a["points"] - a["errors"]
            or not d
            or ratio is None
            or max(
                abs(d["min"] - paper.VIBRATION_DIRECTION_DEG),
                abs(d["max"] - paper.VIBRATION_DIRECTION_DEG),
            )
            > DIRECTION_TOLERANCE_DEG
            or ratio > RECTILINEAR_MAX_MINOR_TO_MAJOR
        ):
            return DIFFERS
    return AGREES


def frahm_verdict(frahm_points: list[dict]) -> str:
    if not frahm_points:
        return NOT_MEASURED
    ok = all(
        f["trough_amplitude_m"] < FRAHM_AMPLITUDE_FRACTION * f["max_trough_amplitude_m"]
        for f in frahm_points
    )
    return AGREES if ok else DIFFERS


def ramp_verdict(ramp_peak_rad_s: float | None, steady_peak_rad_s: float | None) -> str:
    if ramp_peak_rad_s is None or steady_peak_rad_s is None:
        return NOT_MEASURED
    ok = abs(ramp_peak_rad_s - steady_peak_rad_s) <= RAMP_PEAK_TOLERANCE_RAD_S
    return AGREES if ok else DIFFERS
