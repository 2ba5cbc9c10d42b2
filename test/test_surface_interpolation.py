"""The trough surface across a machine step (physics/surface_interpolation.py): the samples the
feed's sub-steps take, every one the cubic Hermite combination of the step's two ends."""

import numpy as np
import pytest

from conveyor_twin.physics.layout import N_COLUMNS
from conveyor_twin.physics.surface_interpolation import (
    hermite_table,
    interpolate_heights,
    interpolate_rates,
)
from conveyor_twin.physics.workspace import (
    HERMITE_RATE,
    HERMITE_VALUE,
    N_SURF,
    SURF_ETA,
    SURF_ETA_D,
    SURF_XI,
    SURF_XI_D,
)

DT = 1e-5


def _hermite(table, j, row, s0, s1, value, rate):
    """Sample ``j`` of row ``value`` (``row``: the value or the rate weights), every weight
    applied: the sum the kernels form for the samples between the ends."""
    w = table[j, row]
    return w[0] * s0[value] + w[1] * s0[rate] + w[2] * s1[value] + w[3] * s1[rate]


@pytest.mark.parametrize("n_sub", [1, 2, 3, 4])
def test_every_sample_is_the_hermite_cubic_of_the_steps_ends_to_the_last_bit(n_sub):
    """The ends are copied rather than summed: their weights are exactly (1, 0, 0, 0) and
    (0, 0, 1, 0), so the copy is what the sum gives, bit for bit."""
    rng = np.random.default_rng(n_sub)
    s0, s1 = rng.standard_normal((2, N_SURF, N_COLUMNS)) * 1e-3
    table = hermite_table(DT, n_sub)
    samples = np.full((2 * n_sub + 1, N_SURF, N_COLUMNS), np.nan)
    interpolate_heights(s0, s1, table, n_sub, samples)
    interpolate_rates(s0, s1, table, n_sub, samples)
    for j in range(2 * n_sub + 1):
        eta = _hermite(table, j, HERMITE_VALUE, s0, s1, SURF_ETA, SURF_ETA_D)
        eta_d = _hermite(table, j, HERMITE_RATE, s0, s1, SURF_ETA, SURF_ETA_D)
        xi_d = _hermite(table, j, HERMITE_RATE, s0, s1, SURF_XI, SURF_XI_D)
        np.testing.assert_allclose(samples[j, SURF_ETA], eta, rtol=1e-13, atol=0)
        np.testing.assert_allclose(samples[j, SURF_ETA_D], eta_d, rtol=1e-13, atol=0)
        np.testing.assert_allclose(samples[j, SURF_XI_D], xi_d, rtol=1e-13, atol=0)
    for row in (SURF_ETA, SURF_ETA_D, SURF_XI_D):
        assert np.array_equal(samples[0, row], s0[row])
        assert np.array_equal(samples[-1, row], s1[row])
        assert np.array_equal(samples[0, row], _hermite_end(table, 0, row, s0, s1))
        assert np.array_equal(samples[-1, row], _hermite_end(table, -1, row, s0, s1))


def _hermite_end(table, j, row, s0, s1):
    if row == SURF_ETA:
        return _hermite(table, j, HERMITE_VALUE, s0, s1, SURF_ETA, SURF_ETA_D)
    value = SURF_ETA if row == SURF_ETA_D else SURF_XI
    return _hermite(table, j, HERMITE_RATE, s0, s1, value, row)


def test_the_heights_alone_leave_the_inner_rates_to_the_contact_steps():
    """A step that may fly forms the heights and the end rates only (free-flight check)."""
    rng = np.random.default_rng(7)
    s0, s1 = rng.standard_normal((2, N_SURF, N_COLUMNS))
    samples = np.full((5, N_SURF, N_COLUMNS), np.nan)
    interpolate_heights(s0, s1, hermite_table(DT, 2), 2, samples)
    assert np.isfinite(samples[:, SURF_ETA]).all()
    assert np.isfinite(samples[[0, -1], SURF_ETA_D]).all()
    assert np.isnan(samples[1:-1, SURF_ETA_D]).all() and np.isnan(samples[:, SURF_XI_D]).all()
