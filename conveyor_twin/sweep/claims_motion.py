"""The claims of SPEC §3 on the trough's motion: self-synchronisation along ~30 deg, the
standstill at Frahm's frequency, and Fig. 8's ramp-down characteristic against the steady
states."""

from __future__ import annotations

import math

from conveyor_twin.sweep import paper
from conveyor_twin.sweep.claim import (
    Claim,
    format_value,
    main_continuation,
    peak_of,
    percent_difference,
)
from conveyor_twin.sweep.outputs import ramp_summary
from conveyor_twin.sweep.parameter_sets import ParameterSet
from conveyor_twin.sweep.verdicts import frahm_verdict, ramp_verdict, synchronisation_verdict


def synchronisation_claim(ps: ParameterSet) -> list[Claim]:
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


def frahm_claim(ps: ParameterSet) -> Claim:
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


def ramp_claims(ps: ParameterSet) -> list[Claim]:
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
                f"{percent_difference(rsum.get('peak_amplitude_m'), steady['amplitude_peak_m'])}"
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
