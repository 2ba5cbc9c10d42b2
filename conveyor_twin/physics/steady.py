"""Steady-state runs: settle until the machine is detectably steady (settling.py), then measure.

Measurements are taken over whole vibration periods (``window.Window``); a measured operating point
is a :class:`SteadyPoint`.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass

import numpy as np

from conveyor_twin.errors import ConfigError
from conveyor_twin.physics import engineering
from conveyor_twin.physics import layout as L
from conveyor_twin.physics.periodic_start import shoot_periodic
from conveyor_twin.physics.settling import BlockLengths, SteadyDetector
from conveyor_twin.physics.simulation import Record, Simulation, presynchronised
from conveyor_twin.physics.window import Window, holds_a_period, measured_slice, window_values


def _spacing(record: Record) -> float:
    """The interval between ``record``'s samples; each sample closes one such interval."""
    return float(record.t[1] - record.t[0])


@dataclass(frozen=True)
class Settled:
    """How settling ended: ``steady`` or not and, when steady, ``proof``: the blocks the criterion
    judged steady, in order (:func:`measurement` starts with them)."""

    steady: bool
    proof: tuple[Record, ...] = ()


def settle(
    sim: Simulation,
    settle_max_s: float = 60.0,
    block_s: float = 0.5,
    tolerance: float = 0.005,
    record_every_s: float = 1e-4,
    start_throw_number: float = math.nan,
) -> Settled:
    """Advance ``sim`` block by block until it is detectably steady or ``settle_max_s`` has
    passed. Works from any state: a fresh start or the end of a previous operating point. The
    blocks are ``block_s`` long, half that while the feed rests on the trough
    (``settling.BlockLengths``; ``start_throw_number``: the throw number just before now, if
    known, as a periodic start measures it)."""
    detector, blocks = SteadyDetector(tolerance), BlockLengths(block_s, start_throw_number)
    gravity = float(sim.p[L.P_G])
    end = sim.time_s + settle_max_s
    judged: list[Record] = []  # the last blocks of the detector's current sequence
    # a remainder shorter than half a block joins the last block: a sliver holds no period
    while (left := end - sim.time_s) >= max(record_every_s, sim.dt):
        length = left if left < 1.5 * blocks.length_s else blocks.length_s
        record = sim.advance(length, record_every_s)
        if not holds_a_period(record):
            continue  # what a periodic start left of a short settling time: too short to judge
        w = Window.of(record)
        if blocks.after(engineering.throw_number(w.trough.z_amplitude_m, w.speed_rad_s, gravity)):
            detector, judged = SteadyDetector(tolerance), []  # one block length per sequence
            if blocks.length_s < length:
                # the block ends with one of the new length: the new sequence's first
                first = record.last(int(round(blocks.length_s / _spacing(record))))
                if holds_a_period(first):
                    judged = [first]
                    detector.add(Window.of(first))
            continue
        judged = judged[1 - SteadyDetector.STEADY_BLOCKS :] + [record]
        if detector.add(w):
            return Settled(True, tuple(judged))
    return Settled(False)


def measurement(
    sim: Simulation, settled: Settled, measure_s: float, record_every_s: float
) -> Record:
    """The stretch a point is measured over: the last ``measure_s`` of simulation. A steady run's
    starts with the blocks that proved it steady, as much of them as ``measure_s`` holds, and
    ``sim`` simulates the rest: they are steady state already, and simulating their length again
    cost 0.5-1 s of a sweep point's 3.5-7. An unsteady run's is simulated in full after the
    settling time, and so is a steady one's whose proof was sampled at another interval (a
    window's mean weighs every sample alike)."""
    proof = settled.proof
    spacing = sim.sample_interval_s(record_every_s)
    if not proof or not math.isclose(_spacing(proof[0]), spacing, rel_tol=1e-6):
        return sim.advance(measure_s, record_every_s)
    kept = min(sum(len(b.t) for b in proof), int(round(measure_s / spacing)))
    rest_s = measure_s - kept * spacing
    rest = sim.samples(rest_s, record_every_s) if rest_s >= 0.5 * spacing else 0
    # one array, the simulation writing into its tail: copies of megabytes into fresh memory
    # cost 1-24 ms each on these hosts (page faults), as much as 0.1 s of simulation
    t, data = np.empty(kept + rest), np.empty((kept + rest, L.N_REC))
    end = kept
    for block in reversed(proof):
        n = min(end, len(block.t))
        t[end - n : end], data[end - n : end] = block.t[-n:], block.data[-n:]
        end -= n
        if end == 0:
            break
    if rest:
        t[kept:] = sim.advance(rest_s, record_every_s, out=data[kept:]).t
    return Record(t, data)


