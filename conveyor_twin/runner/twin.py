"""The twin in one process, without ROS: the Simulation, and optionally the VFD and the camera.

``sim_node`` (the live twin, whose drive and camera are nodes of their own) and the headless
scenario runs (``runner.playback``, with the VFD core and the analysis pipeline inside) drive this
one object, so they integrate, sample, pace, pause and reset the same way. Over 350 lines because
the published conventions (coordinates, particles, loads, diagnostics values) belong with the
state they are read from.

Threading: the thread that calls :meth:`TwinRunner.chunk` (or runs :meth:`TwinRunner.work`) is
the only user of the Simulation. Other threads hand it changes through :meth:`ask` (run between
chunks) and motor supplies through :meth:`set_supply` (queued, judged in order at the next chunk).
"""

from __future__ import annotations

import collections
import math
import queue
import threading
import time
from dataclasses import dataclass
from typing import Any, Callable, Mapping

import numpy as np

from conveyor_twin.analysis.pipeline import AnalysisPipeline
from conveyor_twin.drive.vfd import Vfd
from conveyor_twin.errors import ConfigError, DivergenceError
from conveyor_twin.params.drive import DRIVE_PARAMS
from conveyor_twin.physics import layout as L
from conveyor_twin.physics.simulation import Record, Simulation, static_sag
from conveyor_twin.runner.drive_lead import DriveLead
from conveyor_twin.runner.pacing import Pacer, SamplingPlan
from conveyor_twin.watchdog.supply import SupplyState, SupplyWatchdog

#: a presynchronised start without a drive supplies the break-down speed the drive's default would
DRIVE_BREAKDOWN_SLIP = next(s.default for s in DRIVE_PARAMS if s.name == "breakdown_slip")
#: feed/particles: layer j is drawn j * this above the particle's eta (docs/architecture.md)
DISPLAY_LAYER_SPACING_M = 0.01
#: how long :meth:`TwinRunner.ask` waits for the worker once its physics is ready (a first run's
#: compile, 20-30 s or more on a slow host, is waited for on top)
REQUEST_TIMEOUT_S = 30.0
#: how often a waiting :meth:`TwinRunner.ask` looks whether the worker is gone or the caller quits
_ASK_POLL_S = 0.05
#: chunks filmed at once: the camera is vectorised and a batch costs far less per sample than
#: single chunks (analysis_node batches its input the same way)
FILM_BATCH_CHUNKS = 10
#: the worker's longest sleep while idle (paused or diverged): bounds how late it notices a stop
_IDLE_WAIT_S = 0.2

Reply = tuple[bool, str]


def static_equilibrium(p: np.ndarray) -> np.ndarray:
    """(x, y, alpha, tau) of the machine at rest under the feed's weight: what displacements are
    published from."""
    return np.append(static_sag(p), 0.0)


@dataclass
class _Request:
    run: Callable[[], Reply]
    done: threading.Event
    result: Reply = (False, "")


