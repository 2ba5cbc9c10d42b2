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
  (1e-5 s) later. A step in which no contact can close moves the feed by its exact free flight
  instead (``exact_free_flight``): what the sub-steps would give, without their 16 evaluations.

Both kernels release the GIL and check the state every ``CHECK_EVERY`` steps; at the first
non-finite state they restore the last checked (good) state in ``s`` and return the number of steps
up to it (otherwise ``n_steps``). A run split into calls repeats the unsplit run bit for bit.

Both take the RK4 coefficients from rk4.py. The machine's and the feed's kernels are inlined here
(``inline="always"``; kernel.py keeps their disk cache consistent), and the parameters reach them
as tuples gathered once per call (``machine_parameters``, ``machine_constants``,
``feed_constants``): read from the parameter vector in every evaluation they cost a third of the
machine's time, since the compiler cannot tell the vector from the arrays the stages write.
"""

import numpy as np

from conveyor_twin.physics.feed import (
    feed_acceleration,
    feed_constants,
    feed_reaction,
    load_stage,
    set_surface,
    surface_from_trig,
)
from conveyor_twin.physics.kernel import checked_kernel, kernel
from conveyor_twin.physics.layout import (
    ALPHA,
    ETA,
    N_COLUMNS,
    N_FEED_FORCE,
    N_MACHINE,
    N_PARTICLES,
    N_Q,
    N_STATE,
    P_G,
    PHI1,
    PHI2,
    REC_ETA,
    REC_FEED_V,
    REC_XI,
    V_ALPHA,
    V_X,
    V_Y,
    X,
    XI,
    XI_DOT,
    Y,
)
from conveyor_twin.physics.machine import machine_constants, machine_parameters
from conveyor_twin.physics.machine_solve import machine_acceleration, machine_rates
from conveyor_twin.physics.model import full_derivative
from conveyor_twin.physics.trig import exact_trig, shifted_trig
from conveyor_twin.physics.rk4 import (
    RK4_NODES,
    RK4_STAGES,
    RK4_WEIGHT_SUM,
    RK4_WEIGHTS,
    rk4_combination,
    rk4_next_stage,
    rk4_update,
)
from conveyor_twin.physics.workspace import (
    A_ETA,
    A_XI,
    B_ETA,
    B_ETA_D,
    B_XI_D,
    FEED_ETA,
    FEED_ETA_D,
    FEED_XI,
    FEED_XI_D,
    N_ACC,
    N_BLOCK,
    N_FEED,
    N_SURF,
    N_TRIG,
    N_W,
    SURF_ETA,
    SURF_ETA_D,
    SURF_XI,
    SURF_XI_D,
    TRIG_C_ALPHA,
    TRIG_S_ALPHA,
    W_A,
    W_F,
    W_IMPULSE_F,
    W_IMPULSE_T,
    W_S,
    W_T,
    W_Y,
)

#: steps between checks for a non-finite state (a checkpoint copy each time)
CHECK_EVERY = 16
#: the surface sample each RK4 stage of a feed sub-step is evaluated on: the samples are half a
#: sub-step apart, stage r sits at c_r of the sub-step (RK4_NODES)
_SAMPLE_OF_STAGE = tuple(int(2 * c) for c in RK4_NODES)


@kernel
def _record(s, out, row):
    for i in range(N_MACHINE):
        out[row, i] = s[i]
    v = 0.0
    for i in range(N_PARTICLES):
        v += s[XI_DOT + i]
        out[row, REC_XI + i] = s[XI + i]
        out[row, REC_ETA + i] = s[ETA + i]
    out[row, REC_FEED_V] = v / N_PARTICLES


@checked_kernel
def _all_finite(s):
    for i in range(N_STATE):
        if not np.isfinite(s[i]):
            return False
    return True


@kernel
def run_monolithic(s, p, n_steps, dt, decimation, out):
    """``n_steps`` RK4 steps of all 92 states; a record every ``decimation`` steps into ``out``."""
    qdd = np.empty(N_Q)
    trig = np.empty(N_TRIG)
    samples = np.empty((1, N_SURF, N_COLUMNS))
    surf = samples[0]
    mp = machine_parameters(p)
    mc = machine_constants(p)
    fc = feed_constants(p)
    W = np.zeros(N_W)
    q_feed = np.empty(N_FEED_FORCE)
    k = np.empty((RK4_STAGES, N_STATE))
    stage = np.empty(N_STATE)
    last = s.copy()
    good = 0
    for step in range(n_steps):
        stage[:] = s
        for r in range(RK4_STAGES):
            full_derivative(stage, p, mp, mc, fc, qdd, trig, samples, surf, W, q_feed, k[r])
            rk4_next_stage(s, k, r, dt, N_STATE, stage)
        rk4_update(s, k, dt, N_STATE)
        if (step + 1) % CHECK_EVERY == 0 or step + 1 == n_steps:
            if not _all_finite(s):
                s[:] = last
                return good
            last[:] = s
            good = step + 1
        if (step + 1) % decimation == 0:
            _record(s, out, (step + 1) // decimation - 1)
    return n_steps


@kernel
def _machine_rk4(s, mp, mc, q_feed, dt, qdd, k, stage, trig0, trig):
    """One RK4 step of the 12 machine states with the feed reaction ``q_feed`` held constant;
    ``trig0`` holds cos/sin of the angles at the step's start (``exact_trig``)."""
    for i in range(N_MACHINE):
        stage[i] = s[i]
    for r in range(RK4_STAGES):
        if r == 0:
            for i in range(N_TRIG):
                trig[i] = trig0[i]
        else:
            shifted_trig(
                trig0, stage[ALPHA] - s[ALPHA], stage[PHI1] - s[PHI1], stage[PHI2] - s[PHI2], trig
            )
        machine_acceleration(stage, mp, mc, q_feed, trig, qdd)
        machine_rates(stage, qdd, k[r])
        rk4_next_stage(s, k, r, dt, N_MACHINE, stage)
    rk4_update(s, k, dt, N_MACHINE)


