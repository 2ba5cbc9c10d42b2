"""What a stretch of simulation shows, measured over whole vibration periods: the speed and
phase of the vibrators, the trough's motion ellipse, the eliminator's amplitude and the transport
velocity (:class:`Window`). What a steady point, a settling block and a scenario phase measure."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from conveyor_twin.physics import layout as L
from conveyor_twin.physics.harmonics import Vibration, harmonics, motion_ellipse, whole_periods
from conveyor_twin.physics.simulation import Record


def holds_a_period(record: Record) -> bool:
    """Whether ``record`` spans at least one vibration period at vibrator 1's mean speed."""
    if len(record.t) < 2:
        return False
    speed = float(np.mean(record.qd[:, L.PHI1]))
    return abs(speed) * float(record.t[-1] - record.t[0]) >= 2.0 * math.pi * 1.01


def measured_slice(record: Record) -> slice:
    """The samples a :class:`Window` measures: whole periods at vibrator 1's mean speed."""
    return whole_periods(record.t, float(np.mean(record.qd[:, L.PHI1])))


@dataclass
class Window:
    """What one stretch of simulation shows (whole periods)."""

    speed_rad_s: float
    speed_difference_rad_s: float
    phase_swing_rad: float  # peak-to-peak of phi1 - phi2 over the window: small = locked
    force_direction_deg: float  # direction of the resultant unbalance force, from the phases
    trough: Vibration
    tau_amplitude_m: float
    transport_velocity_m_s: float
    duration_s: float

    @staticmethod
    def of(record: Record) -> "Window":
        qd = record.qd
        sl = measured_slice(record)
        t = record.t[sl]
        q = record.q[sl]
        qd = qd[sl]
        w1 = float(np.mean(qd[:, L.PHI1]))
        w2 = float(np.mean(qd[:, L.PHI2]))
        speed = 0.5 * (w1 + w2)
        c_x, c_z, c_tau = (complex(c) for c in harmonics(t, q[:, [L.X, L.Y, L.TAU]], speed))
        psi = q[:, L.PHI1] - q[:, L.PHI2]
        # resultant unbalance force along alpha + (phi1 - phi2)/2 (mod 180 deg)
        force_dir = math.degrees(0.5 * float(np.mean(psi))) % 180.0
        if force_dir > 90.0:
            force_dir -= 180.0
        return Window(
            speed_rad_s=speed,
            speed_difference_rad_s=w1 - w2,
            phase_swing_rad=float(np.ptp(psi)),
            force_direction_deg=force_dir,
            trough=motion_ellipse(c_x, c_z),
            tau_amplitude_m=abs(c_tau),
            transport_velocity_m_s=float(np.mean(record.feed_velocity[sl])),
            duration_s=float(t[-1] - t[0]),
        )

    def synchronised(self) -> bool:
        """Both vibrators at one speed with a bounded phase difference (no slipping)."""
        return (
            abs(self.speed_difference_rad_s) < 1e-3 * self.speed_rad_s
            and self.phase_swing_rad < math.pi / 2
        )


#: what a window measures, under its ``steady.SteadyPoint`` names and in their order (sweep.csv's
#: measured columns and a scenario's results are these)
WINDOW_FIELDS = (
    "speed_rad_s",
    "transport_velocity_m_s",
    "trough_amplitude_m",
    "trough_direction_deg",
    "trough_minor_to_major",
    "trough_x_amplitude_m",
    "trough_z_amplitude_m",
    "tau_amplitude_m",
    "synchronised",
    "speed_difference_rad_s",
    "phase_swing_rad",
    "force_direction_deg",
)


def window_values(w: Window) -> dict:
    """What a window measures, under its :data:`WINDOW_FIELDS` names."""
    values = (
        w.speed_rad_s,
        w.transport_velocity_m_s,
        w.trough.amplitude_m,
        w.trough.direction_deg,
        w.trough.minor_to_major,
        w.trough.x_amplitude_m,
        w.trough.z_amplitude_m,
        w.tau_amplitude_m,
        w.synchronised(),
        w.speed_difference_rad_s,
        w.phase_swing_rad,
        w.force_direction_deg,
    )
    return dict(zip(WINDOW_FIELDS, values, strict=True))
