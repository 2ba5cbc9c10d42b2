"""Turns the twin's samples into a Rerun recording (no ROS here: the node passes plain numbers).

Every input is decimated in simulation time (``conveyor_twin.viz.decimation``) and buffered; the
buffers (``viz/columns.py``) go to Rerun as columns (``send_columns``) on
:meth:`TwinRecorder.flush`, which the node calls on a wall-clock timer. One ``send_columns`` per
entity and flush is far cheaper than one ``log`` per sample, which keeps the node light next to
the sim. The static parts are drawn by ``viz/scene.py``, the status table by ``viz/status.py``.

Timeline: ``sim_time`` (a duration), taken from the message stamps. Samples without a stamp of
their own (the drive's Float64 topics, the feed mass) are placed at the latest simulation time
seen on the sim's topics.
"""

from __future__ import annotations

from typing import Any, Iterable, Mapping

import numpy as np
import rerun as rr

from conveyor_twin.viz import entities as E
from conveyor_twin.viz.columns import FeedPoints, Frames, Scalars
from conveyor_twin.viz.decimation import RESET_JUMP_S, Decimator, MovingAverage, is_reset
from conveyor_twin.viz.scene import SERIES_STYLE, log_scaled, log_static
from conveyor_twin.viz.schematic import Geometry
from conveyor_twin.viz.status import status_markdown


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
        self._series = {path: Scalars(path) for path in SERIES_STYLE}
        self._dec = {name: Decimator(float(params[rate])) for name, rate in _DECIMATORS.items()}
        self._average = MovingAverage(float(params["velocity_average_window_s"]))
        self._frames = Frames()
        self._velocity_from_particles = velocity_from_particles
        self._previous_particles: tuple[float, np.ndarray] | None = None
        self._feed = FeedPoints()
        self._now = 0.0
        self._trough_x = (
            0.0  # latest trough x (m, not magnified), to place the feed relative to the trough
        )
        #: last value of the slowly changing signals, repeated at held_rate_hz
        self._held: dict[str, float] = {}
        self._pending_charts: dict[str, tuple] = {}
        self._latest: dict[str, float] = {}
        self._log_static()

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
            log_scaled(self._rec, self.geometry, self._mag)

    def set_geometry(self, geometry: Geometry) -> bool:
        """Redraw the static parts for a new geometry; True if it differed."""
        if geometry == self.geometry:
            return False
        self.geometry = geometry
        self._log_static()
        return True

    # ------------------------------------------------------------------ static content
    def _log_static(self) -> None:
        log_static(self._rec, self.geometry, self._mag, self._velocity_from_particles)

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
            springs = self.geometry.springs(m * x, m * z, m * pitch)
            self._frames.add(t, (m * x, m * z, m * pitch), m * tau, phi, springs)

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
            self._feed.add(
                t,
                self.geometry.feed_positions(
                    xs, np.asarray(zs, dtype=float), self._trough_x, self._mag
                ),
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
    def _log_status(self, t: float) -> None:
        text = status_markdown(t, self._held, self._latest, self._average.window_s, self._mag)
        self._rec.set_time(E.TIMELINE, duration=t)
        self._rec.log(E.STATUS, rr.TextDocument(text, media_type=rr.MediaType.MARKDOWN))

    def flush(self) -> None:
        """Send everything buffered (call periodically, and once at the end)."""
        rec = self._rec
        for series in self._series.values():
            series.send(rec)
        self._frames.send(rec, self.geometry.direction)
        for path, chart in self._pending_charts.items():
            self._log_bars(path, *chart)
        self._pending_charts.clear()
        self._feed.send(rec)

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
