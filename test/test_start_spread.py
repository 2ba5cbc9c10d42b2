"""benchmarks/start_spread.py runs a sweep's points again from starts a few nm apart, exactly as
the sweep ran them; compare_sweep.py --spread judges a sweep's hopping points by that spread."""

import csv
import json
import subprocess
import sys
from pathlib import Path

import pytest

from conveyor_twin.cli.main import main as cli

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))
import compare_sweep  # noqa: E402
import start_spread  # noqa: E402


@pytest.fixture(scope="module")
def small_sweep(tmp_path_factory):
    out = tmp_path_factory.mktemp("spread") / "sweep"
    args = ["sweep", "--feed-mass", "1", "--omega-ss", "150,163", "--settle", "1.5"]
    args += ["--measure", "0.5", "--out", str(out), "--no-figures", "--no-progress", "-j", "2"]
    assert cli(args) == 0
    return out


def _point(doc, omega_ss):
    return next(p for p in doc["points"] if p["omega_ss_rad_s"] == omega_ss)


def test_offset_zero_repeats_the_sweeps_run_and_a_resting_feed_ignores_nm_starts(
    small_sweep, tmp_path
):
    out = tmp_path / "spread.json"
    args = [str(small_sweep), "--out", str(out), "--points", "1/150,1/163"]
    assert start_spread.main([*args, "--offsets", "0,-2e-9,2e-9", "-j", "2"]) == 0
    doc = json.loads(out.read_text())
    for omega_ss in (150.0, 163.0):
        p = _point(doc, omega_ss)
        same = p["starts"][0]
        assert same["offset_m"] == 0.0
        assert all(same[q] == p["sweep"][q] for q in start_spread.QUANTITIES), p
    # 2 nm at rest on the trough: a transient far below compare_sweep's 1 %, not decayed in 2 s
    resting = _point(doc, 150.0)
    for q, floor in compare_sweep.QUANTITIES.items():
        lo, hi = resting["range"][q]
        assert hi - lo <= 1e-3 * max(abs(hi), floor), (q, lo, hi)
    # the same 2 nm where the feed hops are amplified: the offsets do reach the start
    hopping = _point(doc, 163.0)["range"]["transport_velocity_m_s"]
    assert hopping[1] - hopping[0] > 1e-3 * abs(hopping[1]), hopping


def test_compare_sweep_judges_hopping_points_by_their_spread(tmp_path, capsys):
    rows = compare_sweep.read_points(compare_sweep.REFERENCE)
    hopping = [k for k, r in rows.items() if float(r["throw_number"]) >= 2.0][:2]
    spread = {"points": []}
    for key, width in zip(hopping, (0.05, 0.001)):
        r = rows[key]
        v = float(r["transport_velocity_m_s"])
        ranges = {q: [float(r[q]), float(r[q])] for q in compare_sweep.QUANTITIES}
        # the reference's value at the top of a range of relative width ``width``
        ranges["transport_velocity_m_s"] = [v * (1 - width), v]
        spread["points"].append(
            {
                "excitation_n": key[0],
                "feed_mass_kg": key[1],
                "omega_ss_rad_s": key[2],
                "range": ranges,
            }
        )
    path = tmp_path / "spread.json"
    path.write_text(json.dumps(spread))
    # the new sweep: both points 4 % below the reference in transport velocity
    new = {k: dict(r) for k, r in rows.items()}
    for key in hopping:
        new[key]["transport_velocity_m_s"] = repr(
            float(rows[key]["transport_velocity_m_s"]) * 0.96
        )
    csv_path = tmp_path / "s.csv"
    with open(csv_path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(next(iter(rows.values()))))
        w.writeheader()
        w.writerows(new.values())
    assert compare_sweep.main([str(csv_path), "--spread", str(path)]) == 0
    out = capsys.readouterr().out
    assert f"start spread of {path}: 2 points, 1 within it, 1 outside" in out
    m, w_ = hopping[1][1], hopping[1][2]
    assert f"40 N, {m:g} kg, {w_:g} rad/s: transport_velocity_m_s 3.90% beyond" in out


@pytest.mark.parametrize(
    "args, said",
    [
        (["--offsets", "1e-3"], "each within 1e-6"),
        (["--offsets", "nan"], "each within 1e-6"),
        (["--points", "1-150"], "is not KG/RAD_S"),
        (["--points", "7/150"], "not independent points of"),
        (["-j", "0"], "--jobs 0 is not allowed"),
    ],
)
def test_bad_settings_are_refused_in_one_line(small_sweep, tmp_path, args, said):
    done = subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / "start_spread.py"), str(small_sweep)]
        + ["--out", str(tmp_path / "s.json"), *args],
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    assert done.returncode == 2 and said in done.stderr, done.stderr
    assert "Traceback" not in done.stderr and not (tmp_path / "s.json").exists()


def test_an_existing_out_file_is_not_overwritten(small_sweep, tmp_path, capsys):
    out = tmp_path / "s.json"
    out.write_text("mine")
    with pytest.raises(SystemExit) as exc:
        start_spread.main([str(small_sweep), "--out", str(out)])
    assert exc.value.code == 2 and "exists" in capsys.readouterr().err
    assert out.read_text() == "mine"
