"""`conveyor-twin calibrate --points CSV`: measured amplitudes read row by row, a bad file or row
named in one line (the line of the file and the column), a spreadsheet's byte-order mark taken."""

import pytest

from conveyor_twin.cli.calibrate_cmd import _read_points
from conveyor_twin.cli.main import main
from conveyor_twin.errors import ConfigError

HEADER = "omega_rad_s,amplitude_m,feed_mass_kg,excitation_n\n"


@pytest.mark.parametrize(
    "text, reason",
    [
        # both said "nothing to fit: give ... and/or --points CSV", with --points given
        (
            "1,2,3\n",
            "no column omega_rad_s, amplitude_m, feed_mass_kg, excitation_n; needs a header row",
        ),
        (HEADER, "no points below the header row"),
        # a Python repr of the target, with no row
        (
            HEADER + "160,0.001,1,40\n161,nan,1,40\n",
            "line 3: amplitude_m 'nan' is not allowed; allowed: a finite number > 0",
        ),
        (HEADER + "160,,1,40\n", "line 2: amplitude_m '' is not allowed"),
        # the file's own line, past a blank one (it counted rows)
        (HEADER + "160,0.001,1,40\n\n161,-1,1,40\n", "line 4: amplitude_m '-1' is not allowed"),
    ],
)
def test_a_points_file_without_points_or_with_a_bad_row_is_named(tmp_path, text, reason):
    path = tmp_path / "p.csv"
    path.write_text(text)
    with pytest.raises(ConfigError) as exc:
        _read_points(str(path))
    assert str(exc.value).startswith(f"{path}: {reason}")


def test_a_points_file_saved_with_a_byte_order_mark_is_read(tmp_path):
    path = tmp_path / "p.csv"
    path.write_text("\ufeff" + HEADER + "160.5,0.0012,1,40\n", encoding="utf-8")
    (point,) = _read_points(str(path))
    assert (point.omega_rad_s, point.amplitude_m, point.feed_mass_kg, point.excitation_n) == (
        160.5,
        0.0012,
        1.0,
        40,
    )


def test_the_command_says_the_points_files_fault(tmp_path, capsys):
    path = tmp_path / "p.csv"
    path.write_text(HEADER)
    assert main(["calibrate", "--points", str(path), "--out", str(tmp_path / "c.yaml")]) == 2
    assert capsys.readouterr().err == (
        f"conveyor-twin calibrate: error: {path}: no points below the header row\n"
    )