@kernel
def _copy_surface(src, dst):
    for r in range(N_SURF):
        for k in range(N_COLUMNS):
            dst[r, k] = src[r, k]


@kernel
def _hermite(th, dt):
    """Cubic Hermite weights at the fraction ``th`` of a step ``dt``: of the value
    (h00, h10, h01, h11: start value, start rate, end value, end rate) and of the rate
    (d00, d10, d01, d11)."""
    th2 = th * th
    th3 = th2 * th
    d00 = (6.0 * th2 - 6.0 * th) / dt
    return (
        (
            2.0 * th3 - 3.0 * th2 + 1.0,
            (th3 - 2.0 * th2 + th) * dt,
            -2.0 * th3 + 3.0 * th2,
            (th3 - th2) * dt,
        ),
        (d00, 3.0 * th2 - 4.0 * th + 1.0, -d00, 3.0 * th2 - 2.0 * th),
    )


@kernel
def _interpolate_heights(s0, s1, dt, n_sub, samples):
    """The height of the surface under each column at the 2*n_sub + 1 half-sub-step times of one
    machine step, into ``samples[j, SURF_ETA]``, and its rate at the step's two ends
    (``samples[0 / 2 n_sub, SURF_ETA_D]``): all that :func:`_feed_stays_free` reads.

    Cubic Hermite in time of the surface trajectory itself, from its displacement and velocity at
    the start (``s0``) and end (``s1``) of the step. The rates in between are left to
    :func:`_interpolate_rates`: a step of free flight does not need them.
    """
    end = 2 * n_sub
    for j in range(end + 1):
        (h00, h10, h01, h11), _ = _hermite(j / (2.0 * n_sub), dt)
        for k in range(N_COLUMNS):
            samples[j, SURF_ETA, k] = (
                h00 * s0[SURF_ETA, k]
                + h10 * s0[SURF_ETA_D, k]
                + h01 * s1[SURF_ETA, k]
                + h11 * s1[SURF_ETA_D, k]
            )
    for k in range(N_COLUMNS):  # the Hermite rate at the ends is the end rate itself
        samples[0, SURF_ETA_D, k] = s0[SURF_ETA_D, k]
        samples[end, SURF_ETA_D, k] = s1[SURF_ETA_D, k]


