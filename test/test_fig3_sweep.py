"""benchmarks/fig3_sweep.py: the sweep's wall time beside the host's speed at the time."""

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "benchmarks" / "fig3_sweep.py"


def test_a_smoke_sweep_reports_its_wall_time_and_the_bench_before_and_after_it(tmp_path):
    r = subprocess.run(
        [sys.executable, str(SCRIPT), "--smoke", "--out", str(tmp_path / "sweep")],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout.splitlines()[-1])
    assert out["points"] == out["computed"] == 2
    assert out["wall_time_s"] > out["sweep_wall_time_s"] > 0.0
    # the bench ran in processes of its own, before and after the sweep's timed part
    before, after = out["host_bench_rtf"]
    assert before > 0.5 and after > 0.5
    assert out["target_met"] is None  # a smoke run is no verdict on the target
