"""The benchmarks without a test of their own run on tiny settings and print what they promise
(their figures are for the benchmarks to quote; here, that they still run against the code they
measure: bistable_80N.py once fell behind a change of convergence.run's arguments)."""

import json

from script_helpers import run_script


def _run(script, *args):
    r = run_script(f"benchmarks/{script}", *args)
    assert r.returncode == 0, r.stderr
    assert "Traceback" not in r.stderr
    return r.stdout.splitlines()


def test_bistable_80N_tabulates_every_setting_from_every_start():
    lines = _run(
        "bistable_80N.py",
        *("--starts", "2", "--settle", "0.3", "--settle-min", "0.1", "--measure", "0.2"),
    )
    assert lines[0] == "| setting | start offset | steady | trough A (mm) | v (m/s) |"
    rows = [line.strip("|").split("|") for line in lines[2:]]
    assert len(rows) == 6  # three settings, two starts each
    assert [r[1].strip() for r in rows] == ["+0 nm", "+1 nm"] * 3
    assert {r[0].strip() for r in rows} == {
        "monolithic dt=1e-5 (paper's plain setting)",
        "multirate x4 (default)",
        "multirate x8 (reference)",
    }
    assert all(float(r[3]) > 0.0 for r in rows)


def test_phase_lock_gives_a_pull_in_rate_per_speed():
    lines = _run("phase_lock.py", "--speeds", "160,60", "--duration", "0.5")
    rows = json.loads(lines[-1])
    assert [r["omega_ss_rad_s"] for r in rows] == [60.0, 160.0]
    for r in rows:
        # the vibrators turn below their synchronous speed by their slip (< 1 %)
        assert 0.99 * r["omega_ss_rad_s"] < r["speed_rad_s"] < r["omega_ss_rad_s"]
    # at the working point the lock along beta pulls in (README: every sweep point synchronises)
    assert rows[1]["stable"] is True and rows[1]["rate_per_s"] < 0.0


def test_wakeup_cost_reports_each_figure_after_each_sleep():
    out = json.loads(_run("wakeup_cost.py", "--count", "5", "--json")[-1])
    assert out["count"] == 5
    for figure in ("publish_us", "python_loop_us"):
        assert set(out[figure]) == {"after_0_ms", "after_1_ms", "after_10_ms"}
        assert all(v > 0.0 for v in out[figure].values())


def test_physics_cpu_settles_then_times_the_duration_in_process_cpu():
    out = json.loads(_run("physics_cpu.py", "--settle", "0.02", "--duration", "0.05")[-1])
    assert (out["settle_s"], out["duration_s"]) == (0.02, 0.05)
    # the run ends after the settling, the 0.01 s warm-up and the timed duration (1 ms steps)
    assert abs(out["end_time_s"] - 0.08) < 1e-9
    assert out["cpu_s"] > 0.0
    assert abs(out["cpu_real_time_factor"] * out["cpu_s"] - 0.05) < 1e-12


def test_executor_cost_measures_both_executors_on_the_same_traffic():
    out = json.loads(_run("executor_cost.py", "--seconds", "1", "--repeats", "1", "--json")[-1])
    for name in ("rclpy", "inline"):
        r = out[name]
        # /clock at 200 Hz and the 100 Hz timer on simulation time: 300 callbacks a second, within
        # a third for a loaded machine's late or lost wake-ups
        assert 200.0 < r["callbacks_per_s"] < 400.0, (name, r)
        assert r["cpu_cores"] > 0.0 and len(r["cpu_cores_runs"]) == 1
