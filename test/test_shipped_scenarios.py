"""Every shipped scenario loads, and each passes its own expectations when run headless."""

from pathlib import Path

import pytest

from conveyor_twin.cli.main import main
from conveyor_twin.runner.scenario import load_scenario

SCENARIOS = sorted((Path(__file__).resolve().parents[1] / "config" / "scenarios").glob("*.yaml"))
NAMES = [p.stem for p in SCENARIOS]


def test_the_shipped_scenarios_are_there_and_load():
    assert {"startup_from_rest", "load_steps", "frahm_dosing", "coast_down", "demo"} <= set(NAMES)
    for path in SCENARIOS:
        scenario = load_scenario(path)
        assert scenario.expect, f"{path.name} checks nothing"


@pytest.mark.slow
@pytest.mark.parametrize("path", SCENARIOS, ids=NAMES)
def test_a_shipped_scenario_passes_headless(path, tmp_path):
    assert main(["run", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 0
