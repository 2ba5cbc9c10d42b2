"""Explicit calibration of chosen parameters on the linear model (nothing is tuned silently).

Table 1 as printed puts the twin's second natural frequency at ~162.4 rad/s with light feed; the
paper's curves peak at ~167 rad/s. The twin keeps Table 1 as its default. This module fits chosen
parameters of the linearised machine (``physics.modes``) to targets the user names:

- second-resonance frequencies at given feed masses (e.g. 167 rad/s at 0.3 kg, paper Fig. 4),
- amplitude-frequency points (trough amplitude along the vibration direction at a speed, feed mass
  and excitation, e.g. read from a measured characteristic),

and the result is written as a complete, separately named parameters file (calibrated_params.py:
the shipped file with the fitted lines changed and marked), e.g.
``config/calibrated_resonance.yaml``. One parameter and one resonance target is solved exactly
(bracketed in log space, then scipy's brentq); anything else is a least-squares fit (scipy's
least_squares, trust-region reflective within the parameters' ranges, on the logarithms of the
parameters with relative residuals, started from the best point of a coarse scan of +-30 % per
parameter). The result says whether the solver converged and, for an over-determined fit, each
parameter's relative standard uncertainty from the Jacobian.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np
from scipy.optimize import brentq, least_squares

from conveyor_twin.errors import ConfigError
from conveyor_twin.params.machine import MODEL_PARAMS
from conveyor_twin.physics import layout as L
from conveyor_twin.physics.modes import frahm_frequency, harmonic_response, natural_modes
from conveyor_twin.physics.simulation import packed_parameters
from conveyor_twin.physics.harmonics import motion_ellipse

#: parameters worth fitting to the second resonance (the rest barely move it)
RESONANCE_PARAMETERS = ("eliminator_stiffness_n_m", "eliminator_mass_kg", "trough_mass_kg")


def second_resonance(
    values: Mapping[str, Any], feed_mass_kg: float, coupling: str = "vertical"
) -> float:
    """Linear second natural frequency (rad/s) with ``feed_mass_kg`` of feed coupled as
    ``coupling``."""
    return natural_modes(packed_parameters(values, feed_mass_kg), coupling)[
        -1
    ].natural_frequency_rad_s


def frahm(values: Mapping[str, Any]) -> float:
    return frahm_frequency(packed_parameters(values))


def linear_trough_amplitude(
    values: Mapping[str, Any], omega_rad_s: float, feed_mass_kg: float, excitation_n: int
) -> float:
    """Major semi-axis of the trough's linear harmonic response (vibrators phased as in a steady
    run), m."""
    p = packed_parameters(values, feed_mass_kg, excitation_n)
    z = harmonic_response(p, omega_rad_s, 0.0, -2.0 * p[L.P_BETA])
    return motion_ellipse(complex(z[0]), complex(z[1])).amplitude_m


@dataclass(frozen=True)
class ResonanceTarget:
    feed_mass_kg: float
    frequency_rad_s: float


@dataclass(frozen=True)
class AmplitudeTarget:
    omega_rad_s: float
    amplitude_m: float
    feed_mass_kg: float
    excitation_n: int


@dataclass
class Calibration:
    parameters: dict[str, float]  # fitted values
    original: dict[str, float]  # the values before
    resonance_targets: list[ResonanceTarget] = field(default_factory=list)
    amplitude_targets: list[AmplitudeTarget] = field(default_factory=list)
    #: model values at the targets after the fit (same order as the targets)
    resonance_fitted_rad_s: list[float] = field(default_factory=list)
    amplitude_fitted_m: list[float] = field(default_factory=list)
    rms_relative_residual: float = 0.0
    #: the solver's verdict: converged, and its message
    converged: bool = True
    status: str = ""
    #: relative 1-sigma uncertainty of each fitted parameter, from the Jacobian and the residual
    #: scatter (empty when the targets determine the parameters exactly: nothing to scatter)
    relative_uncertainty: dict[str, float] = field(default_factory=dict)

    def values(self, base: Mapping[str, Any]) -> dict[str, Any]:
        return {**base, **self.parameters}

    def describe(self) -> str:
        changes = ", ".join(
            f"{k} {self.original[k]:.7g} -> {v:.7g} ({(v / self.original[k] - 1) * 100:+.2f} %)"
            for k, v in self.parameters.items()
        )
        targets = [
            f"2nd resonance {t.frequency_rad_s:g} rad/s at {t.feed_mass_kg:g} kg feed"
            for t in self.resonance_targets
        ]
        if self.amplitude_targets:
            targets.append(f"{len(self.amplitude_targets)} amplitude-frequency points")
        return f"{changes}; fitted to {', '.join(targets)} (linear model, feed coupled vertically)"

    def fit_summary(self) -> str:
        """Convergence, rms residual and the parameters' uncertainties, in one line."""
        text = (
            f"{'converged' if self.converged else 'NOT CONVERGED'} ({self.status}), rms "
            f"relative residual {self.rms_relative_residual:.2e}"
        )
        if self.relative_uncertainty:
            text += "; 1-sigma: " + ", ".join(
                f"{k} +-{u * 100:.2g} %" for k, u in self.relative_uncertainty.items()
            )
        else:
            text += "; the targets determine the parameters exactly (no uncertainty estimate)"
        return text


