"""Helpers of the tests that run the benchmarks and tools as their users do: a script of the
repository in a process of its own, its output captured."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def run_script(
    script: str, *args: str, timeout: float = 300, env: dict | None = None
) -> subprocess.CompletedProcess:
    """Run ``script`` (a path from the repository's root, e.g. ``benchmarks/fig3_sweep.py``) with
    this interpreter and ``args`` (in ``env``, else this process's environment); stdout and stderr
    as text."""
    return subprocess.run(
        [sys.executable, str(ROOT / script), *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        env=env,
    )
