"""sim_node's start-up refusals: a bad parameters file or override is one line on stderr and
exit status 2."""

import subprocess
import sys

import pytest

from processes import ROOT
from ros_graph import private_env


def run_node(*ros_args, timeout=60):
    return subprocess.run(
        [sys.executable, "-m", "conveyor_twin.nodes.sim_node", "--ros-args", *ros_args],
        cwd=ROOT,
        env=private_env(),
        capture_output=True,
        text=True,
        timeout=timeout,
    )


@pytest.mark.parametrize(
    "section, expected",
    [
        (
            "time_step_s: 1",
            "sim.yaml: parameter 'time_step_s' = 1 must be a double (write 1.0, not 1)",
        ),
        (
            "time_step_s: 0.001\n    displacement_rate_hz: 2000.0",
            "sim.yaml: parameter 'displacement_rate_hz' = 2000.0 is above the integration rate "
            "1/time_step_s = 1000 Hz",
        ),
        ("no_such_parameter: 1.0", "sim.yaml: unknown parameter 'no_such_parameter'"),
    ],
)
def test_bad_parameters_file_is_one_line_on_stderr_and_exit_2(tmp_path, section, expected):
    path = tmp_path / "sim.yaml"
    path.write_text(f"sim_node:\n  ros__parameters:\n    {section}\n")
    run = run_node("--params-file", str(path))
    assert run.returncode == 2, run.stderr
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"sim_node: error: {expected}"), run.stderr


def test_bad_override_is_one_line_on_stderr_and_exit_2():
    run = run_node("-p", "feed_mass_kg:=-1.0")
    assert run.returncode == 2
    assert run.stderr.strip() == (
        "sim_node: error: parameter 'feed_mass_kg' = -1.0 is below the minimum; "
        "allowed: a finite double in [0.0001, 50]"
    )
