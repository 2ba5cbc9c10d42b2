"""The points of a sweep (sweep/grid.py): speed and mass lists, and the continuation chains."""

import pytest

from conveyor_twin.errors import ConfigError
from conveyor_twin.sweep.grid import build_chains, parse_masses, parse_speeds


def test_speed_ranges_include_the_stop_and_merge_with_single_speeds():
    assert parse_speeds("160:162:0.5") == [160.0, 160.5, 161.0, 161.5, 162.0]
    assert parse_speeds("150,100:110:5,105") == [100.0, 105.0, 110.0, 150.0]
    assert parse_speeds("0.1:0.3:0.1") == [0.1, 0.2, 0.3]  # no float drift past the stop
    assert parse_masses("4,0.3,1") == [0.3, 1.0, 4.0]


@pytest.mark.parametrize("text", ["", "160:150:1", "1:2", "a:b:c", "0,10", "160:170:0"])
def test_bad_speed_lists_are_refused_with_a_reason(text):
    with pytest.raises(ConfigError):
        parse_speeds(text)


@pytest.mark.parametrize(
    "text, reason",
    [
        ("1,,2", "empty item in the feed mass list '1,,2'"),
        ("", "no feed mass in ''"),
        ("1,x", "feed mass 'x' is not a number"),
        ("0,1", "feed masses must be > 0 kg, got 0"),
    ],
)
def test_bad_mass_lists_are_refused_with_a_reason(text, reason):
    with pytest.raises(ConfigError, match=f"^{reason}$"):
        parse_masses(text)


def test_continuation_chains_run_in_speed_order_and_name_their_predecessor():
    chains = build_chains([40], [1.0, 2.0], [160.0, 161.0, 162.0], "both")
    assert len(chains) == 4
    up = chains[0]
    assert [p.omega_ss_rad_s for p in up] == [160.0, 161.0, 162.0]
    assert [p.previous_omega_ss_rad_s for p in up] == [None, 160.0, 161.0]
    down = chains[1]
    assert [p.omega_ss_rad_s for p in down] == [162.0, 161.0, 160.0]
    assert len(build_chains([40], [1.0], [160.0, 161.0], "independent")) == 2
