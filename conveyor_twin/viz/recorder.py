"""Turns the twin's samples into a Rerun recording (no ROS here: the node passes plain numbers).

Every input is decimated in simulation time (``conveyor_twin.viz.decimation``) and buffered; the
buffers go to Rerun as columns (``send_columns``) on :meth:`TwinRecorder.flush`, which the node
calls on a wall-clock timer. One ``send_columns`` per entity and flush is far cheaper than one
``log`` per sample, which keeps the node light next to the sim.

Timeline: ``sim_time`` (a duration), taken from the message stamps. Samples without a stamp of
their own (the drive's Float64 topics, the feed mass) are placed at the latest simulation time
seen on the sim's topics.
"""

from __future__ import annotations

import math
from typing import Any, Iterable, Mapping

import numpy as np
import rerun as rr

from conveyor_twin.viz import entities as E
from conveyor_twin.viz.decimation import RESET_JUMP_S, Decimator, MovingAverage, is_reset
from conveyor_twin.viz.schematic import ARM_SCALE, N_FEED_COLUMNS, N_FEED_LAYERS, Geometry

#: Display style of each time series: entity -> (legend name, RGB).
SERIES_STYLE: dict[str, tuple[str, tuple[int, int, int]]] = {
    E.TROUGH_X: ("x", (31, 119, 180)),
    E.TROUGH_Z: ("z", (214, 39, 40)),
    E.TAU: ("tau", (44, 160, 44)),
    E.VELOCITY_INSTANT: ("instantaneous (mean of 20 particles)", (180, 180, 180)),
    E.VELOCITY_AVERAGE: ("moving average", (31, 119, 180)),
    E.VELOCITY_ANALYSIS: ("analysis estimate (camera)", (255, 127, 14)),
    E.SPEED_VIBRATORS[0]: ("vibrator 1", (31, 119, 180)),
    E.SPEED_VIBRATORS[1]: ("vibrator 2", (255, 127, 14)),
    E.SPEED_SYNCHRONOUS: ("synchronous (drive)", (40, 40, 40)),
    E.SPEED_BREAKDOWN: ("break-down (drive)", (150, 150, 150)),
    E.DRIVE_SETPOINT: ("setpoint", (150, 150, 150)),
    E.DRIVE_OUTPUT: ("output", (40, 40, 40)),
    E.DOMINANT_FREQUENCY: ("dominant vibration frequency (analysis)", (214, 39, 40)),
    E.FEED_MASS: ("feed mass", (140, 86, 75)),
    E.REAL_TIME_FACTOR: ("real-time factor", (148, 103, 189)),
    E.AMPLITUDE: ("amplitude along the vibration direction", (214, 39, 40)),
    E.DIRECTION: ("direction from the horizontal", (44, 160, 44)),
}

_TROUGH_COLOR = (60, 60, 60)
_ELIMINATOR_COLOR = (44, 160, 44)
_SPRING_COLOR = (120, 120, 120)
_VIBRATOR_COLORS = ((31, 119, 180), (255, 127, 14))
_FEED_LAYER_COLORS = ((140, 86, 75), (176, 118, 90), (205, 150, 110), (230, 185, 140))
_FEED_RADIUS_M = 0.005


class _Scalars:
    """Samples of one Scalars entity waiting to be sent."""

    __slots__ = ("path", "t", "v")

    def __init__(self, path: str):
        self.path = path
        self.t: list[float] = []
        self.v: list[float] = []

    def add(self, t: float, value: float) -> None:
        self.t.append(t)
        self.v.append(value)

    def send(self, rec: rr.RecordingStream) -> None:
        if self.t:
            rec.send_columns(
                self.path,
                indexes=[rr.TimeColumn(E.TIMELINE, duration=np.asarray(self.t))],
                columns=rr.Scalars.columns(scalars=np.asarray(self.v, dtype=np.float64)),
            )
            self.t.clear()
            self.v.clear()


def _z_rotation(angles) -> np.ndarray:
    """Quaternions (x, y, z, w) of rotations by ``angles`` about the drawing's normal."""
    half = 0.5 * np.asarray(angles, dtype=float)
    zero = np.zeros_like(half)
    return np.c_[zero, zero, np.sin(half), np.cos(half)]


