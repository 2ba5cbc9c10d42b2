"""Every node refuses a bad parameter at start-up with one line on stderr and exit status 2."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _start(node, *ros_args):
    return subprocess.run(
        [sys.executable, "-m", f"conveyor_twin.nodes.{node}", "--ros-args", *ros_args],
        cwd=ROOT,
        env=dict(os.environ),
        capture_output=True,
        text=True,
        timeout=60,
    )


@pytest.mark.parametrize(
    "node, override, expected",
    [
        ("drive_node", "accel_time_s:=-1.0", "accel_time_s"),
        ("drive_node", "skip_bands_hz:=[20.0,10.0]", "skip band"),
        ("analysis_node", "window_s:=0.1", "at least 16"),
        ("analysis_node", "taper:=blackman", "taper"),
        ("sim_node", "feed_mass_kg:=-1.0", "feed_mass_kg"),
        ("sim_node", "integrator:=euler", "integrator"),
    ],
)
def test_bad_parameter_is_one_line_on_stderr_and_exit_2(node, override, expected):
    run = _start(node, "-p", override)
    assert run.returncode == 2
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"{node}: error: ") and expected in lines[0], (
        run.stderr
    )


@pytest.mark.parametrize(
    "node, name, value, allowed",
    [
        ("drive_node", "accel_time_s", 10, "a finite double in [0.01, 3600]"),
        ("analysis_node", "window_s", 2, "a finite double in [0.05, 3600]"),
        ("sim_node", "trough_mass_kg", 28, "a finite double in [0.001, 10000]"),
    ],
)
def test_integer_for_a_double_in_a_parameters_file_is_named_with_the_fix(
    tmp_path, node, name, value, allowed
):
    path = tmp_path / "p.yaml"
    path.write_text(f"{node}:\n  ros__parameters:\n    {name}: {value}\n")
    run = _start(node, "--params-file", str(path))
    assert run.returncode == 2
    assert run.stderr.strip() == (
        f"{node}: error: p.yaml: parameter '{name}' = {value} must be a double "
        f"(write {float(value)!r}, not {value}); allowed: {allowed}"
    )


def test_broken_parameters_file_is_one_line(tmp_path):
    path = tmp_path / "broken.yaml"
    path.write_text("sim_node: [unclosed\n")
    run = _start("sim_node", "--params-file", str(path))
    assert run.returncode == 2
    assert len(run.stderr.strip().splitlines()) == 1 and "not valid YAML" in run.stderr


def test_a_misspelled_node_section_stops_the_node_naming_it(tmp_path):
    path = tmp_path / "p.yaml"
    path.write_text("drive_nod:\n  ros__parameters:\n    max_frequency_hz: 10.0\n")
    run = _start("drive_node", "--params-file", str(path))
    assert run.returncode == 2
    assert run.stderr.strip().startswith(
        "drive_node: error: p.yaml: unknown node section 'drive_nod'; known nodes:"
    )


def test_an_out_of_range_override_is_refused_by_our_check_not_rclpy(tmp_path):
    # the descriptors now carry the ranges; the message is still the ParamSpec's
    run = _start("drive_node", "-p", "max_frequency_hz:=2000.0")
    assert run.returncode == 2
    assert run.stderr.strip() == (
        "drive_node: error: parameter 'max_frequency_hz' = 2000.0 is above the maximum; "
        "allowed: a finite double in [0.1, 1000]"
    )
