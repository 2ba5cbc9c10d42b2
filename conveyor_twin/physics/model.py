"""The coupled 46-DOF model of the paper (§3, eqs. 3-11): machine and feed in one derivative.

The machine (eqs. 3-6, 11) is in machine.py and machine_solve.py, the feed (eqs. 7-10) in
feed.py, the work arrays' layout in workspace.py; the state and parameter vectors in layout.py.
The monolithic integrator evaluates this derivative of all 92 states; the multirate one steps
the machine and the feed separately (integrator.py).
"""

from conveyor_twin.physics.feed import (
    feed_acceleration,
    feed_reaction,
    load_stage,
    set_surface,
    surface_from_trig,
)
from conveyor_twin.physics.kernel import kernel
from conveyor_twin.physics.layout import N_MACHINE, N_PARTICLES, V_ALPHA, V_X, V_Y, X, XI, Y
from conveyor_twin.physics.machine_solve import machine_acceleration, machine_rates
from conveyor_twin.physics.trig import exact_trig
from conveyor_twin.physics.workspace import (
    A_ETA,
    A_XI,
    FEED_ETA,
    FEED_ETA_D,
    FEED_XI,
    FEED_XI_D,
    TRIG_C_ALPHA,
    TRIG_S_ALPHA,
    W_A,
    W_F,
    W_S,
    W_T,
)


@kernel
def full_derivative(s, p, mp, mc, fc, trig, samples, surf, W, q_feed, ds):
    """ds/dt of all 92 states with the feed coupled in the same evaluation (monolithic RK4).

    ``mp``, ``mc``, ``fc``: :func:`machine_parameters`, :func:`machine_constants`,
    :func:`feed_constants` of ``p``; ``surf`` is ``samples[0]`` (work space for the surface
    under the columns).
    """
    exact_trig(s, trig)
    surface_from_trig(
        s[X], s[Y], trig[TRIG_C_ALPHA], trig[TRIG_S_ALPHA], s[V_X], s[V_Y], s[V_ALPHA], p, surf
    )
    load_stage(W, W_S, s, XI)
    set_surface(W, W_S, samples, 0)
    feed_acceleration(W, W_S, W_A, fc)
    feed_reaction(W, W_F, W_T, surf, q_feed)
    for i in range(N_PARTICLES):
        ds[XI + FEED_XI + i] = s[XI + FEED_XI_D + i]
        ds[XI + FEED_ETA + i] = s[XI + FEED_ETA_D + i]
        ds[XI + FEED_XI_D + i] = W[W_A + A_XI + i]
        ds[XI + FEED_ETA_D + i] = W[W_A + A_ETA + i]
    rates = machine_rates(s, machine_acceleration(s, mp, mc, q_feed, trig))
    for i in range(N_MACHINE):
        ds[i] = rates[i]