class _Frames:
    """Buffered frames of the animated schematic (machine pose from joint_states, magnified)."""

    def __init__(self):
        self.t: list[float] = []
        self.trough: list[tuple[float, float, float]] = []  # x, z, pitch
        self.tau: list[float] = []
        self.phi: list[tuple[float, float]] = []
        self.springs: list[np.ndarray] = []


class TwinRecorder:
    """The twin's recording: call the ``on_*`` methods with samples, :meth:`flush` periodically."""

    def __init__(
        self,
        rec: rr.RecordingStream,
        params: Mapping[str, Any],
        geometry: Geometry,
        *,
        velocity_from_particles: bool = False,
    ):
        """``velocity_from_particles``: derive the feed velocity from :meth:`on_particles` (when
        the feed/velocity topic is not read): the mean of the particles' displacements over the
        time between two samples, at the midpoint of that time."""
        self._rec = rec
        rec.set_log_tick_enabled(False)
        rec.set_log_time_enabled(False)  # sim_time is the one timeline
        self.geometry = geometry
        self._mag = float(params["displacement_magnification"])
        self._series = {path: _Scalars(path) for path in SERIES_STYLE}
        self._dec = {name: Decimator(float(params[rate])) for name, rate in _DECIMATORS.items()}
        self._average = MovingAverage(float(params["velocity_average_window_s"]))
        self._frames = _Frames()
        self._velocity_from_particles = velocity_from_particles
        self._previous_particles: tuple[float, np.ndarray] | None = None
        self._feed_t: list[float] = []
        self._feed_xy: list[np.ndarray] = []
        self._now = 0.0
        self._trough_x = (
            0.0  # latest trough x (m, not magnified), to place the feed relative to the trough
        )
        #: last value of the slowly changing signals, repeated at held_rate_hz
        self._held: dict[str, float] = {}
        self._pending_charts: dict[str, tuple] = {}
        self._latest: dict[str, float] = {}
        self.log_static()

    # ------------------------------------------------------------------ settings
    def update_params(self, changes: Mapping[str, Any]) -> None:
        """Apply changed (already validated) dynamic parameters."""
        for name, rate in _DECIMATORS.items():
            if rate in changes:
                self._dec[name].set_rate(float(changes[rate]))
        if "velocity_average_window_s" in changes:
            self._average.set_window(float(changes["velocity_average_window_s"]))
        if "displacement_magnification" in changes:
            self._mag = float(changes["displacement_magnification"])
            self._log_scaled()

    def set_geometry(self, geometry: Geometry) -> bool:
        """Redraw the static parts for a new geometry; True if it differed."""
        if geometry == self.geometry:
            return False
        self.geometry = geometry
        self.log_static()
        return True

    # ------------------------------------------------------------------ static content
    def log_static(self) -> None:
        g = self.geometry
        rec = self._rec
        # The 2-D view's y axis points down; one flip here lets everything below use z up.
        rec.log(E.BASE, rr.Transform3D(scale=[1.0, -1.0, 1.0]), static=True)
        rec.log(
            E.GROUND,
            rr.LineStrips2D(g.ground_outline(), colors=[_TROUGH_COLOR], radii=0.004),
            static=True,
        )
        rec.log(
            E.TROUGH,
            rr.LineStrips2D(
                g.trough_outline(), colors=[_TROUGH_COLOR], radii=[0.004, 0.007, 0.004]
            ),
            static=True,
        )
        rec.log(
            E.ELIMINATOR,
            rr.LineStrips2D([g.eliminator_outline()], colors=[_ELIMINATOR_COLOR], radii=0.005),
            static=True,
        )
        rec.log(
            E.SPRINGS,
            rr.LineStrips2D.from_fields(colors=[_SPRING_COLOR], radii=0.003),
            static=True,
        )
        for i, (vib, unb) in enumerate(zip(E.VIBRATORS, E.UNBALANCES)):
            color = _VIBRATOR_COLORS[i]
            rec.log(vib, rr.Transform3D(translation=[*g.vibrator_shafts_m[i], 0.0]), static=True)
            rec.log(vib, rr.LineStrips2D([g.housing()], colors=[color], radii=0.003), static=True)
            arm = g.arm_length_m(i)
            rec.log(
                unb,
                rr.Arrows2D(
                    origins=[[0.0, 0.0]], vectors=[[arm, 0.0]], colors=[color], radii=0.004
                ),
                static=True,
            )
        layers = np.arange(N_FEED_COLUMNS * N_FEED_LAYERS) % N_FEED_LAYERS
        rec.log(
            E.FEED,
            rr.Points2D.from_fields(
                colors=[_FEED_LAYER_COLORS[k] for k in layers],
                radii=[_FEED_RADIUS_M] * len(layers),
            ),
            static=True,
        )
        for path, (name, color) in SERIES_STYLE.items():
            if path == E.VELOCITY_INSTANT and self._velocity_from_particles:
                name = "mean of the 20 particles between two samples"
            rec.log(path, rr.SeriesLines(names=name, colors=[color], widths=1.5), static=True)
        self._log_scaled()

    def _log_scaled(self) -> None:
        """The static parts that depend on the magnification: the note and the eliminator's
        stops."""
        g = self.geometry
        self._rec.log(
            E.ELIMINATOR_GUIDE,
            rr.LineStrips2D(g.eliminator_guide(self._mag), colors=[(120, 170, 120)], radii=0.003),
            static=True,
        )
        _, (_, z1) = g.view_bounds()
        text = (
            f"displacements x{self._mag:g} (not to scale); unbalance arms x{ARM_SCALE:g}; "
            f"feed wrapped over {g.length_m:g} m of trough"
        )
        self._rec.log(
            E.NOTE,
            rr.Points2D(
                [[0.0, z1 - 0.03]],
                radii=0.001,
                labels=[text],
                show_labels=True,
                colors=[(0, 0, 0)],
            ),
            static=True,
        )

    # ------------------------------------------------------------------ inputs
    def _advance(self, t: float) -> None:
        """A sim topic arrived: repeat held values, refresh the status (topics may arrive slightly
        out of order)."""
        if t <= self._now and not is_reset(t, self._now):
            return
        self._now = t
        if self._dec["held"].accept(t):
            for path, value in self._held.items():
                self._series[path].add(t, value)
        if self._dec["status"].accept(t):
            self._log_status(t)

    def _stamp(self, t: float | None) -> float:
        return self._now if t is None or t <= 0.0 else t

    def on_trough(self, t: float, x: float, z: float) -> None:
        self._advance(t)
        if self._dec["trough"].accept(t):
            self._series[E.TROUGH_X].add(t, x)
            self._series[E.TROUGH_Z].add(t, z)

    def on_tau(self, t: float, tau: float) -> None:
        self._advance(t)
        if self._dec["tau"].accept(t):
            self._series[E.TAU].add(t, tau)

    def on_feed_velocity(self, t: float, v: float) -> None:
        self._advance(t)
        mean = self._average.add(t, v)
        self._latest["velocity_average"] = mean
        if self._dec["velocity"].accept(t):
            self._series[E.VELOCITY_INSTANT].add(t, v)
            self._series[E.VELOCITY_AVERAGE].add(t, mean)

    def on_joints(
        self, t: float, positions: Mapping[str, float], velocities: Mapping[str, float]
    ) -> None:
        """joint_states: the machine pose for the schematic, the vibrator speeds for the plots."""
        self._advance(t)
        if "trough_x" in positions:
            self._trough_x = positions["trough_x"]
        if self._dec["speeds"].accept(t):
            for name, path in zip(("vibrator_1", "vibrator_2"), E.SPEED_VIBRATORS):
                if name in velocities:
                    self._series[path].add(t, velocities[name])
                    self._latest[name] = velocities[name]
        if self._dec["schematic"].accept(t):
            try:
                x, z, pitch = (positions[n] for n in ("trough_x", "trough_z", "trough_pitch"))
                phi = (positions["vibrator_1"], positions["vibrator_2"])
                tau = positions["eliminator_tau"]
            except KeyError:
                return  # a partial joint state cannot place the machine; skip the frame
            m = self._mag
            f = self._frames
            f.t.append(t)
            f.trough.append((m * x, m * z, m * pitch))
            f.tau.append(m * tau)
            f.phi.append(phi)
            f.springs.extend(self.geometry.springs(m * x, m * z, m * pitch))

    def on_particles(self, t: float, xs: Iterable[float], zs: Iterable[float]) -> None:
        xs = np.asarray(xs, dtype=float)
        if self._velocity_from_particles:
            previous, self._previous_particles = self._previous_particles, (t, xs)
            if (
                previous is not None
                and previous[1].shape == xs.shape
                and 0.0 < t - previous[0] < RESET_JUMP_S
            ):
                dt = t - previous[0]
                self.on_feed_velocity(t - 0.5 * dt, float(np.mean(xs - previous[1])) / dt)
        self._advance(t)
        if self._dec["feed"].accept(t):
            self._feed_t.append(t)
            self._feed_xy.append(
                self.geometry.feed_positions(
                    xs, np.asarray(zs, dtype=float), self._trough_x, self._mag
                )
            )

    def _set_held(self, path: str, t: float, value: float) -> None:
        if self._held.get(path) != value:
            self._series[path].add(t, value)  # a change shows at once, not at the next repetition
        self._held[path] = value

    def on_frequency_setpoint(self, hz: float) -> None:
        self._set_held(E.DRIVE_SETPOINT, self._now, hz)

    def on_output_frequency(self, hz: float) -> None:
        self._set_held(E.DRIVE_OUTPUT, self._now, hz)

    def on_motor_supply(
        self, t: float | None, synchronous_rad_s: float | None, breakdown_rad_s: float | None
    ) -> None:
        t = self._stamp(t)
        if synchronous_rad_s is not None:
            self._set_held(E.SPEED_SYNCHRONOUS, t, synchronous_rad_s)
        if breakdown_rad_s is not None:
            self._set_held(E.SPEED_BREAKDOWN, t, breakdown_rad_s)

    def on_feed_mass(self, kg: float) -> None:
        self._set_held(E.FEED_MASS, self._now, kg)

    def on_real_time_factor(self, t: float | None, rtf: float) -> None:
        self._set_held(E.REAL_TIME_FACTOR, self._stamp(t), rtf)

    def on_vibration(
        self, t: float, frequency_hz: float, amplitude_m: float, direction_deg: float
    ) -> None:
        t = self._stamp(t)
        self._latest.update(frequency=frequency_hz, amplitude=amplitude_m, direction=direction_deg)
        if self._dec["vibration"].accept(t):
            self._series[E.DOMINANT_FREQUENCY].add(t, frequency_hz)
            self._series[E.AMPLITUDE].add(t, amplitude_m)
            self._series[E.DIRECTION].add(t, direction_deg)

    def on_transport_velocity(self, t: float, v: float) -> None:
        t = self._stamp(t)
        self._latest["velocity_analysis"] = v
        if self._dec["transport"].accept(t):
            self._series[E.VELOCITY_ANALYSIS].add(t, v)

    def on_spectrum(self, t: float, frequency_hz, amplitude_m) -> None:
        self._chart("spectrum", E.SPECTRUM, self._stamp(t), frequency_hz, amplitude_m)

    def on_characteristic(self, t: float, speed_rad_s, amplitude_m) -> None:
        self._chart("characteristic", E.CHARACTERISTIC, self._stamp(t), speed_rad_s, amplitude_m)

    def _chart(self, name: str, path: str, t: float, x, y) -> None:
        if self._dec[name].accept(t):
            self._pending_charts.pop(path, None)
            self._log_bars(path, t, x, y)
        else:
            # the newest chart matters most (the characteristic is cumulative): it goes out at the
            # next flush
            self._pending_charts[path] = (t, x, y)

    def _log_bars(self, path: str, t: float, x, y) -> None:
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        if x.size == 0 or x.size != y.size:
            return
        order = np.argsort(x)
        x, y = x[order], y[order]
        widths = np.abs(np.gradient(x)) if x.size > 1 else np.ones(1)
        positive = widths[widths > 0.0]
        widths = np.where(widths > 0.0, widths, positive.min() if positive.size else 1.0)
        self._rec.set_time(E.TIMELINE, duration=t)
        self._rec.log(path, rr.BarChart(values=y, abscissa=x, widths=widths))

    # ------------------------------------------------------------------ output
    def _send_frames(self) -> None:
        f = self._frames
        if not f.t:
            return
        rec = self._rec
        n = len(f.t)
        times = [rr.TimeColumn(E.TIMELINE, duration=np.asarray(f.t))]
        pose = np.asarray(f.trough)
        rec.send_columns(
            E.TROUGH,
            indexes=times,
            columns=rr.Transform3D.columns(
                translation=np.c_[pose[:, :2], np.zeros(n)], quaternion=_z_rotation(pose[:, 2])
            ),
        )
        travel = np.outer(f.tau, self.geometry.direction)
        rec.send_columns(
            E.ELIMINATOR,
            indexes=times,
            columns=rr.Transform3D.columns(translation=np.c_[travel, np.zeros(n)]),
        )
        phi = np.asarray(f.phi)
        # phi1 turns counter-clockwise, phi2 clockwise (counter-rotation):
        # u2 = (cos phi2, -sin phi2)
        for path, angle in zip(E.UNBALANCES, (phi[:, 0], -phi[:, 1])):
            rec.send_columns(
                path, indexes=times, columns=rr.Transform3D.columns(quaternion=_z_rotation(angle))
            )
        rec.send_columns(
            E.SPRINGS,
            indexes=times,
            columns=rr.LineStrips2D.columns(strips=f.springs).partition([len(f.springs) // n] * n),
        )
        self._frames = _Frames()

    def _log_status(self, t: float) -> None:
        def fmt(value: float | None, spec: str, unit: str = "") -> str:
            return "–" if value is None or not math.isfinite(value) else f"{value:{spec}}{unit}"

        h = self._held.get
        latest = self._latest.get
        amp = latest("amplitude")
        rows = [
            ("simulation time", fmt(t, ".3f", " s")),
            ("real-time factor", fmt(h(E.REAL_TIME_FACTOR), ".2f")),
            (
                "drive setpoint / output",
                f"{fmt(h(E.DRIVE_SETPOINT), '.2f')} / {fmt(h(E.DRIVE_OUTPUT), '.2f', ' Hz')}",
            ),
            ("synchronous speed", fmt(h(E.SPEED_SYNCHRONOUS), ".1f", " rad/s")),
            (
                "vibrator speeds",
                f"{fmt(latest('vibrator_1'), '.1f')} / "
                f"{fmt(latest('vibrator_2'), '.1f', ' rad/s')}",
            ),
            ("feed mass", fmt(h(E.FEED_MASS), ".3g", " kg")),
            (
                f"transport velocity (mean over {self._average.window_s:g} s / analysis)",
                f"{fmt(latest('velocity_average'), '.3f')} / "
                f"{fmt(latest('velocity_analysis'), '.3f', ' m/s')}",
            ),
            ("dominant frequency", fmt(latest("frequency"), ".2f", " Hz")),
            (
                "amplitude, direction",
                f"{fmt(None if amp is None else amp * 1e3, '.2f', ' mm')} at "
                f"{fmt(latest('direction'), '.1f', ' deg')}",
            ),
            ("schematic magnification", f"x{self._mag:g}"),
        ]
        text = "| | |\n|---|---|\n" + "\n".join(f"| {k} | {v} |" for k, v in rows)
        self._rec.set_time(E.TIMELINE, duration=t)
        self._rec.log(E.STATUS, rr.TextDocument(text, media_type=rr.MediaType.MARKDOWN))

    def flush(self) -> None:
        """Send everything buffered (call periodically, and once at the end)."""
        rec = self._rec
        for series in self._series.values():
            series.send(rec)
        self._send_frames()
        for path, chart in self._pending_charts.items():
            self._log_bars(path, *chart)
        self._pending_charts.clear()
        if self._feed_t:
            xy = self._feed_xy
            rec.send_columns(
                E.FEED,
                indexes=[rr.TimeColumn(E.TIMELINE, duration=np.asarray(self._feed_t))],
                columns=rr.Points2D.columns(positions=np.vstack(xy)).partition(
                    [len(p) for p in xy]
                ),
            )
            self._feed_t = []
            self._feed_xy = []

    def close(self) -> None:
        self.flush()
        self._rec.flush()


#: decimator name -> the rate parameter it follows
_DECIMATORS = {
    "trough": "series_rate_hz",
    "tau": "series_rate_hz",
    "velocity": "series_rate_hz",
    "speeds": "series_rate_hz",
    "vibration": "series_rate_hz",
    "transport": "series_rate_hz",
    "schematic": "schematic_rate_hz",
    "feed": "schematic_rate_hz",
    "held": "held_rate_hz",
    "status": "status_rate_hz",
    "spectrum": "analysis_rate_hz",
    "characteristic": "analysis_rate_hz",
}
