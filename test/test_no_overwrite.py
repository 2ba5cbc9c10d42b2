"""No command replaces a file it did not make unless told (issue 11, case 5): one-line refusals."""

import subprocess

from processes import CLI, ROOT
from test_viz_serve_loopback import _env, _viz


def _refused(run, words):
    assert run.returncode == 2, run.stderr
    assert run.stderr.count("\n") == 1 and words in run.stderr, run.stderr


def test_rerun_save_refuses_an_existing_file_in_one_line_and_leaves_it_alone(tmp_path):
    target = tmp_path / "precious.rrd"
    target.write_bytes(b"not yours")
    run = subprocess.run(
        _viz(f"rerun_mode:='save={target}'"),
        cwd=ROOT,
        env=_env(),
        capture_output=True,
        text=True,
        timeout=60,
    )
    _refused(
        run,
        f"viz_node: error: '{target}' exists; "
        "add ',overwrite' to rerun_mode (save=PATH,overwrite)",
    )
    assert target.read_bytes() == b"not yours"


def test_overwrite_without_save_is_a_one_line_error():
    run = subprocess.run(
        _viz("rerun_mode:='serve,overwrite'"),
        cwd=ROOT,
        env=_env(),
        capture_output=True,
        text=True,
        timeout=60,
    )
    _refused(run, "'overwrite' applies to save=PATH")


def test_report_and_calibrate_refuse_a_file_they_did_not_make(tmp_path):
    target = tmp_path / "notes.md"
    target.write_text("mine\n")
    for args in (
        ["report", "--sweep", str(tmp_path), "--out", str(target)],
        ["calibrate", "--target-rad-s", "167", "--out", str(target)],
    ):
        run = subprocess.run([*CLI, *args], cwd=ROOT, capture_output=True, text=True, timeout=120)
        _refused(
            run,
            f"conveyor-twin {args[0]}: error: '{target}' exists; pass --overwrite to replace it",
        )
        assert target.read_text() == "mine\n"


def test_calibrate_regenerates_its_own_file_and_overwrites_another_when_told(tmp_path):
    own = tmp_path / "calibrated.yaml"
    args = ["calibrate", "--target-rad-s", "167", "--out", str(own)]
    for _ in range(2):  # the second run replaces the file the first one made
        run = subprocess.run([*CLI, *args], cwd=ROOT, capture_output=True, text=True, timeout=120)
        assert run.returncode == 0, run.stderr
    other = tmp_path / "other.yaml"
    other.write_text("x\n")
    run = subprocess.run(
        [*CLI, *args[:-1], str(other), "--overwrite"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert run.returncode == 0, run.stderr
    assert other.read_text().startswith("# CALIBRATED parameter set")


def test_sweep_refuses_an_output_directory_of_other_files(tmp_path):
    (tmp_path / "summary.json").write_text("{}")
    run = subprocess.run(
        [
            *CLI,
            "sweep",
            "--omega-ss",
            "160",
            "--feed-mass",
            "1",
            "--out",
            str(tmp_path),
            "--no-progress",
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    _refused(run, f"'{tmp_path}' holds files but no points.jsonl")
    assert (tmp_path / "summary.json").read_text() == "{}"
