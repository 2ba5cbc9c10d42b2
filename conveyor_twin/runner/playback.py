"""Plays a scenario headless: the TwinRunner with the VFD core and the camera pipeline inside.

No ROS: the drive steps with simulation time after every chunk (as drive_node's ticks on /clock
do) and the camera is fed the samples sim_node would publish. Phase results are measured the way
``conveyor-twin steady`` measures (``physics.window.Window``: whole periods, the same transport
velocity), so a phase and a steady state at the same point agree. Waits are judged on 0.5 s
blocks, the blocks ``steady`` settles a hopping feed in (a resting one in halves, after the
first: ``physics.steady.settle``). Over 350 lines because the run loop and its
bookkeeping (events, waits, phases, series and camera estimates) share the loop's state.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from conveyor_twin.physics import engineering
from conveyor_twin.errors import ConfigError
from conveyor_twin.physics import layout as L
from conveyor_twin.physics.simulation import Record
from conveyor_twin.physics.settling import SteadyDetector
from conveyor_twin.physics.window import Window
from conveyor_twin.runner.measure import engineering_results, evaluate, window_results
from conveyor_twin.runner.scenario import Event, Scenario, Wait, ramp_reaches
from conveyor_twin.runner.start import build_runner

BLOCK_S = 0.5
_EPS = 1e-9
#: chunks whose time series rows are computed at once (numpy per batch, not per row)
_SERIES_BATCH_CHUNKS = 10


@dataclass
class _Stretch:
    """Chunks collected for one phase or one wait, with what the drive supplied meanwhile."""

    records: list = field(default_factory=list)
    supply: list = field(default_factory=list)  # (omega_ss, omega_ut, drive hz) per chunk
    feed: list = field(default_factory=list)

    def add(self, record: Record, supply: tuple[float, float, float], feed_kg: float) -> None:
        self.records.append(record)
        self.supply.append(supply)
        self.feed.append(feed_kg)

    def record(self) -> Record:
        return Record.concatenate(self.records)

    def per_sample(self, column: int) -> np.ndarray:
        return np.concatenate(
            [np.full(len(r.t), s[column]) for r, s in zip(self.records, self.supply)]
        )

    @property
    def samples(self) -> int:
        return sum(len(r.t) for r in self.records)


@dataclass
class _WaitState:
    wait: Wait
    at_s: float
    started_s: float
    detector: SteadyDetector
    block: _Stretch = field(default_factory=_Stretch)


@dataclass
class RunResult:
    scenario: Scenario
    phases: list[dict]
    waits: list[dict]
    expectations: list[dict]
    error: str
    series: dict[str, np.ndarray]
    simulated_s: float
    wall_s: float
    settings: dict

    @property
    def passed(self) -> bool:
        return not self.error and all(e["passed"] for e in self.expectations)


class Playback:
    """One headless run; ``on_progress(scenario_s, note)`` is called about once a simulated s."""

    def __init__(
        self,
        scenario: Scenario,
        params_file: str | None = None,
        real_time_factor: float = 0.0,
        series_rate_hz: float = 100.0,
        on_progress: Callable[[float, str], None] | None = None,
    ):
        if not (math.isfinite(series_rate_hz) and series_rate_hz > 0.0):
            raise ConfigError(f"series rate {series_rate_hz!r} Hz is not allowed; allowed: > 0")
        self.scenario = scenario
        self.runner = build_runner(scenario, params_file, real_time_factor)
        if series_rate_hz > 1.0 / self.runner.plan.period_s + _EPS:
            raise ConfigError(
                f"series rate {series_rate_hz:g} Hz is above the recording rate "
                f"{1.0 / self.runner.plan.period_s:g} Hz; allowed: at most that"
            )
        self.series_rate_hz = series_rate_hz
        self._block_samples = int(round(BLOCK_S / self.runner.plan.period_s))
        self._notes: list[str] = []
        self._unsampled: list[tuple[Record, tuple, float]] = []
        self.on_progress = on_progress or (lambda t, note: None)
        self._ramps: list[tuple[float, float]] = []
        self._series: list[dict[str, np.ndarray]] = []
        self._held = {
            "trough_amplitude_m": math.nan,
            "trough_direction_deg": math.nan,
            "tau_amplitude_m": math.nan,
            "transport_velocity_m_s": math.nan,
        }
        self._block = _Stretch()
        self._vibration: list[tuple[float, float, float, float]] = []  # t, A, f, direction
        self._transport: list[tuple[float, float]] = []

    # --- events ----------------------------------------------------------------------------
    def _apply(self, event: Event) -> Wait | None:
        runner, vfd = self.runner, self.runner.drive
        for action, value in event.actions:
            where = f"{self.scenario.path}: events[{event.index}]"
            if action in ("excitation_n", "eliminator_stop_enabled", "feed_mass_kg"):
                runner.apply_changes({action: value})
                if action == "feed_mass_kg":
                    self._ramps = []  # a set mass ends a running ramp
            elif action == "feed_rate_kg_s":
                self._ramps = [(value, event.until_kg)]
            elif action == "setpoint_hz":
                vfd.set_reference(value)
            elif action == "setpoint_rad_s":
                vfd.set_reference(value * vfd.config.pole_pairs / (2.0 * math.pi))
            elif action == "drive":
                outcome = {"start": vfd.start, "stop": vfd.stop, "reset_fault": vfd.reset_fault}[
                    value
                ]()
                if not outcome.success:
                    self._notes.append(f"{where}: drive {value} refused: {outcome.message}")
            elif action == "wait":
                return value
        return None

    def _ramp_feed(self, chunk_s: float) -> None:
        if not self._ramps:
            return
        rate, until = self._ramps[0]
        if not ramp_reaches(rate, until, self.runner.sim.feed_mass_kg):
            # already at or past its mass (the scenario could not know the mass it started from)
            self._ramps = []
            return
        mass = self.runner.sim.feed_mass_kg + rate * chunk_s
        if (rate > 0 and mass >= until) or (rate < 0 and mass <= until):
            mass, self._ramps = until, []
        self.runner.apply_changes({"feed_mass_kg": mass})

    # --- measurements ------------------------------------------------------------------------
    def _camera(self) -> None:
        pipeline = self.runner.analysis
        v, tr = pipeline.last_vibration, pipeline.last_transport
        if v is not None and (not self._vibration or self._vibration[-1][0] != v.time_s):
            self._vibration.append((v.time_s, v.amplitude_m, v.frequency_hz, v.direction_deg))
        if tr is not None and (not self._transport or self._transport[-1][0] != tr.time_s):
            self._transport.append((tr.time_s, tr.velocity_m_s))

    def _camera_means(self, t0: float, t1: float) -> dict[str, float | None]:
        """Means of the camera's estimates whose whole window lies in [t0, t1] (simulation s)."""
        w = self.runner.analysis.config.window_s

        def inside(rows):
            return [r for r in rows if r[0] - w >= t0 - _EPS and r[0] <= t1 + _EPS]

        vib, tr = inside(self._vibration), inside(self._transport)

        def mean(rows, i):
            return float(np.mean([r[i] for r in rows])) if rows else None

        return {
            "camera_amplitude_m": mean(vib, 1),
            "camera_frequency_hz": mean(vib, 2),
            "camera_direction_deg": mean(vib, 3),
            "camera_transport_velocity_m_s": mean(tr, 1),
            "camera_windows": len(vib),
        }

    def _sample_series(self) -> None:
        """Rows of the time series for the chunks collected since the last call."""
        if not self._unsampled:
            return
        period = self.runner.plan.period_s
        record = Record.concatenate([r for r, _, _ in self._unsampled])
        per_chunk = [len(r.t) for r, _, _ in self._unsampled]
        supply = np.repeat(np.array([s for _, s, _ in self._unsampled]), per_chunk, axis=0)
        # scenario time of each sample: its chunk's start plus the time into the chunk
        scenario = np.repeat([sc for _, _, sc in self._unsampled], per_chunk) + np.concatenate(
            [r.t - r.t[0] + period for r, _, _ in self._unsampled]
        )
        self._unsampled = []
        t = record.t
        rate = self.series_rate_hz
        idx = np.nonzero(np.floor(t * rate + _EPS) > np.floor((t - period) * rate + _EPS))[0]
        if not len(idx):
            return
        runner = self.runner
        sub = Record(t[idx], record.data[idx])
        q = runner.coordinates(sub)
        omega_ss, omega_ut, hz, feed_kg = supply[idx].T
        columns = {
            "t_s": sub.t,
            "scenario_time_s": scenario[idx],
            "drive_output_hz": hz,
            "synchronous_speed_rad_s": omega_ss,
            "vibrator_1_speed_rad_s": sub.qd[:, L.PHI1],
            "vibrator_2_speed_rad_s": sub.qd[:, L.PHI2],
            "trough_x_m": q[:, L.X],
            "trough_z_m": q[:, L.Y],
            "trough_pitch_rad": q[:, L.ALPHA],
            "tau_m": q[:, L.TAU],
            "feed_velocity_m_s": sub.feed_velocity,
            "feed_mass_kg": feed_kg,
        }
        columns.update(engineering.motor_signals(sub, runner.sim.p, omega_ss, omega_ut))
        columns["foundation_force_x_n"], columns["foundation_force_z_n"] = (
            engineering.foundation_force(sub, runner.sim.p)
        )
        held = dict(self._held)
        held.update(
            camera_amplitude_m=math.nan,
            camera_frequency_hz=math.nan,
            camera_direction_deg=math.nan,
            camera_transport_velocity_m_s=math.nan,
        )
        if self._vibration:
            _, a, f, d = self._vibration[-1]
            held.update(camera_amplitude_m=a, camera_frequency_hz=f, camera_direction_deg=d)
        if self._transport:
            held["camera_transport_velocity_m_s"] = self._transport[-1][1]
        columns.update({k: np.full(len(idx), v) for k, v in held.items()})
        self._series.append(columns)

    def _measure_block(self, record: Record, supply, feed_kg: float) -> None:
        self._block.add(record, supply, feed_kg)
        if self._block.samples < self._block_samples:
            return
        r = window_results(self.runner.sim, self._block.record())
        self._held = {k: (math.nan if r[k] is None else r[k]) for k in self._held}
        self._block = _Stretch()

    def _phase_result(self, phase, stretch: _Stretch, offset_s: float) -> dict:
        runner = self.runner
        record = stretch.record()
        out: dict[str, Any] = {
            "name": phase.name,
            "from_s": phase.from_s,
            "to_s": phase.to_s,
            "simulation_from_s": phase.from_s + offset_s,
            "simulation_to_s": phase.to_s + offset_s,
        }
        out.update(window_results(runner.sim, record))
        out["drive_output_hz"] = float(np.mean([s[2] for s in stretch.supply]))
        out["feed_mass_kg"] = float(np.mean(stretch.feed))
        out.update(self._camera_means(record.t[0] - runner.plan.period_s, record.t[-1]))
        out.update(
            engineering_results(runner.sim, record, stretch.per_sample(0), stretch.per_sample(1))
        )
        return out

    def _wait_check(self, state: _WaitState, record: Record, supply, feed_kg) -> bool | None:
        """True/False once the wait is over (met or timed out), None while it goes on."""
        state.block.add(record, supply, feed_kg)
        elapsed = self.runner.time_s - state.started_s
        if state.block.samples >= self._block_samples:
            block = state.block.record()
            state.block = _Stretch()
            r = window_results(self.runner.sim, block)
            ok = True
            if state.wait.synchronised:
                ok &= bool(r["synchronised"])
            for key, band in state.wait.bands:
                ok &= band.holds(r[key])
            if state.wait.steady:
                ok &= r["trough_amplitude_m"] is not None and state.detector.add(Window.of(block))
            if ok:
                return True
        return False if elapsed >= state.wait.timeout_s - _EPS else None

    # --- the run -------------------------------------------------------------------------------
    def run(self) -> RunResult:
        sc, runner = self.scenario, self.runner
        chunk_s = runner.plan.chunk_s
        n_total = int(math.ceil(sc.duration_s / chunk_s - 1e-6))
        events = list(sc.events)
        stretches = {p.name: _Stretch() for p in sc.phases}
        phases: dict[str, dict] = {}
        waits: list[dict] = []
        state: _WaitState | None = None
        offset_s = 0.0  # simulation time minus scenario time (grows while a wait holds)
        error = ""
        k, ei = 0, 0
        wall0 = time.perf_counter()
        last_progress = -1
        while k < n_total:
            scenario_s = k * chunk_s
            if state is None:
                while ei < len(events) and events[ei].at_s <= scenario_s + _EPS:
                    wait = self._apply(events[ei])
                    ei += 1
                    if wait is not None:
                        state = _WaitState(wait, scenario_s, runner.time_s, SteadyDetector())
                        break
            vfd = runner.drive
            supply = (
                runner.sim.omega_ss,
                float(runner.sim.p[L.P_OMEGA_UT]),
                vfd.output_frequency_hz,
            )
            feed_kg = runner.sim.feed_mass_kg
            delay = runner.pacer.delay_s(runner.time_s + chunk_s, time.monotonic())
            if delay > 0.0:
                time.sleep(delay)
            started = time.monotonic()
            record = runner.chunk()
            runner.pacer.chunk_done(chunk_s, runner.time_s, started, time.monotonic())
            if record is None:
                error = (
                    f"the simulation diverged (non-finite state) after t = "
                    f"{runner.diverged_at:.6f} s"
                )
                break
            self._ramp_feed(chunk_s)
            self._camera()
            self._unsampled.append((record, supply + (feed_kg,), scenario_s))
            if len(self._unsampled) >= _SERIES_BATCH_CHUNKS:
                self._sample_series()
            self._measure_block(record, supply, feed_kg)
            if state is not None:
                done = self._wait_check(state, record, supply, feed_kg)
                if done is not None:
                    waited = runner.time_s - state.started_s
                    waits.append(
                        {
                            "name": state.wait.name,
                            "at_s": state.at_s,
                            "met": done,
                            "waited_s": waited,
                            "simulation_time_s": runner.time_s,
                        }
                    )
                    offset_s += waited
                    state = None
                elif int(runner.time_s) != last_progress:
                    last_progress = int(runner.time_s)
                    self.on_progress(
                        scenario_s,
                        f"waiting: {state.wait.name} ({runner.time_s - state.started_s:.0f} s)",
                    )
                continue
            for p in sc.phases:
                if p.from_s <= scenario_s + _EPS and (k + 1) * chunk_s <= p.to_s + _EPS:
                    stretches[p.name].add(record, supply, feed_kg)
            k += 1
            for p in sc.phases:
                if (
                    p.name not in phases
                    and p.to_s <= k * chunk_s + _EPS
                    and stretches[p.name].records
                ):
                    phases[p.name] = self._phase_result(p, stretches[p.name], offset_s)
                    stretches[p.name] = _Stretch()
            if int(scenario_s) != last_progress:
                last_progress = int(scenario_s)
                self.on_progress(scenario_s, "")
        runner.film()
        self._camera()
        self._sample_series()
        wall = time.perf_counter() - wall0
        phase_list = [phases[p.name] for p in sc.phases if p.name in phases]
        expectations = evaluate(sc, phases, waits)
        if self._notes:
            error = "; ".join(([error] if error else []) + self._notes)
        series = {
            key: np.concatenate([part[key] for part in self._series])
            for key in (self._series[0] if self._series else {})
        }
        s = runner.sim
        settings = {
            "integrator": s.scheme,
            "time_step_s": s.dt,
            "contact_substeps": s.n_impact,
            "chunk_s": chunk_s,
            "series_rate_hz": self.series_rate_hz,
            "target_real_time_factor": runner.pacer.real_time_factor,
            "camera_window_s": runner.analysis.config.window_s,
            "eliminator_stroke_m": float(s.p[L.P_STROKE]),
            "eliminator_stop_enabled": bool(s.p[L.P_STOP_ON]),
        }
        return RunResult(
            sc, phase_list, waits, expectations, error, series, runner.integrated_s, wall, settings
        )
