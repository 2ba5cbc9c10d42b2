"""What a conveyor designer reads off a run: motor loads, foundation force, stroke, throw number.

ROS-free, computed from recorded states (``physics.simulation.Record``) with the model's own
force laws (``physics.machine``), so the figures are those the integration used. Definitions
(docs/scenarios.md, "Engineering outputs"):

- motor torque ``M_i`` (eq. 11, Kloss) from the drive's synchronous and break-down speed and the
  vibrator speed; slip ``(w_ss - phi_dot) / w_ss``; mechanical power ``M_i * phi_dot`` (W).
- foundation force: what the two suspension spring-dampers put on the foundation, the reaction of
  the forces they put on the trough (x horizontal, z up, N). It carries the feed's weight (the
  rigid parts' weight is the springs' preload, outside the model); the peak and RMS are of the
  dynamic part (the mean removed), the mean is given apart.
- eliminator stroke: the largest |tau| against the end stop's free stroke
  (``eliminator_stroke_m``);
  trough excursion: the largest distance of the trough's mass centre from its static equilibrium
  under the feed (a run-up or coast-down through the first resonance shows here).
- throw number ``Gamma = A_z w^2 / g``: the trough's vertical acceleration amplitude over g
  (horizontal trough); above 1 the feed leaves the trough every period.
"""

from __future__ import annotations

import math

import numpy as np

from conveyor_twin.physics import layout as L
from conveyor_twin.physics.kernel import kernel
from conveyor_twin.physics.layout import (
    ALPHA,
    N_MACHINE,
    N_Q,
    P_B_X_NUM,
    P_B_Y_NUM,
    P_H,
    P_K_X,
    P_K_Y,
    P_L1,
    P_L2,
    P_SPEED_FLOOR,
    PHI1,
)
from conveyor_twin.physics.machine import damping_speed, motor_torque, suspension_spring
from conveyor_twin.physics.simulation import Record, static_sag

#: the foundation-force figures of :func:`summary` (N): per axis, the mean and the dynamic part's
#: peak and RMS
FOUNDATION_FORCE_FIELDS = tuple(
    f"foundation_force_{axis}_{figure}_n" for axis in "xz" for figure in ("mean", "peak", "rms")
)


def motor_signals(
    record: Record, p: np.ndarray, omega_ss: np.ndarray, omega_ut: np.ndarray
) -> dict[str, np.ndarray]:
    """Per sample and vibrator: torque (N m), slip, mechanical power (W).

    ``omega_ss``, ``omega_ut``: the supply in force at each sample (rad/s, arrays like
    ``record.t``).
    """

    out = {}
    omega_ss = np.ascontiguousarray(omega_ss, dtype=float)
    omega_ut = np.ascontiguousarray(omega_ut, dtype=float)
    for n, column in ((1, L.PHI1), (2, L.PHI2)):
        speed = np.ascontiguousarray(record.qd[:, column])
        torque = np.empty(len(speed))
        motor_torques(p[L.P_M_UT], omega_ss, omega_ut, speed, torque)
        with np.errstate(divide="ignore", invalid="ignore"):
            slip = np.where(omega_ss > 0.0, (omega_ss - speed) / omega_ss, np.nan)
        out[f"motor_{n}_torque_n_m"] = torque
        out[f"motor_{n}_slip"] = slip
        out[f"motor_{n}_power_w"] = torque * speed
    return out


@kernel
def motor_torques(M_ut, omega_ss, omega_ut, phi_dot, torque):
    """eq. 11 per sample into ``torque``: :func:`machine.motor_torque` over the arrays of a
    record (a compiled loop: a sweep point's measurement has 20 000 samples)."""
    for i in range(len(phi_dot)):
        torque[i] = motor_torque(M_ut, omega_ss[i], omega_ut[i], phi_dot[i])


@kernel
def suspension_reaction(q, qd, p, fx, fz):
    """Per row of ``q``, ``qd`` (machine coordinates and rates): the force (x, z) of both
    suspension spring-dampers on the foundation, by :func:`machine.suspension_spring`."""
    s = np.zeros(N_MACHINE)  # the machine's states, all suspension_spring reads
    k_x, k_y, h = p[P_K_X], p[P_K_Y], p[P_H]
    for i in range(q.shape[0]):
        for j in range(N_Q):
            s[j] = q[i, j]
            s[N_Q + j] = qd[i, j]
        ca, sa = math.cos(q[i, ALPHA]), math.sin(q[i, ALPHA])
        speed = damping_speed(qd[i, PHI1], p[P_SPEED_FLOOR])
        b_x, b_y = p[P_B_X_NUM] / speed, p[P_B_Y_NUM] / speed
        f1x, f1y, _ = suspension_spring(s, p[P_L1], -h, k_x, k_y, ca, sa, qd[i, ALPHA], b_x, b_y)
        f2x, f2y, _ = suspension_spring(s, -p[P_L2], -h, k_x, k_y, ca, sa, qd[i, ALPHA], b_x, b_y)
        fx[i] = -(f1x + f2x)  # the reaction: what the foundation carries
        fz[i] = -(f1y + f2y)


def foundation_force(record: Record, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Force (x, z) of both suspension spring-dampers on the foundation, N, per sample."""
    fx = np.empty(len(record.t))
    fz = np.empty(len(record.t))
    suspension_reaction(np.ascontiguousarray(record.q), np.ascontiguousarray(record.qd), p, fx, fz)
    return fx, fz


def throw_number(z_amplitude_m: float, speed_rad_s: float, gravity_m_s2: float) -> float:
    """Vertical acceleration amplitude of the trough over g."""
    return float(z_amplitude_m * speed_rad_s**2 / gravity_m_s2) if gravity_m_s2 > 0 else math.nan


def summary(
    record: Record,
    p: np.ndarray,
    omega_ss: np.ndarray,
    omega_ut: np.ndarray,
    z_amplitude_m: float,
    speed_rad_s: float,
) -> dict[str, float]:
    """The engineering figures of one stretch (a phase): means, peaks and RMS as documented."""
    out: dict[str, float] = {}
    for key, values in motor_signals(record, p, omega_ss, omega_ut).items():
        out[key] = float(np.nanmean(values)) if np.isfinite(values).any() else math.nan
    fx, fz = foundation_force(record, p)
    for axis, f in (("x", fx), ("z", fz)):
        dynamic = f - f.mean()
        out[f"foundation_force_{axis}_mean_n"] = float(f.mean())
        out[f"foundation_force_{axis}_peak_n"] = float(np.abs(dynamic).max())
        out[f"foundation_force_{axis}_rms_n"] = float(np.sqrt(np.mean(dynamic**2)))
    tau_peak = float(np.abs(record.q[:, L.TAU]).max())
    xz = record.q[:, [L.X, L.Y]] - static_sag(p)[:2]
    out["trough_peak_m"] = float(np.sqrt((xz**2).sum(axis=1)).max())
    out["tau_peak_m"] = tau_peak
    out["tau_stop_margin_m"] = float(p[L.P_STROKE] - tau_peak)
    out["throw_number"] = throw_number(z_amplitude_m, speed_rad_s, p[L.P_G])
    return out