class TwinRunner:
    """One running twin. ``values`` are validated sim parameters (``params/sim.py``).

    ``drive``: a VFD stepped with simulation time after every chunk, its supply applied to the
    motors and the vibrator speed fed back for stall supervision (None: the supply comes from
    :meth:`set_supply`). ``analysis``: the camera pipeline, fed with the displacement and particle
    samples of every chunk (None: none). ``on_record(record)`` is called with every integrated
    chunk by :meth:`work` and :meth:`step`; ``on_warning(text)`` with every refused supply;
    ``on_info(text)`` with what the worker is doing before its first chunk; ``on_error(text)``
    once when the simulation diverges.
    """

    def __init__(
        self,
        values: Mapping[str, Any],
        drive: Vfd | None = None,
        analysis: AnalysisPipeline | None = None,
        breakdown_slip: float = DRIVE_BREAKDOWN_SLIP,
    ):
        self.plan = SamplingPlan(values)
        self.sim = Simulation(values)
        self.pacer = Pacer(values["real_time_factor"])
        self.initial_speed_rad_s = values["initial_synchronous_speed_rad_s"]
        self.breakdown_slip = breakdown_slip
        self.drive = drive
        self.analysis = analysis
        self.on_record: Callable[[Record], None] = lambda record: None
        self.on_warning: Callable[[str], None] = lambda text: None
        self.on_info: Callable[[str], None] = lambda text: None
        self.on_error: Callable[[str], None] = lambda text: None
        #: called with what powers the motors whenever that changes (the supply watchdog's verdict)
        self.on_supply_change: Callable[[SupplyState, float], None] = lambda state, timeout_s: None
        #: called before the worker waits for the drive (runner/drive_lead.py): what it holds
        #: must go out, or the drive never hears the time it is to answer
        self.on_drive_wait: Callable[[], None] = lambda: None
        self.paused = values["start_paused"]
        self.diverged_at: float | None = None
        #: simulated seconds integrated since start (never goes back; the achieved-factor count)
        self.integrated_s = 0.0
        # bounded: a paused twin keeps receiving the drive's supplies
        self._supply_in: collections.deque = collections.deque(maxlen=100)
        self._requests: queue.Queue[_Request] = queue.Queue()
        self._started = threading.Event()  # a worker runs (or ran) work()
        self._ready = threading.Event()  # the worker's physics is compiled or loaded
        self._ended = threading.Event()  # the worker loop has ended: nobody serves requests
        #: why the worker loop ended, if an exception ended it ("" otherwise)
        self.failure = ""
        self._unfilmed: list[tuple[Record, float, float]] = []  # (record, end s, drive Hz)
        self.start_state()
        # An external drive's supply is a heartbeat (watchdog/supply.py); the pre-synchronised
        # start's supply stands in for it until the drive first speaks.
        initial = (
            (self.sim.omega_ss, self.sim.p[L.P_OMEGA_UT]) if self.initial_speed_rad_s > 0 else None
        )
        self.supply = SupplyWatchdog(values["supply_timeout_s"], initial)
        self.supply_state = self.supply.state(self.sim.time_s)
        self.drive_lead = DriveLead(values["supply_timeout_s"])

    # --- state ------------------------------------------------------------------------------
    def start_state(self) -> None:
        """The initial state: presynchronised at ``initial_synchronous_speed_rad_s``, or rest."""
        w = self.initial_speed_rad_s
        if w > 0.0:
            self.sim.presynchronise(w, (1.0 - self.breakdown_slip) * w)
        else:
            self.sim.reset()
        self.equilibrium = static_equilibrium(self.sim.p)

    @property
    def time_s(self) -> float:
        return self.sim.time_s

    @property
    def physics_ready(self) -> bool:
        """Whether the worker has its physics compiled or loaded (:meth:`prepare_physics`)."""
        return self._ready.is_set()

    # --- inputs (any thread) ------------------------------------------------------------------
    def set_supply(self, omega_ss: float, omega_ut: float, stamp_s: float) -> None:
        """The drive's synchronous and break-down speed (rad/s), stamped with simulation time
        ``stamp_s``: judged by the supply watchdog at the next chunk."""
        self._supply_in.append((float(stamp_s), float(omega_ss), float(omega_ut)))
        # one stamped ahead of the sim (sent before a reset) is no sign of a drive keeping up
        if stamp_s <= self.sim.time_s + 1e-6:
            self.drive_lead.heard(float(stamp_s), time.monotonic())

    def ask(
        self,
        run: Callable[[], Reply],
        wait: bool = True,
        timeout_s: float = REQUEST_TIMEOUT_S,
        give_up: Callable[[], bool] = lambda: False,
    ) -> Reply:
        """Run ``run`` on the worker between chunks; its (success, message), or why not: a
        worker that has ended, ``give_up()`` true (the caller is shutting down) or ``timeout_s``
        (counted from the physics being ready while a worker prepares it). A caller waiting here
        (a service callback) must not outlive a worker that will never answer: its process would
        not stop."""
        request = _Request(run, threading.Event())
        self._requests.put(request)
        self.drive_lead.wake()
        if not wait:
            return True, ""
        deadline = None
        while not request.done.wait(_ASK_POLL_S):
            if self._ended.is_set():
                if request.done.is_set():  # served just before the worker ended
                    break
                return False, "the simulation worker stopped" + (
                    f": {self.failure}" if self.failure else ""
                )
            if give_up():
                return False, "the simulation is shutting down"
            preparing = self._started.is_set() and not self._ready.is_set()
            if deadline is None and not preparing:
                deadline = time.monotonic() + timeout_s
            if deadline is not None and time.monotonic() > deadline:
                return False, f"the simulation worker did not answer within {timeout_s:g} s"
        return request.result

    # --- changes (worker thread, between chunks) ------------------------------------------------
    def apply_changes(self, changes: Mapping[str, Any]) -> Reply:
        """Run-time parameters: feed_mass_kg, excitation_n, eliminator_stop_enabled,
        real_time_factor. The machine state does not jump."""
        sim = self.sim
        if "feed_mass_kg" in changes:
            sim.set_feed_mass(changes["feed_mass_kg"])
            self.equilibrium = static_equilibrium(sim.p)
        if "excitation_n" in changes:
            sim.set_excitation(changes["excitation_n"])
        if "eliminator_stop_enabled" in changes:
            sim.set_eliminator_stop(changes["eliminator_stop_enabled"])
        if "real_time_factor" in changes:
            self.pacer.real_time_factor = changes["real_time_factor"]
            self.pacer.restart()
        applied = ", ".join(f"{k} = {v!r}" for k, v in changes.items())
        return True, f"applied at t = {sim.time_s:.6f} s: {applied}"

    def pause(self) -> Reply:
        already = self.paused
        self.paused = True
        return True, f"{'already ' if already else ''}paused at t = {self.sim.time_s:.6f} s"

    def resume(self) -> Reply:
        if self.diverged_at is not None:
            return False, self._diverged_message()
        was = self.paused
        self.paused = False
        self.pacer.restart()
        return True, f"{'resumed' if was else 'already running'} at t = {self.sim.time_s:.6f} s"

    def step(self) -> Reply:
        """One chunk while paused."""
        if self.diverged_at is not None:
            return False, self._diverged_message()
        if not self.paused:
            return False, "sim/step advances one chunk while paused; call sim/pause first"
        record = self.chunk()
        if record is None:
            return False, self._diverged_message()
        self.on_record(record)
        return True, f"stepped {self.plan.chunk_s:g} s to t = {self.sim.time_s:.6f} s (paused)"

    def reset(self) -> Reply:
        """Back to the initial state at t = 0, the parameters kept. The motors stay unpowered
        until the drive sends a fresh supply (one sent before the reset never counts)."""
        self.start_state()
        self._supply_in.clear()
        self.supply.restart(self.sim.time_s)
        self.drive_lead.restart(self.sim.time_s, time.monotonic())
        self._apply_supplies()
        cleared = self.diverged_at is not None
        self.diverged_at = None
        self.pacer.restart()
        state = "presynchronised" if self.initial_speed_rad_s > 0 else "at rest"
        return True, (
            f"reset to the initial state ({state}) at t = {self.sim.time_s:g} s; "
            + self.supply_state.describe(self.supply.timeout_s)
            + ("; divergence cleared" if cleared else "")
            + ("; still paused" if self.paused else "")
        )

    def _diverged_message(self) -> str:
        return f"the simulation diverged after t = {self.diverged_at:.6f} s; call sim/reset"

    # --- integration (worker thread) ------------------------------------------------------------
    def _apply_supplies(self) -> None:
        """Power the motors from the supply the watchdog judges in force now (none: they coast).
        With a drive inside the runner, that drive supplies the motors after every chunk."""
        if self.drive is not None:
            return
        now = self.sim.time_s
        while self._supply_in:
            try:
                self.supply.offer(*self._supply_in.popleft(), now)
            except ConfigError as exc:
                self.on_warning(f"drive/motor_supply refused: {exc}")
        before, state = self.supply_state.source, self.supply.state(now)
        self.supply_state = state
        self.sim.set_supply(state.omega_ss_rad_s, state.omega_ut_rad_s)
        if state.source != before:
            self.on_supply_change(state, self.supply.timeout_s)

    def chunk(self) -> Record | None:
        """Integrate one chunk; its record, or None when it diverged (``diverged_at`` is set)."""
        self._apply_supplies()
        sim, plan = self.sim, self.plan
        t0 = sim.time_s
        try:
            record = sim.advance(plan.chunk_s, plan.period_s)
        except DivergenceError as exc:
            self.integrated_s += sim.time_s - t0
            self.diverged_at = exc.last_good_time_s
            self.on_error(
                f"{self._diverged_message()} (feed {sim.feed_mass_kg:g} kg, excitation "
                f"{sim.values['excitation_n']} N, synchronous speed {sim.omega_ss:g} rad/s); "
                "integration stopped, the last good state kept"
            )
            return None
        self.integrated_s += sim.time_s - t0
        if self.drive is not None:
            self._drive_step(record)
        if self.analysis is not None:
            drive_hz = self.drive.output_frequency_hz if self.drive is not None else math.nan
            self._unfilmed.append((record, sim.time_s, drive_hz))
            if len(self._unfilmed) >= FILM_BATCH_CHUNKS:
                self.film()
        return record

    def _drive_step(self, record: Record) -> None:
        drive = self.drive
        # the slower motor is the one nearer to stalling (as drive_node judges joint_states)
        drive.measure_speed(float(np.min(np.abs(record.qd[-1, L.PHI1 : L.PHI2 + 1]))))
        drive.step(self.plan.chunk_s)
        self.sim.set_supply(drive.synchronous_speed_rad_s, drive.breakdown_speed_rad_s)

    def film(self) -> None:
        """Hand the chunks not yet filmed to the camera: what analysis_node receives from sim_node
        and drive_node, at their rates."""
        if not self._unfilmed:
            return
        record = Record.concatenate([r for r, _, _ in self._unfilmed])
        q = self.coordinates(record)
        shown = self.plan.select("displacement", record.t)
        self.analysis.add_trough(record.t[shown], q[shown, L.X], q[shown, L.Y])
        shown = self.plan.select("particles", record.t)
        if len(shown):
            xs, _ = self.particle_positions(record)
            self.analysis.add_particles(record.t[shown], xs[shown])
        if self.drive is not None:
            for _, t_s, hz in self._unfilmed:
                self.analysis.add_drive_frequency(t_s, hz)
        self._unfilmed = []

    def prepare_physics(self, say: Callable[[str], None]) -> None:
        """Have the integrator compiled or loaded now (``Simulation.prepare_kernels``), saying so
        before and after: a first run's compile (about 20 s) would otherwise be a silent wait
        inside the first chunk."""
        say(
            "preparing the physics: numba loads it from its cache, or compiles it on the first "
            "run in a checkout (about 20 s)"
        )
        took = self.sim.prepare_kernels()
        say(f"physics ready in {took:.1f} s; simulation time starts now")

    def work(self, stopping: threading.Event) -> None:
        """The worker loop: serve requests, keep pace, integrate and hand on chunks until
        ``stopping`` is set. An exception other than a refused request ends it (the caller
        reports it); a request waiting then, or made later, is answered that the worker stopped.
        """
        self._started.set()
        try:
            self.prepare_physics(self.on_info)
            self._ready.set()
            while not stopping.is_set():
                self._work_once()
        except Exception as exc:
            self.failure = f"{type(exc).__name__}: {exc}"
            raise
        finally:
            self._ended.set()

    def _work_once(self) -> None:
        """Serve the requests, then wait for the schedule or the drive, or integrate a chunk."""
        idle = self.paused or self.diverged_at is not None
        self._serve(_IDLE_WAIT_S if idle else 0.0)
        if self.paused or self.diverged_at is not None:
            return
        delay = self.pacer.delay_s(self.sim.time_s + self.plan.chunk_s, time.monotonic())
        if delay > 0.0:
            self._serve(delay)  # a request (pause, reset, new factor) ends the wait early
            return
        if self.drive is None and self.drive_lead.hold(
            self.sim.time_s + self.plan.chunk_s,
            self.pacer.real_time_factor,
            self.on_drive_wait,
        ):
            return
        started = time.monotonic()
        record = self.chunk()
        if record is not None:
            self.on_record(record)
        self.pacer.chunk_done(self.plan.chunk_s, self.sim.time_s, started, time.monotonic())

    def wake(self) -> None:
        """End an idle worker's wait (after setting its ``stopping`` event)."""
        self.ask(lambda: (True, ""), wait=False)

    def _serve(self, wait_s: float) -> None:
        """Run the queued requests; wait up to ``wait_s`` for the first one."""
        try:
            request = (
                self._requests.get(timeout=wait_s) if wait_s > 0.0 else self._requests.get_nowait()
            )
        except queue.Empty:
            return
        while True:
            try:
                request.result = request.run()
            except ConfigError as exc:
                request.result = (False, str(exc))
            except Exception as exc:
                request.result = (
                    False,
                    f"the simulation worker failed: {type(exc).__name__}: {exc}",
                )
                raise
            finally:
                request.done.set()
            try:
                request = self._requests.get_nowait()
            except queue.Empty:
                return

    # --- outputs (ROS-free conventions of the published samples) ---------------------------------
    def coordinates(self, record: Record) -> np.ndarray:
        """q (n, 6) as published: from the static equilibrium under the current feed, the vibrator
        angles wrapped to [-pi, pi) (their speeds carry the unwrapped motion)."""
        x0, y0, a0, tau0 = self.equilibrium
        q = record.q - np.array([x0, y0, a0, 0.0, 0.0, tau0])
        q[:, L.PHI1 : L.PHI2 + 1] = (
            np.mod(q[:, L.PHI1 : L.PHI2 + 1] + math.pi, 2.0 * math.pi) - math.pi
        )
        return q

    def particle_positions(self, record: Record) -> tuple[np.ndarray, np.ndarray]:
        """x and z (n, 20) of the particles in display order (index = column * 4 + layer):
        x = column x + xi (unwrapped), z = H + eta + layer spacing, from the static equilibrium."""
        p = self.sim.p
        order = np.array(
            [L.particle_index(c, j) for c in range(L.N_COLUMNS) for j in range(L.N_LAYERS)]
        )
        columns = (np.arange(L.N_COLUMNS) - (L.N_COLUMNS - 1) / 2.0) * p[L.P_D]
        x0 = np.repeat(columns, L.N_LAYERS)
        z0 = p[L.P_H_SURF] + np.tile(np.arange(L.N_LAYERS) * DISPLAY_LAYER_SPACING_M, L.N_COLUMNS)
        return x0 + record.xi[:, order], z0 + record.eta[:, order] - self.equilibrium[1]

    def loads(self, record: Record) -> tuple[np.ndarray, np.ndarray]:
        """Per sample: the joint efforts (n, 6) as published (NaN for the trough's three joints,
        the motor torques of eq. 11 for the vibrators, the spring force -k_tau tau for the
        eliminator) and the suspension's force on the foundation (n, 2: x, z in N)."""
        from conveyor_twin.physics import engineering

        p, n = self.sim.p, len(record.t)
        supply = (np.full(n, p[L.P_OMEGA_SS]), np.full(n, p[L.P_OMEGA_UT]))
        motors = engineering.motor_signals(record, p, *supply)
        effort = np.full((n, L.N_Q), math.nan)
        effort[:, L.PHI1] = motors["motor_1_torque_n_m"]
        effort[:, L.PHI2] = motors["motor_2_torque_n_m"]
        effort[:, L.TAU] = -p[L.P_K_TAU] * record.q[:, L.TAU]
        return effort, np.column_stack(engineering.foundation_force(record, p))

    def status_values(self, state: str, achieved_rtf: float) -> list[tuple[str, str]]:
        """The key/value pairs of the simulation's diagnostics (docs/architecture.md)."""
        sim, pacer = self.sim, self.pacer
        return [
            ("state", state),
            ("real_time_factor", f"{achieved_rtf:.4f}"),
            ("target_real_time_factor", f"{pacer.real_time_factor:g}"),
            ("lag_s", f"{pacer.lag_s:.4f}"),
            ("slipped_s", f"{pacer.slipped_s:.4f}"),
            ("chunk_overruns", str(pacer.overruns)),
            ("sim_time_s", f"{sim.time_s:.6f}"),
            ("last_good_time_s", "" if self.diverged_at is None else f"{self.diverged_at:.6f}"),
            ("feed_mass_kg", f"{sim.feed_mass_kg:.6g}"),
            ("excitation_n", str(sim.values["excitation_n"])),
            ("contact_substeps", str(sim.n_impact)),
            ("resting_substeps", str(sim.n_rest)),
            ("synchronous_speed_rad_s", f"{sim.omega_ss:.6g}"),
            ("breakdown_speed_rad_s", f"{sim.p[L.P_OMEGA_UT]:.6g}"),
            ("vibrator_1_speed_rad_s", f"{sim.state[L.V_PHI1]:.6g}"),
            ("vibrator_2_speed_rad_s", f"{sim.state[L.V_PHI2]:.6g}"),
            ("motor_supply", self.supply_state.source),
            ("motor_supply_age_s", f"{self.supply_state.age_s:.3f}"),
            ("motor_supply_losses", str(self.supply.losses)),
            ("drive_waits", str(self.drive_lead.waits)),
            ("drive_wait_s", f"{self.drive_lead.waited_s:.3f}"),
        ]

    def health(
        self, achieved_rtf: float, slipped_since_s: float, interval_s: float
    ) -> tuple[str, int, str]:
        """(state, level 0 OK / 1 WARN / 2 ERROR, message) of the simulation for diagnostics."""
        pacer, target = self.pacer, self.pacer.real_time_factor
        if self.diverged_at is not None:
            return (
                "diverged",
                2,
                (
                    f"diverged after t = {self.diverged_at:.6f} s (non-finite state): "
                    "integration stopped, last good state kept; call sim/reset"
                ),
            )
        if self.paused:
            return "paused", 0, f"paused at t = {self.sim.time_s:.3f} s"
        if self.drive is None and not self.supply_state.powered:
            return "running", 1, self.supply_state.describe(self.supply.timeout_s)
        if target > 0.0 and (slipped_since_s > 0.0 or pacer.lag_s > 0.5 * Pacer.MAX_LAG_S):
            return (
                "running",
                1,
                (
                    f"cannot keep pace: real-time factor {achieved_rtf:.3f} of "
                    f"{target:g} (lag {pacer.lag_s:.2f} s; schedule moved "
                    f"{slipped_since_s:.2f} s in the last {interval_s:.1f} s)"
                ),
            )
        pace = " (as fast as possible)" if target == 0.0 else f" (target {target:g})"
        return "running", 0, f"running at real-time factor {achieved_rtf:.3f}{pace}"