def settle_from_start(
    sim: Simulation, periodic_start: bool, settle_max_s, block_s, tolerance, record_every_s
) -> Settled:
    """:func:`settle` within ``settle_max_s`` from now; with ``periodic_start`` (a pre-synchronised
    start) the free transient is shot off first (``periodic_start.shoot_periodic``), within the
    same time, and tells the settling whether the feed rests."""
    t0 = sim.time_s
    throw = shoot_periodic(sim, settle_max_s).throw_number if periodic_start else math.nan
    left = settle_max_s - (sim.time_s - t0)
    return settle(sim, left, block_s, tolerance, record_every_s, start_throw_number=throw)


def settled_point(
    sim: Simulation,
    periodic_start: bool,
    settle_max_s: float,
    measure_s: float,
    block_s: float,
    tolerance: float,
    record_every_s: float,
) -> dict:
    """Settle ``sim`` from now (:func:`settle_from_start`), measure it (:func:`measurement`):
    :func:`operating_point` and ``simulated_s``, the simulated time this took (the measurement
    window is its last ``measure_s``)."""
    t0 = sim.time_s
    settled = settle_from_start(
        sim, periodic_start, settle_max_s, block_s, tolerance, record_every_s
    )
    settle_time = sim.time_s - t0
    record = measurement(sim, settled, measure_s, record_every_s)
    result = operating_point(sim, record, settled.steady, settle_time)
    result["simulated_s"] = sim.time_s - t0
    return result


#: what a run adds to a :class:`SteadyPoint` in its JSON (``run_steady``, a sweep's points)
RUN_FIELDS = ("presynchronised", "periodic_start", "simulated_s", "wall_time_s")


@dataclass(frozen=True)
class SteadyPoint:
    """One measured operating point: with :data:`RUN_FIELDS`, the JSON of ``conveyor-twin steady``
    and the measured part of a sweep record (sweep/store.py), field for field (:meth:`as_dict`)."""

    omega_ss_rad_s: float
    breakdown_speed_rad_s: float
    feed_mass_kg: float
    excitation_n: int
    speed_rad_s: float
    transport_velocity_m_s: float
    trough_amplitude_m: float
    trough_direction_deg: float
    trough_minor_to_major: float
    trough_x_amplitude_m: float
    trough_z_amplitude_m: float
    tau_amplitude_m: float
    synchronised: bool
    speed_difference_rad_s: float
    phase_swing_rad: float
    force_direction_deg: float
    settled: bool
    settle_time_s: float
    measure_s: float
    integrator: str
    time_step_s: float
    contact_substeps: int
    # the engineering outputs (ENGINEERING_FIELDS), as a scenario phase reports them
    motor_1_torque_n_m: float
    motor_1_slip: float
    motor_1_power_w: float
    motor_2_torque_n_m: float
    motor_2_slip: float
    motor_2_power_w: float
    foundation_force_x_mean_n: float
    foundation_force_x_peak_n: float
    foundation_force_x_rms_n: float
    foundation_force_z_mean_n: float
    foundation_force_z_peak_n: float
    foundation_force_z_rms_n: float
    trough_peak_m: float
    tau_peak_m: float
    tau_stop_margin_m: float
    throw_number: float

    def as_dict(self) -> dict:
        return asdict(self)


#: the engineering outputs of :func:`engineering_figures`, in a :class:`SteadyPoint`'s order
ENGINEERING_FIELDS = (
    "motor_1_torque_n_m",
    "motor_1_slip",
    "motor_1_power_w",
    "motor_2_torque_n_m",
    "motor_2_slip",
    "motor_2_power_w",
    *engineering.FOUNDATION_FORCE_FIELDS,
    "trough_peak_m",
    "tau_peak_m",
    "tau_stop_margin_m",
    "throw_number",
)


