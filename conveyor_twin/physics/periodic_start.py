"""A steady-state run's start on its periodic response: the free transient taken out by shooting.

A pre-synchronised start (``Simulation.presynchronise``) sits on the linear harmonic response,
which misses the full model's by a few per cent (the feed, the motors' slip). The difference rings
down in the machine's free modes, and near the second resonance (damping ratio ~0.002) that takes
seconds: at 2 kg and 150 rad/s the trough amplitude beats by +-6 % at first and by +-0.1 % after
5 s, most of what a sweep point spends settling.

Over n whole vibrator periods the forced response repeats, so the change of the machine's state
(x, y, alpha, tau and their rates) over them is the free part's alone: s(T) - s(0) = (Phi - I)
e(0), with Phi the linearised machine's transition matrix over T (``modes.transition_matrix``).
Solving for e(0) and taking Phi e(0) off s(T) is a step of Newton's method for the periodic
response (shooting), with the linear machine's Phi for the full model's. The feed is carried along
with the trough surface under it, so its contacts keep their compression. The steps repeat until
the change over n periods is below ``tolerance`` of the vibration; a correction after which the
change does not at least halve is undone and ends them (a hopping feed near the resonance is too
far from linear). The settling criterion (``settle``) still decides when the run is steady, and
the simulated time spent here counts as settling. The throw number over the last interval run
tells the settling whether the feed rests (``PeriodicStart.throw_number``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from conveyor_twin.physics import layout as L
from conveyor_twin.physics.engineering import throw_number
from conveyor_twin.physics.harmonics import harmonic
from conveyor_twin.physics.modes import transition_matrix
from conveyor_twin.physics.simulation import Simulation, rest_state
from conveyor_twin.physics.surface import surface_at
from conveyor_twin.physics.workspace import SURF_ETA, SURF_ETA_D, SURF_XI, SURF_XI_D

#: the machine's linear coordinates, then their rates: the state of transition_matrix
MACHINE_COORDINATES = (L.X, L.Y, L.ALPHA, L.TAU)
MACHINE_STATE = np.array(MACHINE_COORDINATES + (L.V_X, L.V_Y, L.V_ALPHA, L.V_TAU))
N_COORDINATES = len(MACHINE_COORDINATES)
#: the most whole periods one shooting interval may take
MAX_PERIODS = 8
#: a free mode is told from the forced response over an interval when its multiplier mu over the
#: interval is this far from 1 (|mu - 1|; a mode that turns a whole number of times in it is not)
MIN_SEPARATION = 0.5
#: a correction is kept when the change over the next interval is at most this share of the one
#: it corrected
MIN_SHRINK = 0.5


@dataclass(frozen=True)
class PeriodicStart:
    """What :func:`shoot_periodic` did: its interval in periods, how many corrections it kept, the
    change over each interval it ran (relative to the vibration), and the throw number over the
    last of them (nan if it ran none)."""

    periods: int
    corrections: int
    defects: tuple[float, ...]
    throw_number: float = math.nan


def shooting_interval(p: np.ndarray, omega: float, dt: float) -> tuple[int, float, np.ndarray]:
    """The fewest whole periods of ``omega`` (at most :data:`MAX_PERIODS`) over which every free
    mode's multiplier is :data:`MIN_SEPARATION` from 1 (else the best separated): the periods,
    their length in whole steps of ``dt``, and Phi over that length."""
    best = None
    for n in range(1, MAX_PERIODS + 1):
        interval = round(n * 2.0 * math.pi / omega / dt) * dt
        phi = transition_matrix(p, omega, interval)
        separation = float(np.min(np.abs(np.linalg.eigvals(phi) - 1.0)))
        if best is None or separation > best[0]:
            best = (separation, n, interval, phi)
        if separation >= MIN_SEPARATION:
            break
    return best[1:]


def move_machine_with_feed(sim: Simulation, new_machine: np.ndarray) -> None:
    """Set the machine's linear state to ``new_machine`` and move every particle by what the
    trough surface under its column moved (position and velocity)."""
    s = sim.state
    before = surface_at(s, sim.p)
    s[MACHINE_STATE] = new_machine
    shift = surface_at(s, sim.p) - before
    columns = np.arange(L.N_PARTICLES) % L.N_COLUMNS
    for block, row in (
        (L.XI, SURF_XI),
        (L.ETA, SURF_ETA),
        (L.XI_DOT, SURF_XI_D),
        (L.ETA_DOT, SURF_ETA_D),
    ):
        s[block : block + L.N_PARTICLES] += shift[row, columns]


def shoot_periodic(
    sim: Simulation, budget_s: float, tolerance: float = 1e-3, max_corrections: int = 4
) -> PeriodicStart:
    """Advance ``sim`` (a pre-synchronised start) in intervals of whole vibrator periods, taking
    the free transient off its machine state after each (the module's docstring), until the change
    over an interval is below ``tolerance`` of the vibration, ``max_corrections`` are made, or a
    correction is undone. Advances at most ``budget_s`` (part of a settling time)."""
    p = sim.p
    rest = rest_state(p)[MACHINE_STATE]  # sagged under the feed, eliminator centred, still
    k = N_COORDINATES
    omega = 0.5 * (sim.state[L.V_PHI1] + sim.state[L.V_PHI2])
    n, interval, phi = shooting_interval(p, omega, sim.dt)
    # the interval is whole steps, so the forced response moved on by lag = interval - n periods
    lag = interval - n * 2.0 * math.pi / omega
    # the rates in radians of vibration, so that a harmonic's state has its amplitude as norm
    scale = np.concatenate([np.ones(k), np.full(k, 1.0 / omega)])
    defects: list[float] = []
    corrections = 0
    uncorrected = None
    record = None
    end = sim.time_s + budget_s
    while sim.time_s + interval <= end:
        s0 = sim.state[MACHINE_STATE]
        record = sim.advance(interval)
        s1 = sim.state[MACHINE_STATE]
        # the forced response's rate at s1, harmonic: (velocities, -omega^2 displacements)
        rate = np.concatenate([s1[k:], -omega * omega * (s1[:k] - rest[:k])])
        change = s1 - lag * rate - s0
        vibration = float(np.linalg.norm(scale * (s1 - rest)))
        defect = float(np.linalg.norm(scale * change)) / max(vibration, 1e-12)
        defects.append(defect)
        if uncorrected is not None and defect > MIN_SHRINK * defects[-2]:
            # the linear machine is too far from this one (a hopping feed): the last correction
            # is undone, its interval's simulated time stays spent, and the throw number is the
            # kept interval's
            sim.state, sim.q_feed, sim.trig_carry, record = uncorrected
            corrections -= 1
            break
        if defect < tolerance or corrections == max_corrections:
            break
        uncorrected = (sim.state.copy(), sim.q_feed.copy(), sim.trig_carry.copy(), record)
        free = phi @ np.linalg.solve(phi - np.eye(len(phi)), change)
        move_machine_with_feed(sim, s1 - free)
        corrections += 1
    throw = math.nan
    if record is not None:  # whole periods, sampled every step: the fit needs no window
        z = abs(harmonic(record.t, record.q[:, L.Y], omega))
        throw = throw_number(z, omega, float(p[L.P_G]))
    return PeriodicStart(n, corrections, tuple(defects), throw)
