"""The drive's settings (ROS-free): frequency limits, ramp times, skip bands, motor and
supervision parameters, and the checks that make a combination of them one the drive can run.

The names, meanings and ranges are those of ``params.drive.VFD_PARAMS``; ``drive/vfd.py`` runs
a drive on them.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Mapping

from conveyor_twin.errors import ConfigError
from conveyor_twin.params.drive import VFD_PARAMS
from conveyor_twin.params.spec import field_defaults, validate, validate_value

_SPECS = {s.name: s for s in VFD_PARAMS}
_default = field_defaults(VFD_PARAMS)


@dataclass(frozen=True)
class VfdConfig:
    """One combination of the drive's settings, checked as a whole when it is made (so also by
    :meth:`Vfd.reconfigure <conveyor_twin.drive.vfd.Vfd.reconfigure>`)."""

    max_frequency_hz: float = _default("max_frequency_hz")
    min_frequency_hz: float = _default("min_frequency_hz")
    accel_time_s: float = _default("accel_time_s")
    decel_time_s: float = _default("decel_time_s")
    skip_bands_hz: tuple[float, ...] = _default("skip_bands_hz")
    pole_pairs: int = _default("pole_pairs")
    breakdown_slip: float = _default("breakdown_slip")
    stall_trip_time_s: float = _default("stall_trip_time_s")
    setpoint_timeout_s: float = _default("setpoint_timeout_s")
    speed_timeout_s: float = _default("speed_timeout_s")

    def __post_init__(self):
        for f in dataclasses.fields(self):
            value = validate_value(_SPECS[f.name], getattr(self, f.name))
            if isinstance(value, list):
                object.__setattr__(self, f.name, tuple(value))
        if self.min_frequency_hz >= self.max_frequency_hz:
            raise ConfigError(
                f"min_frequency_hz = {self.min_frequency_hz!r} must be below "
                f"max_frequency_hz = {self.max_frequency_hz!r}"
            )
        flat = self.skip_bands_hz
        if len(flat) % 2:
            raise ConfigError(
                f"parameter 'skip_bands_hz' = {list(flat)!r} must hold pairs [lo1, hi1, lo2, hi2, "
                "...]"
            )
        bands = sorted(zip(flat[0::2], flat[1::2]))
        for lo, hi in bands:
            if not lo < hi:
                raise ConfigError(
                    f"skip band [{lo!r}, {hi!r}] Hz: the lower edge must be below the upper edge"
                )
            for name in ("min_frequency_hz", "max_frequency_hz"):
                # The clamp would otherwise park the output inside the band.
                if lo < getattr(self, name) < hi:
                    raise ConfigError(
                        f"skip band [{lo!r}, {hi!r}] Hz contains {name} = {getattr(self, name)!r}"
                    )
        for (lo1, hi1), (lo2, hi2) in zip(bands, bands[1:]):
            if lo2 <= hi1:
                raise ConfigError(
                    f"skip bands [{lo1!r}, {hi1!r}] and [{lo2!r}, {hi2!r}] Hz overlap or touch; "
                    "merge them into one"
                )

    @classmethod
    def from_params(cls, values: Mapping[str, Any]) -> "VfdConfig":
        """From a node's parameter values (unrelated keys such as update_rate_hz are ignored)."""
        mine = {k: v for k, v in values.items() if k in _SPECS}
        return cls(**validate(VFD_PARAMS, mine))

    @property
    def bands(self) -> tuple[tuple[float, float], ...]:
        return tuple(sorted(zip(self.skip_bands_hz[0::2], self.skip_bands_hz[1::2])))

    def skip_band_containing(self, frequency_hz: float) -> tuple[float, float] | None:
        """The skip band strictly containing ``frequency_hz`` (its edges are allowed), if any."""
        return next(((lo, hi) for lo, hi in self.bands if lo < frequency_hz < hi), None)

    @property
    def accel_rate_hz_s(self) -> float:
        return self.max_frequency_hz / self.accel_time_s

    @property
    def decel_rate_hz_s(self) -> float:
        return self.max_frequency_hz / self.decel_time_s
