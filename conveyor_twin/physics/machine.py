"""The machine of the paper (§3): the terms of its mass matrix and forces (eqs. 3-6) and its
motors (eq. 11), as kernels.

machine_solve.py makes them the matrix equation and solves it; trig.py gives the cos/sin of the
angles they take.

Derivation (reproduced symbolically by ``tools/derive_eom.py``, which test_equations_of_motion.py
compares with these kernels): Lagrange's equations of the second kind for the machine
q = [x, y, alpha, phi1, phi2, tau], written per mass point as M(q) = sum m J^T J + rotational
inertias and h(q, q_dot) = sum m J^T (J_dot q_dot), so that M q_ddot = Q - h (eq. 3). Points:

* trough centre (m_r) and the rotational inertias J_r, J_e (pitch), J_1 (alpha + phi1),
  J_2 (alpha - phi2);
* unbalance i (m_i) at w_i = R(alpha) (s_i + e_i u_i), s_i = (a_i, h_i),
  u_1 = (cos phi1, sin phi1), u_2 = (cos phi2, -sin phi2) (counter-rotation);
* eliminator (m_e) at R(alpha) n tau, n = (cos beta, sin beta), on a line through the mass centre.

No small-angle approximation is made. Q holds the suspension springs and dampers at (l_1, -h)
and (-l_2, -h), the eliminator spring/damper (and optional end stop), the motors (eq. 11) minus
linear bearing resistance, the weight of the unbalances' eccentricity, and the feed's reaction
``q_feed`` (on x, y, alpha; from feed.py). Gravity on the rigid parts is carried by the preloaded
suspension: coordinates are measured from static equilibrium, as in the paper's eq. 6.
"""

import math

