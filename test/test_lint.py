"""The repository passes its lint: ruff with the rules and line length of ruff.toml, and is
formatted by ruff format."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "ruff.toml"


def _ruff(command: str, *args: str, stdin: str | None = None) -> subprocess.CompletedProcess:
    # The venv's ruff (the pin of constraints.txt), without a cache written into the checkout.
    return subprocess.run(
        [sys.executable, "-m", "ruff", command, "--no-cache", "--config", str(CONFIG), *args],
        cwd=ROOT,
        input=stdin,
        capture_output=True,
        text=True,
    )


def _ruff_check(*args: str, stdin: str | None = None) -> subprocess.CompletedProcess:
    return _ruff("check", *args, stdin=stdin)


def test_the_repository_has_no_lint_findings():
    r = _ruff_check("--output-format=concise", ".")
    findings = r.stdout + r.stderr
    assert r.returncode == 0, f"ruff check found (fix them, or run `ruff format`):\n{findings}"


def test_the_lint_allows_99_characters_a_line_and_reports_100():
    line_of = {n: "x = " + '"' + "a" * (n - 6) + '"\n' for n in (99, 100)}
    assert {n: len(text) - 1 for n, text in line_of.items()} == {99: 99, 100: 100}
    ok = _ruff_check("--stdin-filename", "probe.py", "-", stdin=line_of[99])
    assert ok.returncode == 0, ok.stdout + ok.stderr
    long = _ruff_check("--stdin-filename", "probe.py", "-", stdin=line_of[100])
    assert long.returncode == 1 and "E501" in long.stdout, long.stdout + long.stderr


def test_the_repository_is_as_ruff_format_writes_it():
    r = _ruff("format", "--check", ".")
    assert r.returncode == 0, f"run `ruff format` on these files:\n{r.stdout}{r.stderr}"