@kernel
def _interpolate_rates(s0, s1, dt, n_sub, samples):
    """The rest of the surface samples of :func:`_interpolate_heights`: the vertical and
    horizontal velocity of the surface under each column (rows SURF_ETA_D, SURF_XI_D), the
    derivative of the same Hermite cubics."""
    for j in range(2 * n_sub + 1):
        _, (d00, d10, d01, d11) = _hermite(j / (2.0 * n_sub), dt)
        for k in range(N_COLUMNS):
            samples[j, SURF_ETA_D, k] = (
                d00 * s0[SURF_ETA, k]
                + d10 * s0[SURF_ETA_D, k]
                + d01 * s1[SURF_ETA, k]
                + d11 * s1[SURF_ETA_D, k]
            )
            samples[j, SURF_XI_D, k] = (
                d00 * s0[SURF_XI, k]
                + d10 * s0[SURF_XI_D, k]
                + d01 * s1[SURF_XI, k]
                + d11 * s1[SURF_XI_D, k]
            )


@kernel
def _feed_stage(W, blk, acc, samples, j, fc, w):
    """Evaluate one RK4 stage of the feed (block ``blk`` on surface sample ``j``) into ``acc``, and
    add the layer-0 contact forces, weighted by ``w``, to the step's impulse on the trough."""
    set_surface(W, blk, samples, j)
    feed_acceleration(W, blk, acc, fc)
    for k in range(N_COLUMNS):
        W[W_IMPULSE_F + k] += w * W[W_F + k]
        W[W_IMPULSE_T + k] += w * W[W_T + k]


@kernel
def _next_stage(W, blk, acc, nxt, c):
    """Stage block ``nxt`` = the feed state W[W_Y:] + c * (derivative of stage ``blk``)."""
    up = N_COLUMNS
    for i in range(N_PARTICLES):
        W[nxt + B_ETA + up + i] = W[W_Y + FEED_ETA + i] + c * W[blk + B_ETA_D + up + i]
        W[nxt + B_XI_D + up + i] = W[W_Y + FEED_XI_D + i] + c * W[acc + A_XI + i]
        W[nxt + B_ETA_D + up + i] = W[W_Y + FEED_ETA_D + i] + c * W[acc + A_ETA + i]


