"""What supply a simulation takes: the synchronous and break-down speeds of its motors (eq. 11),
and how fast a start at speed may be for its machine step."""

import math

from conveyor_twin.errors import ConfigError


def check_supply(omega_ss: float, omega_ut: float) -> None:
    """Raise :class:`ConfigError` unless (synchronous, break-down speed) is a possible supply."""
    for name, v in (("synchronous speed", omega_ss), ("break-down speed", omega_ut)):
        if not math.isfinite(v) or v < 0.0:
            raise ConfigError(f"{name} {v!r} rad/s is not allowed; allowed: a finite value >= 0")
    if omega_ut > omega_ss:
        raise ConfigError(
            f"break-down speed {omega_ut!r} rad/s is above the synchronous speed {omega_ss!r}"
        )


#: the fewest machine steps in a vibrator period that a start at speed accepts: RK4 resolves a
#: period so (the working point has 3900 at the paper's step); the drive's highest output, 1000 Hz
#: on one pole pair, gets 100 at that step
MIN_STEPS_PER_PERIOD = 100


def max_speed_rad_s(dt: float) -> float:
    """The highest synchronous speed a start at speed takes with machine steps of ``dt``."""
    return 2.0 * math.pi / (MIN_STEPS_PER_PERIOD * dt)


def check_start_speed(omega_ss: float, dt: float) -> None:
    """Raise :class:`ConfigError` unless a start at the synchronous speed ``omega_ss`` resolves
    the vibrator period with machine steps of ``dt``."""
    if omega_ss > max_speed_rad_s(dt) * (1.0 + 1e-12):  # 1000 Hz on one pole pair is allowed
        raise ConfigError(
            f"synchronous speed {omega_ss:g} rad/s is not allowed with machine steps of {dt:g} "
            f"s; allowed: up to {max_speed_rad_s(dt):.6g} rad/s (a vibrator period of "
            f"{MIN_STEPS_PER_PERIOD} steps or more)"
        )
