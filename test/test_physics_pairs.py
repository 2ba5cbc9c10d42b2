"""benchmarks/physics_pairs.py: two checkouts' physics timed chunk by chunk on the same work."""

import json

import pytest
from script_helpers import ROOT, run_script


def _run(*args):
    return run_script("benchmarks/physics_pairs.py", *args)


def test_a_checkout_against_itself_integrates_the_same_motion_from_every_snapshot():
    r = _run(
        "--against", str(ROOT), "--settle", "0.05", "--chunks", "3", "--rounds", "2", "--json"
    )
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    # both workers started from the same snapshots and computed the same bits, and a chunk run
    # again from its snapshot repeats itself (the snapshot restores the whole integrator state)
    assert out["largest_state_difference"] == 0.0
    assert out["repeatable"] is True
    assert out["chunks"] == 6
    assert out["this"] == out["other"] == str(ROOT / "conveyor_twin" / "__init__.py")
    assert out["real_time_factor_this"] > 0.0 and out["real_time_factor_other"] > 0.0


def test_a_directory_without_the_package_is_refused_in_one_line(tmp_path):
    r = _run("--against", str(tmp_path))
    assert r.returncode == 2
    assert r.stderr.strip().splitlines()[-1].endswith("no conveyor_twin package there")
    assert "Traceback" not in r.stderr


@pytest.mark.parametrize(
    "option, value, named",
    [
        ("--chunks", "0", "--chunks 0 is not allowed"),
        ("--rounds", "0", "--rounds 0 is not allowed"),
        ("--chunk", "-1", "--chunk -1.0 is not allowed"),
        ("--chunk", "nan", "--chunk nan is not allowed"),
        ("--feed-mass", "-1", "feed_mass_kg"),
        ("--omega-ss", "nan", "synchronous speed nan"),
    ],
)
def test_bad_settings_are_refused_in_one_line_before_any_worker_starts(option, value, named):
    r = _run("--against", str(ROOT), option, value)
    assert r.returncode == 2
    last = r.stderr.strip().splitlines()[-1]
    assert named in last and "allowed" in last
    assert "Traceback" not in r.stderr and r.stdout == ""
