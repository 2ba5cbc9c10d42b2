"""benchmarks/realtime.py: the live twin's real-time factor, CPU per node and estimates, from two
short fast-forward runs of the whole twin (its figures are the benchmark's to quote, not checked
here; their meaning is)."""

import json
import math
import os
import statistics
import sys
from pathlib import Path

import pytest
from script_helpers import run_script

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))
from realtime_report import print_median, print_report  # noqa: E402

NODES = ("sim_node", "drive_node", "analysis_node", "viz_node")
ESTIMATES = ("frequency_hz", "amplitude_m", "direction_deg", "transport_velocity_m_s")
#: the benchmark's setpoint on 2 pole pairs: the vibrators' synchronous speed, Hz
SYNCHRONOUS_HZ = 50.93 / 2
DURATION_S = 5.0


@pytest.fixture(scope="module")
def scratch(tmp_path_factory):
    """The runs' temporary directory (TMPDIR)."""
    return tmp_path_factory.mktemp("realtime_tmp")


@pytest.fixture(scope="module")
def result(scratch):
    # fast-forwarding, the estimates' stretch (20-30 simulated s after the setpoint) passes within
    # the 5 s window on a host that reaches 6x (15x on the 2-core hosts of 2026-12-25)
    r = run_script(
        "benchmarks/realtime.py",
        *("--duration", str(DURATION_S), "--with-viz", "--presynchronised"),
        *("--real-time-factor", "0", "--runs", "2", "--json"),
        env={**os.environ, "TMPDIR": str(scratch)},
    )
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert len(lines) == 1, r.stdout
    out = json.loads(lines[0])
    assert set(out) == {"runs", "median"} and len(out["runs"]) == 2
    return out


def test_every_node_s_cpu_is_reported_and_the_twin_s_is_their_sum(result):
    for report in result["runs"]:
        cores = report["cpu_cores"]
        assert set(cores) == {*NODES, "benchmark"}
        assert all(cores[n] > 0.0 for n in NODES)
        # each figure rounded to 1e-3 core
        assert report["twin_cpu_cores"] == pytest.approx(sum(cores[n] for n in NODES), abs=3e-3)
        for n in NODES:
            assert report["cpu_core_s_per_sim_s"][n] == pytest.approx(
                cores[n] / report["real_time_factor"], rel=0.05, abs=2e-3
            )
        assert report["machine_cores"] >= 1
        assert report["code"]["package_dir"] == str(ROOT / "conveyor_twin")


def test_each_run_removes_its_scenario_recording_and_log(result, scratch):
    # all that stays is the twins' shared directory of domain locks (cli/up_graph.py)
    assert {p.name for p in scratch.iterdir()} <= {"conveyor-twin"}


def test_the_factor_is_simulated_over_wall_time(result):
    for report in result["runs"]:
        assert report["duration_s"] == pytest.approx(DURATION_S, abs=0.3)
        assert report["real_time_factor"] == pytest.approx(
            report["sim_time_advanced_s"] / report["duration_s"], rel=2e-3
        )
        assert report["presynchronised"] is True
        assert report["estimates_after_s"] == [20.0, 30.0]
        assert isinstance(report["camera_record_restarts"], int)
        assert report["camera_record_restarts"] >= 0


def test_the_estimates_are_those_of_the_machine_at_its_working_point(result):
    # the window starts after the setpoint: a run that simulated the stretch's end within it has
    # passed the whole stretch (how fast the host is decides that, not this test)
    reached = [r for r in result["runs"] if r["sim_time_advanced_s"] >= r["estimates_after_s"][1]]
    if not reached:
        pytest.skip("no run fast-forwarded through the estimates' stretch on this host")
    for report in reached:
        assert report["vibration_estimates"] > 0
        # the trough vibrates at the vibrators' speed, less their slip (< 1 %)
        assert report["frequency_hz"]["median"] == pytest.approx(SYNCHRONOUS_HZ, rel=0.01)
        assert report["frequency_hz"]["median"] < SYNCHRONOUS_HZ
        # README: 1.092-1.098 mm and 0.07725 m/s ("What is published while fast-forwarding"),
        # along 29.5 deg ("Measured results", at the same point)
        assert report["amplitude_m"]["median"] == pytest.approx(1.097e-3, rel=0.03)
        assert report["direction_deg"]["median"] == pytest.approx(29.5, abs=1.0)
        assert report["transport_velocity_m_s"]["median"] == pytest.approx(0.0773, rel=0.03)
        assert all(math.isfinite(report[k]["std"]) for k in ESTIMATES)


def test_the_medians_are_those_of_the_runs(result):
    runs, median = result["runs"], result["median"]
    assert median["runs"] == 2
    for key in ("real_time_factor", "twin_cpu_cores"):
        values = [r[key] for r in runs]
        assert median[key] == statistics.median(values)
        assert median[f"{key}_range"] == [min(values), max(values)]
    for n in (*NODES, "benchmark"):
        assert median["cpu_cores"][n] == statistics.median(r["cpu_cores"][n] for r in runs)
    for key in ESTIMATES:  # of the runs that have estimates
        values = [r[key]["median"] for r in runs if r[key] is not None]
        assert median[key] == (statistics.median(values) if values else None)
    assert median["camera_record_restarts"] == sum(r["camera_record_restarts"] for r in runs)


def test_without_json_the_same_figures_are_lines_of_text(result, capsys):
    report = result["runs"][0]
    print_report(report)
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 6
    assert lines[0].startswith(f"{report['duration_s']:.0f} s wall, ")
    assert f"real-time factor {report['real_time_factor']:.4f}" in lines[0]
    assert f"camera record restarts in the window: {report['camera_record_restarts']};" in lines[2]
    assert lines[3].startswith(f"CPU (cores): twin {report['twin_cpu_cores']:.2f}: sim_node ")
    assert lines[5].startswith(f"code: {ROOT / 'conveyor_twin'} at ")
    median = result["median"]
    print_median(median)
    (line,) = capsys.readouterr().out.splitlines()
    assert line.startswith(f"median of 2 runs: real-time factor {median['real_time_factor']:.4f} ")
    assert f"twin {median['twin_cpu_cores']:.3f} cores" in line
