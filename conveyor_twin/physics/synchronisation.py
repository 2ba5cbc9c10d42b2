"""Self-synchronisation of the two vibrators: how fast a phase offset pulls back (or runs away).

Starting from the synchronous motion along beta (pre-synchronised), vibrator 2 is set back by an
offset; the phase difference psi = phi1 - phi2 is then averaged per second and its deviation from
the locked value 2*beta fitted with an exponential. A negative rate means the lock is stable and
gives the pull-in time constant; a positive one means the lock along beta is unstable there.
The motors are stiff (Kloss slope 2 M_ut / (s_k w_ss) ~ 0.6 N m s against a synchronising torque
of ~1e-3 N m), so these rates are slow: time constants of tens of seconds to minutes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from conveyor_twin.physics import layout as L
from conveyor_twin.physics.simulation import presynchronised


@dataclass
class PhaseDrift:
    omega_ss_rad_s: float
    speed_rad_s: float
    offset_rad: float
    rate_per_s: float  # d ln|psi - 2 beta| / dt
    deviations_rad: list  # per-second means of psi - 2 beta

    @property
    def stable(self) -> bool:
        return self.rate_per_s < 0.0

    @property
    def time_constant_s(self) -> float:
        return math.inf if self.rate_per_s == 0.0 else -1.0 / self.rate_per_s


def phase_drift(
    values: dict,
    omega_ss: float,
    offset_rad: float = 0.3,
    duration_s: float = 5.0,
    breakdown_slip: float = 0.1,
) -> PhaseDrift:
    sim = presynchronised(values, omega_ss, breakdown_slip)
    sim.state[L.PHI2] -= offset_rad
    locked = 2.0 * sim.p[L.P_BETA]
    times, devs, speeds = [], [], []
    for _ in range(max(2, int(round(duration_s)))):
        r = sim.advance(1.0, 1e-3)
        devs.append(float(np.mean(r.q[:, L.PHI1] - r.q[:, L.PHI2])) - locked)
        times.append(float(np.mean(r.t)))
        speeds.append(float(np.mean(r.qd[:, L.PHI1])))
    rate = float(np.polyfit(times, np.log(np.abs(devs)), 1)[0])
    return PhaseDrift(omega_ss, float(np.mean(speeds)), offset_rad, rate, devs)
