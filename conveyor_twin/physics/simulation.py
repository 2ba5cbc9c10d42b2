"""A running instance of the model: state, time, inputs, and chunked integration.

This is the ROS-free object that sim_node, the CLI and the sweeps drive. Inputs (synchronous
and break-down speed from the drive, feed mass, excitation) change between chunks without any
jump in the machine state.
"""

from __future__ import annotations

import contextlib
import copy
import math
import time
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from conveyor_twin.errors import DivergenceError
from conveyor_twin.params.sim import SIM_PARAMS
from conveyor_twin.params.spec import validate, validate_value
from conveyor_twin.physics import contact_resolution
from conveyor_twin.physics import layout as L
from conveyor_twin.physics.feed_step import feed_rests
from conveyor_twin.physics.integrator import run_monolithic, run_multirate
from conveyor_twin.physics.modes import harmonic_response, linear_matrices
from conveyor_twin.physics.supply_limits import check_start_speed, check_supply
from conveyor_twin.physics.surface import surface_at
from conveyor_twin.physics.workspace import (
    N_TRIG_CARRY,
    SURF_ETA,
    SURF_ETA_D,
    SURF_XI,
    SURF_XI_D,
)

_SPECS = {s.name: s for s in SIM_PARAMS}


def pack_parameters(values: Mapping[str, Any]) -> np.ndarray:
    """The kernels' parameter vector from validated sim parameters (SI; beta in rad)."""
    p = np.zeros(L.N_P)
    for name, slot in L.MODEL_SLOTS.items():
        p[slot] = float(values[name])
    p[L.P_BETA] = math.radians(values["vibration_angle_deg"])
    p[L.P_COS_BETA] = math.cos(p[L.P_BETA])  # derived once: the kernels need them every evaluation
    p[L.P_SIN_BETA] = math.sin(p[L.P_BETA])
    p[L.P_STOP_ON] = 1.0 if values["eliminator_stop_enabled"] else 0.0
    p[L.P_FEED_ON] = 1.0
    set_excitation(p, values, values["excitation_n"])
    p[L.P_M_N] = values["feed_mass_kg"] / L.N_PARTICLES
    return p


def packed_parameters(
    values: Mapping[str, Any], feed_mass_kg: float | None = None, excitation_n: int | None = None
) -> np.ndarray:
    """:func:`pack_parameters` of sim parameters ``values`` (validated here), with the feed mass
    and / or the excitation replaced."""
    v = dict(values)
    if feed_mass_kg is not None:
        v["feed_mass_kg"] = float(feed_mass_kg)
    if excitation_n is not None:
        v["excitation_n"] = int(excitation_n)
    return pack_parameters(validate(SIM_PARAMS, v))


def set_excitation(p: np.ndarray, values: Mapping[str, Any], excitation_n: int) -> None:
    m_u = (
        values["unbalance_mass_40n_kg"] if excitation_n == 40 else values["unbalance_mass_80n_kg"]
    )
    p[L.P_M1] = m_u
    p[L.P_M2] = m_u


def rest_state(p: np.ndarray) -> np.ndarray:
    """The machine at static equilibrium: motors still with both unbalances hanging down, the
    trough sagged under the feed's weight, the feed stacked at rest on it.

    Hanging unbalances put their resultant force vertical (phi1 - phi2 = -pi), 60 deg away from
    the synchronous phase along beta; after a start from rest the vibrators pull into that phase
    slowly (see ``presynchronise``).
    """
    s = np.zeros(L.N_STATE)
    s[[L.X, L.Y, L.ALPHA]] = static_sag(p)
    s[L.PHI1] = (
        -0.5 * math.pi - s[L.ALPHA]
    )  # u_1 = (cos phi1, sin phi1) turned by alpha points down
    s[L.PHI2] = 0.5 * math.pi + s[L.ALPHA]  # u_2 = (cos phi2, -sin phi2) likewise
    seat_feed(s, p)
    return s


def static_sag(p: np.ndarray) -> np.ndarray:
    """(x, y, alpha) of static equilibrium under the feed's weight (the suspension carries the
    rest)."""
    _, _, K = linear_matrices(p, 1.0, "none")
    weight = static_feed_reaction(p)
    # least squares: a direction without a spring (k = 0 is allowed) has no sag; it stays 0
    return np.linalg.lstsq(K[:3, :3], weight, rcond=None)[0]


def seat_feed(s: np.ndarray, p: np.ndarray) -> None:
    """Put the particles at rest on the trough surface, each contact compressed by its load."""
    surf = surface_at(s, p)
    weight = p[L.P_M_N] * p[L.P_G]
    for k in range(L.N_COLUMNS):
        eta = surf[SURF_ETA, k]
        for j in range(L.N_LAYERS):
            i = L.particle_index(k, j)
            load = weight * (L.N_LAYERS - j)
            eta -= (load / p[L.P_K_S]) ** (1.0 / p[L.P_P_EXP])
            s[L.XI + i] = surf[SURF_XI, k]
            s[L.ETA + i] = eta
            s[L.XI_DOT + i] = surf[SURF_XI_D, k]
            s[L.ETA_DOT + i] = surf[SURF_ETA_D, k]


