"""conveyor-twin run: headless scenarios, their outputs and exit status; a phase measures what
`steady` measures at the same point."""

import csv
import json
import os
import re

import pytest
import yaml

from conveyor_twin.cli.main import main
from conveyor_twin.params.sim import SIM_PARAMS
from conveyor_twin.params.spec import load_node_params
from conveyor_twin.physics.steady import ENGINEERING_FIELDS, run_steady
from conveyor_twin.runner.playback import Playback
from conveyor_twin.runner.scenario import parse_scenario
from test_cli_clients import cli

SHORT = {
    "name": "short",
    "start": {"synchronous_speed_rad_s": 160.0, "feed_mass_kg": 1.0},
    "duration_s": 3.0,
    "events": [{"at_s": 2.0, "feed_rate_kg_s": 1.0, "until_kg": 1.5}],
    "phases": [
        {"name": "hold", "from_s": 0.5, "to_s": 2.0},
        {"name": "loading", "from_s": 2.0, "to_s": 3.0},
    ],
    "expect": [
        {"phase": "hold", "synchronised": True, "trough_direction_deg": {"min": 28.0, "max": 31.0}}
    ],
}
PHASE_KEYS = {
    "name",
    "from_s",
    "to_s",
    "speed_rad_s",
    "transport_velocity_m_s",
    "trough_amplitude_m",
    "trough_direction_deg",
    "tau_amplitude_m",
    "synchronised",
    "drive_output_hz",
    "camera_amplitude_m",
    "camera_frequency_hz",
    "camera_transport_velocity_m_s",
    "motor_1_torque_n_m",
    "motor_1_slip",
    "motor_1_power_w",
    "foundation_force_x_peak_n",
    "foundation_force_z_rms_n",
    "tau_peak_m",
    "tau_stop_margin_m",
    "throw_number",
}


def scenario_file(tmp_path, doc, name="sc.yaml"):
    path = tmp_path / name
    path.write_text(yaml.safe_dump(doc))
    return path


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("run")
    out = tmp / "out"
    code = main(["run", str(scenario_file(tmp, SHORT)), "--out", str(out), "--quiet"])
    return code, out


def test_a_passing_scenario_exits_0_and_writes_summary_series_and_figure(short_run):
    code, out = short_run
    assert code == 0
    doc = json.loads((out / "summary.json").read_text())
    assert doc["passed"] is True and doc["error"] is None
    assert doc["command"][:2] == ["conveyor-twin", "run"] and "--out" in doc["command"]
    hold, loading = doc["phases"]
    assert PHASE_KEYS <= set(hold)
    assert (hold["name"], hold["from_s"], hold["to_s"]) == ("hold", 0.5, 2.0)
    # 160 rad/s synchronous at 2 pole pairs: 50.93 Hz; with 1 kg the motors slip 0.23 rad/s
    assert hold["drive_output_hz"] == pytest.approx(160.0 * 2 / (2 * 3.141592653589793), rel=1e-9)
    assert hold["speed_rad_s"] == pytest.approx(159.77, abs=0.05)
    # the camera (one 2 s window fits neither phase) and the machine's own measurement
    assert hold["camera_amplitude_m"] is None and hold["camera_windows"] == 0
    assert hold["motor_1_slip"] == pytest.approx((160.0 - hold["speed_rad_s"]) / 160.0, rel=0.05)
    # 1 -> 1.5 kg over 0.5 s (mean 1.25), then held at 1.5 for 0.5 s
    assert loading["feed_mass_kg"] == pytest.approx(1.375, abs=0.01)
    (check,) = [e for e in doc["expectations"] if e["result"] == "trough_direction_deg"]
    assert check["passed"] and 28.0 <= check["value"] <= 31.0
    rows = list(csv.DictReader(open(out / "series.csv")))
    assert len(rows) == 300  # 3 s at 100 Hz
    for key in (
        "t_s",
        "drive_output_hz",
        "vibrator_1_speed_rad_s",
        "trough_x_m",
        "tau_m",
        "feed_mass_kg",
        "camera_amplitude_m",
        "motor_1_torque_n_m",
        "foundation_force_z_n",
        "trough_amplitude_m",
    ):
        assert key in rows[0]
    assert float(rows[-1]["feed_mass_kg"]) == pytest.approx(1.5)
    assert (out / "signals.png").read_bytes()[:4] == b"\x89PNG"


def test_a_failing_expectation_exits_1_and_a_used_directory_is_refused(
    tmp_path, short_run, capsys
):
    _, used = short_run
    doc = dict(SHORT, expect=[{"phase": "hold", "transport_velocity_m_s": {"min": 5.0}}])
    path = scenario_file(tmp_path, doc)
    assert main(["run", str(path), "--out", str(used), "--quiet"]) == 2
    assert "not empty; pass --overwrite" in capsys.readouterr().err
    assert main(["run", str(path), "--out", str(tmp_path / "o"), "--quiet"]) == 1
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert summary["passed"] is False
    assert "FAILED: hold: transport_velocity_m_s" in capsys.readouterr().out


