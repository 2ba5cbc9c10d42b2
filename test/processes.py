"""Process handling shared by the tests that start nodes."""

import signal
import subprocess
import sys
from contextlib import contextmanager
from pathlib import Path

from conveyor_twin import lifetime

ROOT = Path(__file__).resolve().parent.parent
#: the command line of `conveyor-twin` with this interpreter
CLI = [sys.executable, "-m", "conveyor_twin.cli.main"]


def stop_process(proc: subprocess.Popen, timeout_s: float = 20.0) -> int:
    """SIGINT (as ros2 launch sends), then SIGKILL after ``timeout_s``; the exit status."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    return proc.returncode


def assert_clean_exits(codes: dict[str, int | None], log_dir: Path, tail_lines: int = 60) -> None:
    """No traceback in any node's log and exit status 0 for each; a node that broke either has
    the end of its log in the message (a teardown stopped by node_main's deadline leaves only its
    thread stacks there, and those are what tell where it hung)."""
    bad = {}
    for name, code in codes.items():
        text = (log_dir / f"{name}.log").read_text()
        if code != 0 or "Traceback" in text:
            bad[name] = (code, "\n".join(text.splitlines()[-tail_lines:]))
    assert not bad, "\n".join(
        f"--- {name}: exit status {code}; the end of its log:\n{tail}"
        for name, (code, tail) in bad.items()
    )


def start_node(name: str, log_dir: Path, env: dict, *overrides: str):
    """``python -m conveyor_twin.nodes.NAME --ros-args -p OVERRIDE...`` with its output in
    ``log_dir/NAME.log``; (name, process, open log file)."""
    log = open(log_dir / f"{name}.log", "w")
    args = [sys.executable, "-m", f"conveyor_twin.nodes.{name}", "--ros-args"]
    for o in overrides:
        args += ["-p", o]
    return (
        name,
        # through lifetime: a test run killed outright leaves no node behind
        subprocess.Popen(
            lifetime.command(args), cwd=ROOT, env=env, stdout=log, stderr=subprocess.STDOUT
        ),
        log,
    )


@contextmanager
def node_process(name: str, log_dir: Path, env: dict, *overrides: str, timeout_s: float = 20.0):
    """:func:`start_node` for a with block: the process; at the block's end it is stopped
    (:func:`stop_process`, then ``returncode`` holds its exit status) and a traceback in its log
    fails the test."""
    _, proc, log = start_node(name, log_dir, env, *overrides)
    try:
        yield proc
    finally:
        stop_process(proc, timeout_s)
        log.close()
        text = (log_dir / f"{name}.log").read_text()
        assert "Traceback" not in text, text


def run_captured(args: list[str], env: dict | None, timeout_s: float, cwd: Path = ROOT):
    """Run ``args`` to its end with its stdout and stderr captured as text; the
    CompletedProcess."""
    return subprocess.run(
        args, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout_s
    )


def one_line(stream: str) -> str:
    """The one line ``stream`` holds (a user error's message); fails on more or none."""
    lines = stream.strip().splitlines()
    assert len(lines) == 1, stream
    return lines[0]
