"""A parameters, scenario, points or stored-points file that is not UTF-8 text is one line on
stderr naming the file and where it stops being text, exit status 2 (no UnicodeDecodeError)."""

import shutil

import pytest
import yaml

from conveyor_twin.cli.main import main
from conveyor_twin.errors import ConfigError
from conveyor_twin.params.files import read_text


#: Latin-1 'é' on the second line: a file saved in another encoding
LATIN1 = b"sim_node:\n  caf\xe9: 1\n"
REASON = "not UTF-8 text (byte 0xe9 on line 2)"
SCENARIO = {
    "name": "short",
    "start": {"synchronous_speed_rad_s": 160.0, "feed_mass_kg": 1.0},
    "duration_s": 1.0,
}


def _one_line(capsys, command: str, message: str) -> None:
    err = capsys.readouterr().err
    assert err == f"conveyor-twin {command}: error: {message}\n"


def test_the_shared_reader_names_the_byte_and_line_where_the_text_stops(tmp_path):
    f = tmp_path / "x.yaml"
    f.write_bytes(LATIN1)
    with pytest.raises(ConfigError) as err:
        read_text(f, f"cannot read thing '{f}'")
    assert str(err.value) == f"cannot read thing '{f}': {REASON}"
    f.write_bytes("café\r\n".encode())
    assert read_text(f, "unused") == "café\r\n"


@pytest.mark.parametrize("command", ["modes", "run"])
def test_a_parameters_file_not_utf8_is_refused_in_one_line(tmp_path, capsys, command):
    params = tmp_path / "p.yaml"
    params.write_bytes(LATIN1)
    scenario = tmp_path / "sc.yaml"
    scenario.write_text(yaml.safe_dump(SCENARIO))
    args = {
        "modes": ["modes"],
        "run": ["run", str(scenario), "--out", str(tmp_path / "o"), "--quiet"],
    }[command]
    assert main([*args, "--params", str(params)]) == 2
    _one_line(capsys, command, f"cannot read parameters file '{params}': {REASON}")
    assert not (tmp_path / "o").exists()


def test_a_scenario_file_not_utf8_is_refused_in_one_line(tmp_path, capsys):
    scenario = tmp_path / "sc.yaml"
    scenario.write_bytes(b"name: caf\xe9\n")
    assert main(["run", str(scenario), "--out", str(tmp_path / "o"), "--quiet"]) == 2
    _one_line(
        capsys,
        "run",
        f"cannot read scenario file '{scenario}': not UTF-8 text (byte 0xe9 on line 1)",
    )
    assert not (tmp_path / "o").exists()


def test_a_points_csv_not_utf8_is_refused_in_one_line(tmp_path, capsys):
    points = tmp_path / "p.csv"
    points.write_bytes(
        b"omega_rad_s,amplitude_m,feed_mass_kg,excitation_n\n160,1e-3,0.3,40 \xe9\n"
    )
    out = tmp_path / "c.yaml"
    assert main(["calibrate", "--points", str(points), "--out", str(out)]) == 2
    _one_line(capsys, "calibrate", f"cannot read points file '{points}': {REASON}")
    assert not out.exists()


def test_stored_points_not_utf8_are_refused_by_sweep_and_report(sweep_dir, tmp_path, capsys):
    foreign = tmp_path / "sw"
    shutil.copytree(sweep_dir, foreign)
    (foreign / "points.jsonl").write_bytes(b'{"key": 1}\n{"key": "caf\xe9"}\n')
    sweep = ["sweep", "--feed-mass", "1", "--omega-ss", "160", "--settle", "0", "--measure", "0.1"]
    assert main([*sweep, "--out", str(foreign), "--no-figures", "--no-progress"]) == 2
    message = f"cannot read the stored points '{foreign / 'points.jsonl'}': {REASON}"
    _one_line(capsys, "sweep", message)
    out = tmp_path / "rep" / "r.md"
    assert main(["report", "--sweep", str(foreign), "--out", str(out)]) == 2
    _one_line(capsys, "report", message)
    assert not (tmp_path / "rep").exists()


def test_a_calibrated_file_not_utf8_is_refused_before_the_report_writes_anything(
    sweep_dir, tmp_path, capsys
):
    calibrated = tmp_path / "cal.yaml"
    calibrated.write_bytes(LATIN1)
    out = tmp_path / "rep" / "r.md"
    assert (
        main(
            [
                "report",
                "--sweep",
                str(sweep_dir),
                "--calibrated",
                str(calibrated),
                "--out",
                str(out),
            ]
        )
        == 2
    )
    _one_line(capsys, "report", f"cannot read parameters file '{calibrated}': {REASON}")
    assert not (tmp_path / "rep").exists()


def test_a_summary_or_ramp_not_utf8_is_no_finished_sweep_or_ramp(sweep_dir, tmp_path, capsys):
    foreign = tmp_path / "sw"
    shutil.copytree(sweep_dir, foreign)
    (foreign / "ramp_40N_1kg.json").write_bytes(b'{"label": "caf\xe9"}\n')
    out = tmp_path / "rep" / "r.md"
    # a ramp that does not read is left out, as one cut short is (it raised UnicodeDecodeError)
    assert main(["report", "--sweep", str(foreign), "--out", str(out)]) == 0
    assert not (tmp_path / "rep" / "data" / "sw" / "ramp_40N_1kg.json").exists()
    capsys.readouterr()
    (foreign / "summary.json").write_bytes(b'{"caf\xe9": 1}\n')
    assert main(["report", "--sweep", str(foreign), "--out", str(tmp_path / "r2.md")]) == 2
    _one_line(
        capsys,
        "report",
        f"{foreign} is not a finished sweep directory (no readable summary.json); run "
        "`conveyor-twin sweep --out DIR` first",
    )
