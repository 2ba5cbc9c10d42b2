"""conveyor-twin sweep: the grid machinery on tiny grids
(CSV, resumption, fingerprints, the dask path).

Points are deliberately short (no settling, 0.3 s measured): the physics is tested elsewhere; here
what matters is that every point is computed once, stored as it finishes, and that a resumed sweep
gives exactly what an uninterrupted one gives (the model is deterministic).
"""

import csv
import json
import math
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from conveyor_twin.cli.main import main
from conveyor_twin.physics.steady import ENGINEERING_FIELDS
from conveyor_twin.sweep.grid import build_chains, parse_masses, parse_speeds
from conveyor_twin.sweep.store import CSV_COLUMNS, POINTS_FILE

FAST = ["--settle", "0", "--measure", "0.3", "--no-figures", "--no-progress"]
REPO = Path(__file__).resolve().parent.parent


def _rows(d: Path) -> list[dict]:
    with (d / "sweep.csv").open() as f:
        return list(csv.DictReader(f))


def _summary(d: Path) -> dict:
    return json.loads((d / "summary.json").read_text())


def test_speed_ranges_include_the_stop_and_merge_with_single_speeds():
    assert parse_speeds("160:162:0.5") == [160.0, 160.5, 161.0, 161.5, 162.0]
    assert parse_speeds("150,100:110:5,105") == [100.0, 105.0, 110.0, 150.0]
    assert parse_speeds("0.1:0.3:0.1") == [0.1, 0.2, 0.3]  # no float drift past the stop
    assert parse_masses("4,0.3,1") == [0.3, 1.0, 4.0]


@pytest.mark.parametrize("text", ["", "160:150:1", "1:2", "a:b:c", "0,10", "160:170:0"])
def test_bad_speed_lists_are_refused_with_a_reason(text):
    from conveyor_twin.errors import ConfigError

    with pytest.raises(ConfigError):
        parse_speeds(text)


def test_continuation_chains_run_in_speed_order_and_name_their_predecessor():
    chains = build_chains([40], [1.0, 2.0], [160.0, 161.0, 162.0], "both")
    assert len(chains) == 4
    up = chains[0]
    assert [p.omega_ss_rad_s for p in up] == [160.0, 161.0, 162.0]
    assert [p.previous_omega_ss_rad_s for p in up] == [None, 160.0, 161.0]
    down = chains[1]
    assert [p.omega_ss_rad_s for p in down] == [162.0, 161.0, 160.0]
    assert len(build_chains([40], [1.0], [160.0, 161.0], "independent")) == 2


def test_sweep_writes_one_csv_row_per_point_with_the_required_columns(tmp_path, capsys):
    out = tmp_path / "s"
    assert (
        main(
            [
                "sweep",
                "--excitation",
                "40",
                "--feed-mass",
                "0.3,1",
                "--omega-ss",
                "150",
                "--out",
                str(out),
                "-j",
                "2",
                *FAST,
            ]
        )
        == 0
    )
    rows = _rows(out)
    assert len(rows) == 2
    required = (
        "excitation_n",
        "feed_mass_kg",
        "omega_ss_rad_s",
        "speed_rad_s",
        "transport_velocity_m_s",
        "trough_amplitude_m",
        "tau_amplitude_m",
        "synchronised",
        "trough_direction_deg",
        "settled",
        "settle_time_s",
        "continuation",
    )
    assert set(required) <= set(rows[0]) and tuple(rows[0]) == CSV_COLUMNS
    # the columns before the engineering outputs keep their order; those follow, as a phase's
    old = (
        "excitation_n",
        "feed_mass_kg",
        "omega_ss_rad_s",
        "continuation",
        "previous_omega_ss_rad_s",
        "speed_rad_s",
        "transport_velocity_m_s",
        "trough_amplitude_m",
        "trough_direction_deg",
        "trough_minor_to_major",
        "trough_x_amplitude_m",
        "trough_z_amplitude_m",
        "tau_amplitude_m",
        "synchronised",
        "speed_difference_rad_s",
        "phase_swing_rad",
        "force_direction_deg",
        "settled",
        "settle_time_s",
        "measure_s",
        "presynchronised",
        "integrator",
        "time_step_s",
        "contact_substeps",
        "wall_time_s",
        "error",
    )
    assert CSV_COLUMNS == old + ENGINEERING_FIELDS
    assert {
        "motor_1_torque_n_m",
        "foundation_force_z_rms_n",
        "tau_stop_margin_m",
        "throw_number",
    } <= set(ENGINEERING_FIELDS)
    assert {r["feed_mass_kg"] for r in rows} == {"0.3", "1.0"}
    for r in rows:
        assert r["excitation_n"] == "40" and r["continuation"] == "independent"
        assert float(r["speed_rad_s"]) == pytest.approx(150.0, abs=1.0)  # just below synchronous
        assert r["synchronised"] == "true"
        assert float(r["trough_direction_deg"]) == pytest.approx(30.0, abs=2.0)
        for k in ENGINEERING_FIELDS:
            assert math.isfinite(float(r[k])), k
        assert float(r["motor_1_torque_n_m"]) > 0.0 and float(r["throw_number"]) > 0.0
        assert float(r["tau_stop_margin_m"]) == pytest.approx(
            0.012 - float(r["tau_peak_m"]), abs=1e-12
        )
    s = _summary(out)
    assert s["run"]["computed"] == 2 and s["run"]["reused"] == 0
    assert s["grid"]["omega_ss_rad_s"] == [150.0]
    assert "sweep: 2 points" in capsys.readouterr().out


