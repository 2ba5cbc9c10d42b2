"""Linear analysis of the machine about static equilibrium: natural frequencies, damping ratios,
the Frahm frequency, and the forced harmonic response used to start steady-state runs.

The linearised machine has the four coordinates (x, y, alpha, tau); the unbalances count as point
masses at their shafts (their orbit averaged over a turn). The feed is added either coupled
vertically only (``'vertical'``: it rides on the trough vertically and slides freely along it — the
paper's rule that sin^2(beta) = 1/4 of it joins the motion along beta) or rigidly (``'rigid'``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from conveyor_twin.physics import layout as L
from conveyor_twin.physics.machine import damping_speed

FEED_COUPLINGS = ("vertical", "rigid", "none")


def _column_offsets(p: np.ndarray) -> np.ndarray:
    return (np.arange(L.N_COLUMNS) - (L.N_COLUMNS - 1) / 2.0) * p[L.P_D]


def linear_matrices(p: np.ndarray, speed_rad_s: float, feed_coupling: str = "vertical"):
    """M, C, K (4x4 over x, y, alpha, tau) linearised at rest; dampers evaluated at
    ``speed_rad_s``."""
    if feed_coupling not in FEED_COUPLINGS:
        raise ValueError(f"feed coupling {feed_coupling!r}; allowed: {', '.join(FEED_COUPLINGS)}")
    m1, m2, me = p[L.P_M1], p[L.P_M2], p[L.P_M_E]
    a1, h1, a2, h2, e1, e2 = p[L.P_A1], p[L.P_H1], p[L.P_A2], p[L.P_H2], p[L.P_E1], p[L.P_E2]
    beta = p[L.P_BETA]
    M = np.zeros((4, 4))
    m_tot = p[L.P_M_R] + me + m1 + m2
    M[0, 0] = M[1, 1] = m_tot
    M[0, 2] = -(m1 * h1 + m2 * h2)
    M[1, 2] = m1 * a1 + m2 * a2
    M[2, 2] = (
        p[L.P_J_R]
        + p[L.P_J_E]
        + p[L.P_J1]
        + p[L.P_J2]
        + m1 * (a1**2 + h1**2 + e1**2)
        + m2 * (a2**2 + h2**2 + e2**2)
    )
    M[0, 3] = me * math.cos(beta)
    M[1, 3] = me * math.sin(beta)
    M[3, 3] = me
    if feed_coupling != "none":
        m_n = p[L.P_M_N]
        c = _column_offsets(p)
        H = p[L.P_H_SURF]
        per_column = m_n * L.N_LAYERS
        M[1, 1] += per_column * L.N_COLUMNS
        M[1, 2] += per_column * c.sum()
        M[2, 2] += per_column * (c**2).sum()
        if feed_coupling == "rigid":
            M[0, 0] += per_column * L.N_COLUMNS
            M[0, 2] -= per_column * L.N_COLUMNS * H
            M[2, 2] += per_column * L.N_COLUMNS * H**2
    M = np.triu(M) + np.triu(M, 1).T

    # the kernel's Python function: a first call of the compiled one costs a process that has run
    # no kernel yet (a sweep's parent, writing its summary) 0.4 s of numba's set-up
    speed = damping_speed.py_func(speed_rad_s, p[L.P_SPEED_FLOOR])

    def suspension(kx, ky, ktau):
        A = np.zeros((4, 4))
        for Px in (p[L.P_L1], -p[L.P_L2]):
            Py = -p[L.P_H]
            # linearised attachment displacement: d = (x - Py*alpha, y + Px*alpha)
            jx = np.array([1.0, 0.0, -Py, 0.0])
            jy = np.array([0.0, 1.0, Px, 0.0])
            A += kx * np.outer(jx, jx) + ky * np.outer(jy, jy)
        A[3, 3] += ktau
        return A

    K = suspension(p[L.P_K_X], p[L.P_K_Y], p[L.P_K_TAU])
    C = suspension(p[L.P_B_X_NUM] / speed, p[L.P_B_Y_NUM] / speed, p[L.P_B_TAU_NUM] / speed)
    return M, C, K


@dataclass
class Mode:
    natural_frequency_rad_s: float
    damping_ratio: float
    shape: np.ndarray  # (x, y, alpha, tau), largest entry 1


def natural_modes(p: np.ndarray, feed_coupling: str = "vertical") -> list[Mode]:
    """Undamped modes of the linearised machine, lowest first; damping ratios from the modal
    projection of C with the speed-dependent dampers evaluated at each mode's own frequency."""
    M, _, K = linear_matrices(p, 1.0, feed_coupling)
    Lc = np.linalg.cholesky(M)
    Li = np.linalg.inv(Lc)
    lam, V = np.linalg.eigh(Li @ K @ Li.T)
    modes = []
    for lam_i, v in sorted(zip(lam, V.T), key=lambda t: t[0]):
        phi = Li.T @ v
        w = math.sqrt(max(lam_i, 0.0))
        _, C, _ = linear_matrices(p, w, feed_coupling)
        zeta = float(phi @ C @ phi) / (2.0 * w * float(phi @ M @ phi)) if w > 0 else 0.0
        shape = phi / phi[np.argmax(np.abs(phi))]
        modes.append(Mode(w, zeta, shape))
    return modes


