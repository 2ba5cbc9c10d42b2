"""The explicit calibration on the linear model, and the separately named parameters file it
writes."""

import argparse
import json
import copy

import pytest

from conveyor_twin.errors import ConfigError
from conveyor_twin.params.sim import SIM_PARAMS
from conveyor_twin.params.spec import default_params_path, load_node_params
from conveyor_twin.sweep.calibrated_params import calibration_note, write_calibrated_params
from conveyor_twin.sweep.calibration import (
    AmplitudeTarget,
    ResonanceTarget,
    calibrate,
    frahm,
    linear_trough_amplitude,
    second_resonance,
)

TABLE1 = load_node_params(SIM_PARAMS, "sim_node")


def test_table1_puts_the_second_resonance_near_162_4_with_light_feed():
    assert second_resonance(TABLE1, 0.3) == pytest.approx(162.4, abs=0.1)
    assert frahm(TABLE1) == pytest.approx(110.94, abs=0.01)


def test_one_parameter_is_solved_exactly_for_a_resonance_target_and_table1_is_untouched():
    before = copy.deepcopy(TABLE1)
    cal = calibrate(TABLE1, ["eliminator_stiffness_n_m"], [ResonanceTarget(0.3, 167.0)])
    assert TABLE1 == before
    k = cal.parameters["eliminator_stiffness_n_m"]
    assert second_resonance(cal.values(TABLE1), 0.3) == pytest.approx(167.0, abs=1e-6)
    assert cal.resonance_fitted_rad_s[0] == pytest.approx(167.0, abs=1e-6)
    # the resonance scales nearly with sqrt(k_tau): (167/162.4)^2 ~ 1.06
    assert k / 320002.0 == pytest.approx(1.065, abs=0.01)
    assert "eliminator_stiffness_n_m 320002 ->" in cal.describe()


def test_amplitude_points_from_a_known_stiffness_give_that_stiffness_back():
    truth = {**TABLE1, "eliminator_stiffness_n_m": 320002.0 * 1.04}
    points = [
        AmplitudeTarget(w, linear_trough_amplitude(truth, w, 0.3, 80), 0.3, 80)
        for w in (150.0, 160.0, 163.0, 166.0, 170.0)
    ]
    cal = calibrate(TABLE1, ["eliminator_stiffness_n_m"], amplitude_targets=points)
    assert cal.parameters["eliminator_stiffness_n_m"] == pytest.approx(320002.0 * 1.04, rel=1e-5)
    assert cal.rms_relative_residual < 1e-5


def test_two_parameters_fit_two_resonance_targets():
    targets = [ResonanceTarget(0.3, 165.0), ResonanceTarget(4.0, 163.0)]
    cal = calibrate(TABLE1, ["eliminator_stiffness_n_m", "trough_mass_kg"], targets)
    v = cal.values(TABLE1)
    assert second_resonance(v, 0.3) == pytest.approx(165.0, abs=1e-3)
    assert second_resonance(v, 4.0) == pytest.approx(163.0, abs=1e-3)


@pytest.mark.parametrize(
    "names, targets, match",
    [
        (
            ["eliminator_stiffness_n_m", "trough_mass_kg"],
            [ResonanceTarget(0.3, 167.0)],
            "at least as many targets",
        ),
        (["no_such_parameter"], [ResonanceTarget(0.3, 167.0)], "not a numeric model parameter"),
        (
            ["eliminator_stop_enabled"],
            [ResonanceTarget(0.3, 167.0)],
            "not a numeric model parameter",
        ),
        (["eliminator_stiffness_n_m"], [ResonanceTarget(0.3, -1.0)], "positive"),
    ],
)
def test_ill_posed_calibrations_are_refused_with_a_reason(names, targets, match):
    with pytest.raises(ConfigError, match=match):
        calibrate(TABLE1, names, targets)


def test_the_calibrated_file_is_the_source_with_only_the_fitted_line_changed_and_marked(tmp_path):
    cal = calibrate(TABLE1, ["eliminator_stiffness_n_m"], [ResonanceTarget(0.3, 167.0)])
    out = write_calibrated_params(
        default_params_path(), tmp_path / "calibrated_resonance.yaml", cal, "test"
    )
    src = default_params_path().read_text().splitlines()
    new = out.read_text().splitlines()
    header = [
        line
        for line in new
        if line.startswith("# CALIBRATED")
        or line.startswith("# Made from")
        or line.startswith("# Fit: converged")
        or line.startswith("# Every other")
    ]
    assert len(header) == 4
    body = new[len(header) :]
    assert len(body) == len(src)
    changed = [(a, b) for a, b in zip(src, body) if a != b]
    assert (
        len(changed) == 1
        and "eliminator_stiffness_n_m" in changed[0][1]
        and "CALIBRATED" in changed[0][1]
    )
    values = load_node_params(SIM_PARAMS, "sim_node", out)
    assert second_resonance(values, 0.3) == pytest.approx(167.0, abs=1e-4)
    assert calibration_note(out).startswith("CALIBRATED parameter set, not Table 1")
    assert calibration_note(default_params_path()) == ""