def test_an_independent_sweep_point_is_exactly_the_steady_command(tmp_path, capsys):
    out = tmp_path / "s"
    assert (
        main(
            ["sweep", "--feed-mass", "1", "--omega-ss", "150", "--out", str(out), "-j", "1", *FAST]
        )
        == 0
    )
    capsys.readouterr()
    assert (
        main(
            [
                "steady",
                "--omega-ss",
                "150",
                "--feed-mass",
                "1",
                "--settle",
                "0",
                "--measure",
                "0.3",
                "--json",
            ]
        )
        == 0
    )
    steady = json.loads(capsys.readouterr().out)
    (row,) = _rows(out)
    for k in (
        "speed_rad_s",
        "transport_velocity_m_s",
        "trough_amplitude_m",
        "tau_amplitude_m",
        *ENGINEERING_FIELDS,
    ):
        assert float(row[k]) == steady[k], k


def test_an_interrupted_continuation_resumes_from_the_stored_state_and_matches_an_uninterrupted_run(  # noqa: E501
    tmp_path, capsys
):
    out = tmp_path / "s"
    args = [
        "sweep",
        "--feed-mass",
        "1",
        "--omega-ss",
        "150:151:0.5",
        "--mode",
        "up",
        "--out",
        str(out),
        "-j",
        "1",
        *FAST,
    ]
    assert main(args) == 0
    full = _rows(out)
    lines = (out / POINTS_FILE).read_text().splitlines()
    assert len(lines) == 3
    # as if killed after the first point, in the middle of writing the second
    (out / POINTS_FILE).write_text(lines[0] + "\n" + lines[1][: len(lines[1]) // 2])
    assert main(args) == 0
    s = _summary(out)
    assert (s["run"]["reused"], s["run"]["computed"]) == (1, 2)
    resumed = _rows(out)
    assert [r["previous_omega_ss_rad_s"] for r in resumed] == ["", "150.0", "150.5"]
    for a, b in zip(full, resumed):
        for k in (
            "speed_rad_s",
            "transport_velocity_m_s",
            "trough_amplitude_m",
            "tau_amplitude_m",
        ):
            assert a[k] == b[k]  # bit-identical: the chain continued from the stored end state
    assert resumed[1]["presynchronised"] == "false"


def test_a_finished_sweep_run_again_computes_nothing(tmp_path, capsys):
    out = tmp_path / "s"
    args = ["sweep", "--feed-mass", "1", "--omega-ss", "150", "--out", str(out), "-j", "1", *FAST]
    assert main(args) == 0
    assert main(args) == 0
    s = _summary(out)
    assert (s["run"]["reused"], s["run"]["computed"]) == (1, 0)


def test_points_of_other_settings_are_refused_not_mixed(tmp_path, capsys):
    out = tmp_path / "s"
    assert (
        main(
            ["sweep", "--feed-mass", "1", "--omega-ss", "150", "--out", str(out), "-j", "1", *FAST]
        )
        == 0
    )
    capsys.readouterr()
    other = [a if a != "0.3" else "0.4" for a in FAST]  # another measurement window
    assert (
        main(
            [
                "sweep",
                "--feed-mass",
                "1",
                "--omega-ss",
                "150",
                "--out",
                str(out),
                "-j",
                "1",
                *other,
            ]
        )
        == 2
    )
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "other settings" in err[0]


def test_ctrl_c_keeps_the_finished_points_and_the_rerun_takes_them_over(tmp_path, ros_env):
    out = tmp_path / "s"
    cmd = [
        sys.executable,
        "-m",
        "conveyor_twin.cli.main",
        "sweep",
        "--feed-mass",
        "1",
        "--omega-ss",
        "150:152:0.5",
        "--out",
        str(out),
        "-j",
        "1",
        "--settle",
        "0",
        "--measure",
        "0.3",
        "--no-figures",
    ]
    proc = subprocess.Popen(
        cmd, cwd=REPO, env=ros_env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    points = out / POINTS_FILE
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not (
        points.exists() and points.read_text().count("\n") >= 1
    ):
        time.sleep(0.1)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "interrupted" in err and "Traceback" not in err
    done_before = points.read_text().count("\n")
    assert 1 <= done_before < 5
    rerun = subprocess.run(
        cmd + ["--no-progress"], cwd=REPO, env=ros_env, capture_output=True, text=True, timeout=300
    )
    assert rerun.returncode == 0, rerun.stderr
    s = _summary(out)
    assert s["run"]["reused"] == done_before and s["run"]["computed"] == 5 - done_before
    assert len(_rows(out)) == 5


def test_the_dask_path_gives_the_same_points_as_the_process_pool(tmp_path, capsys):
    distributed = pytest.importorskip("distributed")
    ref = tmp_path / "ref"
    assert (
        main(
            ["sweep", "--feed-mass", "1", "--omega-ss", "150", "--out", str(ref), "-j", "1", *FAST]
        )
        == 0
    )
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=True, dashboard_address=":0"
    ) as cluster:
        out = tmp_path / "dask"
        assert (
            main(
                [
                    "sweep",
                    "--feed-mass",
                    "1",
                    "--omega-ss",
                    "150",
                    "--out",
                    str(out),
                    "--dask",
                    cluster.scheduler_address,
                    *FAST,
                ]
            )
            == 0
        )
    assert _summary(out)["run"]["backend"].startswith("dask")
    (a,), (b,) = _rows(ref), _rows(out)
    for k in ("speed_rad_s", "transport_velocity_m_s", "trough_amplitude_m"):
        assert a[k] == b[k]


def test_an_unreachable_dask_scheduler_is_a_config_error_naming_it():
    pytest.importorskip("distributed")
    from conveyor_twin.errors import ConfigError
    from conveyor_twin.sweep.runner import DaskBackend

    with pytest.raises(ConfigError, match="dask scheduler at 'tcp://127.0.0.1:9'"):
        DaskBackend("tcp://127.0.0.1:9", timeout_s=1.0)


def test_the_progress_bar_estimates_the_time_left_from_this_runs_throughput():
    import io

    from conveyor_twin.sweep.progress import Progress

    buf = io.StringIO()
    p = Progress(total=10, already_done=4, stream=buf)
    assert p.eta_s() is None
    p.t0 -= 6.0  # 6 s for the first point of this run
    p.advance("x")
    assert p.eta_s() == pytest.approx(6.0 * 5, rel=0.05)
    assert "5/10 points" in buf.getvalue() and "left" in buf.getvalue()


def test_the_recorded_command_names_every_option_that_changes_the_result(tmp_path, capsys):
    out = tmp_path / "s"
    assert (
        main(
            [
                "sweep",
                "--feed-mass",
                "1",
                "--omega-ss",
                "150",
                "--out",
                str(out),
                "-j",
                "1",
                "--eliminator-stop",
                "--substeps",
                "2",
                *FAST,
            ]
        )
        == 0
    )
    summary = _summary(out)
    assert (
        summary["sim_values"]["eliminator_stop_enabled"] is True
        and summary["sim_values"]["contact_substeps"] == 2
    )
    command = summary["command"]
    assert "--eliminator-stop" in command and "--substeps 2" in command
    # the recorded command, run again, finds every point already done (same settings, same physics)
    capsys.readouterr()
    assert main(command.split()[1:] + ["-j", "1", "--no-figures", "--no-progress"]) == 0
    assert len(_rows(out)) == 1 and "0 computed now" in capsys.readouterr().out
