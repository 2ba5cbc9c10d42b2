"""Fewer feed sub-steps where the feed rests, more where a light feed's contacts need them
(``contact_steps_per_period``): how many, and what counts as resting.

The stiff part of the feed is its contacts. A particle of mass m_n on a contact spring k_s
(eq. 7) swings with the period T_c = 2 pi sqrt(m_n / k_s); a resting contact only follows the
trough's slow motion with a small chatter at that period, and holding a fixed number of sub-steps
per T_c holds its resolution fixed whatever the feed mass: heavy feed (long T_c) needs fewer. An
impact is another matter: its error grows with the jump of eq. 7's force at the turn from
compressing to restituting, which is of its depth, and at hopping feed it stays with
``contact_substeps`` (the convergence study and the sweep against 8 sub-steps showed the fewer
sub-steps losing accuracy there: docs/convergence.md).

A contact rests when it is closed and both its compression and the rate of it are within
:data:`REST_FACTOR` times those of its static load: a resting stack under the trough's vibration
stays within 2.8 and 0.17 times at 4 kg/150 rad/s, 3.9 and 0.26 times at 0.3 kg/159 rad/s (its
load at most doubles where the throw number is below 1, and unloading along k R^2 lets it creep
to about twice its static compression), while an impact at the working point (1 kg, 160 rad/s)
compresses a contact up to 310 times (benchmarks/resting_contacts.py). A machine
step takes the fewer sub-steps when every contact rests at its start: within the step (a tenth
of T_c or less) a resting contact cannot open and close again.

The default, 30 sub-steps per period, is the resolution that 4 sub-steps give at 0.3 kg (30.8
per period), where the convergence study proved them enough.
"""

import math

import numpy as np

from conveyor_twin.physics.layout import N_LAYERS, P_G, P_K_S, P_M_N, P_P_EXP
from conveyor_twin.physics.workspace import N_REST, REST_DELTA, REST_RATE

#: a contact rests while its compression and the rate of it are within this many times those of
#: its static load
REST_FACTOR = 10.0


def contact_period_s(p) -> float:
    """T_c = 2 pi sqrt(m_n / k_s) of one particle on one contact of parameter vector ``p``."""
    return 2.0 * math.pi * math.sqrt(p[P_M_N] / p[P_K_S])


def substeps_for(dt: float, period_s: float, steps_per_period: float) -> int:
    """The fewest sub-steps of a machine step ``dt`` that hold ``steps_per_period`` in
    ``period_s`` (at least 1)."""
    # the relative 1e-12 keeps a ratio that is whole up to rounding from taking one more
    return max(1, math.ceil(dt * steps_per_period / period_s * (1.0 - 1e-12)))


#: the most sub-steps :func:`impact_substeps` adds up to (the smallest feed, 1e-4 kg, takes 214 at
#: the paper's step): a feed or a step beyond it runs under-resolved, and a divergence says so
MAX_IMPACT_SUBSTEPS = 256


def impact_substeps(p, dt: float, n_sub: int, steps_per_period: float) -> int:
    """The sub-steps of a machine step with a contact that does not rest: ``n_sub``, or more
    where the contact period would hold fewer than ``steps_per_period`` of them (a feed lighter
    than 0.3 kg at the shipped step and stiffness; a coarser step or a stiffer contact at any
    mass), up to :data:`MAX_IMPACT_SUBSTEPS`; ``n_sub`` with 0 per period. The resolution the
    convergence study proved at 0.3 kg holds so: with 4 sub-steps a 0.002 kg feed at 162 rad/s
    took 2.8 per period and ran backwards (-0.17 m/s against +0.14 m/s with 16)."""
    if steps_per_period == 0.0:
        return n_sub
    needed = substeps_for(dt, contact_period_s(p), steps_per_period)
    return max(n_sub, min(needed, MAX_IMPACT_SUBSTEPS))


def resting_substeps(p, dt: float, n_sub: int, steps_per_period: float) -> int:
    """The sub-steps of a machine step in which every contact rests: those that hold
    ``steps_per_period`` in the contact period, at most ``n_sub`` (``n_sub`` with 0 per period)."""
    if steps_per_period == 0.0:
        return n_sub
    return min(n_sub, substeps_for(dt, contact_period_s(p), steps_per_period))


def rest_limits(p) -> np.ndarray:
    """(N_REST, N_LAYERS): for the contact under layer j, the largest compression (row
    REST_DELTA) and rate of compression (row REST_RATE) at which it counts as resting:
    REST_FACTOR times its static compression under the N_LAYERS - j particles on it, and that
    times the contact's angular frequency there (sqrt(slope / m_n): 2 pi / T_c for the linear
    law). Zero without gravity (no static load: nothing counts as resting)."""
    m_n, k_s, p_exp = p[P_M_N], p[P_K_S], p[P_P_EXP]
    limits = np.zeros((N_REST, N_LAYERS))
    for j in range(N_LAYERS):
        static = ((N_LAYERS - j) * m_n * max(p[P_G], 0.0) / k_s) ** (1.0 / p_exp)
        slope = p_exp * k_s * static ** (p_exp - 1.0) if p_exp != 1.0 else k_s
        limits[REST_DELTA, j] = REST_FACTOR * static
        limits[REST_RATE, j] = REST_FACTOR * static * math.sqrt(slope / m_n)
    return limits


def describe(contact_substeps: int, steps_per_period: float | None) -> str:
    """The sub-step setting in words, for tables and logs."""
    if not steps_per_period:
        return f"{contact_substeps} sub-steps"
    return (
        f"{contact_substeps} sub-steps, fewer where the feed rests ({steps_per_period:g} per "
        "contact period)"
    )
