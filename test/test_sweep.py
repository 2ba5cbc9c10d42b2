"""conveyor-twin sweep: the grid machinery on tiny grids
(CSV, resumption, fingerprints, the dask path).

Points are deliberately short (no settling, 0.3 s measured): the physics is tested elsewhere; here
what matters is that every point is computed once, stored as it finishes, and that a resumed sweep
gives exactly what an uninterrupted one gives (the model is deterministic).
"""

import csv
import dataclasses
import json
import math
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from conveyor_twin.cli.main import main
from conveyor_twin.physics.steady import ENGINEERING_FIELDS, RUN_FIELDS, SteadyPoint
from conveyor_twin.sweep.grid import PointSpec
from conveyor_twin.sweep.store import CSV_COLUMNS, POINTS_FILE

#: the point most tests sweep: one feed mass at a speed just below synchronous
POINT = ["--feed-mass", "1", "--omega-ss", "150"]
#: how long each point settles and is measured (the same options for sweep and steady)
WINDOW = ["--settle", "0", "--measure", "0.3"]
FAST = [*WINDOW, "--no-figures", "--no-progress"]
#: what a point measures, compared bit for bit between runs that must agree
MEASURED = ("speed_rad_s", "transport_velocity_m_s", "trough_amplitude_m", "tau_amplitude_m")
REPO = Path(__file__).resolve().parent.parent


def _sweep(out: Path, *options: str, point=POINT) -> list[str]:
    """The arguments of a sweep of ``point`` into ``out``, with ``options``."""
    return ["sweep", *point, "--out", str(out), *options]


def _rows(d: Path) -> list[dict]:
    with (d / "sweep.csv").open() as f:
        return list(csv.DictReader(f))


def _summary(d: Path) -> dict:
    return json.loads((d / "summary.json").read_text())


def test_the_csv_columns_are_the_point_then_its_steady_point_in_order_engineering_last():
    # the columns a reader of an older sweep.csv relies on keep their places: the point's
    # identity first, then what steady measures in SteadyPoint's order (the run's fields and the
    # error among them), the engineering outputs, as a scenario phase reports them, last
    point = tuple(f.name for f in dataclasses.fields(PointSpec))
    measured = [
        f.name
        for f in dataclasses.fields(SteadyPoint)
        if f.name not in point and f.name != "breakdown_speed_rad_s"
    ]
    assert CSV_COLUMNS[: len(point)] == point
    assert [c for c in CSV_COLUMNS[len(point) :] if c not in (*RUN_FIELDS, "error")] == measured
    assert CSV_COLUMNS[-len(ENGINEERING_FIELDS) :] == ENGINEERING_FIELDS
    assert {
        "motor_1_torque_n_m",
        "foundation_force_z_rms_n",
        "tau_stop_margin_m",
        "throw_number",
    } <= set(ENGINEERING_FIELDS)


def test_sweep_writes_one_csv_row_per_point_with_the_stores_columns(tmp_path, capsys):
    out = tmp_path / "s"
    two_masses = ["--excitation", "40", "--feed-mass", "0.3,1", "--omega-ss", "150"]
    assert main(_sweep(out, "-j", "2", *FAST, point=two_masses)) == 0
    rows = _rows(out)
    assert len(rows) == 2 and tuple(rows[0]) == CSV_COLUMNS
    assert {r["feed_mass_kg"] for r in rows} == {"0.3", "1.0"}
    for r in rows:
        assert r["excitation_n"] == "40" and r["continuation"] == "independent"
        assert r["omega_ss_rad_s"] == "150.0" and r["previous_omega_ss_rad_s"] == ""
        assert float(r["speed_rad_s"]) == pytest.approx(150.0, abs=1.0)  # just below synchronous
        assert r["synchronised"] == "true" and r["settled"] in ("true", "false")
        assert float(r["trough_direction_deg"]) == pytest.approx(30.0, abs=2.0)
        assert float(r["trough_amplitude_m"]) > 0.0 and float(r["tau_amplitude_m"]) > 0.0
        for k in ("transport_velocity_m_s", "settle_time_s", *ENGINEERING_FIELDS):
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
    assert main(_sweep(out, "-j", "1", *FAST)) == 0
    capsys.readouterr()
    assert main(["steady", *POINT, *WINDOW, "--json"]) == 0
    steady = json.loads(capsys.readouterr().out)
    (row,) = _rows(out)
    for k in (*MEASURED, *ENGINEERING_FIELDS):
        assert float(row[k]) == steady[k], k


