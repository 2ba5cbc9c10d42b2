"""Figures, summary and the validation report, from synthetic sweep directories with known answers.

The records are made up (no physics): curves of every feed mass pass through one known point, so
the report must name that point; one point is left unsettled and one unsynchronised; the 80 N
directory carries a ramp-down; a third directory is a calibrated parameter set.
"""

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

from conveyor_twin.cli.main import main
from conveyor_twin.params.sim import SIM_PARAMS
from conveyor_twin.params.spec import load_node_params
from conveyor_twin.sweep.outputs import ramp_file, write_outputs
from conveyor_twin.sweep import paper, verdicts
from conveyor_twin.sweep.report import generate
from conveyor_twin.sweep.grid import point_key
from conveyor_twin.sweep.store import PointStore, read_csv

TABLE1 = load_node_params(SIM_PARAMS, "sim_node")
MEET = {40: (161.0, 0.30), 80: (161.5, 0.40)}
MASSES = (0.3, 1.0, 2.0, 3.0)


def _velocity(exc, k, speed):
    w0, v0 = MEET[exc]
    centre, width = 163.0 - 0.6 * k, 1.0 + 0.5 * k
    shape = lambda w: 1.0 / math.sqrt(1.0 + ((w - centre) / width) ** 2)  # noqa: E731
    return v0 / shape(w0) * shape(speed)


def _record(exc, m, k, w, cont="independent", prev=None, settled=True, sync=True):
    speed = w - 0.25
    v = _velocity(exc, k, speed) if speed > 120.0 else 0.0
    amp = 1e-6 if abs(speed - 110.94) < 2 else 2e-3 * v / 0.3 + 1e-5
    return {
        "key": point_key(exc, m, w, cont),
        "fingerprint": "synthetic",
        "continuation": cont,
        "previous_omega_ss_rad_s": prev,
        "error": "",
        "omega_ss_rad_s": w,
        "feed_mass_kg": m,
        "excitation_n": exc,
        "speed_rad_s": speed,
        "transport_velocity_m_s": v,
        "trough_amplitude_m": amp,
        "trough_direction_deg": 29.8,
        "trough_minor_to_major": 0.001,
        "tau_amplitude_m": 2 * amp,
        "synchronised": sync,
        "settled": settled,
        "settle_time_s": 3.0,
        "measure_s": 2.0,
        "presynchronised": True,
        "wall_time_s": 1.0,
    }


def _ramp(exc, m):
    speeds = np.linspace(150.0, 170.0, 81)
    amps = [2e-3 / math.sqrt(1 + ((s - 162.0) / 0.8) ** 2) for s in speeds]
    return {
        "settings": {
            "excitation_n": exc,
            "feed_mass_kg": m,
            "start_rad_s": 172.0,
            "stop_rad_s": 150.0,
            "rate_rad_s2": 0.5,
            "breakdown_slip": 0.1,
            "settle_max_s": 30.0,
            "chunk_s": 0.05,
            "record_every_s": 1e-3,
        },
        "settled_before_ramp": True,
        "duration_s": 44.0,
        "sweep_per_window_hz": 0.16,
        "fft_resolution_hz": 0.5,
        "wall_time_s": 10.0,
        "trace": {"time_s": [], "speed_rad_s": [], "omega_ss_rad_s": []},
        "windows": [
            {
                "time_s": 1.0,
                "speed_rad_s": s,
                "amplitude_m": a,
                "direction_deg": 30.0,
                "snr": 100.0,
                "accepted": True,
            }
            for s, a in zip(speeds, amps)
        ],
        "characteristic": {
            "speed_rad_s": list(speeds),
            "amplitude_m": amps,
            "counts": [1] * len(speeds),
        },
        "fingerprint": "synthetic",
    }


