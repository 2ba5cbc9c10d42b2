"""The feed of the paper (§3, eqs. 7-10): particles in columns on the trough surface, as kernels.

Twenty particles stand in five columns of four layers at body points (c_k, H) of the trough.
Contact i is particle i on the one below it, or on the trough surface for layer 0: a normal force
of eq. 7 (compressing with k, restituting with k R^2) and regularised Coulomb friction (eqs. 8-9);
each particle then moves by eq. 10. The layer-0 forces are the feed's reaction on the machine's
(x, y, alpha) (``q_feed``, taken by machine.py). The kernels work on the flat work array W of
workspace.py.
"""

import math

import numpy as np

from conveyor_twin.physics.kernel import kernel
from conveyor_twin.physics.layout import (
    ALPHA,
    N_COLUMNS,
    N_PARTICLES,
    P_D,
    P_FEED_ON,
    P_G,
    P_H_SURF,
    P_K_S,
    P_M_N,
    P_MU,
    P_P_EXP,
    P_R,
    P_V_REG,
    X,
    Y,
)
from conveyor_twin.physics.rk4 import RK4_STAGES
from conveyor_twin.physics.workspace import (
    A_ETA,
    A_XI,
    B_ETA,
    B_ETA_D,
    B_XI_D,
    FEED_ETA,
    FEED_ETA_D,
    FEED_XI_D,
    LINE,
    N_BLOCK,
    N_W,
    PHANTOM_ETA,
    SURF_ARM_X,
    SURF_ARM_Y,
    SURF_ETA,
    SURF_ETA_D,
    SURF_XI,
    SURF_XI_D,
    W_F,
    W_S,
    W_T,
)


@kernel
def column_offset(p, k):
    """Horizontal position c_k of feed column k: -2d, -d, 0, d, 2d."""
    return (k - (N_COLUMNS - 1) * 0.5) * p[P_D]


@kernel
def surface_kinematics(x, y, alpha, x_d, y_d, alpha_d, p, surf):
    """Trough surface under each column (the 'layer 0' of eqs. 7-8), from the machine motion.

    Displacement and velocity of body point (c_k, H), and its world arm from the mass centre
    (the lever of the feed's reaction).
    """
    surface_from_trig(x, y, math.cos(alpha), math.sin(alpha), x_d, y_d, alpha_d, p, surf)


@kernel
def surface_from_trig(x, y, ca, sa, x_d, y_d, alpha_d, p, surf):
    """:func:`surface_kinematics` with cos and sin of the pitch already known."""
    H = p[P_H_SURF]
    for k in range(N_COLUMNS):
        c_k = column_offset(p, k)
        wx = ca * c_k - sa * H
        wy = sa * c_k + ca * H
        surf[SURF_XI, k] = x + wx - c_k
        surf[SURF_ETA, k] = y + wy - H
        surf[SURF_XI_D, k] = x_d - alpha_d * wy
        surf[SURF_ETA_D, k] = y_d + alpha_d * wx
        surf[SURF_ARM_X, k] = wx
        surf[SURF_ARM_Y, k] = wy


@kernel
def contact_force(delta, delta_d, k_s, p_exp, R2):
    """Normal force of eq. 7: k delta^p compressing, k R^2 delta^p restituting, 0 apart.

    At exactly zero relative velocity eq. 7's sgn(0) = 0 would give the mean of the two branches,
    so a contact at rest would carry only (1 + R^2)/2 of its load and sink; a resting contact is
    taken as loaded instead, which makes delta = weight/k its static equilibrium.
    Written without branches (selects only) so that the loops over particles vectorise.
    """
    pen = max(delta, 0.0)
    if p_exp != 1.0:
        pen = pen**p_exp
    factor = R2 if delta_d < 0.0 else 1.0
    return k_s * pen * factor


@kernel
def smooth_sign(v, inv_v_reg):
    """sgn(v) of eq. 8, replaced by a linear ramp for |v| < v_reg (regularised Coulomb)."""
    return min(max(v * inv_v_reg, -1.0), 1.0)


@kernel
def load_stage(W, blk, f, src):
    """Copy the feed state f[src:src+80] into the particles' entries of stage block ``blk``."""
    for i in range(N_PARTICLES):
        W[blk + B_ETA + N_COLUMNS + i] = f[src + FEED_ETA + i]
        W[blk + B_XI_D + N_COLUMNS + i] = f[src + FEED_XI_D + i]
        W[blk + B_ETA_D + N_COLUMNS + i] = f[src + FEED_ETA_D + i]


@kernel
def set_surface(W, blk, samples, j):
    """The trough surface under each column (height, its rates) into stage block ``blk``, from the
    surface arrays ``samples[j]`` (indexed, not sliced: a slice in the inner loop costs a view)."""
    for k in range(N_COLUMNS):
        W[blk + B_ETA + k] = samples[j, SURF_ETA, k]
        W[blk + B_ETA_D + k] = samples[j, SURF_ETA_D, k]
        W[blk + B_XI_D + k] = samples[j, SURF_XI_D, k]