from conveyor_twin.physics.kernel import kernel
from conveyor_twin.physics.layout import (
    ALPHA,
    P_A1,
    P_A2,
    P_B_TAU_NUM,
    P_B_X_NUM,
    P_B_Y_NUM,
    P_BS1,
    P_BS2,
    P_COS_BETA,
    P_E1,
    P_E2,
    P_G,
    P_H,
    P_H1,
    P_H2,
    P_J1,
    P_J2,
    P_J_E,
    P_J_R,
    P_K_STOP,
    P_K_TAU,
    P_K_X,
    P_K_Y,
    P_L1,
    P_L2,
    P_M1,
    P_M2,
    P_M_E,
    P_M_R,
    P_M_UT,
    P_OMEGA_SS,
    P_OMEGA_UT,
    P_SIN_BETA,
    P_SPEED_FLOOR,
    P_STOP_ON,
    P_STROKE,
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
from conveyor_twin.physics.trig import angle_cos_sin

#: the Kloss denominator's floor, (rad/s)^2: far below any slip in operation (s_k^2 ~ 1e2), so it
#: only ever stands in for zero
KLOSS_DENOMINATOR_FLOOR = 1e-300


@kernel
def motor_torque(M_ut, omega_ss, omega_ut, phi_dot):
    """Kloss torque of an induction motor, eq. 11 (zero when the drive supplies nothing).

    Without a branch: the floor on the denominator gives 0 / tiny = 0 where both slips vanish.
    A test for that case (``if den == 0``) kept LLVM from scheduling the two motors' divisions
    with the rest of the stage: without it the machine's RK4 step takes 9 % less (294 -> 267 ns,
    benchmarks/physics_breakdown.py), and the results are the same bit for bit."""
    slip = omega_ss - phi_dot
    s_k = omega_ss - omega_ut
    den = s_k * s_k + slip * slip
    return 2.0 * M_ut * slip * s_k / max(den, KLOSS_DENOMINATOR_FLOOR)


@kernel
def damping_speed(phi1_dot, speed_floor):
    """The speed the dampers' numerators are divided by: Table 1's damping is b = b_num /
    |phi1_dot| (suspension and eliminator alike), with |phi1_dot| held at ``speed_floor`` or
    above so that a start from rest stays finite."""
    return max(abs(phi1_dot), speed_floor)


@kernel
def machine_parameters(p):
    """The machine's parameters as the kernels take them, gathered once per run (a tuple: the
    evaluations then read registers, not the parameter vector). Unpacked by name in
    :func:`machine_terms`."""
    return (
        p[P_M_E],
        p[P_M1],
        p[P_M2],
        p[P_E1],
        p[P_E2],
        p[P_J1],
        p[P_J2],
        p[P_J_R],
        p[P_J_E],
        p[P_G],
        p[P_A1],
        p[P_H1],
        p[P_A2],
        p[P_H2],
        p[P_COS_BETA],
        p[P_SIN_BETA],
        p[P_SPEED_FLOOR],
        p[P_B_X_NUM],
        p[P_B_Y_NUM],
        p[P_B_TAU_NUM],
        p[P_K_X],
        p[P_K_Y],
        p[P_L1],
        p[P_L2],
        p[P_H],
        p[P_M_UT],
        p[P_OMEGA_SS],
        p[P_OMEGA_UT],
        p[P_BS1],
        p[P_BS2],
        p[P_K_TAU],
        p[P_STOP_ON] != 0.0,
        p[P_STROKE],
        p[P_K_STOP],
    )


@kernel
def suspension_spring(s, Px, Py, k_x, k_y, ca, sa, alpha_d, b_x, b_y):
    """Force (x, y) and moment of the spring-damper attached at body point (Px, Py)."""
    wPx = ca * Px - sa * Py
    wPy = sa * Px + ca * Py
    fx = -k_x * (s[X] + wPx - Px) - b_x * (s[V_X] - alpha_d * wPy)
    fy = -k_y * (s[Y] + wPy - Py) - b_y * (s[V_Y] + alpha_d * wPx)
    return fx, fy, wPx * fy - wPy * fx


@kernel
def machine_terms(s, mp, q_feed, trig):
    """The state-dependent entries of M (eq. 4) and rhs = Q - h (eqs. 3, 6) as scalars.

    Returns ``(M_xa, M_ya, M_aa, M_x1, M_y1, M_a1, M_x2, M_y2, M_a2, M_xt, M_yt, rhs_x, rhs_y,
    rhs_a, rhs_1, rhs_2, rhs_t)`` (a = alpha, 1/2 = phi1/phi2, t = tau); the rest of M is constant
    (:func:`machine_constants`) or zero. Scalars, not an array, so that the inlined solve keeps
    them in registers. ``mp``: :func:`machine_parameters`; ``q_feed`` is the feed's generalised
    reaction on (x, y, alpha); ``trig`` the cos/sin of alpha, phi1, phi2 in ``s`` (``exact_trig``
    or ``shifted_cos_sin``).
    """
    (
        m_e,
        m_1,
        m_2,
        e_1,
        e_2,
        J_1,
        J_2,
        J_r,
        J_e,
        g,
        a_1,
        h_1,
        a_2,
        h_2,
        cb,
        sb,
        speed_floor,
        b_x_num,
        b_y_num,
        b_tau_num,
        k_x,
        k_y,
        l_1,
        l_2,
        h,
        M_ut,
        omega_ss,
        omega_ut,
        b_s1,
        b_s2,
        k_tau,
        stop_on,
        stroke,
        k_stop,
    ) = mp

    tau = s[TAU]
    alpha_d = s[V_ALPHA]
    phi1_d = s[V_PHI1]
    phi2_d = s[V_PHI2]
    tau_d = s[V_TAU]
    ca, sa, cp1, sp1, cp2, sp2 = angle_cos_sin(trig)

    # world-frame arms: r_i unbalance about its shaft, w_i unbalance about the mass centre
    r1x = e_1 * (ca * cp1 - sa * sp1)
    r1y = e_1 * (sa * cp1 + ca * sp1)
    r2x = e_2 * (ca * cp2 + sa * sp2)
    r2y = e_2 * (sa * cp2 - ca * sp2)
    w1x = ca * a_1 - sa * h_1 + r1x
    w1y = sa * a_1 + ca * h_1 + r1y
    w2x = ca * a_2 - sa * h_2 + r2x
    w2y = sa * a_2 + ca * h_2 + r2y
    nx = ca * cb - sa * sb  # eliminator direction R(alpha) n
    ny = sa * cb + ca * sb
    wex = tau * nx
    wey = tau * ny

    M_xa = -(m_1 * w1y + m_2 * w2y + m_e * wey)
    M_ya = m_1 * w1x + m_2 * w2x + m_e * wex
    M_aa = (
        J_r
        + J_e
        + J_1
        + J_2
        + m_1 * (w1x * w1x + w1y * w1y)
        + m_2 * (w2x * w2x + w2y * w2y)
        + m_e * tau * tau
    )
    M_x1 = -m_1 * r1y
    M_y1 = m_1 * r1x
    M_x2 = m_2 * r2y
    M_y2 = -m_2 * r2x
    M_a1 = J_1 + m_1 * (w1x * r1x + w1y * r1y)
    M_a2 = -J_2 - m_2 * (w2x * r2x + w2y * r2y)
    M_xt = m_e * nx
    M_yt = m_e * ny

    # velocity-product terms h = sum m J^T (J_dot q_dot); convective accelerations a_c
    th1 = 2.0 * alpha_d * phi1_d + phi1_d * phi1_d
    th2 = phi2_d * phi2_d - 2.0 * alpha_d * phi2_d
    a2 = alpha_d * alpha_d
    ac1x = -a2 * w1x - th1 * r1x
    ac1y = -a2 * w1y - th1 * r1y
    ac2x = -a2 * w2x - th2 * r2x
    ac2y = -a2 * w2y - th2 * r2y
    acex = -a2 * wex - 2.0 * alpha_d * tau_d * ny
    acey = -a2 * wey + 2.0 * alpha_d * tau_d * nx
    h_x = m_1 * ac1x + m_2 * ac2x + m_e * acex
    h_y = m_1 * ac1y + m_2 * ac2y + m_e * acey
    h_alpha = (
        m_1 * (w1x * ac1y - w1y * ac1x)
        + m_2 * (w2x * ac2y - w2y * ac2x)
        + m_e * 2.0 * alpha_d * tau_d * tau
    )
    h_phi1 = -m_1 * a2 * (r1x * w1y - r1y * w1x)
    h_phi2 = m_2 * a2 * (r2x * w2y - r2y * w2x)
    h_tau = -m_e * a2 * tau

    # suspension: springs and dampers (b = numerator / |phi1_dot|) at (l_1, -h) and (-l_2, -h)
    inv_speed = 1.0 / damping_speed(phi1_d, speed_floor)  # one division for the three dampers
    b_x = b_x_num * inv_speed
    b_y = b_y_num * inv_speed
    b_tau = b_tau_num * inv_speed
    f1x, f1y, m1 = suspension_spring(s, l_1, -h, k_x, k_y, ca, sa, alpha_d, b_x, b_y)
    f2x, f2y, m2 = suspension_spring(s, -l_2, -h, k_x, k_y, ca, sa, alpha_d, b_x, b_y)
    Q_x = q_feed[X] + f1x + f2x
    Q_y = q_feed[Y] + f1y + f2y
    Q_alpha = q_feed[ALPHA] + m1 + m2

    # weight of the eccentric masses (potential m_i g r_iy)
    Q_alpha -= g * (m_1 * r1x + m_2 * r2x)
    Q_phi1 = -m_1 * g * r1x
    Q_phi2 = m_2 * g * r2x

    # motors (eq. 11) and linear bearing resistance
    Q_phi1 += motor_torque(M_ut, omega_ss, omega_ut, phi1_d) - b_s1 * phi1_d
    Q_phi2 += motor_torque(M_ut, omega_ss, omega_ut, phi2_d) - b_s2 * phi2_d

    # eliminator suspension and its optional end stop
    Q_tau = -k_tau * tau - b_tau * tau_d
    if stop_on:
        over = abs(tau) - stroke
        if over > 0.0:
            Q_tau -= math.copysign(k_stop * over, tau)

    return (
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
        Q_x - h_x,
        Q_y - h_y,
        Q_alpha - h_alpha,
        Q_phi1 - h_phi1,
        Q_phi2 - h_phi2,
        Q_tau - h_tau,
    )


@kernel
def machine_constants(p):
    """The constant part of M, derived once per run: ``(M_xx = M_yy, M_11, M_22, M_tt)`` and the
    inverses of the last three (M_xy = M_at = M_12 = 0). A tuple the solve keeps in registers:
    divided out per evaluation they would sit on its critical path."""
    m_tot = p[P_M_R] + p[P_M_E] + p[P_M1] + p[P_M2]
    M_11 = p[P_J1] + p[P_M1] * p[P_E1] * p[P_E1]
    M_22 = p[P_J2] + p[P_M2] * p[P_E2] * p[P_E2]
    M_tt = p[P_M_E]
    return m_tot, M_11, M_22, M_tt, 1.0 / M_11, 1.0 / M_22, 1.0 / M_tt