def test_an_interrupted_continuation_resumes_from_the_stored_state_and_matches_an_uninterrupted_run(  # noqa: E501
    tmp_path, capsys
):
    out = tmp_path / "s"
    up = ["--feed-mass", "1", "--omega-ss", "150:151:0.5", "--mode", "up"]
    args = _sweep(out, "-j", "1", *FAST, point=up)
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
        for k in MEASURED:
            assert a[k] == b[k]  # bit-identical: the chain continued from the stored end state
    assert resumed[1]["presynchronised"] == "false"


def test_a_new_sweep_starts_its_warm_workers_before_the_physics_is_imported_and_uses_them(
    tmp_path, capsys, monkeypatch
):
    from conveyor_twin.sweep import backends

    started = []

    class Recorded(backends.ProcessBackend):
        def __init__(self, workers=None, warm=False):
            started.append((workers, warm))
            super().__init__(workers, warm)

    monkeypatch.setattr(backends, "ProcessBackend", Recorded)
    out = tmp_path / "s"
    assert main(_sweep(out, *FAST)) == 0
    assert started == [(1, True)]  # one chain: one worker, warmed, and no second pool
    assert main(_sweep(out, *FAST)) == 0  # resumed: nothing to compute, no pool at all
    assert started == [(1, True)]


def test_a_sweep_refused_after_its_workers_started_ends_them_itself(tmp_path, capsys, monkeypatch):
    import gc
    import multiprocessing
    import warnings

    from conveyor_twin.errors import ConfigError
    from conveyor_twin.sweep import runner

    def refuse(*args, **kwargs):  # what the grid may still refuse once the workers are up
        raise ConfigError("refused by the grid")

    monkeypatch.setattr(runner, "run_grid", refuse)
    args = _sweep(tmp_path / "s", *WINDOW, "--no-progress")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert main(args) == 2
        gc.collect()  # a pool left running would be ended here, with a ResourceWarning
    assert "refused by the grid" in capsys.readouterr().err
    assert multiprocessing.active_children() == []
    assert not [w for w in caught if "pool" in str(w.message)], [str(w.message) for w in caught]


@pytest.mark.parametrize(
    "masses, options, finished_then",
    [
        ("1", [], [0]),  # one point on two cores: a core is free from the start
        ("0.3,1,2", ["-j", "2"], [2]),  # three on two: free once only the last is computed
        ("1", ["--no-figures"], []),  # no figures: nothing to import
    ],
)
def test_the_figures_import_starts_as_soon_as_the_grid_leaves_a_core_free(
    tmp_path, capsys, monkeypatch, masses, options, finished_then
):
    import os

    from conveyor_twin.sweep import figures

    out = tmp_path / "s"
    started = []  # the points finished when the import was started
    monkeypatch.setattr(os, "cpu_count", lambda: 2)
    points = out / POINTS_FILE  # written with the first point finished

    def finished():
        return len(points.read_text().splitlines()) if points.exists() else 0

    monkeypatch.setattr(figures, "import_in_background", lambda: started.append(finished()))
    args = [*WINDOW, "--no-progress", *options]
    assert (
        main(["sweep", "--feed-mass", masses, "--omega-ss", "150", "--out", str(out), *args]) == 0
    )
    assert started == finished_then


def test_a_finished_sweep_run_again_computes_nothing(tmp_path, capsys):
    out = tmp_path / "s"
    args = _sweep(out, "-j", "1", *FAST)
    assert main(args) == 0
    assert main(args) == 0
    s = _summary(out)
    assert (s["run"]["reused"], s["run"]["computed"]) == (1, 0)