def _sweep(
    d: Path, exc: int, values=TABLE1, params_file="config/conveyor_twin.yaml", ramp=False, note=""
):
    store = PointStore(d)
    speeds = [110.0, 111.0, *np.arange(150.0, 172.01, 0.5).tolist()]
    for k, m in enumerate(MASSES):
        for w in speeds:
            store.append(
                _record(
                    exc,
                    m,
                    k,
                    w,
                    settled=not (k == 1 and w == 150.0),
                    sync=not (k == 2 and w == 150.5),
                )
            )
    if exc == 40:  # one mass also as continuation chains, with a jump between up and down
        prev = None
        for w in speeds:
            store.append({**_record(40, 1.0, 1, w, "up", prev)})
            prev = w
        prev = None
        for w in reversed(speeds):
            store.append(
                {
                    **_record(40, 1.0, 1, w - 1.0, "down", prev),
                    "omega_ss_rad_s": w,
                    "key": point_key(40, 1.0, w, "down"),
                }
            )
            prev = w
    if ramp:
        (d / ramp_file(exc, 0.3)).write_text(json.dumps(_ramp(exc, 0.3)))
    meta = {
        "command": f"conveyor-twin sweep --excitation {exc} ...",
        "params_file": params_file,
        "calibration_note": note,
        "settings": {"settle_max_s": 60.0, "measure_s": 2.0, "tolerance": 0.005},
        "fingerprint": "synthetic",
        "mode": "independent",
        "grid": {"excitation_n": exc, "feed_masses_kg": list(MASSES), "omega_ss_rad_s": speeds},
        "run": {"total": 0, "reused": 0, "computed": 0, "errors": [], "wall_time_s": 12.0},
    }
    return write_outputs(d, store.sorted_records(), values, meta)


@pytest.fixture(scope="module")
def sweeps(tmp_path_factory):
    root = tmp_path_factory.mktemp("sweeps")
    s40 = _sweep(root / "s40", 40)
    s80 = _sweep(root / "s80", 80, ramp=True)
    cal_values = {**TABLE1, "eliminator_stiffness_n_m": 340855.0}
    scal = _sweep(
        root / "scal",
        40,
        cal_values,
        "config/calibrated_resonance.yaml",
        note="CALIBRATED parameter set, not Table 1: eliminator_stiffness_n_m 320002 -> 340855",
    )
    return root, s40, s80, scal


@pytest.fixture(scope="module")
def report(sweeps, tmp_path_factory):
    """docs/validation.md rendered once from the three synthetic sweeps (drawing its figures is
    most of the cost); the tests below read it."""
    root, *_ = sweeps
    out = tmp_path_factory.mktemp("report") / "docs" / "validation.md"
    generate(
        [root / "s40", root / "s80", root / "scal"], out, command="conveyor-twin report (test)"
    )
    return out