@kernel
def feed_constants(p):
    """The feed's constants as the kernels take them, derived once per run:
    ``(k_s, p, R^2, mu, 1/v_reg, 1/m_n, g)`` (k_s = 0 with the feed switched off)."""
    k_s = p[P_K_S] if p[P_FEED_ON] != 0.0 else 0.0
    return k_s, p[P_P_EXP], p[P_R] * p[P_R], p[P_MU], 1.0 / p[P_V_REG], 1.0 / p[P_M_N], p[P_G]


@kernel
def _normal(W, blk, i, k_s, p_exp, R2):
    """Normal force of contact i of stage block ``blk`` (particle i on the body N_COLUMNS entries
    before it): eq. 7."""
    below, on = blk + i, blk + N_COLUMNS + i
    return contact_force(
        W[below + B_ETA] - W[on + B_ETA], W[below + B_ETA_D] - W[on + B_ETA_D], k_s, p_exp, R2
    )


@kernel
def _slip(W, blk, i):
    """Sliding velocity of contact i of stage block ``blk``: the particle's on the body below."""
    return W[blk + B_XI_D + N_COLUMNS + i] - W[blk + B_XI_D + i]


@kernel
def feed_acceleration(W, blk, acc, constants):
    """Eqs. 7-10: the particles' accelerations in stage block ``blk`` into acceleration block
    ``acc``.

    Contact i is particle i on the one below it (i - N_COLUMNS), or on the trough surface for
    layer 0. The contact forces are left in W[W_F:], W[W_T:] (the trough's share:
    :func:`feed_reaction`). ``constants``: :func:`feed_constants` (a tuple, so that nothing is
    reloaded or divided per call).

    The linear law evaluates the contact above each particle again (on the block's phantom layer
    for the top one: :func:`feed_workspace`) rather than reading it back from W[W_F:]: the
    accelerations then come from registers and the loop vectorises; read back, LLVM left them
    scalar, and a sub-step took 20 % longer (benchmarks/physics_breakdown.py). The two
    evaluations of a contact are the same operations on the same numbers; fastmath may contract
    them into the differences differently, so the pair can differ in the last bit. The power law
    keeps one evaluation per contact: its pow costs more than the read-back.
    """
    k_s, p_exp, R2, mu, inv_v_reg, inv_m, g = constants
    up = N_COLUMNS  # from the body below to the particle on it
    if p_exp == 1.0:  # the linear law as its own loop: no pow in the common case
        for i in range(N_PARTICLES):
            f = _normal(W, blk, i, k_s, 1.0, R2)
            t = -mu * f * smooth_sign(_slip(W, blk, i), inv_v_reg)
            f_above = _normal(W, blk, up + i, k_s, 1.0, R2)
            t_above = -mu * f_above * smooth_sign(_slip(W, blk, up + i), inv_v_reg)
            W[W_F + i] = f
            W[W_T + i] = t
            W[acc + A_XI + i] = (t - t_above) * inv_m
            W[acc + A_ETA + i] = (f - f_above) * inv_m - g
    else:
        for i in range(N_PARTICLES):
            f = _normal(W, blk, i, k_s, p_exp, R2)
            W[W_F + i] = f
            W[W_T + i] = -mu * f * smooth_sign(_slip(W, blk, i), inv_v_reg)
        for i in range(N_COLUMNS):  # nothing rests on the top layer
            W[W_F + N_PARTICLES + i] = 0.0
            W[W_T + N_PARTICLES + i] = 0.0
        for i in range(N_PARTICLES):
            W[acc + A_XI + i] = (W[W_T + i] - W[W_T + up + i]) * inv_m
            W[acc + A_ETA + i] = (W[W_F + i] - W[W_F + up + i]) * inv_m - g


@kernel
def feed_workspace():
    """A work array W for the feed kernels: zeros, with the phantom layer of every stage block at
    PHANTOM_ETA, starting on a cache line (workspace.py)."""
    # on a cache line (workspace.LINE): numba aligns its arrays to 32 bytes only
    buf = np.zeros(N_W + LINE)
    lead = (LINE - (buf.ctypes.data // buf.itemsize) % LINE) % LINE
    W = buf[lead : lead + N_W]
    for r in range(RK4_STAGES):
        for k in range(N_COLUMNS):
            W[W_S + r * N_BLOCK + B_ETA + N_COLUMNS + N_PARTICLES + k] = PHANTOM_ETA
    return W


@kernel
def feed_reaction(W, normal, tangential, surf, q_feed):
    """The generalised reaction on the machine's (x, y, alpha) of the layer-0 contact forces (or
    impulses) W[normal:normal+5], W[tangential:tangential+5], levers from the surface array
    ``surf``."""
    qx = 0.0
    qy = 0.0
    qa = 0.0
    for k in range(N_COLUMNS):
        qx -= W[tangential + k]
        qy -= W[normal + k]
        qa += surf[SURF_ARM_Y, k] * W[tangential + k] - surf[SURF_ARM_X, k] * W[normal + k]
    q_feed[X] = qx
    q_feed[Y] = qy
    q_feed[ALPHA] = qa
