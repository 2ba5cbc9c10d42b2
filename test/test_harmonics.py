"""The least-squares fundamental that the steady-state windows measure with (physics/harmonics)."""

import numpy as np
import pytest

from conveyor_twin.physics.harmonics import harmonic, harmonics, whole_periods

OMEGA = 160.0  # rad/s, the working point


def sampled(columns):
    """Signals sampled every 1e-4 s over whole periods at OMEGA: c ~ Re(c e^{iwt}) + offset."""
    t = 0.0371 + np.arange(25_000) * 1e-4  # a start off any period boundary
    t = t[whole_periods(t, OMEGA)]
    rows = [(c * np.exp(1j * OMEGA * t)).real + offset for c, offset in columns]
    return t, np.column_stack(rows)


def test_harmonics_recovers_each_columns_amplitude_and_phase_beside_an_offset():
    truth = [(1.1e-3 * np.exp(0.4j), 2e-3), (-0.3e-3j, -5e-4), (4.2e-5 * np.exp(-2.9j), 0.0)]
    t, signals = sampled(truth)
    found = harmonics(t, signals, OMEGA)
    assert found.shape == (3,)
    for c, (expected, _) in zip(found, truth):
        assert abs(c - expected) <= 1e-12 * abs(expected)


def test_harmonics_of_several_columns_equals_each_column_alone():
    t, signals = sampled([(1e-3, 1e-4), (2e-3j, 0.0), (5e-4 * np.exp(1.3j), -3e-4)])
    together = harmonics(t, signals, OMEGA)
    alone = [harmonic(t, signals[:, j], OMEGA) for j in range(3)]
    assert isinstance(alone[0], complex)
    # the same factorisation solves every column: equal to rounding
    assert together == pytest.approx(alone, rel=1e-13, abs=1e-19)
