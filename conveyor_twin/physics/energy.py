"""Mechanical energy of the machine (for invariant checks): T = q_dot^T M q_dot / 2 plus the
potential of the suspension, the eliminator spring and the eccentric weight of the unbalances."""

import math

import numpy as np

from conveyor_twin.physics import layout as L
from conveyor_twin.physics.machine_solve import mass_matrix_and_forces
from conveyor_twin.physics.trig import exact_trig
from conveyor_twin.physics.workspace import N_TRIG


def machine_energy(s: np.ndarray, p: np.ndarray) -> float:
    M = np.zeros((L.N_Q, L.N_Q))
    trig = np.zeros(N_TRIG)
    exact_trig(s, trig)
    mass_matrix_and_forces(s, p, np.zeros(L.N_FEED_FORCE), M, np.zeros(L.N_Q), trig)
    qd = s[L.N_Q : L.N_MACHINE]
    kinetic = 0.5 * qd @ M @ qd
    ca, sa = math.cos(s[L.ALPHA]), math.sin(s[L.ALPHA])
    potential = 0.5 * p[L.P_K_TAU] * s[L.TAU] ** 2
    for Px in (p[L.P_L1], -p[L.P_L2]):
        Py = -p[L.P_H]
        dx = s[L.X] + ca * Px - sa * Py - Px
        dy = s[L.Y] + sa * Px + ca * Py - Py
        potential += 0.5 * (p[L.P_K_X] * dx**2 + p[L.P_K_Y] * dy**2)
    # height of each unbalance's eccentricity: (R(alpha) e u)_y
    r1y = p[L.P_E1] * math.sin(s[L.ALPHA] + s[L.PHI1])
    r2y = p[L.P_E2] * math.sin(s[L.ALPHA] - s[L.PHI2])
    potential += p[L.P_G] * (p[L.P_M1] * r1y + p[L.P_M2] * r2y)
    return kinetic + potential
