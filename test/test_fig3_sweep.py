"""benchmarks/fig3_sweep.py: the sweep's wall time beside the host's speed at the time."""

import json

from script_helpers import run_script


def _run(*args):
    return run_script("benchmarks/fig3_sweep.py", *args)


def test_a_smoke_sweep_reports_its_wall_time_and_the_bench_before_and_after_it(tmp_path):
    r = _run("--smoke", "--out", str(tmp_path / "sweep"))
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout.splitlines()[-1])
    assert out["points"] == out["computed"] == 2
    assert out["wall_time_s"] > out["sweep_wall_time_s"] > 0.0
    # the bench ran in processes of its own, before and after the sweep's timed part
    before, after = out["host_bench_rtf"]
    assert before > 0.5 and after > 0.5
    assert out["target_met"] is None  # a smoke run is no verdict on the target
    assert out["no_verdict_because"] == "a smoke run"


def test_only_the_whole_sweep_computed_in_the_run_is_judged_against_the_target(tmp_path):
    one_point = ["--speeds", "160", "--masses", "0.3", "--settle", "1", "--measure", "0.5"]
    args = [*one_point, "--no-host-bench", "--out", str(tmp_path / "sweep")]
    first = _run(*args)
    assert first.returncode == 0, first.stderr
    out = json.loads(first.stdout.splitlines()[-1])
    assert out["computed"] == 1 and out["target_met"] is None
    given = "--speeds, --masses, --settle, --measure"
    because = f"not the Fig. 3 sweep as the target asks it ({given} given)"
    assert out["no_verdict_because"] == because
    assert f"({because})" in first.stderr.splitlines()[-1]
    # resumed, the run's wall time covers none of the points' computation
    again = _run(*args)
    assert again.returncode == 0, again.stderr
    out = json.loads(again.stdout.splitlines()[-1])
    assert (out["computed"], out["reused"]) == (0, 1) and out["target_met"] is None
    assert out["no_verdict_because"] == "points taken over from an earlier run in --out (1)"
    assert out["simulated_s_per_wall_s"] is None and out["floor_wall_time_s"] is None