@kernel
def _feed_rk4(W, samples, j0, fc, h):
    """One RK4 sub-step ``h`` of the feed state W[W_Y:] (in place) on the surface samples
    j0 .. j0 + 2.

    The stages are written out so that every block offset is a compile-time constant (the loops
    then vectorise); the derivative of a stage's positions is its velocities, read where they are.
    The impulse the feed exchanges with the trough is summed with the RK4 weights.
    """
    S0, S1, S2, S3 = W_S, W_S + N_BLOCK, W_S + 2 * N_BLOCK, W_S + 3 * N_BLOCK
    A0, A1, A2, A3 = W_A, W_A + N_ACC, W_A + 2 * N_ACC, W_A + 3 * N_ACC
    J0, J1, J2, J3 = (
        j0 + _SAMPLE_OF_STAGE[0],
        j0 + _SAMPLE_OF_STAGE[1],
        j0 + _SAMPLE_OF_STAGE[2],
        j0 + _SAMPLE_OF_STAGE[3],
    )
    load_stage(W, S0, W, W_Y)
    _feed_stage(W, S0, A0, samples, J0, fc, h * RK4_WEIGHTS[0] / RK4_WEIGHT_SUM)
    _next_stage(W, S0, A0, S1, RK4_NODES[1] * h)
    _feed_stage(W, S1, A1, samples, J1, fc, h * RK4_WEIGHTS[1] / RK4_WEIGHT_SUM)
    _next_stage(W, S1, A1, S2, RK4_NODES[2] * h)
    _feed_stage(W, S2, A2, samples, J2, fc, h * RK4_WEIGHTS[2] / RK4_WEIGHT_SUM)
    _next_stage(W, S2, A2, S3, RK4_NODES[3] * h)
    _feed_stage(W, S3, A3, samples, J3, fc, h * RK4_WEIGHTS[3] / RK4_WEIGHT_SUM)
    up = N_COLUMNS
    w = h / RK4_WEIGHT_SUM
    for i in range(N_PARTICLES):
        W[W_Y + FEED_XI + i] += w * rk4_combination(
            W[S0 + B_XI_D + up + i],
            W[S1 + B_XI_D + up + i],
            W[S2 + B_XI_D + up + i],
            W[S3 + B_XI_D + up + i],
        )
        W[W_Y + FEED_ETA + i] += w * rk4_combination(
            W[S0 + B_ETA_D + up + i],
            W[S1 + B_ETA_D + up + i],
            W[S2 + B_ETA_D + up + i],
            W[S3 + B_ETA_D + up + i],
        )
        W[W_Y + FEED_XI_D + i] += w * rk4_combination(
            W[A0 + A_XI + i], W[A1 + A_XI + i], W[A2 + A_XI + i], W[A3 + A_XI + i]
        )
        W[W_Y + FEED_ETA_D + i] += w * rk4_combination(
            W[A0 + A_ETA + i], W[A1 + A_ETA + i], W[A2 + A_ETA + i], W[A3 + A_ETA + i]
        )


@kernel
def _feed_stays_free(f, samples, dt, n_sub, g):
    """True if, moving freely (gravity only), no particle touches another or the trough during the
    step: then free flight *is* the feed's motion over the step, and exact.

    Particle on particle: both fall with g, the gap is linear in time, so its two ends decide.
    Particle on trough: the gap (a parabola minus the surface's Hermite cubic) is checked at the
    2 n_sub + 1 surface samples, with a margin ``dts^2 (g + |a_surface|)`` (dts = sample spacing)
    that covers its curvature between samples and the offset of the RK4 stage states the sub-steps
    would have evaluated the contacts at — so those would all have found zero force too.
    """
    top = N_PARTICLES - N_COLUMNS
    free = True
    for i in range(top):
        gap = f[FEED_ETA + N_COLUMNS + i] - f[FEED_ETA + i]
        end = gap + dt * (f[FEED_ETA_D + N_COLUMNS + i] - f[FEED_ETA_D + i])
        free = free & (gap > 0.0) & (end > 0.0)
    if not free:  # resting or colliding feed: decided without the surface
        return False
    n_times = 2 * n_sub + 1
    dts = dt / (n_times - 1)
    for k in range(N_COLUMNS):
        # the Hermite cubic's acceleration is linear in time: its largest magnitude is at an end
        end = n_times - 1
        rise = (samples[end, SURF_ETA, k] - samples[0, SURF_ETA, k]) / dt
        a0 = (
            6.0 * rise - 4.0 * samples[0, SURF_ETA_D, k] - 2.0 * samples[end, SURF_ETA_D, k]
        ) / dt
        a1 = (
            -6.0 * rise + 2.0 * samples[0, SURF_ETA_D, k] + 4.0 * samples[end, SURF_ETA_D, k]
        ) / dt
        margin = dts * dts * (g + max(abs(a0), abs(a1)))
        eta0 = f[FEED_ETA + k]
        v0 = f[FEED_ETA_D + k]
        for j in range(n_times):
            t = j * dts
            free = free & (eta0 + t * (v0 - 0.5 * g * t) - samples[j, SURF_ETA, k] > margin)
        if not free:
            return False
    return True


