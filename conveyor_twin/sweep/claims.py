"""Each claim of SPEC §3 as an object: the paper's figure, the twin's, a verdict and its reason.

The verdicts follow the thresholds named below (test_claims.py checks each at its edge); the
texts are what docs/validation.md shows (report.py renders them, it judges nothing). Every
number comes from a parameter set's stored points (parameter_sets.py, summary.py) or the linear
model of its parameters; the reasons name the measured cause of a difference.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from conveyor_twin.sweep import paper
from conveyor_twin.sweep import summary as S
from conveyor_twin.sweep.calibration import second_resonance
from conveyor_twin.sweep.outputs import ramp_summary
from conveyor_twin.sweep.parameter_sets import ParameterSet

AGREES, DIFFERS, INDICATIVE, NOT_MEASURED = "agrees", "differs", "indicative", "not measured"

#: the light feed at which the claims evaluate the linear model (the sweeps' lightest mass)
LIGHT_FEED_KG = 0.3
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


def _pct(a, b) -> str:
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


def _attune_claims(ps: ParameterSet, resonance_reason: str) -> list[Claim]:
    out = []
    paper_text = f"{paper.ATTUNE_SPEED_RAD_S:g} rad/s, {paper.ATTUNE_VELOCITY_M_S:g} m/s"
    for exc, claim, masses_text in (
        (
            40,
            "40 N: ~0.35 m/s at ~166 rad/s, nearly independent of feed mass up to > 2 kg "
            "(Figs. 3, 4)",
            "<= 3 kg",
        ),
        (80, "80 N: ~0.35 m/s held up to ~5 kg (Fig. 5)", "<= 5 kg"),
    ):
        cont, a = main_continuation(ps, exc)
        if a is None:
            out.append(Claim(claim, paper_text, f"not swept at {exc} N", "", NOT_MEASURED, ""))
            continue
        mp = a.get("meeting_point")
        if not mp:
            out.append(
                Claim(
                    claim,
                    paper_text,
                    f"no meeting point ({a.get('meeting_point_error', '')})",
                    "",
                    NOT_MEASURED,
                    "",
                )
            )
            continue
        twin = (
            f"curves of {', '.join(f'{m:g}' for m in mp['feed_masses_kg'])} kg closest at "
            f"**{mp['speed_rad_s']:.2f} rad/s**: **{mp['velocity_m_s']:.3f} m/s**, spread "
            f"(max-min) {mp['spread_m_s']:.3f} m/s, CV "
            f"{mp['coefficient_of_variation'] * 100:.1f} % ({cont})"
        )
        diff = (
            f"{mp['speed_rad_s'] - paper.ATTUNE_SPEED_RAD_S:+.2f} rad/s; velocity "
            f"{_pct(mp['velocity_m_s'], paper.ATTUNE_VELOCITY_M_S)}"
        )
        if coarse(a):
            twin += " " + coarse_note(a)
            verdict = INDICATIVE
            why = "the sweep is too coarse near the resonance to locate the meeting point"
        else:
            verdict = attune_verdict(mp["speed_rad_s"], mp["velocity_m_s"])
            speed_off = (
                abs(mp["speed_rad_s"] - paper.ATTUNE_SPEED_RAD_S) > ATTUNE_SPEED_TOLERANCE_RAD_S
            )
            why = resonance_reason if speed_off else "agrees in speed"
            off = abs(mp["velocity_m_s"] / paper.ATTUNE_VELOCITY_M_S - 1.0)
            if off > ATTUNE_VELOCITY_TOLERANCE:
                why += (
                    "; the common velocity follows the trough amplitude there, which Table "
                    "1's damping and the feed model set (nothing was tuned to 0.35 m/s)"
                )
        out.append(Claim(claim + f" [masses {masses_text}]", paper_text, twin, diff, verdict, why))
    return out


def _peak_claim(ps: ParameterSet, resonance_reason: str) -> list[Claim]:
    cont, a = main_continuation(ps, 40)
    if a is None or len(a["peaks"]) < 2:
        return []
    light = min(a["peaks"], key=lambda p: p["feed_mass_kg"])
    heavy = peak_of(a, paper.PEAK_HEAVY_FEED_KG) or max(
        a["peaks"], key=lambda p: p["feed_mass_kg"]
    )
    w_light, w_heavy = light["velocity_peak_speed_rad_s"], heavy["velocity_peak_speed_rad_s"]
    twin = (
        f"velocity peak {w_light:.2f} rad/s at {light['feed_mass_kg']:g} kg, "
        f"{w_heavy:.2f} rad/s at {heavy['feed_mass_kg']:g} kg "
        f"(linear: {second_resonance(ps.values, light['feed_mass_kg']):.2f} / "
        f"{second_resonance(ps.values, heavy['feed_mass_kg']):.2f})"
    )
    shift = w_light - w_heavy
    diff = (
        f"light {w_light - paper.PEAK_LIGHT_RAD_S:+.2f} rad/s; "
        f"shift {shift:.2f} rad/s vs the paper's "
        f"{paper.PEAK_LIGHT_RAD_S - paper.PEAK_HEAVY_RAD_S:g}"
    )
    linear_shift = second_resonance(ps.values, LIGHT_FEED_KG) - second_resonance(
        ps.values, paper.PEAK_HEAVY_FEED_KG
    )
    why = (
        resonance_reason + "; with 1/4 of the feed joining the resonating mass (SPEC §2 "
        f"coupling) Table 1 moves the linear resonance by only {linear_shift:.2f} rad/s from "
        "0.3 to 4 kg, so the paper's 4 rad/s shift is larger than the model's mass ratios give "
        "(see the calibration section)"
    )
    stroke = ps.values["eliminator_stroke_m"]
    if light["tau_peak_m"] > stroke and not ps.values["eliminator_stop_enabled"]:
        why += (
            f"; at the peak the eliminator swings {light['tau_peak_m'] * 1e3:.1f} mm, beyond "
            f"the real {stroke * 1e3:g} mm stroke: the end stop (sweep --eliminator-stop) is "
            "off here, and the paper notes that the stop flattens the light-feed resonance"
        )
    verdict = peak_verdict(w_light, shift)
    if coarse(a):
        twin += " " + coarse_note(a)
        verdict = INDICATIVE
    return [
        Claim(
            "Peak at ~167 rad/s for small feed, moving down to ~163 rad/s at 4 kg (Fig. 4)",
            f"{paper.PEAK_LIGHT_RAD_S:g} -> {paper.PEAK_HEAVY_RAD_S:g} rad/s",
            twin,
            diff,
            verdict,
            why,
        )
    ]


def _linear_claim(ps: ParameterSet) -> Claim:
    empty = ps.analysis["linear"]["empty_machine"][-1]
    w = empty["natural_frequency_rad_s"]
    verdict = linear_verdict(w)
    return Claim(
        "Linear analysis of Table 1: second natural frequency of the empty machine ~162.5 rad/s",
        f"{paper.SPEC_LINEAR_EMPTY_RAD_S:g} rad/s",
        f"{w:.2f} rad/s (damping ratio {empty['damping_ratio']:.4f})",
        f"{w - paper.SPEC_LINEAR_EMPTY_RAD_S:+.2f} rad/s",
        verdict,
        "same model" if verdict == AGREES else "parameters differ from Table 1",
    )


def _fig9_claim(ps: ParameterSet, w2_light: float) -> list[Claim]:
    texts, velocities = [], []
    for exc in (40, 80):
        _, a = main_continuation(ps, exc)
        if a is None:
            continue
        v = [x for x in a["at_paper_speed"]["velocity_m_s"] if x is not None]
        velocities += v
        if v:
            texts.append(f"{exc} N: {min(v):.3f}-{max(v):.3f} m/s over {len(v)} masses")
        else:
            texts.append(f"{exc} N: {paper.FIG9_SPEED_RAD_S:g} rad/s outside the measured speeds")
    if not texts:
        return []
    reason = (
        f"{paper.FIG9_SPEED_RAD_S:g} rad/s is above the twin's resonance for light feed"
        if w2_light < paper.FIG9_SPEED_RAD_S
        else ""
    )
    return [
        Claim(
            "Fig. 9: velocity vs load at 165 rad/s, both excitations",
            "~0.35 m/s, nearly constant",
            "; ".join(texts),
            "see Fig. 9 below",
            fig9_verdict(velocities),
            reason,
        )
    ]


def _synchronisation_claim(ps: ParameterSet) -> list[Claim]:
    texts, analyses = [], []
    for exc in (40, 80):
        for cont, a in ps.analysis["excitations"].get(str(exc), {}).items():
            analyses.append(a)
            d = a.get("direction_deg") or {}
            lo, hi, median = (format_value(d.get(k), ".1f") for k in ("min", "max", "median"))
            ratio = format_value(a.get("max_minor_to_major"), ".3f")
            texts.append(
                f"{exc} N {cont}: {a['synchronised']}/{a['points'] - a['errors']} "
                f"synchronised, direction {lo}-{hi} deg (median {median}), "
                f"minor/major <= {ratio}"
            )
    if not texts:
        return []
    return [
        Claim(
            "The vibrators self-synchronise; the trough moves rectilinearly at ~30 deg (§5)",
            "synchronised, 30 deg, rectilinear",
            "; ".join(texts),
            "",
            synchronisation_verdict(analyses),
            "runs start pre-synchronised (SPEC: from rest the motors take minutes to lock); "
            "synchronisation is checked, not assumed",
        )
    ]


def _frahm_claim(ps: ParameterSet) -> Claim:
    fr = ps.analysis["linear"]["frahm_rad_s"]
    texts, points = [], []
    for exc in (40, 80):
        for cont, a in ps.analysis["excitations"].get(str(exc), {}).items():
            f = a.get("frahm")
            if f:
                points.append(f)
                texts.append(
                    f"{exc} N {cont}: at {f['speed_rad_s']:.1f} rad/s trough "
                    f"{f['trough_amplitude_m'] * 1e3:.4f} mm (max of the sweep "
                    f"{f['max_trough_amplitude_m'] * 1e3:.3f} mm), velocity "
                    f"{f['transport_velocity_m_s']:.4f} m/s"
                )
    twin = f"Frahm sqrt(k_tau/m_e) = {fr:.2f} rad/s; " + (
        "; ".join(texts) if texts else "no swept point within 3 rad/s of it"
    )
    return Claim(
        "At ~110.9 rad/s (Frahm) trough amplitude and transport velocity fall to ~0",
        f"{paper.FRAHM_RAD_S:g} rad/s, ~0",
        twin,
        f"{fr - paper.FRAHM_RAD_S:+.2f} rad/s",
        frahm_verdict(points),
        "" if texts else "extend the sweep's speeds to include ~111 rad/s",
    )


def _ramp_claims(ps: ParameterSet) -> list[Claim]:
    out = []
    for ramp in ps.ramps:
        rsum = ramp_summary(ramp)
        s = ramp["settings"]
        _, a = main_continuation(ps, s["excitation_n"])
        steady = peak_of(a, s["feed_mass_kg"]) if a else None
        twin = (
            f"ramp {s['start_rad_s']:g} -> {s['stop_rad_s']:g} rad/s at "
            f"{s['rate_rad_s2']:g} rad/s^2: camera peak "
            f"{format_value(rsum.get('peak_amplitude_m', math.nan) * 1e3, '.2f', 'mm')} at "
            f"{format_value(rsum.get('peak_speed_rad_s'), '.2f', 'rad/s')}"
        )
        diff = ""
        if steady:
            twin += (
                f"; steady-state peak {steady['amplitude_peak_m'] * 1e3:.2f} mm at "
                f"{steady['amplitude_peak_speed_rad_s']:.2f} rad/s"
            )
            dw = rsum.get("peak_speed_rad_s", math.nan) - steady["amplitude_peak_speed_rad_s"]
            diff = (
                f"ramp vs steady: {format_value(dw, '+.2f')} rad/s, amplitude "
                f"{_pct(rsum.get('peak_amplitude_m'), steady['amplitude_peak_m'])}"
            )
        why = (
            f"the frequency moves {rsum['sweep_per_window_hz']:.3f} Hz per FFT window against "
            f"a resolution of {rsum['fft_resolution_hz']:.2f} Hz; a ramp faster than the "
            "resonance's time constant lags and lowers the peak. The lab's amplitude was "
            f"limited to {paper.LAB_AMPLITUDE_LIMIT_MM:g} mm"
        )
        verdict = ramp_verdict(
            rsum.get("peak_speed_rad_s"), steady["amplitude_peak_speed_rad_s"] if steady else None
        )
        out.append(
            Claim(
                f"Fig. 8: characteristic of the nearly empty conveyor "
                f"({s['feed_mass_kg']:g} kg, {s['excitation_n']} N) from a slow "
                "ramp-down, camera at 100 Hz",
                "agrees with the simulation near the second resonance",
                twin,
                diff,
                verdict,
                why,
            )
        )
    return out


def claims(ps: ParameterSet) -> list[Claim]:
    """The claims of SPEC §3 for one parameter set, in the report's order."""
    w2_light = second_resonance(ps.values, LIGHT_FEED_KG)
    offset = w2_light - paper.PEAK_LIGHT_RAD_S
    resonance_reason = (
        f"the twin's linear second resonance is {w2_light:.1f} rad/s at 0.3 kg, "
        f"{offset:+.1f} rad/s from the paper's light-feed peak "
        f"({paper.PEAK_LIGHT_RAD_S:g}); the whole resonance zone, and the point "
        "where the curves meet, moves with it"
    )
    return (
        _attune_claims(ps, resonance_reason)
        + _peak_claim(ps, resonance_reason)
        + [_linear_claim(ps)]
        + _fig9_claim(ps, w2_light)
        + _synchronisation_claim(ps)
        + [_frahm_claim(ps)]
        + _ramp_claims(ps)
    )
