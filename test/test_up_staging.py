"""`up` stages its scenario's parameters file in a temporary directory of its own; one killed
outright cannot remove it, so the next `up` removes those of the `up`s that have ended."""

import os
import subprocess
import sys
import tempfile

from conveyor_twin.cli.up_scenario import STAGING_PREFIX, prepare_scenario, remove_stale_staging


def _ended_pid() -> int:
    done = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True
    )
    return int(done.stdout)


def test_the_staging_of_ups_that_ended_is_removed_and_that_of_running_ones_kept(tmp_path):
    stale = tmp_path / f"{STAGING_PREFIX}{_ended_pid()}_k2_x"
    stale.mkdir()
    (stale / "scenario_params.yaml").write_text("sim_node: {}\n")
    running = tmp_path / f"{STAGING_PREFIX}{os.getpid()}_abc"
    running.mkdir()
    unnamed = tmp_path / f"{STAGING_PREFIX}q_rs7"  # no pid: not known to be an ended `up`'s
    unnamed.mkdir()
    a_file = tmp_path / f"{STAGING_PREFIX}{_ended_pid()}_file"
    a_file.write_text("not a staging directory")

    assert remove_stale_staging(str(tmp_path)) == [stale]
    assert not stale.exists()
    assert running.is_dir() and unnamed.is_dir() and a_file.is_file()


def test_staging_a_scenario_names_its_directory_after_this_process_and_clears_stale_ones(
    tmp_path, monkeypatch
):
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    stale = tmp_path / f"{STAGING_PREFIX}{_ended_pid()}_old"
    stale.mkdir()
    staged = prepare_scenario(None, None)
    try:
        directory = os.path.dirname(staged.overlay)
        assert os.path.basename(directory).startswith(f"{STAGING_PREFIX}{os.getpid()}_")
        assert os.path.isfile(staged.overlay) and not stale.exists()
    finally:
        staged.stop()
    assert not os.path.exists(directory)