def frahm_frequency(p: np.ndarray) -> float:
    """Eq. 2: the excitation frequency at which the eliminator holds the trough still."""
    return math.sqrt(p[L.P_K_TAU] / p[L.P_M_E])


def harmonic_response(
    p: np.ndarray, omega: float, phi1_0: float, phi2_0: float, feed_coupling: str = "vertical"
) -> np.ndarray:
    """Complex amplitudes Z of (x, y, alpha, tau), q(t) = Re(Z e^{i omega t}), for the two
    unbalances turning at ``omega`` from phases ``phi1_0``, ``phi2_0`` (vibrator 2 clockwise)."""
    M, C, K = linear_matrices(p, omega, feed_coupling)
    m1, m2, e1, e2 = p[L.P_M1], p[L.P_M2], p[L.P_E1], p[L.P_E2]
    w2 = omega * omega
    # unbalance arms as phasors: r_1 = e1 (cos, sin)(wt + phi1_0), r_2 = e2 (cos, -sin)(wt +
    # phi2_0)
    r1x = e1 * np.exp(1j * phi1_0)
    r1y = -1j * r1x
    r2x = e2 * np.exp(1j * phi2_0)
    r2y = 1j * r2x
    F = np.zeros(4, dtype=complex)
    F[0] = w2 * (m1 * r1x + m2 * r2x)
    F[1] = w2 * (m1 * r1y + m2 * r2y)
    F[2] = w2 * (
        m1 * (p[L.P_A1] * r1y - p[L.P_H1] * r1x) + m2 * (p[L.P_A2] * r2y - p[L.P_H2] * r2x)
    ) - p[L.P_G] * (m1 * r1x + m2 * r2x)
    return np.linalg.solve(K - w2 * M + 1j * omega * C, F)


def transition_matrix(
    p: np.ndarray, speed_rad_s: float, duration_s: float, feed_coupling: str = "vertical"
) -> np.ndarray:
    """Phi (8x8) of the linearised free machine over ``duration_s``: the state (x, y, alpha, tau,
    then their rates) of a free motion at ``duration_s`` is Phi times the state at 0. Dampers
    evaluated at ``speed_rad_s``, as for :func:`harmonic_response`."""
    M, C, K = linear_matrices(p, speed_rad_s, feed_coupling)
    n = len(M)
    Mi = np.linalg.inv(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Mi @ K, -Mi @ C]])
    # the damped modes are distinct (4 of them, each an underdamped pair), so A diagonalises
    lam, V = np.linalg.eig(A)
    return (V @ np.diag(np.exp(lam * duration_s)) @ np.linalg.inv(V)).real
