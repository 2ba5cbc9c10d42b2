"""The trough surface under each column across one machine step, for the feed's sub-steps: cubic
Hermite in time from the surface's displacement and velocity at the step's two ends.

The samples are half a sub-step apart (2 n_sub + 1 of them), the times at which the RK4 stages of
the feed's sub-steps evaluate the contacts (feed_step.py). Their weights are the same in every
machine step and are formed once per run (:func:`hermite_table`): formed per sample in every step,
the sub-steps ran 2-4 % slower.
"""

import numpy as np

from conveyor_twin.physics.kernel import kernel
from conveyor_twin.physics.layout import N_COLUMNS
from conveyor_twin.physics.workspace import (
    HERMITE_RATE,
    HERMITE_VALUE,
    N_HERMITE,
    N_HERMITE_ROWS,
    SURF_ETA,
    SURF_ETA_D,
    SURF_XI,
    SURF_XI_D,
)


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
def hermite_table(dt, n_sub):
    """The weights of :func:`_hermite` at the 2 n_sub + 1 half-sub-step times of a machine step
    ``dt`` (workspace.py's Hermite table)."""
    table = np.empty((2 * n_sub + 1, N_HERMITE_ROWS, N_HERMITE))
    for j in range(2 * n_sub + 1):
        h, d = _hermite(j / (2.0 * n_sub), dt)
        for i in range(N_HERMITE):
            table[j, HERMITE_VALUE, i] = h[i]
            table[j, HERMITE_RATE, i] = d[i]
    return table


@kernel
def _weights(table, j, row):
    """Row ``row`` of sample ``j`` of a Hermite table, as the tuple :func:`_hermite_sum` takes."""
    return table[j, row, 0], table[j, row, 1], table[j, row, 2], table[j, row, 3]


@kernel
def _hermite_sum(weights, s0, s1, value, rate, k):
    """The Hermite combination ``weights`` (of :func:`_hermite`) of row ``value`` of column ``k``
    and its rate row ``rate``, from the surface arrays at the step's start (``s0``) and end
    (``s1``)."""
    h0, h1, h2, h3 = weights
    return h0 * s0[value, k] + h1 * s0[rate, k] + h2 * s1[value, k] + h3 * s1[rate, k]


@kernel
def _copy_end(s0, s1, row, end, samples):
    """Row ``row`` of the first and last samples: the step's ends themselves. The Hermite
    weights there are exactly (1, 0, 0, 0) and (0, 0, 1, 0) (their rates' likewise), so the sums
    they would form are these values, bit for bit."""
    for k in range(N_COLUMNS):
        samples[0, row, k] = s0[row, k]
        samples[end, row, k] = s1[row, k]


@kernel
def interpolate_heights(s0, s1, table, n_sub, samples):
    """The height of the surface under each column at the 2*n_sub + 1 half-sub-step times of one
    machine step (``table``: :func:`hermite_table` of the step and ``n_sub``), into
    ``samples[j, SURF_ETA]``, and its rate at the step's two ends
    (``samples[0 / 2 n_sub, SURF_ETA_D]``): all that ``clear_of_trough_at_samples`` (feed_step.py)
    reads.

    Cubic Hermite in time of the surface trajectory itself, from its displacement and velocity at
    the start (``s0``) and end (``s1``) of the step. The rates in between are left to
    :func:`interpolate_rates`: a step of free flight does not need them.
    """
    end = 2 * n_sub
    for j in range(1, end):
        h = _weights(table, j, HERMITE_VALUE)
        for k in range(N_COLUMNS):
            samples[j, SURF_ETA, k] = _hermite_sum(h, s0, s1, SURF_ETA, SURF_ETA_D, k)
    _copy_end(s0, s1, SURF_ETA, end, samples)
    _copy_end(s0, s1, SURF_ETA_D, end, samples)


@kernel
def interpolate_rates(s0, s1, table, n_sub, samples):
    """The rest of the surface samples of :func:`interpolate_heights`: the vertical and
    horizontal velocity of the surface under each column (rows SURF_ETA_D, SURF_XI_D), the
    derivative of the same Hermite cubics."""
    end = 2 * n_sub
    for j in range(1, end):
        d = _weights(table, j, HERMITE_RATE)
        for k in range(N_COLUMNS):
            samples[j, SURF_ETA_D, k] = _hermite_sum(d, s0, s1, SURF_ETA, SURF_ETA_D, k)
            samples[j, SURF_XI_D, k] = _hermite_sum(d, s0, s1, SURF_XI, SURF_XI_D, k)
    _copy_end(s0, s1, SURF_XI_D, end, samples)  # the heights' call has the vertical rates
