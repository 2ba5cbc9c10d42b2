"""The machine's equation of motion M q_ddot = Q - h (eq. 3) from the terms of machine.py: as a
matrix equation, and solved for q_ddot (with the rates of the 12 machine states).

The matrix form (:func:`mass_matrix_and_forces`) serves the energy and the comparison with the
symbolic derivation. The integrators solve from the terms themselves: phi1, phi2 and tau couple
only to (x, y, alpha) in M, so they are eliminated first (Schur complement) and a 3x3 symmetric
system remains — no general 6x6 solve (:func:`machine_acceleration`).
"""

from conveyor_twin.physics.kernel import kernel
from conveyor_twin.physics.layout import (
    ALPHA,
    N_Q,
    PHI1,
    PHI2,
    TAU,
    V_ALPHA,
    V_PHI1,
    V_PHI2,
    V_TAU,
    V_X,
    V_Y,
    X,
    Y,
)
from conveyor_twin.physics.machine import machine_constants, machine_parameters, machine_terms

#: where the entries of M that :func:`machine_terms` returns first stand (the upper triangle;
#: the rest of M is :func:`machine_constants` or zero), and the rows of the rhs it returns after
#: them
TERM_ENTRIES_OF_M = (
    (X, ALPHA),
    (Y, ALPHA),
    (ALPHA, ALPHA),
    (X, PHI1),
    (Y, PHI1),
    (ALPHA, PHI1),
    (X, PHI2),
    (Y, PHI2),
    (ALPHA, PHI2),
    (X, TAU),
    (Y, TAU),
)
TERM_ROWS_OF_RHS = (X, Y, ALPHA, PHI1, PHI2, TAU)


@kernel
def mass_matrix_and_forces(s, p, q_feed, M, rhs, trig):
    """Fill M (6x6, eq. 4) and rhs = Q - h (eqs. 3, 6) for the machine state in ``s``."""
    terms = machine_terms(s, machine_parameters(p), q_feed, trig)
    m_tot, M_11, M_22, M_tt, _, _, _ = machine_constants(p)
    for i in range(N_Q):
        for j in range(N_Q):
            M[i, j] = 0.0
    M[X, X] = m_tot
    M[Y, Y] = m_tot
    M[PHI1, PHI1] = M_11
    M[PHI2, PHI2] = M_22
    M[TAU, TAU] = M_tt
    n_m = len(TERM_ENTRIES_OF_M)
    for n in range(n_m):
        i, j = TERM_ENTRIES_OF_M[n]
        M[i, j] = terms[n]
    for n in range(len(TERM_ROWS_OF_RHS)):
        rhs[TERM_ROWS_OF_RHS[n]] = terms[n_m + n]
    for i in range(N_Q):
        for j in range(i):
            M[i, j] = M[j, i]


@kernel
def machine_acceleration(s, mp, mc, q_feed, trig):
    """q_ddot of the machine, as the tuple (x, y, alpha, phi1, phi2, tau): M q_ddot = Q - h by the
    reduced 3x3 solve (``mp``, ``mc``: :func:`machine_parameters`, :func:`machine_constants`).
    ``s`` and ``trig`` may be arrays or tuples of the same layout (the RK4 stages of
    machine_step.machine_rk4 keep theirs in tuples, that is in registers)."""
    (
        M_xa,
        M_ya,
        M_aa,
        M_x1,
        M_y1,
        M_a1,
        M_x2,
        M_y2,
        M_a2,
        M_xt,
        M_yt,
        r_x,
        r_y,
        r_a,
        r_1,
        r_2,
        r_t,
    ) = machine_terms(s, mp, q_feed, trig)
    m_tot, _, _, _, i_1, i_2, i_t = mc
    # reduced 3x3 system S a = b on (x, y, alpha): S = M_qq - sum_k c_k c_k^T / M_kk
    S00 = m_tot - M_x1 * M_x1 * i_1 - M_x2 * M_x2 * i_2 - M_xt * M_xt * i_t
    S01 = -M_x1 * M_y1 * i_1 - M_x2 * M_y2 * i_2 - M_xt * M_yt * i_t
    S02 = M_xa - M_x1 * M_a1 * i_1 - M_x2 * M_a2 * i_2
    S11 = m_tot - M_y1 * M_y1 * i_1 - M_y2 * M_y2 * i_2 - M_yt * M_yt * i_t
    S12 = M_ya - M_y1 * M_a1 * i_1 - M_y2 * M_a2 * i_2
    S22 = M_aa - M_a1 * M_a1 * i_1 - M_a2 * M_a2 * i_2
    g_1 = r_1 * i_1
    g_2 = r_2 * i_2
    g_t = r_t * i_t
    b0 = r_x - M_x1 * g_1 - M_x2 * g_2 - M_xt * g_t
    b1 = r_y - M_y1 * g_1 - M_y2 * g_2 - M_yt * g_t
    b2 = r_a - M_a1 * g_1 - M_a2 * g_2
    # symmetric 3x3 by cofactors
    C00 = S11 * S22 - S12 * S12
    C01 = S02 * S12 - S01 * S22
    C02 = S01 * S12 - S02 * S11
    C11 = S00 * S22 - S02 * S02
    C12 = S01 * S02 - S00 * S12
    C22 = S00 * S11 - S01 * S01
    inv_det = 1.0 / (S00 * C00 + S01 * C01 + S02 * C02)
    a0 = (C00 * b0 + C01 * b1 + C02 * b2) * inv_det
    a1 = (C01 * b0 + C11 * b1 + C12 * b2) * inv_det
    a2 = (C02 * b0 + C12 * b1 + C22 * b2) * inv_det
    return (
        a0,
        a1,
        a2,
        (r_1 - M_x1 * a0 - M_y1 * a1 - M_a1 * a2) * i_1,
        (r_2 - M_x2 * a0 - M_y2 * a1 - M_a2 * a2) * i_2,
        (r_t - M_xt * a0 - M_yt * a1) * i_t,
    )


@kernel
def machine_rates(s, qdd):
    """ds/dt of the 12 machine states of ``s`` (array or tuple) as a tuple: their velocities, then
    ``qdd`` (:func:`machine_acceleration`)."""
    return (s[V_X], s[V_Y], s[V_ALPHA], s[V_PHI1], s[V_PHI2], s[V_TAU]) + qdd
