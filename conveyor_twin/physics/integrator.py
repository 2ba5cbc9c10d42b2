"""Fixed-step classical RK4 over the 92 states, in chunks, with decimated records.

Two schemes (``integrator`` parameter):

* ``monolithic`` — one RK4 over all 92 states at ``dt``: the paper's plain setting at
  dt = 1e-5 s. It under-resolves the feed contacts (contact period ~1e-4 s for particles of a few
  grams), which the convergence study quantifies.
* ``multirate`` (default) — the machine (12 states) takes an RK4 step of ``dt`` with the feed's
  reaction held at its mean over the previous step; the particles then take ``n_sub`` RK4
  sub-steps across the same interval on the trough surface, interpolated by cubic Hermite from the
  machine's start and end states. The impulse they exchange with the trough is accumulated with the
  RK4 weights, so the momentum the machine receives equals what the feed received, one step
  (1e-5 s) later.

Both kernels release the GIL and check the state every ``CHECK_EVERY`` steps; at the first
non-finite state they restore the last checked (good) state in ``s`` and return the number of steps
up to it (otherwise ``n_steps``).
"""
import numpy as np
from numba import njit

from conveyor_twin.physics.layout import (
    ALPHA, ETA, N_COLUMNS, N_MACHINE, PHI1, PHI2, N_PARTICLES, N_STATE, REC_ETA, REC_FEED_V, REC_XI, V_ALPHA, V_X,
    V_Y, X, XI, XI_DOT, Y)
from conveyor_twin.physics.model import (
    N_FEED, N_SURF, N_TRIG, N_W, SURF_ARM_X, SURF_ARM_Y, SURF_ETA, SURF_ETA_D, SURF_XI, SURF_XI_D, W_K, W_STAGE,
    exact_trig, feed_derivative, full_derivative, machine_acceleration, shifted_trig, surface_kinematics)

_KERNEL = dict(cache=True, nogil=True, error_model="numpy", fastmath={"nsz", "arcp", "contract", "reassoc"})
#: steps between checks for a non-finite state (a checkpoint copy each time)
CHECK_EVERY = 16


@njit(**_KERNEL)
def _record(s, out, row):
    for i in range(N_MACHINE):
        out[row, i] = s[i]
    v = 0.0
    for i in range(N_PARTICLES):
        v += s[XI_DOT + i]
        out[row, REC_XI + i] = s[XI + i]
        out[row, REC_ETA + i] = s[ETA + i]
    out[row, REC_FEED_V] = v / N_PARTICLES


@njit(cache=True, nogil=True)  # no fastmath here: under reassoc/arcp LLVM may fold a NaN test away
def _all_finite(s):
    for i in range(N_STATE):
        if not np.isfinite(s[i]):
            return False
    return True