def test_the_calibrate_command_writes_the_file_and_refuses_unpaired_targets(tmp_path, capsys):
    from conveyor_twin.cli import calibrate_cmd

    parser = argparse.ArgumentParser()
    calibrate_cmd.add_parser(parser.add_subparsers())
    out = tmp_path / "c.yaml"
    args = parser.parse_args(["calibrate", "--target-rad-s", "167", "--out", str(out), "--json"])
    assert args.run(args) == 0
    result = json.loads(capsys.readouterr().out)
    assert out.exists() and list(result["parameters"]) == ["eliminator_stiffness_n_m"]
    assert result["converged"] is True and result["solver_status"].startswith("brentq: converged")
    text = parser.parse_args(
        ["calibrate", "--target-rad-s", "167", "--out", str(out), "--overwrite"]
    )
    assert text.run(text) == 0
    assert "  fit: converged (brentq: converged" in capsys.readouterr().out
    bad = parser.parse_args(
        [
            "calibrate",
            "--target-rad-s",
            "167",
            "--target-rad-s",
            "163",
            "--feed-mass",
            "0.3",
            "--out",
            str(out),
        ]
    )
    with pytest.raises(ConfigError, match="one mass per target"):
        bad.run(bad)


def test_the_shipped_calibrated_file_is_the_shipped_file_with_only_marked_lines_changed():
    """config/calibrated_resonance.yaml must not drift from config/conveyor_twin.yaml; if this
    fails, regenerate it: conveyor-twin calibrate --parameter eliminator_stiffness_n_m
    --target-rad-s 167 --feed-mass 0.3 --out config/calibrated_resonance.yaml"""
    shipped = default_params_path()
    calibrated = shipped.parent / "calibrated_resonance.yaml"
    if not calibrated.exists():
        pytest.skip("no calibrated parameter set shipped")
    src = shipped.read_text().splitlines()
    lines = calibrated.read_text().splitlines()
    body = lines[lines.index(src[0]) :]  # after the calibration's own header
    assert len(body) == len(src)
    changed = [b for a, b in zip(src, body) if a != b]
    assert changed and all("[CALIBRATED; was" in b for b in changed)
    assert calibration_note(calibrated).startswith("CALIBRATED parameter set, not Table 1")
    values = load_node_params(SIM_PARAMS, "sim_node", calibrated)
    assert second_resonance(values, 0.3) == pytest.approx(167.0, abs=1e-3)


def test_a_fit_reports_convergence_and_the_jacobian_uncertainty_of_noisy_points():
    truth = {**TABLE1, "eliminator_stiffness_n_m": 320002.0 * 1.04}
    speeds = (150.0, 155.0, 160.0, 163.0, 166.0, 170.0)
    scatter = (1.02, 0.99, 1.01, 0.98, 1.015, 0.985)  # +-2 % measurement error, known
    points = [
        AmplitudeTarget(w, linear_trough_amplitude(truth, w, 0.3, 80) * e, 0.3, 80)
        for w, e in zip(speeds, scatter)
    ]
    cal = calibrate(TABLE1, ["eliminator_stiffness_n_m"], amplitude_targets=points)
    assert cal.converged and cal.status.startswith("least_squares")
    k = cal.parameters["eliminator_stiffness_n_m"]
    u = cal.relative_uncertainty["eliminator_stiffness_n_m"]
    # a 2 % amplitude scatter pins the stiffness far closer near the resonance: 0 < u << 2 %
    assert 0.0 < u < 0.005
    assert abs(k / (320002.0 * 1.04) - 1.0) < 4 * u  # the truth within 4 sigma
    assert "1-sigma: eliminator_stiffness_n_m" in cal.fit_summary()


def test_an_exact_solve_reports_brentq_convergence_and_no_uncertainty():
    cal = calibrate(TABLE1, ["eliminator_stiffness_n_m"], [ResonanceTarget(0.3, 167.0)])
    assert cal.converged and cal.status.startswith("brentq: converged")
    assert cal.relative_uncertainty == {}
    assert "determine the parameters exactly" in cal.fit_summary()
