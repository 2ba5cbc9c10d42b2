"""benchmarks/physics_breakdown.py: what a machine step's parts cost, and how often the feed flies
or rests."""

import json
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import physics_breakdown  # noqa: E402

#: few repetitions: the figures' meaning is checked here, their speed by the benchmark
SHORT = ["--steps", "2000", "--repeats", "1", "--settle", "0.5"]


def _report(capsys, *args):
    assert physics_breakdown.main([*SHORT, *args]) == 0
    return json.loads(capsys.readouterr().out)


def test_a_feed_resting_on_the_trough_rests_in_every_step_and_never_flies(capsys):
    r = _report(capsys, "--feed-mass", "4", "--omega-ss", "150", "--window", "0.04")
    assert r["resting_share"] == 1.0
    assert r["flight_share"] == {"whole_feed": 0.0, "per_column": [0.0] * 5}
    assert r["resting_substeps"] == 2 < r["contact_substeps"] == 4
    assert r["substeps_per_step"] == 2.0
    parts, resting_parts = r["part_ns_per_step"], r["resting_part_ns_per_step"]
    assert min(parts.values()) > 0.0 and min(resting_parts.values()) > 0.0
    # every step rests: the estimate is the machine, its surface, the rest test and the resting
    # feed's parts (each figure rounded to 0.1 ns)
    expected = (
        parts["machine"]
        + parts["trig_surface"]
        + parts["rest_check"]
        + sum(resting_parts.values())
    )
    assert r["step_ns_estimate"] == pytest.approx(expected, abs=0.5)


def test_a_hopping_feed_flies_or_rests_in_distinct_steps_of_the_same_window(capsys):
    r = _report(capsys, "--feed-mass", "1", "--omega-ss", "160", "--window", "0.08")
    flight, resting = r["flight_share"]["whole_feed"], r["resting_share"]
    # at the working point the feed leaves the trough in every period (two periods judged)
    assert 0.05 < flight < 0.95
    assert all(share >= flight for share in r["flight_share"]["per_column"])
    # a flying step cannot start resting: judged over the same steps, the shares add up to <= 1
    assert flight + resting <= 1.0 + 1e-12
    contact = 1.0 - flight - resting
    substeps = contact * r["contact_substeps"] + resting * r["resting_substeps"]
    assert r["substeps_per_step"] == pytest.approx(substeps, abs=5e-4)