@njit(**_KERNEL)
def run_monolithic(s, p, n_steps, dt, decimation, out):
    """``n_steps`` RK4 steps of all 92 states; a record every ``decimation`` steps into ``out``."""
    M = np.empty((6, 6))
    rhs = np.empty(6)
    qdd = np.empty(6)
    trig = np.empty(N_TRIG)
    surf = np.empty((N_SURF, N_COLUMNS))
    W = np.zeros(N_W)
    q_feed = np.empty(3)
    k = np.empty((4, N_STATE))
    stage = np.empty(N_STATE)
    last = s.copy()
    good = 0
    for step in range(n_steps):
        stage[:] = s
        for r in range(4):
            full_derivative(stage, p, M, rhs, qdd, trig, surf, W, q_feed, k[r])
            if r < 3:
                h = 0.5 * dt if r < 2 else dt
                for i in range(N_STATE):
                    stage[i] = s[i] + h * k[r, i]
        for i in range(N_STATE):
            s[i] += dt / 6.0 * (k[0, i] + 2.0 * k[1, i] + 2.0 * k[2, i] + k[3, i])
        if (step + 1) % CHECK_EVERY == 0 or step + 1 == n_steps:
            if not _all_finite(s):
                s[:] = last
                return good
            last[:] = s
            good = step + 1
        if (step + 1) % decimation == 0:
            _record(s, out, (step + 1) // decimation - 1)
    return n_steps


@njit(**_KERNEL)
def _machine_rk4(s, p, q_feed, dt, M, rhs, qdd, k, stage, trig0, trig):
    """One RK4 step of the 12 machine states with the feed reaction ``q_feed`` held constant."""
    for i in range(N_MACHINE):
        stage[i] = s[i]
    exact_trig(s, trig0)
    for r in range(4):
        if r == 0:
            trig[:] = trig0
        else:
            shifted_trig(trig0, stage[ALPHA] - s[ALPHA], stage[PHI1] - s[PHI1], stage[PHI2] - s[PHI2], trig)
        machine_acceleration(stage, p, q_feed, M, rhs, qdd, trig)
        for i in range(6):
            k[r, i] = stage[6 + i]
            k[r, 6 + i] = qdd[i]
        if r < 3:
            h = 0.5 * dt if r < 2 else dt
            for i in range(N_MACHINE):
                stage[i] = s[i] + h * k[r, i]
    for i in range(N_MACHINE):
        s[i] += dt / 6.0 * (k[0, i] + 2.0 * k[1, i] + 2.0 * k[2, i] + k[3, i])


@njit(**_KERNEL)
def _interpolate_surface(s0, s1, dt, n_sub, eta, eta_d, xi_d):
    """The surface under each column at the 2*n_sub + 1 half-sub-step times of one machine step.

    Cubic Hermite in time of the surface trajectory itself, from its displacement and velocity at
    the start (``s0``) and end (``s1``) of the step.
    """
    for j in range(2 * n_sub + 1):
        th = j / (2.0 * n_sub)
        th2 = th * th
        th3 = th2 * th
        h00 = 2.0 * th3 - 3.0 * th2 + 1.0
        h10 = (th3 - 2.0 * th2 + th) * dt
        h01 = -2.0 * th3 + 3.0 * th2
        h11 = (th3 - th2) * dt
        d00 = (6.0 * th2 - 6.0 * th) / dt
        d10 = 3.0 * th2 - 4.0 * th + 1.0
        d01 = -d00
        d11 = 3.0 * th2 - 2.0 * th
        for k in range(N_COLUMNS):
            eta[j, k] = h00 * s0[SURF_ETA, k] + h10 * s0[SURF_ETA_D, k] + h01 * s1[SURF_ETA, k] + h11 * s1[SURF_ETA_D, k]
            eta_d[j, k] = (d00 * s0[SURF_ETA, k] + d10 * s0[SURF_ETA_D, k] + d01 * s1[SURF_ETA, k]
                           + d11 * s1[SURF_ETA_D, k])
            xi_d[j, k] = d00 * s0[SURF_XI, k] + d10 * s0[SURF_XI_D, k] + d01 * s1[SURF_XI, k] + d11 * s1[SURF_XI_D, k]


@njit(**_KERNEL)
def run_multirate(s, q_feed, p, n_steps, dt, n_sub, decimation, out):
    """``n_steps`` machine steps of ``dt``, each with ``n_sub`` particle sub-steps.

    ``q_feed`` (length 3) is the feed reaction carried from step to step (integrator state).
    """
    M = np.empty((6, 6))
    rhs = np.empty(6)
    qdd = np.empty(6)
    km = np.empty((4, N_MACHINE))
    stage_m = np.empty(N_MACHINE)
    trig0 = np.empty(N_TRIG)
    trig = np.empty(N_TRIG)
    surf0 = np.empty((N_SURF, N_COLUMNS))
    surf1 = np.empty((N_SURF, N_COLUMNS))
    n_times = 2 * n_sub + 1
    s_eta = np.empty((n_times, N_COLUMNS))
    s_eta_d = np.empty((n_times, N_COLUMNS))
    s_xi_d = np.empty((n_times, N_COLUMNS))
    f = s[XI:]  # view: the particles are integrated in place
    W = np.zeros(N_W)
    qf = np.empty(3)
    impulse = np.empty(3)
    last = s.copy()
    last_q_feed = q_feed.copy()
    good = 0
    h = dt / n_sub
    surface_kinematics(s[X], s[Y], s[ALPHA], s[V_X], s[V_Y], s[V_ALPHA], p, surf0)
    for step in range(n_steps):
        _machine_rk4(s, p, q_feed, dt, M, rhs, qdd, km, stage_m, trig0, trig)
        surface_kinematics(s[X], s[Y], s[ALPHA], s[V_X], s[V_Y], s[V_ALPHA], p, surf1)
        _interpolate_surface(surf0, surf1, dt, n_sub, s_eta, s_eta_d, s_xi_d)
        arm_x = surf1[SURF_ARM_X]
        arm_y = surf1[SURF_ARM_Y]
        impulse[:] = 0.0
        for sub in range(n_sub):
            for i in range(N_FEED):
                W[W_STAGE + i] = f[i]
            for r in range(4):
                j = 2 * sub + (r + 1) // 2  # stage time: start, middle, middle, end of the sub-step
                kr = W_K + r * N_FEED
                feed_derivative(W, W_STAGE, kr, s_eta[j], s_eta_d[j], s_xi_d[j], arm_x, arm_y, p, qf)
                w = h / 6.0 if (r == 0 or r == 3) else h / 3.0
                impulse[0] += w * qf[0]
                impulse[1] += w * qf[1]
                impulse[2] += w * qf[2]
                if r < 3:
                    c = 0.5 * h if r < 2 else h
                    for i in range(N_FEED):
                        W[W_STAGE + i] = f[i] + c * W[kr + i]
            for i in range(N_FEED):
                f[i] += h / 6.0 * (W[W_K + i] + 2.0 * W[W_K + N_FEED + i] + 2.0 * W[W_K + 2 * N_FEED + i]
                                   + W[W_K + 3 * N_FEED + i])
        for i in range(3):
            q_feed[i] = impulse[i] / dt
        if (step + 1) % CHECK_EVERY == 0 or step + 1 == n_steps:
            if not _all_finite(s):
                s[:] = last
                q_feed[:] = last_q_feed
                return good
            last[:] = s
            last_q_feed[:] = q_feed
            good = step + 1
        surf0[:, :] = surf1
        if (step + 1) % decimation == 0:
            _record(s, out, (step + 1) // decimation - 1)
    return n_steps