def test_the_physics_is_prepared_before_the_progress_bar_starts(tmp_path, capsys):
    # a first run's compile (~20 s) is then said, and kept out of the time left and the factor
    assert main(["run", str(scenario_file(tmp_path, SHORT)), "--out", str(tmp_path / "o")]) == 0
    err = capsys.readouterr().err.splitlines()
    assert err[0].startswith("conveyor-twin run: preparing the physics")
    assert re.fullmatch(
        r"conveyor-twin run: physics ready in \d+\.\d s; simulation time starts now", err[1]
    )
    assert err[2].startswith("run short [") and "elapsed 0:00" in err[2]


def test_a_broken_file_is_one_line_on_stderr_and_exit_2(tmp_path):
    path = scenario_file(tmp_path, dict(SHORT, events=[{"at_s": 1.0, "drive": "fly"}]))
    run = cli(os.environ.copy(), "run", str(path), "--out", str(tmp_path / "o"))
    assert run.returncode == 2
    assert run.stderr.strip() == (
        f"conveyor-twin run: error: {path}: events[0].drive: 'fly' is not allowed; "
        "allowed: start, stop, reset_fault"
    )
    assert not (tmp_path / "o").exists()


def test_a_wait_holds_the_scenario_clock_and_a_timeout_fails_the_run():
    doc = {
        "name": "w",
        "start": {"synchronous_speed_rad_s": 160.0},
        "duration_s": 1.5,
        "events": [
            {"at_s": 0.5, "wait": "synchronised", "timeout_s": 5.0, "name": "sync"},
            {
                "at_s": 1.0,
                "wait": {"speed_rad_s": {"min": 170.0}},
                "timeout_s": 1.0,
                "name": "never",
            },
        ],
        "phases": [{"name": "after", "from_s": 0.5, "to_s": 1.0}],
    }
    result = Playback(parse_scenario(doc, "w.yaml")).run()
    sync, never = result.waits
    # presynchronised: the first 0.5 s block is synchronised
    assert sync["met"] and sync["waited_s"] == pytest.approx(0.5, abs=1e-9)
    assert not never["met"] and never["waited_s"] == pytest.approx(1.0, abs=1e-9)
    (after,) = result.phases
    assert after["simulation_from_s"] == pytest.approx(1.0) and after[
        "simulation_to_s"
    ] == pytest.approx(1.5)
    assert result.simulated_s == pytest.approx(1.5 + 0.5 + 1.0, abs=1e-6)
    assert not result.passed
    assert [e["passed"] for e in result.expectations] == [True, False]


def test_a_phase_agrees_with_steady_at_the_same_point():
    """`steady` at 160 rad/s with 1 kg and a scenario started there, measured over the same 2 s
    (steady without its periodic start, which a scenario's pre-synchronised start does not take,
    so that both follow the same trajectory)."""
    values = load_node_params(SIM_PARAMS, "sim_node", overrides={"feed_mass_kg": 1.0})
    point = run_steady(
        values,
        160.0,
        0.1,
        settle_max_s=3.0,
        measure_s=2.0,
        record_every_s=1e-3,
        periodic_start=False,
    )
    t0 = point["simulated_s"] - 2.0  # the window: the run's last 2 s
    doc = {
        "name": "at steady",
        "start": {"synchronous_speed_rad_s": 160.0, "feed_mass_kg": 1.0},
        "duration_s": t0 + 2.0,
        "phases": [{"name": "p", "from_s": t0, "to_s": t0 + 2.0}],
    }
    (phase,) = Playback(parse_scenario(doc, "s.yaml")).run().phases
    compared = ("speed_rad_s", "transport_velocity_m_s", "trough_amplitude_m", "tau_amplitude_m")
    print({k: (point[k], phase[k]) for k in compared + ENGINEERING_FIELDS})
    # the same samples up to the supply's last bit (160 rad/s through the drive's Hz and back)
    assert phase["speed_rad_s"] == pytest.approx(point["speed_rad_s"], rel=1e-9)
    assert phase["trough_amplitude_m"] == pytest.approx(point["trough_amplitude_m"], rel=1e-6)
    assert phase["trough_direction_deg"] == pytest.approx(point["trough_direction_deg"], abs=1e-4)
    assert phase["tau_amplitude_m"] == pytest.approx(point["tau_amplitude_m"], rel=1e-6)
    assert phase["transport_velocity_m_s"] == pytest.approx(
        point["transport_velocity_m_s"], rel=1e-3
    )
    assert phase["synchronised"] is point["synchronised"] is True
    # the engineering outputs: the same functions over the same whole periods (the supply differs
    # in its last bits only; measured: equal, the throw number within 1e-14 relative)
    for k in ENGINEERING_FIELDS:
        assert phase[k] == pytest.approx(point[k], rel=1e-9, abs=1e-15), k