def engineering_figures(
    p: np.ndarray, record: Record, omega_ss, omega_ut, window: Window | None = None
) -> dict[str, float]:
    """The engineering outputs (``physics.engineering.summary``) of a stretch, over the samples
    its :class:`Window` measures (whole periods), with the window's vertical amplitude and speed
    for the throw number. ``omega_ss``, ``omega_ut``: the supply, constant or per sample of
    ``record``. A stretch shorter than a period: over all of it, the throw number nan. One
    function for a steady state (:func:`operating_point`) and a scenario phase
    (``runner.measure``)."""
    n = len(record.t)
    omega_ss = np.broadcast_to(np.asarray(omega_ss, dtype=float), (n,))
    omega_ut = np.broadcast_to(np.asarray(omega_ut, dtype=float), (n,))
    if not holds_a_period(record):
        speed = float(np.mean(record.qd[:, L.PHI1])) if n else 0.0
        return engineering.summary(record, p, omega_ss, omega_ut, math.nan, speed)
    if window is None:
        window = Window.of(record)
    sl = measured_slice(record)
    return engineering.summary(
        Record(record.t[sl], record.data[sl]),
        p,
        omega_ss[sl],
        omega_ut[sl],
        window.trough.z_amplitude_m,
        window.speed_rad_s,
    )


def steady_point(
    sim: Simulation, record: Record, settled: bool, settle_time_s: float
) -> SteadyPoint:
    """The operating point ``record`` (the measurement stretch) shows on ``sim``: its
    :class:`Window` and its engineering outputs (:func:`engineering_figures`) at ``sim``'s
    supply."""
    w = Window.of(record)
    figures = engineering_figures(sim.p, record, sim.omega_ss, float(sim.p[L.P_OMEGA_UT]), w)
    return SteadyPoint(
        omega_ss_rad_s=sim.omega_ss,
        breakdown_speed_rad_s=float(sim.p[L.P_OMEGA_UT]),
        feed_mass_kg=sim.feed_mass_kg,
        excitation_n=sim.values["excitation_n"],
        **window_values(w),
        settled=settled,
        settle_time_s=settle_time_s,
        measure_s=w.duration_s,
        integrator=sim.scheme,
        time_step_s=sim.dt,
        contact_substeps=sim.n_impact,
        **{k: figures[k] for k in ENGINEERING_FIELDS},
    )


def operating_point(sim: Simulation, record: Record, settled: bool, settle_time_s: float) -> dict:
    """:func:`steady_point` as a flat dict (the JSON of ``conveyor-twin steady``, without
    :data:`RUN_FIELDS`)."""
    return steady_point(sim, record, settled, settle_time_s).as_dict()


def run_steady(
    values: dict,
    omega_ss: float,
    breakdown_slip: float = 0.1,
    settle_max_s: float = 60.0,
    measure_s: float = 2.0,
    block_s: float = 0.5,
    tolerance: float = 0.005,
    record_every_s: float = 1e-4,
    periodic_start: bool = True,
    start_offset_m: float = 0.0,
) -> dict:
    """One steady-state run (pre-synchronised start, then with ``periodic_start`` the free
    transient shot off: :func:`settle_from_start`); returns the measured
    operating point (:func:`operating_point` and :data:`RUN_FIELDS`). ``start_offset_m`` moves the
    first particle's start by that much along and across the trough: starts a few nm apart show
    how far a chaotic point's result depends on its start (benchmarks/start_spread.py)."""
    for name, v, lo in (
        ("omega_ss", omega_ss, 1.0),
        ("settle", settle_max_s, 0.0),
        ("measure", measure_s, 0.1),
        ("block", block_s, 0.05),
    ):
        if not math.isfinite(v) or v < lo:
            raise ConfigError(f"{name} = {v!r} is not allowed; allowed: a finite value >= {lo:g}")
    if not math.isfinite(start_offset_m) or abs(start_offset_m) > 1e-6:
        raise ConfigError(
            f"start offset {start_offset_m!r} m is not allowed; allowed: |offset| <= 1e-6 m"
        )
    if not 0.0 < breakdown_slip < 1.0:
        raise ConfigError(
            f"breakdown slip {breakdown_slip!r} is not allowed; allowed: 0 < s_k < 1"
        )
    wall0 = time.perf_counter()
    sim = presynchronised(values, omega_ss, breakdown_slip)
    sim.state[L.XI] += start_offset_m
    sim.state[L.ETA] += start_offset_m
    result = settled_point(
        sim, periodic_start, settle_max_s, measure_s, block_s, tolerance, record_every_s
    )
    result["presynchronised"] = True
    result["periodic_start"] = periodic_start
    result["wall_time_s"] = time.perf_counter() - wall0
    return result
