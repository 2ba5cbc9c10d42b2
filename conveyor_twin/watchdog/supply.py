"""The motor supply as a heartbeat: the motors are powered only from a fresh supply of the drive.

A real motor loses power when its inverter dies. The drive sends its supply (synchronous and
break-down speed) every tick, stamped with simulation time; the sim powers the motors from the
newest supply while it is at most ``timeout_s`` old in simulation time, and unpowers them (0, 0:
they coast) when none is. A supply is judged by its stamp against the sim's own time, so one sent
before a reset or by a drive of an earlier run (a latched sample; stamp ahead of the sim's time) or
one delayed past the timeout never powers the motors; and by its arrival: ``restart`` (sim reset)
forgets every supply taken so far.

A pre-synchronised start (``initial``) stands in for the drive until the first drive supply is
taken: it is what lets the sim run on its own at a working point (tests, benchmarks). From then on
only the drive powers the motors, also after a reset.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from conveyor_twin.errors import ConfigError
from conveyor_twin.physics.supply_limits import check_supply

UNPOWERED = (0.0, 0.0)
#: how far a stamp may lie ahead of the sim's time: the drive stamps with the last /clock it got,
#: which is never later than the sim, up to the nanosecond rounding of the stamps
_STAMP_AHEAD_TOLERANCE_S = 1e-6


@dataclass(frozen=True)
class SupplyState:
    """What powers the motors at one simulation time."""

    omega_ss_rad_s: float
    omega_ut_rad_s: float
    #: 'drive' (a fresh drive supply), 'initial' (pre-synchronised start, no drive yet), 'none'
    source: str
    #: simulation seconds since the supply in force (or the last one) was stamped; since the start
    #: or reset when there was none
    age_s: float

    @property
    def powered(self) -> bool:
        return self.source != "none"

    def describe(self, timeout_s: float) -> str:
        if self.source == "drive":
            return f"motors on the drive's supply ({self.omega_ss_rad_s:.6g} rad/s synchronous)"
        if self.source == "initial":
            return (
                f"motors on the pre-synchronised start supply ({self.omega_ss_rad_s:.6g} rad/s) "
                "until the drive sends one"
            )
        return (
            f"no motor supply from the drive for {self.age_s:.2f} s (supply_timeout_s "
            f"{timeout_s:g}): motors unpowered"
        )


class SupplyWatchdog:
    """Decides, at each simulation time, which supply (if any) powers the motors."""

    def __init__(
        self, timeout_s: float, initial: tuple[float, float] | None = None, start_s: float = 0.0
    ):
        if not (math.isfinite(timeout_s) and timeout_s > 0.0):
            raise ConfigError(
                f"supply timeout {timeout_s!r} s is not allowed; allowed: a finite value > 0"
            )
        if initial is not None:
            check_supply(*initial)
        self.timeout_s = timeout_s
        self._initial = initial
        self._drive_spoke = False
        #: times the motors lost a supply they were running on (the drive's or the initial one)
        self.losses = 0
        self.restart(start_s)

    def restart(self, start_s: float = 0.0) -> None:
        """Start (or reset) at simulation time ``start_s``: no supply taken yet."""
        self._supply: tuple[float, float, float] | None = None  # (stamp s, w_ss, w_ut)
        self._since_s = start_s
        self._was_powered = self._initial is not None and not self._drive_spoke

    def offer(self, stamp_s: float, omega_ss: float, omega_ut: float, now_s: float) -> None:
        """A drive supply stamped ``stamp_s`` arrives at simulation time ``now_s``.

        Raises :class:`ConfigError` saying why it is refused (bad values, sent before a reset or by
        a drive not on simulation time, too old); the supply in force is kept.
        """
        check_supply(omega_ss, omega_ut)
        if stamp_s > now_s + _STAMP_AHEAD_TOLERANCE_S:
            raise ConfigError(
                f"stamped {stamp_s:.3f} s, ahead of simulation time {now_s:.3f} s "
                "(sent before a reset or restart, or the drive is not on simulation "
                "time: use_sim_time)"
            )
        if now_s - stamp_s > self.timeout_s:
            raise ConfigError(
                f"stamped {stamp_s:.3f} s, {now_s - stamp_s:.3f} s old at simulation "
                f"time {now_s:.3f} s (supply_timeout_s {self.timeout_s:g})"
            )
        if self._supply is None or stamp_s >= self._supply[0]:
            self._supply = (stamp_s, omega_ss, omega_ut)
        self._drive_spoke = True

    def state(self, now_s: float) -> SupplyState:
        """The supply in force at simulation time ``now_s``; counts a loss when it ends."""
        if self._supply is not None and now_s - self._supply[0] <= self.timeout_s:
            stamp, w_ss, w_ut = self._supply
            result = SupplyState(w_ss, w_ut, "drive", now_s - stamp)
        elif self._initial is not None and not self._drive_spoke:
            result = SupplyState(*self._initial, "initial", now_s - self._since_s)
        else:
            last = self._since_s if self._supply is None else self._supply[0]
            result = SupplyState(*UNPOWERED, "none", max(0.0, now_s - last))
        if self._was_powered and not result.powered:
            self.losses += 1
        self._was_powered = result.powered
        return result
