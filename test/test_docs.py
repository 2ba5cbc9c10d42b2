"""Generated documentation stays true to the code."""
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_parameter_reference_is_generated_from_the_current_specs():
    r = subprocess.run([sys.executable, str(ROOT / "tools" / "param_table.py"), "--check"])
    assert r.returncode == 0, "docs/parameters.md is stale: run python tools/param_table.py"
