"""conveyor-twin steady / modes / bench: output, errors (stdout/stderr, exit status)."""

import json
import subprocess
import sys
from dataclasses import fields
from pathlib import Path

import pytest

from conveyor_twin.cli.main import main
from conveyor_twin.physics.steady import RUN_FIELDS, SteadyPoint


def _run(*args, timeout=600):
    return subprocess.run(
        [sys.executable, "-m", "conveyor_twin.cli.main", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def test_help_is_fast_because_it_compiles_nothing():
    code = (
        "import sys, conveyor_twin.cli.main as m; m.build_parser(); "
        "print(sorted(k for k in ('numba', 'rclpy', 'rerun', 'matplotlib') if k in sys.modules))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout
    assert out.strip() == "[]"
    assert _run("--help").returncode == 0


@pytest.mark.parametrize(
    "args, fragment",
    [
        (["steady", "--omega-ss", "nan"], "--omega-ss: 'nan' is not finite"),
        (["steady", "--omega-ss", "160", "--feed-mass", "-1"], "--feed-mass: '-1' must be > 0"),
        (["steady", "--omega-ss", "160", "--excitation", "50"], "invalid choice: 50"),
        (
            ["steady", "--omega-ss", "160", "--feed-mass", "80"],
            "feed_mass_kg' = 80.0 is above the maximum",
        ),
        (
            # the vibrator period under 100 steps of 1e-5 s (it ran into a numpy traceback)
            ["steady", "--omega-ss", "3e5", "--settle", "0", "--measure", "0.1"],
            "synchronous speed 300000 rad/s is not allowed with machine steps of 1e-05 s; "
            "allowed: up to 6283.19 rad/s",
        ),
        (["bench", "--omega-ss", "1e6"], "allowed: up to 6283.19 rad/s"),
        (
            # the options were dropped for the plain setting without a word
            [
                "steady",
                "--omega-ss",
                "160",
                "--plain",
                *("--dt", "1e-6", "--integrator", "multirate"),
            ],
            "--plain is the paper's plain setting (monolithic RK4, dt = 1e-5 s, no sub-steps) "
            "and cannot be combined with --dt, --integrator",
        ),
        (["modes", "--params", "/nonexistent.yaml"], "cannot read parameters file"),
        (
            ["steady", "--omega-ss", "160", "--bogus"],
            "conveyor-twin steady: error: unrecognized arguments: --bogus",
        ),
        (["steady", "--omega-ss", "160", "--measure", "0.05"], "--measure: '0.05' must be >= 0.1"),
        (["bench", "--repeats", "0"], "--repeats: '0' must be >= 1"),
        (["bench", "--repeats", "2.5"], "--repeats: '2.5' is not a whole number"),
        (
            ["sweep", "--feed-mass", "1", "--omega-ss", "160", "-j", "0"],
            "--jobs: '0' must be >= 1",
        ),
        (
            ["steady", "--omega-ss", "5", "--settle", "0", "--measure", "1"],
            "window (1 s) is shorter than one vibration period (1.2",
        ),
    ],
)
def test_bad_arguments_exit_2_with_one_line_naming_the_problem(args, fragment):
    r = _run(*args)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and fragment in lines[0], r.stderr
    assert "Traceback" not in r.stderr


def test_wrong_parameters_file_names_the_parameter_and_what_is_allowed(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("sim_node:\n  ros__parameters:\n    eliminator_stiffness_n_m: 320002\n")
    assert main(["modes", "--params", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "eliminator_stiffness_n_m" in err and "write 320002.0" in err
    broken = tmp_path / "broken.yaml"
    broken.write_text("sim_node: [unclosed\n")
    assert main(["modes", "--params", str(broken)]) == 2
    assert "not valid YAML" in capsys.readouterr().err


def test_modes_json_gives_the_natural_frequencies_and_frahm(capsys):
    assert main(["modes", "--feed-coupling", "none", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["frahm_frequency_rad_s"] == pytest.approx(110.94, abs=0.01)
    assert out["second_resonance_rad_s"] == pytest.approx(162.49, abs=0.05)
    assert len(out["natural_frequencies_rad_s"]) == 4


def test_steady_json_reports_the_specified_fields(capsys):
    assert (
        main(
            [
                "steady",
                "--omega-ss",
                "150",
                "--feed-mass",
                "1",
                "--settle",
                "1",
                "--measure",
                "0.5",
                "--json",
            ]
        )
        == 0
    )
    out = json.loads(capsys.readouterr().out)
    # field for field the measured operating point, and how it was run
    assert set(out) == {f.name for f in fields(SteadyPoint)} | set(RUN_FIELDS)
    assert isinstance(out["synchronised"], bool)
    assert out["presynchronised"] is True
    assert out["periodic_start"] is True
    assert 149.0 < out["speed_rad_s"] < 150.0


def test_steady_harmonic_start_skips_the_shooting_and_says_so(capsys):
    args = ["steady", "--omega-ss", "150", "--settle", "0", "--measure", "0.2", "--json"]
    assert main(args + ["--harmonic-start"]) == 0
    harmonic = json.loads(capsys.readouterr().out)
    assert main(args) == 0
    shot = json.loads(capsys.readouterr().out)
    assert harmonic["periodic_start"] is False and shot["periodic_start"] is True
    # with no settling time the shooting has no budget either: the same run, bit for bit
    assert shot["trough_amplitude_m"] == harmonic["trough_amplitude_m"]
    # and the text output's first line says which start it took
    assert main(args[:-1]) == 0
    assert "started pre-synchronised, on the periodic response)" in capsys.readouterr().out
    assert main(args[:-1] + ["--harmonic-start"]) == 0
    assert capsys.readouterr().out.splitlines()[0].endswith("started pre-synchronised)")


def test_bench_json_reports_real_time_factor_for_default_and_plain(capsys):
    assert main(["bench", "--duration", "0.05", "--repeats", "2", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["real_time_factor"] > 0 and out["steps_per_second"] > 0
    assert out["plain"]["integrator"] == "monolithic" and out["plain"]["time_step_s"] == 1e-5
    import conveyor_twin
    from conveyor_twin.physics.kernel import compile_target

    # the code that ran, so that a comparison of two checkouts can tell them apart
    assert Path(out["package_dir"]) == Path(conveyor_twin.__file__).resolve().parent
    # and the CPU it was compiled for: figures of two CPU models differ by up to 2x
    assert out["cpu"] == compile_target()[1] != ""


def test_bench_compares_the_given_numerics_with_the_papers_plain_ones(capsys):
    assert (
        main(["bench", "--substeps", "2", "--duration", "0.05", "--repeats", "1", "--json"]) == 0
    )
    out = json.loads(capsys.readouterr().out)
    assert (out["integrator"], out["contact_substeps"]) == ("multirate", 2)
    assert (out["plain"]["integrator"], out["plain"]["contact_substeps"]) == ("monolithic", 1)


def test_the_end_stop_option_reaches_the_model_only_where_a_command_has_it():
    import argparse

    from conveyor_twin.cli.common import sim_values

    model = dict(
        params=None, excitation=None, dt=None, substeps=None, integrator=None, plain=False
    )
    assert (
        sim_values(argparse.Namespace(**model, eliminator_stop=True))["eliminator_stop_enabled"]
        is True
    )
    assert (
        sim_values(argparse.Namespace(**model, eliminator_stop=False))["eliminator_stop_enabled"]
        is False
    )
    assert (
        sim_values(argparse.Namespace(**model))["eliminator_stop_enabled"] is False
    )  # e.g. bench: no such option