@kernel
def _free_flight(f, dt, g):
    """The feed's exact motion over ``dt`` under gravity alone (what RK4 gives for it, too)."""
    for i in range(N_PARTICLES):
        f[FEED_XI + i] += dt * f[FEED_XI_D + i]
        f[FEED_ETA + i] += dt * (f[FEED_ETA_D + i] - 0.5 * g * dt)
        f[FEED_ETA_D + i] -= g * dt


@kernel
def run_multirate(s, q_feed, p, n_steps, dt, n_sub, exact_flight, decimation, out):
    """``n_steps`` machine steps of ``dt``, each with ``n_sub`` particle sub-steps — or, with
    ``exact_flight``, in one exact free-flight step where no contact can be active (see
    :func:`_feed_stays_free`).

    ``q_feed`` (length 3) is the feed reaction carried from step to step (integrator state).
    """
    qdd = np.empty(N_Q)
    km = np.empty((RK4_STAGES, N_MACHINE))
    stage_m = np.empty(N_MACHINE)
    trig0 = np.empty(N_TRIG)
    trig = np.empty(N_TRIG)
    surf0 = np.empty((N_SURF, N_COLUMNS))
    surf1 = np.empty((N_SURF, N_COLUMNS))
    samples = np.empty((2 * n_sub + 1, N_SURF, N_COLUMNS))
    f = s[XI:]  # view: the particles are integrated in place
    W = np.zeros(N_W)
    last = s.copy()
    last_q_feed = q_feed.copy()
    good = 0
    h = dt / n_sub
    mp = machine_parameters(p)
    mc = machine_constants(p)
    fc = feed_constants(p)
    g = p[P_G]
    for step in range(-1, n_steps):
        # The surface is evaluated at one place only, at the end of each step (step -1: the start
        # of the chunk): inlined copies of it could round differently, and a run split into chunks
        # would then not repeat the unsplit run bit for bit. The cos/sin of the angles there serve
        # the surface and the next machine step alike.
        if step >= 0:
            _machine_rk4(s, mp, mc, q_feed, dt, qdd, km, stage_m, trig0, trig)
        exact_trig(s, trig0)
        surface_from_trig(
            s[X],
            s[Y],
            trig0[TRIG_C_ALPHA],
            trig0[TRIG_S_ALPHA],
            s[V_X],
            s[V_Y],
            s[V_ALPHA],
            p,
            surf1,
        )
        if step < 0:
            _copy_surface(surf1, surf0)
            continue
        _interpolate_heights(surf0, surf1, dt, n_sub, samples)
        if exact_flight and _feed_stays_free(f, samples, dt, n_sub, g):
            _free_flight(f, dt, g)
            for i in range(N_FEED_FORCE):
                q_feed[i] = 0.0
        else:
            _interpolate_rates(surf0, surf1, dt, n_sub, samples)
            for i in range(N_FEED):
                W[W_Y + i] = f[i]
            for k in range(N_COLUMNS):
                W[W_IMPULSE_F + k] = 0.0
                W[W_IMPULSE_T + k] = 0.0
            for sub in range(n_sub):
                _feed_rk4(W, samples, 2 * sub, fc, h)
            for i in range(N_FEED):
                f[i] = W[W_Y + i]
            # the momentum the feed exchanged with the trough over the step, as a mean force
            feed_reaction(W, W_IMPULSE_F, W_IMPULSE_T, surf1, q_feed)
            for i in range(N_FEED_FORCE):
                q_feed[i] /= dt
        if (step + 1) % CHECK_EVERY == 0 or step + 1 == n_steps:
            if not _all_finite(s):
                s[:] = last
                q_feed[:] = last_q_feed
                return good
            last[:] = s
            last_q_feed[:] = q_feed
            good = step + 1
        _copy_surface(surf1, surf0)
        if (step + 1) % decimation == 0:
            _record(s, out, (step + 1) // decimation - 1)
    return n_steps