def static_feed_reaction(p: np.ndarray) -> np.ndarray:
    """The feed's reaction on (x, y, alpha) at rest: its weight (symmetric columns: no moment)."""
    return np.array([0.0, -L.N_PARTICLES * p[L.P_M_N] * p[L.P_G] * p[L.P_FEED_ON], 0.0])


def _record_columns(start: int, n: int) -> property:
    """A :class:`Record` property: the view of its ``n`` columns from ``start`` on."""
    return property(lambda record: record.data[:, start : start + n])


@dataclass
class Record:
    """Decimated samples of a stretch of simulation: ``t`` (n,) and ``data`` (n, N_REC)."""

    t: np.ndarray
    data: np.ndarray

    q = _record_columns(L.REC_Q, L.N_Q)
    qd = _record_columns(L.REC_QD, L.N_Q)
    xi = _record_columns(L.REC_XI, L.N_PARTICLES)
    eta = _record_columns(L.REC_ETA, L.N_PARTICLES)

    @property
    def feed_velocity(self) -> np.ndarray:
        return self.data[:, L.REC_FEED_V]

    def last(self, n: int) -> "Record":
        """The last ``n`` samples (all of them if there are fewer)."""
        return Record(self.t[-n:], self.data[-n:]) if n > 0 else Record(self.t[:0], self.data[:0])

    @staticmethod
    def concatenate(records: list["Record"]) -> "Record":
        return Record(
            np.concatenate([r.t for r in records]), np.concatenate([r.data for r in records])
        )


