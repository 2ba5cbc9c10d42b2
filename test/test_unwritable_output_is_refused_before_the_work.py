"""An output path the process cannot write is refused in one line, exit status 2, before the
command computes anything: a path under a regular file, and one on /proc (a test as root cannot
rely on permission bits)."""

import os

import pytest
import yaml

from conveyor_twin.cli.main import main
from conveyor_twin.errors import ConfigError
from conveyor_twin.output_files import check_writable

POINT = ["--feed-mass", "1", "--omega-ss", "160", "--settle", "0", "--measure", "0.1"]
SCENARIO = {
    "name": "short",
    "start": {"synchronous_speed_rad_s": 160.0, "feed_mass_kg": 1.0},
    "duration_s": 1.0,
}


#: the work of each command, which a refused output must not reach
WORK = {
    "sweep": "conveyor_twin.sweep.runner.run_grid",
    "run": "conveyor_twin.runner.playback.Playback.run",
    "calibrate": "conveyor_twin.sweep.calibration.calibrate",
    "report": "conveyor_twin.sweep.report.load_sweeps",
}


def _no_work(monkeypatch, command):
    def work(*args, **kwargs):
        raise AssertionError(f"{command} started its work before refusing its output")

    monkeypatch.setattr(WORK[command], work)


def _commands(tmp_path, sweep_dir, out):
    scenario = tmp_path / "sc.yaml"
    scenario.write_text(yaml.safe_dump(SCENARIO))
    return {
        "sweep": ["sweep", *POINT, "--out", f"{out}/sw", "--no-progress"],
        "run": ["run", str(scenario), "--out", f"{out}/run", "--quiet"],
        "calibrate": ["calibrate", "--target-rad-s", "165", "--out", f"{out}/c.yaml"],
        "report": ["report", "--sweep", str(sweep_dir), "--out", f"{out}/r.md"],
    }


@pytest.mark.parametrize("command", ["sweep", "run", "calibrate", "report"])
def test_an_output_under_a_regular_file_is_refused_naming_it(tmp_path, sweep_dir, capsys, command):
    blocker = tmp_path / "f"
    blocker.write_text("mine\n")
    args = _commands(tmp_path, sweep_dir, blocker)[command]
    assert main(args) == 2
    out = args[args.index("--out") + 1]
    assert capsys.readouterr().err == (
        f"conveyor-twin {command}: error: cannot write '{out}': '{blocker}' is not a directory\n"
    )
    assert blocker.read_text() == "mine\n"


@pytest.mark.parametrize("command", ["sweep", "run", "calibrate", "report"])
def test_an_output_on_proc_is_refused_before_the_work(
    tmp_path, sweep_dir, capsys, monkeypatch, command
):
    _no_work(monkeypatch, command)
    args = _commands(tmp_path, sweep_dir, "/proc/no-such-dir")[command]
    assert main(args) == 2
    out = args[args.index("--out") + 1]
    err = capsys.readouterr().err
    assert err.startswith(f"conveyor-twin {command}: error: cannot write '{out}': ")
    assert err.endswith(" (creating a file in '/proc')\n") and err.count("\n") == 1


def test_the_check_leaves_nothing_behind_and_passes_a_writable_path(tmp_path):
    new = tmp_path / "a" / "b"
    assert check_writable(new, directory=True) == new
    assert check_writable(tmp_path / "a" / "c.md") == tmp_path / "a" / "c.md"
    assert os.listdir(tmp_path) == []


def test_an_existing_file_the_process_may_not_write_is_refused(tmp_path):
    if os.geteuid() == 0:
        pytest.skip("root writes a read-only file")
    f = tmp_path / "ro.md"
    f.write_text("x")
    f.chmod(0o444)
    with pytest.raises(ConfigError) as err:
        check_writable(f)
    assert str(err.value) == f"cannot write '{f}': Permission denied"