def test_the_sweep_summary_finds_the_known_meeting_point_and_draws_every_figure(sweeps):
    root, s40, s80, _ = sweeps
    mp = s40["analysis"]["excitations"]["40"]["independent"]["meeting_point"]
    assert mp["speed_rad_s"] == pytest.approx(MEET[40][0], abs=0.1)
    assert mp["velocity_m_s"] == pytest.approx(MEET[40][1], rel=0.03)
    assert s40["parameter_set"]["table1"] is True
    assert set(s40["figures"]) == {
        "fig3_fig4_velocity_40N.png",
        "amplitude_40N.png",
        "fig9_velocity_vs_load.png",
    }
    assert (
        "fig8_characteristic_80N_0.3kg.png" in s80["figures"]
        and "fig5_velocity_80N.png" in s80["figures"]
    )
    for name in s40["figures"]:
        assert (root / "s40" / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    rows = read_csv(root / "s40" / "sweep.csv")
    assert len(rows) == s40["points"] and {r["continuation"] for r in rows} == {
        "independent",
        "up",
        "down",
    }
    frahm = s40["analysis"]["excitations"]["40"]["independent"]["frahm"]
    assert frahm["speed_rad_s"] == pytest.approx(110.75) and frahm[
        "trough_amplitude_m"
    ] == pytest.approx(1e-6)


def test_the_report_states_each_claim_beside_the_twins_number_and_links_existing_figures(report):
    out = report
    text = out.read_text()
    for heading in (
        "## Sweeps",
        "## Claims at a glance",
        "### Table 1",
        "### calibrated_resonance",
        "## Linear modal analysis",
        "## Calibration (explicit, optional)",
        "Fig. 8: ramp-down",
    ):
        assert heading in text, heading
    # the 40 N claim names the meeting point that the synthetic curves were built with
    row40 = next(line for line in text.splitlines() if line.startswith("| 40 N: ~0.35 m/s"))
    speed = float(re.search(r"closest at \*\*([\d.]+) rad/s", row40).group(1))
    velocity = float(re.search(r"\*\*([\d.]+) m/s\*\*", row40).group(1))
    assert speed == pytest.approx(MEET[40][0], abs=0.1) and velocity == pytest.approx(
        MEET[40][1], rel=0.03
    )
    _, _, _, difference, verdict, _ = (
        cell.strip() for cell in row40.strip().strip("|").split("|")
    )
    # 161 vs the paper's 166 rad/s; the velocity agrees
    assert float(re.match(r"([+-][\d.]+) rad/s", difference).group(1)) == pytest.approx(
        MEET[40][0] - paper.ATTUNE_SPEED_RAD_S, abs=0.1
    )
    assert verdict == verdicts.DIFFERS  # 5 rad/s off, beyond ATTUNE_SPEED_TOLERANCE_RAD_S
    assert (
        "162.49" in text and "110.94" in text
    )  # linear analysis of Table 1: empty machine, Frahm
    assert "eliminator_stiffness_n_m" in text and "value for 167 rad/s at 0.3 kg" in text
    assert "not synchronised" in text and "not settled" in text
    assert "Hysteresis at 40 N" in text
    links = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text)
    assert len(links) >= 8
    for link in links:
        png = out.parent / link
        assert png.is_file() and png.read_bytes()[:4] == b"\x89PNG", link
    assert any(
        "_calibrated_resonance" in link for link in links
    )  # the calibrated set's own figures


def test_the_report_command_writes_the_file_and_refuses_a_directory_without_a_sweep(
    sweeps, tmp_path, capsys
):
    root, *_ = sweeps
    out = tmp_path / "v.md"
    assert main(["report", "--sweep", str(root / "s40"), "--out", str(out)]) == 0
    assert out.is_file() and (tmp_path / "figures" / "fig3_fig4_velocity_40N.png").is_file()
    capsys.readouterr()
    assert main(["report", "--sweep", str(tmp_path), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not a finished sweep directory" in err[0]


GOLDEN = Path(__file__).resolve().parent / "data" / "report_synthetic.md"


def _normalised(text: str, root: Path) -> str:
    """The report without its time stamp and with the temporary sweep root named SWEEPS."""
    # the report shows a directory outside the working directory by its last two parts
    lines = text.replace(str(root), "SWEEPS").replace(f"{root.name}/", "SWEEPS/").splitlines()
    return "\n".join(line for line in lines if not line.startswith("Generated ")) + "\n"


def test_the_report_text_is_unchanged_from_the_same_sweep_data(sweeps, report):
    """test/data/report_synthetic.md was rendered by the code at bd895d0 from these sweeps
    (re-rendered when the claims tables got their verdict column, and when the numerics column
    named the resting feed's sub-steps, which is all that changed)."""
    root, *_ = sweeps
    assert _normalised(report.read_text(), root) == GOLDEN.read_text()


def test_the_report_keeps_its_sweeps_data_and_regenerates_from_it_alone(report, tmp_path):
    first = report
    kept = sorted(p.name for p in (first.parent / "data").iterdir())
    assert kept == ["s40", "s80", "scal"]
    assert not any(
        "end_state" in line
        for line in (first.parent / "data" / "s40" / "points.jsonl").read_text().splitlines()
    )
    again = tmp_path / "docs" / "validation.md"
    generate([first.parent / "data" / n for n in kept], again, command="again")

    def body(path):  # claims, tables and figure links: everything but the sources' names
        text = path.read_text()
        return text[text.index("## Claims at a glance") : text.index("## Regenerate")]

    assert body(again) == body(first)
    assert sorted(p.name for p in (again.parent / "figures").iterdir()) == sorted(
        p.name for p in (first.parent / "figures").iterdir()
    )
