"""The classical fourth-order Runge-Kutta method: its coefficients, once, for every stepper.

Butcher tableau (Kutta 1901; as in Hairer, Norsett & Wanner, *Solving Ordinary Differential
Equations I*, 2nd ed., Springer 1993, section II.1, "the classical Runge-Kutta method")::

    0   |
    1/2 | 1/2
    1/2 | 0    1/2
    1   | 0    0    1
    ----+-------------------
        | 1/6  1/3  1/3  1/6

Stage r + 1 starts from y + c_{r+1} h k_r (the only non-zero a_{ij} is a_{r+1,r} = c_{r+1}). The
weights are kept as the integers (1, 2, 2, 1) over their sum 6, so that every stepper forms
``h / 6 * (k0 + 2 k1 + 2 k2 + k3)``: one rounding pattern everywhere (test_rk4.py checks the order
conditions and the h^4 convergence).
"""

from conveyor_twin.physics.kernel import kernel

RK4_STAGES = 4
#: c_r: the stage times as fractions of the step
RK4_NODES = (0.0, 0.5, 0.5, 1.0)
#: b_r * RK4_WEIGHT_SUM
RK4_WEIGHTS = (1.0, 2.0, 2.0, 1.0)
RK4_WEIGHT_SUM = 6.0


@kernel
def rk4_combination(k0, k1, k2, k3):
    """sum_r 6 b_r k_r (to be scaled by h / RK4_WEIGHT_SUM)."""
    return RK4_WEIGHTS[0] * k0 + RK4_WEIGHTS[1] * k1 + RK4_WEIGHTS[2] * k2 + RK4_WEIGHTS[3] * k3


@kernel
def rk4_next_stage(s, k, r, dt, n, stage):
    """After stage ``r``'s derivative k[r], the state of stage r + 1 into ``stage`` (none after
    the last); ``s[:n]`` is the state at the step's start."""
    if r < RK4_STAGES - 1:
        h = RK4_NODES[r + 1] * dt
        for i in range(n):
            stage[i] = s[i] + h * k[r, i]


@kernel
def rk4_update(s, k, dt, n):
    """The step from the stage derivatives k[0..3], in place on s[:n]."""
    for i in range(n):
        s[i] += dt / RK4_WEIGHT_SUM * rk4_combination(k[0, i], k[1, i], k[2, i], k[3, i])