def _specs():
    return {s.name: s for s in MODEL_PARAMS}


def _check_parameters(names: Sequence[str]) -> None:
    specs = _specs()
    for n in names:
        if n not in specs or specs[n].kind is not float:
            raise ConfigError(
                f"cannot calibrate {n!r}: not a numeric model parameter; "
                f"e.g. {', '.join(RESONANCE_PARAMETERS)}"
            )
    if len(set(names)) != len(names) or not names:
        raise ConfigError("name each parameter to calibrate once, at least one")


def _residuals(values, names, x, res_t, amp_t) -> np.ndarray:
    v = {**values, **{n: float(math.exp(xi)) for n, xi in zip(names, x)}}
    r = [second_resonance(v, t.feed_mass_kg) / t.frequency_rad_s - 1.0 for t in res_t]
    r += [
        math.log(
            linear_trough_amplitude(v, t.omega_rad_s, t.feed_mass_kg, t.excitation_n)
            / t.amplitude_m
        )
        for t in amp_t
    ]
    return np.array(r)


def _bounds(names) -> tuple[np.ndarray, np.ndarray]:
    specs = _specs()
    lo = np.array([math.log(max(specs[n].minimum or 1e-12, 1e-12)) for n in names])
    hi = np.array([math.log(specs[n].maximum or 1e12) for n in names])
    return lo, hi


def _solve_one(values, name, target: ResonanceTarget) -> tuple[float, bool, str]:
    """The value of ``name`` that puts the second resonance on ``target`` (bracket in log, then
    brentq), whether brentq converged, and its flag."""

    def f(logv):
        return (
            second_resonance({**values, name: float(math.exp(logv))}, target.feed_mass_kg)
            - target.frequency_rad_s
        )

    lo_b, hi_b = (b[0] for b in _bounds([name]))
    x0 = math.log(values[name])
    a, b = x0 - 0.05, x0 + 0.05
    fa, fb = f(a), f(b)
    while fa * fb > 0.0:
        a, b = max(lo_b, a - 2 * (b - a)), min(hi_b, b + 2 * (b - a))
        fa, fb = f(a), f(b)
        if (a <= lo_b and b >= hi_b) and fa * fb > 0.0:
            raise ConfigError(
                f"no value of {name} within its range puts the second resonance at "
                f"{target.frequency_rad_s:g} rad/s"
            )
    root, result = brentq(f, a, b, xtol=1e-13, rtol=4 * np.finfo(float).eps, full_output=True)
    status = f"brentq: {result.flag} ({result.iterations} iterations)"
    return float(math.exp(root)), result.converged, status