class Simulation:
    """The 46-DOF conveyor, integrated with fixed-step RK4 in chunks.

    ``values`` are sim parameters (names of ``params/sim.py``); missing ones take their defaults.
    """

    def __init__(self, values: Mapping[str, Any] | None = None, feed: bool = True):
        self.values = validate(SIM_PARAMS, dict(values or {}))
        self.p = pack_parameters(self.values)
        # feed=False: the empty machine (the particles exist but touch nothing)
        self.p[L.P_FEED_ON] = 1.0 if feed else 0.0
        self.dt = self.values["time_step_s"]
        self.n_sub = self.values["contact_substeps"]
        self.scheme = self.values["integrator"]
        self.exact_flight = self.values["exact_free_flight"]
        self.reset()

    # --- state
    def reset(self) -> None:
        """Back to the machine at rest with the feed seated (the initial state)."""
        self.state = rest_state(self.p)
        self.q_feed = static_feed_reaction(self.p)
        # the multirate scheme's cos/sin of the machine's angles (trig.carried_trig); NaN: none
        self.trig_carry = np.full(N_TRIG_CARRY, np.nan)
        self.time_s = 0.0

    @property
    def feed_mass_kg(self) -> float:
        return self.p[L.P_M_N] * L.N_PARTICLES

    @property
    def n_impact(self) -> int:
        """The feed's sub-steps in a machine step with a contact that does not rest:
        ``contact_substeps``, more for a feed too light for them (contact_resolution.py); from the
        feed mass, so chosen anew when it changes. ``n_sub`` for the monolithic scheme, which has
        no steps of its own for the feed."""
        if self.scheme != "multirate":
            return self.n_sub
        return contact_resolution.impact_substeps(
            self.p, self.dt, self.n_sub, self.values["contact_steps_per_period"]
        )

    @property
    def n_rest(self) -> int:
        """The feed's sub-steps in a machine step where every contact rests (at most
        :attr:`n_impact`; contact_resolution.py), chosen anew as it is."""
        if self.scheme != "multirate":
            return self.n_sub
        return contact_resolution.resting_substeps(
            self.p, self.dt, self.n_impact, self.values["contact_steps_per_period"]
        )

    @property
    def omega_ss(self) -> float:
        return self.p[L.P_OMEGA_SS]

    # --- inputs
    def set_supply(self, omega_ss: float, omega_ut: float) -> None:
        """Synchronous and break-down speed from the drive, rad/s (0, 0 = unpowered)."""
        check_supply(omega_ss, omega_ut)
        self.p[L.P_OMEGA_SS] = omega_ss
        self.p[L.P_OMEGA_UT] = omega_ut

    def set_feed_mass(self, feed_mass_kg: float) -> None:
        """Change the feed mass now: particle masses change, positions and velocities do not."""
        validate_value(_SPECS["feed_mass_kg"], feed_mass_kg)
        self.values["feed_mass_kg"] = feed_mass_kg
        self.p[L.P_M_N] = feed_mass_kg / L.N_PARTICLES

    def set_excitation(self, excitation_n: int) -> None:
        validate_value(_SPECS["excitation_n"], excitation_n)
        self.values["excitation_n"] = excitation_n
        set_excitation(self.p, self.values, excitation_n)

    def set_eliminator_stop(self, enabled: bool) -> None:
        """Switch the eliminator's end stops on or off now (the state does not change)."""
        validate_value(_SPECS["eliminator_stop_enabled"], enabled)
        self.values["eliminator_stop_enabled"] = enabled
        self.p[L.P_STOP_ON] = 1.0 if enabled else 0.0

    def presynchronise(self, omega_ss: float, omega_ut: float) -> None:
        """Start at speed and in phase instead of from rest (what ``steady`` does, and says so).

        Both vibrators turn at the synchronous speed less the slip that the bearing resistance
        needs, phased so that their resultant force acts along beta; the machine starts on its
        linear harmonic response at that speed (feed coupled vertically), the feed seated on it.
        From rest, the stiff motors take minutes to pull the phases together.
        """
        self.reset()
        self.set_supply(omega_ss, omega_ut)
        s_k = omega_ss - omega_ut
        bearing = self.p[L.P_BS1] * omega_ss
        slip = bearing * s_k / (2.0 * self.p[L.P_M_UT]) if self.p[L.P_M_UT] > 0 else 0.0
        omega = omega_ss - slip
        s = self.state
        s[L.PHI1] = 0.0
        s[L.PHI2] = -2.0 * self.p[L.P_BETA]
        s[L.V_PHI1] = omega
        s[L.V_PHI2] = omega
        z = harmonic_response(
            self.p, omega, s[L.PHI1], s[L.PHI2]
        )  # complex amplitudes of x, y, alpha, tau
        sag = np.append(static_sag(self.p), 0.0)
        for n, (idx, vidx) in enumerate(
            ((L.X, L.V_X), (L.Y, L.V_Y), (L.ALPHA, L.V_ALPHA), (L.TAU, L.V_TAU))
        ):
            s[idx] = sag[n] + z[n].real
            s[vidx] = (1j * omega * z[n]).real
        seat_feed(s, self.p)

    def feed_rests(self) -> bool:
        """Whether every contact rests now, as the multirate integrator judges a step's start."""
        surf = surface_at(self.state, self.p)
        return bool(feed_rests(self.state[L.XI :], surf, contact_resolution.rest_limits(self.p)))

    # --- integration
    def prepare_kernels(self) -> float:
        """Have numba compile (about 20 s, once per checkout) or load the integrator now, on a
        copy advanced one step (this simulation does not move); the wall seconds it took."""
        started = time.perf_counter()
        with contextlib.suppress(DivergenceError):  # compiled all the same; the run reports it
            copy.deepcopy(self).advance(self.dt)
        return time.perf_counter() - started

    def _steps(self, duration_s: float, record_every_s: float | None) -> tuple[int, int]:
        """(steps, steps per sample) that :meth:`advance` takes for ``duration_s``."""
        decimation = max(1, int(round((record_every_s or self.dt) / self.dt)))
        n_steps = int(round(duration_s / self.dt))
        return n_steps - n_steps % decimation, decimation

    def sample_interval_s(self, record_every_s: float | None = None) -> float:
        """The interval :meth:`advance` samples at for ``record_every_s`` (whole steps)."""
        return self.dt * self._steps(0.0, record_every_s)[1]

    def samples(self, duration_s: float, record_every_s: float | None = None) -> int:
        """How many samples :meth:`advance` records over ``duration_s``."""
        n_steps, decimation = self._steps(duration_s, record_every_s)
        return n_steps // decimation

    def advance(
        self,
        duration_s: float,
        record_every_s: float | None = None,
        out: np.ndarray | None = None,
    ) -> Record:
        """Integrate ``duration_s`` (rounded to whole steps); samples every ``record_every_s``,
        into ``out`` if given (C-contiguous, :meth:`samples` rows or more; the record is a view
        of it).

        Raises :class:`DivergenceError` if the state stops being finite; the state and time then
        stay at the last good step.
        """
        n_steps, decimation = self._steps(duration_s, record_every_s)
        if out is None:
            out = np.empty((n_steps // decimation, L.N_REC))
        if self.scheme == "monolithic":
            done = run_monolithic(self.state, self.p, n_steps, self.dt, decimation, out)
        else:
            done = run_multirate(
                self.state,
                self.q_feed,
                self.trig_carry,
                self.p,
                n_steps,
                self.dt,
                self.n_impact,
                self.n_rest,
                contact_resolution.rest_limits(self.p),
                self.exact_flight,
                decimation,
                out,
            )
        t0 = self.time_s
        self.time_s = t0 + done * self.dt
        n_rec = done // decimation
        t = t0 + self.dt * decimation * np.arange(1, n_rec + 1)
        if done < n_steps:
            raise DivergenceError(
                f"the simulation diverged (non-finite state) after t = {self.time_s:.6f} s; "
                "the last good state is kept",
                self.time_s,
            )
        return Record(t, out[:n_rec])


def presynchronised(
    values: Mapping[str, Any], omega_ss: float, breakdown_slip: float
) -> Simulation:
    """A :class:`Simulation` of ``values`` started at speed and in phase
    (:meth:`Simulation.presynchronise`) on a supply of ``omega_ss`` and the drive's break-down
    speed ``(1 - breakdown_slip) omega_ss``."""
    sim = Simulation(values)
    check_start_speed(omega_ss, sim.dt)
    sim.presynchronise(omega_ss, (1.0 - breakdown_slip) * omega_ss)
    return sim
