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
  Whether it can is judged from the surface at the step's two ends while the feed is well clear
  of the trough, and from the surface's samples across the step near a contact; either way the
  same steps fly.
  A step in which every contact rests takes fewer sub-steps where the contact period allows
  (``contact_steps_per_period``, contact_resolution.py).

Both kernels release the GIL and check the state every ``CHECK_EVERY`` steps; at the first
non-finite state they restore the last checked (good) state in ``s`` and return the number of steps
up to it (otherwise ``n_steps``). A run split into calls repeats the unsplit run bit for bit.

The multirate scheme's feed step is in feed_step.py (the sub-steps and the exact free flight),
on the surface interpolated across the machine step by surface_interpolation.py.

Both take the RK4 coefficients from rk4.py. The machine's and the feed's kernels are inlined here
(``inline="always"``; kernel.py keeps their disk cache consistent), and the parameters reach them
as tuples gathered once per call (``machine_parameters``, ``machine_constants``,
``feed_constants``): read from the parameter vector in every evaluation they cost a third of the
machine's time, since the compiler cannot tell the vector from the arrays the stages write.
"""

import numpy as np

from conveyor_twin.physics.feed import (
    feed_constants,
    feed_reaction,
    feed_workspace,
    surface_from_trig,
)
from conveyor_twin.physics.feed_step import (
    clear_of_trough_at_samples,
    clear_of_trough_throughout,
    feed_rests,
    feed_rk4,
    free_flight,
    particles_stay_apart,
)
from conveyor_twin.physics.kernel import checked_kernel, kernel
from conveyor_twin.physics.layout import (
    ALPHA,
    ETA,
    N_COLUMNS,
    N_FEED_FORCE,
    N_MACHINE,
    N_PARTICLES,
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
from conveyor_twin.physics.machine_step import machine_rk4
from conveyor_twin.physics.model import full_derivative
from conveyor_twin.physics.rk4 import RK4_STAGES, rk4_next_stage, rk4_update
from conveyor_twin.physics.surface_interpolation import (
    hermite_table,
    interpolate_heights,
    interpolate_rates,
)
from conveyor_twin.physics.trig import carried_trig, next_trig, store_trig
from conveyor_twin.physics.workspace import (
    N_FEED,
    N_SURF,
    N_TRIG,
    TRIG_C_ALPHA,
    TRIG_S_ALPHA,
    W_IMPULSE_F,
    W_IMPULSE_T,
    W_Y,
)

#: steps between checks for a non-finite state (a checkpoint copy each time)
CHECK_EVERY = 16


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
    trig = np.empty(N_TRIG)
    samples = np.empty((1, N_SURF, N_COLUMNS))
    surf = samples[0]
    mp = machine_parameters(p)
    mc = machine_constants(p)
    fc = feed_constants(p)
    W = feed_workspace()
    q_feed = np.empty(N_FEED_FORCE)
    k = np.empty((RK4_STAGES, N_STATE))
    stage = np.empty(N_STATE)
    last = s.copy()
    good = 0
    for step in range(n_steps):
        stage[:] = s
        for r in range(RK4_STAGES):
            full_derivative(stage, p, mp, mc, fc, trig, samples, surf, W, q_feed, k[r])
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
def _copy_surface(src, dst):
    for r in range(N_SURF):
        for k in range(N_COLUMNS):
            dst[r, k] = src[r, k]


@kernel
def run_multirate(
    s, q_feed, trig_carry, p, n_steps, dt, n_sub, n_rest, rest, exact_flight, decimation, out
):
    """``n_steps`` machine steps of ``dt``, each with ``n_sub`` particle sub-steps — ``n_rest``
    (<= ``n_sub``) where every contact rests at the step's start (:func:`feed_rests`, limits
    ``rest``) — or, with ``exact_flight``, in one exact free-flight step where no contact can be
    active (feed_step.py: :func:`particles_stay_apart`, then :func:`clear_of_trough_throughout`
    or, near a contact, :func:`clear_of_trough_at_samples`).

    ``q_feed`` (length 3) is the feed reaction carried from step to step, ``trig_carry`` the
    cos/sin of the machine's angles (trig.carried_trig; NaN: none yet): integrator state.
    """
    trig0 = np.empty(N_TRIG)
    surf0 = np.empty((N_SURF, N_COLUMNS))
    surf1 = np.empty((N_SURF, N_COLUMNS))
    samples = np.empty((2 * n_sub + 1, N_SURF, N_COLUMNS))
    f = s[XI:]  # view: the particles are integrated in place
    W = feed_workspace()
    last = s.copy()
    last_q_feed = q_feed.copy()
    last_trig = trig_carry.copy()
    good = 0
    h_sub = dt / n_sub
    h_rest = dt / n_rest
    table_sub = hermite_table(dt, n_sub)
    table_rest = hermite_table(dt, n_rest)
    mp = machine_parameters(p)
    mc = machine_constants(p)
    fc = feed_constants(p)
    g = p[P_G]
    age = 0
    flew = False  # the last step was exact free flight (none yet in this chunk)
    for step in range(-1, n_steps):
        # The surface is evaluated at one place only, at the end of each step (step -1: the start
        # of the chunk): inlined copies of it could round differently, and a run split into chunks
        # would then not repeat the unsplit run bit for bit. The cos/sin of the angles there serve
        # the surface and the next machine step alike.
        if step >= 0:
            alpha0, phi10, phi20 = s[ALPHA], s[PHI1], s[PHI2]
            machine_rk4(s, mp, mc, q_feed, dt, trig0)
            age = next_trig(s, alpha0, phi10, phi20, age, trig0)
        else:
            age = carried_trig(s, trig_carry, trig0)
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
        # A feed that flew through the last step ends it clear of the trough by more than the
        # flight margin, so it cannot rest now. A resting feed is not free, so it needs no
        # free-flight check either.
        resting = n_rest < n_sub and not flew and feed_rests(f, surf0, rest)
        n = n_rest if resting else n_sub
        table = table_rest if resting else table_sub
        heights = False
        flew = False
        if exact_flight and not resting and particles_stay_apart(f, dt):
            flew = clear_of_trough_throughout(f, surf0, surf1, dt, n, g)
            if not flew:
                interpolate_heights(surf0, surf1, table, n, samples)
                heights = True
                flew = clear_of_trough_at_samples(f, samples, dt, n, g)
        if flew:
            free_flight(f, dt, g)
            for i in range(N_FEED_FORCE):
                q_feed[i] = 0.0
        else:
            if not heights:
                interpolate_heights(surf0, surf1, table, n, samples)
            interpolate_rates(surf0, surf1, table, n, samples)
            for i in range(N_FEED):
                W[W_Y + i] = f[i]
            for k in range(N_COLUMNS):
                W[W_IMPULSE_F + k] = 0.0
                W[W_IMPULSE_T + k] = 0.0
            h = h_rest if resting else h_sub
            for sub in range(n):
                feed_rk4(W, samples, 2 * sub, fc, h)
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
                trig_carry[:] = last_trig
                return good
            last[:] = s
            last_q_feed[:] = q_feed
            store_trig(trig0, age, last_trig)
            good = step + 1
        _copy_surface(surf1, surf0)
        if (step + 1) % decimation == 0:
            _record(s, out, (step + 1) // decimation - 1)
    store_trig(trig0, age, trig_carry)
    return n_steps
