"""The claims' verdicts flip at their named thresholds; the paper's figures and the steady-point
schema are defined once."""

import ast
import dataclasses
from pathlib import Path

from conveyor_twin.physics.steady import RUN_FIELDS, SteadyPoint
from conveyor_twin.sweep import verdicts as V
from conveyor_twin.sweep.claim import Claim
from conveyor_twin.sweep import paper
from conveyor_twin.sweep.store import CSV_COLUMNS

SWEEP = Path(paper.__file__).parent


def test_attune_verdict_agrees_only_within_both_tolerances():
    w, v = paper.ATTUNE_SPEED_RAD_S, paper.ATTUNE_VELOCITY_M_S
    tol_w, tol_v = V.ATTUNE_SPEED_TOLERANCE_RAD_S, V.ATTUNE_VELOCITY_TOLERANCE
    assert V.attune_verdict(w - 0.99 * tol_w, v * (1 + 0.99 * tol_v)) == V.AGREES
    assert V.attune_verdict(w - 1.01 * tol_w, v) == V.DIFFERS
    assert V.attune_verdict(w, v * (1 - 1.01 * tol_v)) == V.DIFFERS


def test_peak_verdict_needs_the_light_peak_and_its_shift_to_agree():
    light, shift = paper.PEAK_LIGHT_RAD_S, paper.PEAK_LIGHT_RAD_S - paper.PEAK_HEAVY_RAD_S
    tol = V.PEAK_TOLERANCE_RAD_S
    assert V.peak_verdict(light + 0.99 * tol, shift - 0.99 * tol) == V.AGREES
    assert V.peak_verdict(light + 1.01 * tol, shift) == V.DIFFERS
    # the twin's Table 1 case: peak 4.5 rad/s low, shift 0.7 rad/s instead of 4
    assert V.peak_verdict(162.55, 0.66) == V.DIFFERS


def test_linear_verdict_is_the_same_model_within_half_a_rad_per_second():
    w = paper.SPEC_LINEAR_EMPTY_RAD_S
    assert V.linear_verdict(w - 0.99 * V.LINEAR_TOLERANCE_RAD_S) == V.AGREES
    assert V.linear_verdict(w + 1.01 * V.LINEAR_TOLERANCE_RAD_S) == V.DIFFERS


def test_fig9_verdict_needs_every_velocity_near_the_papers():
    v = paper.ATTUNE_VELOCITY_M_S
    assert V.fig9_verdict([]) == V.NOT_MEASURED
    assert V.fig9_verdict([v, v * (1 + 0.99 * V.ATTUNE_VELOCITY_TOLERANCE)]) == V.AGREES
    assert V.fig9_verdict([v, v * (1 - 1.01 * V.ATTUNE_VELOCITY_TOLERANCE)]) == V.DIFFERS


def _sync(direction=(29.0, 31.0), ratio=0.01, synchronised=10, points=10, errors=0):
    return {
        "points": points,
        "errors": errors,
        "synchronised": synchronised,
        "direction_deg": {"min": direction[0], "max": direction[1], "median": 30.0},
        "max_minor_to_major": ratio,
    }


def test_synchronisation_verdict_needs_every_point_locked_rectilinear_and_along_30_deg():
    d, r = V.DIRECTION_TOLERANCE_DEG, V.RECTILINEAR_MAX_MINOR_TO_MAJOR
    assert V.synchronisation_verdict([]) == V.NOT_MEASURED
    assert V.synchronisation_verdict([_sync((30 - 0.99 * d, 30 + 0.99 * d), 0.99 * r)]) == V.AGREES
    assert V.synchronisation_verdict([_sync(), _sync((27.5, 63.4))]) == V.DIFFERS
    assert V.synchronisation_verdict([_sync(ratio=1.01 * r)]) == V.DIFFERS
    assert V.synchronisation_verdict([_sync(synchronised=9)]) == V.DIFFERS
    assert V.synchronisation_verdict([_sync(synchronised=9, errors=1)]) == V.AGREES
    assert V.synchronisation_verdict([{**_sync(), "direction_deg": {}}]) == V.DIFFERS


def test_frahm_verdict_needs_the_trough_nearly_still():
    top = 8e-3
    point = {
        "trough_amplitude_m": 0.99 * V.FRAHM_AMPLITUDE_FRACTION * top,
        "max_trough_amplitude_m": top,
    }
    assert V.frahm_verdict([]) == V.NOT_MEASURED
    assert V.frahm_verdict([point]) == V.AGREES
    point["trough_amplitude_m"] = 1.01 * V.FRAHM_AMPLITUDE_FRACTION * top
    assert V.frahm_verdict([point]) == V.DIFFERS


def test_ramp_verdict_compares_the_camera_peak_with_the_steady_peak():
    tol = V.RAMP_PEAK_TOLERANCE_RAD_S
    assert V.ramp_verdict(None, 162.5) == V.NOT_MEASURED
    assert V.ramp_verdict(162.5 - 0.99 * tol, 162.5) == V.AGREES
    assert V.ramp_verdict(162.5 - 1.01 * tol, 162.5) == V.DIFFERS


def _float_literals(path: Path) -> set[float]:
    """The float literals of a module, except keyword arguments (plot styles: alpha=0.35 ...)."""
    tree = ast.parse(path.read_text())
    styles = {id(k.value) for k in ast.walk(tree) if isinstance(k, ast.keyword)}
    return {
        n.value
        for n in ast.walk(tree)
        if isinstance(n, ast.Constant) and type(n.value) is float and id(n) not in styles
    }


def test_the_papers_figures_are_written_in_the_paper_module_only():
    figures = {v for k, v in vars(paper).items() if k.isupper() and isinstance(v, float)}
    # figures that are also round numbers of the twin's own choice (4 kg feed, 3 mm, 30 deg ...)
    # cannot be told apart from them; the distinctive ones must not be repeated anywhere
    distinctive = {
        paper.ATTUNE_SPEED_RAD_S,
        paper.ATTUNE_VELOCITY_M_S,
        paper.PEAK_LIGHT_RAD_S,
        paper.PEAK_HEAVY_RAD_S,
        paper.FIG9_SPEED_RAD_S,
        paper.FRAHM_RAD_S,
        paper.SPEC_LINEAR_EMPTY_RAD_S,
    }
    assert distinctive <= figures
    for path in SWEEP.glob("*.py"):
        if path.name != "paper.py":
            assert not (_float_literals(path) & distinctive), path.name


def test_a_steady_point_has_exactly_the_measured_columns_of_a_sweep_record():
    fields = [f.name for f in dataclasses.fields(SteadyPoint)]
    identity = {"continuation", "previous_omega_ss_rad_s", "error"}
    measured_breakdown = {"breakdown_speed_rad_s"}  # in the JSON record, not a sweep.csv column
    assert set(CSV_COLUMNS) - identity == set(fields) - measured_breakdown | set(RUN_FIELDS)
    point = SteadyPoint(**{name: 0 for name in fields})
    assert list(point.as_dict()) == fields


def test_a_claim_carries_statement_figures_verdict_and_reason():
    fields = [f.name for f in dataclasses.fields(Claim)]
    assert fields == ["statement", "paper", "twin", "difference", "verdict", "reason"]
