"""The one set of RK4 coefficients is the classical method, and its steppers converge as h^4."""

from fractions import Fraction

import numpy as np
import pytest

from conveyor_twin.physics import layout as L
from conveyor_twin.physics import workspace as WS
from conveyor_twin.physics.feed import feed_constants, feed_workspace
from conveyor_twin.physics.feed_step import feed_rk4
from conveyor_twin.physics.rk4 import (
    RK4_NODES,
    RK4_STAGES,
    RK4_WEIGHT_SUM,
    RK4_WEIGHTS,
    rk4_next_stage,
    rk4_update,
)
from conveyor_twin.physics.simulation import Simulation


def test_coefficients_satisfy_the_eight_order_conditions_of_order_four():
    c = [Fraction(x) for x in RK4_NODES]
    b = [Fraction(w) / Fraction(RK4_WEIGHT_SUM) for w in RK4_WEIGHTS]
    # explicit, a_{r+1,r} = c_{r+1}: stage r + 1 starts from y + c_{r+1} h k_r
    a = [[Fraction(0)] * RK4_STAGES for _ in range(RK4_STAGES)]
    for r in range(RK4_STAGES - 1):
        a[r + 1][r] = c[r + 1]
    n = range(RK4_STAGES)
    assert all(sum(a[i]) == c[i] for i in n)  # row sums are the nodes
    conditions = [
        (sum(b), 1),
        (sum(b[i] * c[i] for i in n), Fraction(1, 2)),
        (sum(b[i] * c[i] ** 2 for i in n), Fraction(1, 3)),
        (sum(b[i] * a[i][j] * c[j] for i in n for j in n), Fraction(1, 6)),
        (sum(b[i] * c[i] ** 3 for i in n), Fraction(1, 4)),
        (sum(b[i] * c[i] * a[i][j] * c[j] for i in n for j in n), Fraction(1, 8)),
        (sum(b[i] * a[i][j] * c[j] ** 2 for i in n for j in n), Fraction(1, 12)),
        (sum(b[i] * a[i][j] * a[j][k] * c[k] for i in n for j in n for k in n), Fraction(1, 24)),
    ]
    assert [got for got, _ in conditions] == [want for _, want in conditions]


def _oscillator_error(dt: float, omega: float = 2 * np.pi, t_end: float = 1.0) -> float:
    """Norm of the state error at t_end of y'' = -omega^2 y, y(0) = 1, stepped with the shared
    RK4 kernels (the state's norm: at a turning point y alone would show only the h^5 amplitude
    error, not the h^4 phase error)."""
    s = np.array([1.0, 0.0])
    k = np.empty((RK4_STAGES, 2))
    stage = np.empty(2)
    for _ in range(int(round(t_end / dt))):
        stage[:] = s
        for r in range(RK4_STAGES):
            k[r] = (stage[1], -(omega**2) * stage[0])
            rk4_next_stage(s, k, r, dt, 2, stage)
        rk4_update(s, k, dt, 2)
    return float(np.hypot(s[0] - np.cos(omega * t_end), s[1] / omega + np.sin(omega * t_end)))


def test_shared_rk4_kernels_error_drops_sixteen_fold_when_the_step_halves():
    e1, e2, e3 = (_oscillator_error(dt) for dt in (1 / 50, 1 / 100, 1 / 200))
    assert e1 < 1e-4  # in the asymptotic range: omega dt = 0.13
    assert e1 / e2 == pytest.approx(16.0, rel=0.05)
    assert e2 / e3 == pytest.approx(16.0, rel=0.05)


def _chain_error(h: float, t_end: float = 2e-4) -> float:
    """Max |eta error| at t_end, relative to the largest initial displacement, of the feed stepper
    on a still trough: each column is a chain of four particles on linear contacts (R = 1, no
    friction) released 10 % off its static compression, a linear system with the exact solution
    of its modes."""
    sim = Simulation(
        {"feed_mass_kg": 1.0, "restitution_coefficient": 1.0, "friction_coefficient": 0.0}
    )
    p = sim.p
    m, k, g = p[L.P_M_N], p[L.P_K_S], p[L.P_G]
    layers = L.N_LAYERS
    # static heights of one column (each contact compressed by the weight it carries) ...
    eta_eq = -np.cumsum([m * g * (layers - j) / k for j in range(layers)])
    # ... and the stiffness matrix of the chain about them (bottom contact on the fixed surface)
    A = 2.0 * np.eye(layers) - np.eye(layers, k=1) - np.eye(layers, k=-1)
    A[-1, -1] = 1.0
    lam, V = np.linalg.eigh(k / m * A)
    u0 = 0.1 * eta_eq
    exact = eta_eq + V @ (np.cos(np.sqrt(lam) * t_end) * (V.T @ u0))
    W = feed_workspace()
    for layer in range(layers):
        for column in range(L.N_COLUMNS):
            W[WS.W_Y + WS.FEED_ETA + L.particle_index(column, layer)] = eta_eq[layer] + u0[layer]
    samples = np.zeros((3, WS.N_SURF, L.N_COLUMNS))  # the surface at rest at eta = 0
    fc = feed_constants(p)
    for _ in range(int(round(t_end / h))):
        feed_rk4(W, samples, 0, fc, h)
    eta = W[WS.W_Y + WS.FEED_ETA : WS.W_Y + WS.FEED_ETA + L.N_PARTICLES].reshape(
        layers, L.N_COLUMNS
    )
    assert (np.diff(np.concatenate([[0.0], eta[:, 0]])) < 0).all()  # every contact stayed closed
    return float(np.abs(eta - exact[:, None]).max() / np.abs(u0).max())


def test_feed_stepper_error_drops_sixteen_fold_when_the_sub_step_halves():
    e1, e2, e3 = (_chain_error(h) for h in (1e-6, 5e-7, 2.5e-7))
    # highest mode: omega h = 0.084 at 1e-6 s; round-off (1e-16 relative) stays far below e3
    assert e1 < 1e-7
    assert e1 / e2 == pytest.approx(16.0, rel=0.1)
    assert e2 / e3 == pytest.approx(16.0, rel=0.1)
