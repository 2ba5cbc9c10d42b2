"""The feed's motion across one machine step of the multirate scheme, on the surface samples of
surface_interpolation.py: ``n_sub`` RK4 sub-steps, or, where no contact can close during the
step, its exact free flight (what the sub-steps would give, without their evaluations); and
whether every contact rests, where fewer sub-steps do (contact_resolution.py).
"""

from conveyor_twin.physics.feed import feed_acceleration, load_stage, set_surface
from conveyor_twin.physics.kernel import kernel
from conveyor_twin.physics.layout import N_COLUMNS, N_PARTICLES
from conveyor_twin.physics.rk4 import RK4_NODES, RK4_WEIGHT_SUM, RK4_WEIGHTS, rk4_combination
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
    REST_DELTA,
    REST_RATE,
    SURF_ETA,
    SURF_ETA_D,
    W_A,
    W_F,
    W_IMPULSE_F,
    W_IMPULSE_T,
    W_S,
    W_T,
    W_Y,
)

#: the surface sample each RK4 stage of a feed sub-step is evaluated on: the samples are half a
#: sub-step apart, stage r sits at c_r of the sub-step (RK4_NODES)
_SAMPLE_OF_STAGE = tuple(int(2 * c) for c in RK4_NODES)
#: what :func:`clear_of_trough_throughout` keeps above the samples' margin, m: far above the
#: rounding of mm-sized heights (1e-19 m), far below a flying particle's clearance (um to mm)
CLEARANCE_ROUNDING_M = 1e-9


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
def feed_rk4(W, samples, j0, fc, h):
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
def particles_stay_apart(f, dt):
    """True if, moving freely, no particle touches the one below it during the step: both fall
    with g, so the gap is linear in time and its two ends decide."""
    top = N_PARTICLES - N_COLUMNS
    apart = True
    for i in range(top):
        gap = f[FEED_ETA + N_COLUMNS + i] - f[FEED_ETA + i]
        end = gap + dt * (f[FEED_ETA_D + N_COLUMNS + i] - f[FEED_ETA_D + i])
        apart = apart & (gap > 0.0) & (end > 0.0)
    return apart


@kernel
def _flight_margin(eta0, v0, eta1, v1, dt, dts, g):
    """``dts^2 (g + |a_surface|)``, the margin of :func:`clear_of_trough_at_samples` for the
    surface's Hermite cubic from (eta0, v0) to (eta1, v1) over ``dt`` (samples ``dts`` apart),
    and that largest |a_surface|: the cubic's acceleration is linear in time, so it is largest at
    an end."""
    rise = (eta1 - eta0) / dt
    a0 = (6.0 * rise - 4.0 * v0 - 2.0 * v1) / dt
    a1 = (-6.0 * rise + 2.0 * v0 + 4.0 * v1) / dt
    a = max(abs(a0), abs(a1))
    return dts * dts * (g + a), a


@kernel
def clear_of_trough_at_samples(f, samples, dt, n_sub, g):
    """True if, moving freely, no particle of layer 0 touches the trough during the step: the gap
    (a parabola minus the surface's Hermite cubic) is checked at the 2 n_sub + 1 surface samples,
    with the margin of :func:`_flight_margin`, which covers its curvature between samples and the
    offset of the RK4 stage states the sub-steps would have evaluated the contacts at — so those
    would all have found zero force too."""
    n_times = 2 * n_sub + 1
    end = n_times - 1
    dts = dt / end
    for k in range(N_COLUMNS):
        margin, _ = _flight_margin(
            samples[0, SURF_ETA, k],
            samples[0, SURF_ETA_D, k],
            samples[end, SURF_ETA, k],
            samples[end, SURF_ETA_D, k],
            dt,
            dts,
            g,
        )
        eta0 = f[FEED_ETA + k]
        v0 = f[FEED_ETA_D + k]
        free = True
        for j in range(n_times):
            t = j * dts
            free = free & (eta0 + t * (v0 - 0.5 * g * t) - samples[j, SURF_ETA, k] > margin)
        if not free:
            return False
    return True


@kernel
def clear_of_trough_throughout(f, surf0, surf1, dt, n_sub, g):
    """True if layer 0 is so far above the trough that :func:`clear_of_trough_at_samples` is
    sure to hold, judged from the surface arrays at the step's two ends only (no samples needed).

    With |a_surface| <= a (:func:`_flight_margin`), the surface rises by at most
    v_s t + a t^2 / 2 and the particle falls by at most -v t + g t^2 / 2 in a time t <= dt, so the
    gap stays above gap_0 - dt max(v_s - v, 0) - (g + a) dt^2 / 2. If that exceeds the samples'
    margin by :data:`CLEARANCE_ROUNDING_M`, every sample passes, rounding included: the decision,
    and so the step, is the same as with the samples; a step this close to a contact is left to
    them."""
    dts = dt / (2 * n_sub)
    clear = True
    for k in range(N_COLUMNS):
        v_s = surf0[SURF_ETA_D, k]
        margin, a = _flight_margin(
            surf0[SURF_ETA, k], v_s, surf1[SURF_ETA, k], surf1[SURF_ETA_D, k], dt, dts, g
        )
        v = f[FEED_ETA_D + k]
        lowest = (
            f[FEED_ETA + k] - surf0[SURF_ETA, k] - dt * max(v_s - v, 0.0) - 0.5 * (g + a) * dt * dt
        )
        clear = clear & (lowest > margin + CLEARANCE_ROUNDING_M)
    return clear


@kernel
def free_flight(f, dt, g):
    """The feed's exact motion over ``dt`` under gravity alone (what RK4 gives for it, too)."""
    for i in range(N_PARTICLES):
        f[FEED_XI + i] += dt * f[FEED_XI_D + i]
        f[FEED_ETA + i] += dt * (f[FEED_ETA_D + i] - 0.5 * g * dt)
        f[FEED_ETA_D + i] -= g * dt


@kernel
def feed_rests(f, surf, rest):
    """True if every contact of the feed state ``f`` on the surface array ``surf`` rests: closed,
    with its compression and the rate of it below the limits ``rest`` of its layer
    (contact_resolution.rest_limits). Compression is the body below minus the particle, as in
    feed.feed_acceleration."""
    rests = True
    for k in range(N_COLUMNS):  # layer 0 on the trough surface
        delta = surf[SURF_ETA, k] - f[FEED_ETA + k]
        rate = surf[SURF_ETA_D, k] - f[FEED_ETA_D + k]
        rests = rests & (delta > 0.0) & (delta < rest[REST_DELTA, 0])
        rests = rests & (abs(rate) < rest[REST_RATE, 0])
    for i in range(N_COLUMNS, N_PARTICLES):  # every other particle on the one below it
        j = i // N_COLUMNS
        delta = f[FEED_ETA + i - N_COLUMNS] - f[FEED_ETA + i]
        rate = f[FEED_ETA_D + i - N_COLUMNS] - f[FEED_ETA_D + i]
        rests = rests & (delta > 0.0) & (delta < rest[REST_DELTA, j])
        rests = rests & (abs(rate) < rest[REST_RATE, j])
    return rests
