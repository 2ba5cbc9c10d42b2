"""Each claim of SPEC §3 as a :class:`Claim`: the paper's figure, the twin's, a verdict and its
reason; here the claims on the transport velocity and the resonance (Figs. 3-5, 9, the linear
analysis), and :func:`claims`, all of them in the report's order.

The verdicts follow the thresholds of verdicts.py (test_claims.py checks each at its edge); the
motion's claims are in claims_motion.py. The texts are what docs/validation.md shows (report.py
renders them, it judges nothing). Every number comes from a parameter set's stored points
(parameter_sets.py, summary.py) or the linear model of its parameters; the reasons name the
measured cause of a difference.
"""

from __future__ import annotations

from conveyor_twin.sweep import paper
from conveyor_twin.sweep.calibration import second_resonance
from conveyor_twin.sweep.claim import (
    Claim,
    coarse,
    coarse_note,
    main_continuation,
    peak_of,
    percent_difference,
)
from conveyor_twin.sweep.claims_motion import frahm_claim, ramp_claims, synchronisation_claim
from conveyor_twin.sweep.parameter_sets import ParameterSet
from conveyor_twin.sweep.verdicts import (
    AGREES,
    ATTUNE_SPEED_TOLERANCE_RAD_S,
    ATTUNE_VELOCITY_TOLERANCE,
    INDICATIVE,
    NOT_MEASURED,
    attune_verdict,
    fig9_verdict,
    linear_verdict,
    peak_verdict,
)

#: the light feed at which the claims evaluate the linear model (the sweeps' lightest mass)
LIGHT_FEED_KG = 0.3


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
            f"{percent_difference(mp['velocity_m_s'], paper.ATTUNE_VELOCITY_M_S)}"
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
        + synchronisation_claim(ps)
        + [frahm_claim(ps)]
        + ramp_claims(ps)
    )
