"""The VFD's settings (conveyor_twin.drive.vfd_config): defaults, the checks of a combination,
reconfiguration, the shipped parameters file."""

import math

import pytest

from conveyor_twin.drive.vfd import Vfd
from conveyor_twin.drive.vfd_config import VfdConfig
from conveyor_twin.errors import ConfigError
from conveyor_twin.params.drive import DRIVE_PARAMS
from conveyor_twin.params.spec import load_node_params


def test_default_skip_band_covers_the_first_resonance_zone():
    config = VfdConfig()
    ((lo, hi),) = config.bands
    to_rad_s = 2 * math.pi / config.pole_pairs
    assert lo * to_rad_s <= 36.0 and hi * to_rad_s >= 51.0  # SPEC section 1: ~36-51 rad/s
    assert (hi - lo) * to_rad_s < 17.0  # and not much more (15.4 rad/s)


def test_invalid_configurations_are_refused_with_a_reason():
    with pytest.raises(ConfigError, match="min_frequency_hz"):
        VfdConfig(min_frequency_hz=60.0, max_frequency_hz=60.0)
    with pytest.raises(ConfigError, match="pairs"):
        VfdConfig(skip_bands_hz=(10.0, 12.0, 20.0))
    with pytest.raises(ConfigError, match="overlap"):
        VfdConfig(skip_bands_hz=(10.0, 15.0, 14.0, 20.0))
    with pytest.raises(ConfigError, match="lower edge"):
        VfdConfig(skip_bands_hz=(15.0, 10.0))
    with pytest.raises(ConfigError, match="contains min_frequency_hz"):
        VfdConfig(min_frequency_hz=12.0, skip_bands_hz=(11.4, 16.3))
    with pytest.raises(ConfigError, match="accel_time_s"):
        VfdConfig(accel_time_s=0.0)
    with pytest.raises(ConfigError, match="pole_pairs"):
        VfdConfig(pole_pairs=2.0)


def test_bad_reconfiguration_keeps_the_old_settings():
    vfd = Vfd(VfdConfig(accel_time_s=10.0))
    with pytest.raises(ConfigError):
        vfd.reconfigure(accel_time_s=-1.0)
    assert vfd.config.accel_time_s == 10.0
    vfd.reconfigure(accel_time_s=2.0, skip_bands_hz=[])
    assert vfd.config.accel_rate_hz_s == 30.0 and vfd.config.bands == ()


def test_shipped_parameters_file_builds_the_default_drive():
    values = load_node_params(DRIVE_PARAMS, "drive_node")
    assert VfdConfig.from_params(values) == VfdConfig()
    assert {s.name for s in DRIVE_PARAMS} == set(values)