@pytest.mark.parametrize(
    "other",
    [
        [a if a != "0.3" else "0.4" for a in FAST],  # another measurement window
        [*FAST, "--harmonic-start"],  # another start
    ],
    ids=["measurement window", "start"],
)
def test_points_of_other_settings_are_refused_not_mixed(tmp_path, capsys, other):
    out = tmp_path / "s"
    assert main(_sweep(out, "-j", "1", *FAST)) == 0
    capsys.readouterr()
    assert main(_sweep(out, "-j", "1", *other)) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "other settings" in err[0]


def test_points_computed_by_other_physics_code_are_refused_not_reused(
    tmp_path, capsys, monkeypatch
):
    from conveyor_twin.sweep import continuation

    out = tmp_path / "s"
    assert main(_sweep(out, "-j", "1", *FAST)) == 0
    capsys.readouterr()
    # the same command after an upgrade that changed physics/
    monkeypatch.setattr(continuation, "code_digest", lambda: "other code")
    assert main(_sweep(out, "-j", "1", *FAST)) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "the physics code differ" in err[0]


def test_ctrl_c_keeps_the_finished_points_and_the_rerun_takes_them_over(tmp_path, ros_env):
    out = tmp_path / "s"
    five = ["--feed-mass", "1", "--omega-ss", "150:152:0.5"]
    # points long enough (about 1 s each) that Ctrl-C lands while the sweep runs: with the usual
    # 0.3 s the other four could be done before the signal arrives
    long_points = ["--settle", "0", "--measure", "10"]
    sweep = _sweep(out, "-j", "1", *long_points, "--no-figures", point=five)  # its progress bar
    cmd = [sys.executable, "-m", "conveyor_twin.cli.main", *sweep]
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
    assert main(_sweep(ref, "-j", "1", *FAST)) == 0
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=True, dashboard_address=":0"
    ) as cluster:
        out = tmp_path / "dask"
        assert main(_sweep(out, "--dask", cluster.scheduler_address, *FAST)) == 0
    assert _summary(out)["run"]["backend"].startswith("dask")
    (a,), (b,) = _rows(ref), _rows(out)
    for k in MEASURED:
        assert a[k] == b[k]


def test_an_unreachable_dask_scheduler_is_a_config_error_naming_it():
    pytest.importorskip("distributed")
    from conveyor_twin.errors import ConfigError
    from conveyor_twin.sweep.backends import DaskBackend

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
    assert main(_sweep(out, "-j", "1", "--eliminator-stop", "--substeps", "2", *FAST)) == 0
    summary = _summary(out)
    assert (
        summary["sim_values"]["eliminator_stop_enabled"] is True
        and summary["sim_values"]["contact_substeps"] == 2
        # --substeps N is N in every step, the resting feed's too
        and summary["sim_values"]["contact_steps_per_period"] == 0.0
    )
    command = summary["command"]
    assert "--eliminator-stop" in command and "--substeps 2" in command
    # the recorded command, run again, finds every point already done (same settings, same physics)
    capsys.readouterr()
    assert main(command.split()[1:] + ["-j", "1", "--no-figures", "--no-progress"]) == 0
    assert len(_rows(out)) == 1 and "0 computed now" in capsys.readouterr().out


@pytest.mark.parametrize(
    "point, reason",
    [
        (
            ["--feed-mass", "1,60", "--omega-ss", "150"],
            "--feed-mass: parameter 'feed_mass_kg' = 60.0 is above the maximum",
        ),
        (["--feed-mass", "1", "--omega-ss", "0.5,150"], "--omega-ss 0.5 is not allowed"),
        (["--feed-mass", "1", "--omega-ss", "150,7000"], "allowed: up to 6283.19 rad/s"),
    ],
)
def test_a_grid_point_the_model_refuses_stops_the_sweep_before_any_point(
    tmp_path, capsys, point, reason
):
    # the 1 kg point was computed and stored before the 60 kg one was refused
    assert main(_sweep(tmp_path / "s", *FAST, point=point)) == 2
    assert reason in capsys.readouterr().err
    assert not (tmp_path / "s").exists()