def calibrate(
    values: Mapping[str, Any],
    parameters: Sequence[str],
    resonance_targets: Sequence[ResonanceTarget] = (),
    amplitude_targets: Sequence[AmplitudeTarget] = (),
) -> Calibration:
    """Fit ``parameters`` of ``values`` to the targets with the linear model."""
    names = list(parameters)
    _check_parameters(names)
    res_t, amp_t = list(resonance_targets), list(amplitude_targets)
    if len(res_t) + len(amp_t) < len(names):
        raise ConfigError(
            f"{len(names)} parameters need at least as many targets, got {len(res_t) + len(amp_t)}"
        )
    for t in res_t:
        if not (t.frequency_rad_s > 0.0 and t.feed_mass_kg > 0.0):
            raise ConfigError(f"resonance target {t} needs a positive frequency and feed mass")
    for t in amp_t:
        if not (t.omega_rad_s > 0.0 and t.amplitude_m > 0.0 and t.feed_mass_kg > 0.0):
            raise ConfigError(
                f"amplitude target {t} needs a positive speed, amplitude and feed mass"
            )
    values = dict(values)
    original = {n: float(values[n]) for n in names}
    uncertainty: dict[str, float] = {}
    if len(names) == 1 and len(res_t) == 1 and not amp_t:
        value, converged, status = _solve_one(values, names[0], res_t[0])
        fitted = {names[0]: value}
    else:
        fitted, converged, status, uncertainty = _least_squares(values, names, res_t, amp_t)
    v = {**values, **fitted}
    r = _residuals(values, names, [math.log(fitted[n]) for n in names], res_t, amp_t)
    return Calibration(
        fitted,
        original,
        res_t,
        amp_t,
        [second_resonance(v, t.feed_mass_kg) for t in res_t],
        [linear_trough_amplitude(v, t.omega_rad_s, t.feed_mass_kg, t.excitation_n) for t in amp_t],
        float(np.sqrt(np.mean(r**2))) if len(r) else 0.0,
        converged,
        status,
        uncertainty,
    )


def _coarse_start(
    values, names, res_t, amp_t, lo, hi, span: float = 0.3, n: int = 61, rounds: int = 2
):
    """Best point of a coordinate-wise scan over +-``span`` (log) of each parameter.

    Amplitude residuals near a sharp resonance have a local minimum wherever a point sits on the
    model's peak, so the local fit starts from here rather than from the given values.
    """
    x = np.array([math.log(values[n]) for n in names])
    best = float(np.sum(_residuals(values, names, x, res_t, amp_t) ** 2))
    centre = x.copy()
    for _ in range(rounds):
        for j in range(len(x)):
            for xj in np.linspace(centre[j] - span, centre[j] + span, n):
                trial = x.copy()
                trial[j] = float(np.clip(xj, lo[j], hi[j]))
                cost = float(np.sum(_residuals(values, names, trial, res_t, amp_t) ** 2))
                if cost < best:
                    best, x = cost, trial
    return x


def _least_squares(values, names, res_t, amp_t):
    """Bounded least squares in log space: (fitted values, converged, status, relative
    uncertainties)."""
    lo, hi = _bounds(names)
    x0 = _coarse_start(values, names, res_t, amp_t, lo, hi)
    fit = least_squares(
        lambda x: _residuals(values, names, x, res_t, amp_t),
        x0,
        bounds=(lo, hi),
        method="trf",
        xtol=1e-12,
        ftol=1e-12,
        gtol=1e-12,
    )
    uncertainty = {}
    dof = len(fit.fun) - len(names)
    if dof > 0:
        # covariance of the log-parameters: s^2 (J^T J)^-1, s^2 the residuals' scatter; in log
        # space its standard deviations are the parameters' relative uncertainties
        s2 = float(fit.fun @ fit.fun) / dof
        cov = s2 * np.linalg.pinv(fit.jac.T @ fit.jac)
        uncertainty = {n: float(math.sqrt(max(cov[j, j], 0.0))) for j, n in enumerate(names)}
    fitted = {n: float(math.exp(xi)) for n, xi in zip(names, fit.x)}
    status = f"least_squares: {fit.message} ({fit.nfev} evaluations)"
    return fitted, bool(fit.success), status, uncertainty


def resonance_candidates(
    values: Mapping[str, Any],
    target: ResonanceTarget,
    check_feed_mass_kg: float = 4.0,
    parameters: Sequence[str] = RESONANCE_PARAMETERS,
) -> list[dict]:
    """What each single parameter would have to be to hit ``target``, and what else that moves."""
    out = []
    for name in parameters:
        cal = calibrate(values, [name], [target])
        v = cal.values(values)
        out.append(
            {
                "parameter": name,
                "table1": cal.original[name],
                "value": cal.parameters[name],
                "change_percent": (cal.parameters[name] / cal.original[name] - 1.0) * 100.0,
                "frahm_rad_s": frahm(v),
                "second_resonance_at_check_rad_s": second_resonance(v, check_feed_mass_kg),
                "check_feed_mass_kg": check_feed_mass_kg,
            }
        )
    return out
