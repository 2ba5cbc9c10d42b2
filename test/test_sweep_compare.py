"""benchmarks/compare_sweep.py: a new sweep.csv against a reference, point by point."""

import csv
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))
import compare_sweep  # noqa: E402

REFERENCE = compare_sweep.REFERENCE


def _rows() -> list[dict]:
    with open(REFERENCE, newline="") as f:
        return list(csv.DictReader(f))


def _write(path: Path, rows: list[dict]) -> Path:
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    return path


def _scaled(rows, pick, quantity, factor):
    """``rows`` with ``quantity`` of the first row that ``pick`` accepts times ``factor``."""
    out = [dict(r) for r in rows]
    row = next(r for r in out if pick(r))
    row[quantity] = repr(float(row[quantity]) * factor)
    return out


def test_the_stored_reference_holds_the_fig3_grid_with_both_classes_of_point():
    rows = _rows()
    assert len(rows) == 5 * 51
    classes = compare_sweep.compare(
        compare_sweep.read_points(REFERENCE), compare_sweep.read_points(REFERENCE)
    )
    assert len(classes["resting"]) > 100 and len(classes["hopping"]) > 30
    assert all(dev == 0.0 for points in classes.values() for dev, *_ in points)


def test_a_resting_point_off_by_more_than_the_tolerance_fails_and_is_named(tmp_path, capsys):
    rows = _scaled(_rows(), lambda r: float(r["throw_number"]) < 0.5, "trough_amplitude_m", 1.012)
    assert compare_sweep.main([str(_write(tmp_path / "s.csv", rows)), "--show", "1"]) == 1
    out = capsys.readouterr().out
    assert "resting feed: 188 points, worst deviation 1.200%, 1 beyond 1.0%" in out
    assert "trough_amplitude_m 1.200%" in out and "DIFFER" in out


def test_a_resting_point_within_the_tolerance_passes(tmp_path, capsys):
    rows = _scaled(_rows(), lambda r: float(r["throw_number"]) < 0.5, "tau_amplitude_m", 0.992)
    assert compare_sweep.main([str(_write(tmp_path / "s.csv", rows))]) == 0
    assert "worst deviation 0.800%" in capsys.readouterr().out


def test_a_hopping_point_beyond_the_tolerance_is_reported_but_does_not_fail(tmp_path, capsys):
    rows = _scaled(
        _rows(), lambda r: float(r["throw_number"]) > 1.5, "transport_velocity_m_s", 1.05
    )
    assert compare_sweep.main([str(_write(tmp_path / "s.csv", rows))]) == 0
    out = capsys.readouterr().out
    assert "hopping feed: 67 points, worst deviation 5.000%, 1 beyond 1.0%" in out


def test_tiny_values_are_compared_against_their_floor_not_relatively():
    assert compare_sweep.deviation("2e-7", "1e-7", 1e-3) == pytest.approx(1e-4)
    assert compare_sweep.deviation("1.01", "1.0", 1e-3) == pytest.approx(0.01)


def test_a_missing_point_or_a_broken_file_is_a_one_line_error(tmp_path, capsys):
    assert compare_sweep.main([str(_write(tmp_path / "s.csv", _rows()[:-1]))]) == 2
    assert "missing from the new sweep" in capsys.readouterr().err
    assert compare_sweep.main([str(tmp_path / "absent.csv")]) == 2
    assert capsys.readouterr().err.startswith("compare_sweep: ")


def test_a_file_that_is_not_a_sweep_csv_is_refused_by_name(tmp_path, capsys):
    other = tmp_path / "other.csv"
    other.write_text("a,b\n1,2\n")
    assert compare_sweep.main([str(other)]) == 2
    assert capsys.readouterr().err == (
        f"compare_sweep: {other} is not a sweep's sweep.csv (no rows with excitation_n, "
        "feed_mass_kg, omega_ss_rad_s, continuation, ...)\n"
    )
