"""How `up` stops a node that does not stop: the stacks of its threads in the log first (SIGUSR1,
which every node answers from its signal handler), then SIGTERM, then SIGKILL."""

import signal
import subprocess
import sys
import time

from conveyor_twin import lifetime
from conveyor_twin.cli import up_children
from conveyor_twin.cli.up_children import Child, stop_children
from polling import wait_until
from processes import node_process, start_node

#: a process that catches SIGTERM (so `up` takes it for a node with rclpy up and sends SIGINT
#: first), ignores SIGINT and SIGTERM, and dumps its stacks on SIGUSR1 as node_main arranges
_HUNG = """
import faulthandler, signal, sys, time
signal.signal(signal.SIGINT, signal.SIG_IGN)
signal.signal(signal.SIGTERM, lambda *a: None)
faulthandler.register(signal.SIGUSR1, all_threads=True)
print("ready", flush=True)
def hung_in_teardown():
    while True:
        time.sleep(0.05)
hung_in_teardown()
"""


def _wait_until_catches(pid: int, sig: signal.Signals, timeout_s: float = 30.0) -> None:
    end = time.monotonic() + timeout_s
    while not up_children._catches(pid, sig):
        assert time.monotonic() < end, f"pid {pid} never caught {sig.name}"
        time.sleep(0.1)


def test_a_running_node_writes_the_stacks_of_its_threads_on_sigusr1_and_keeps_running(
    ros_env, tmp_path
):
    with node_process("analysis_node", tmp_path, ros_env) as proc:
        _wait_until_catches(proc.pid, signal.SIGUSR1)
        proc.send_signal(signal.SIGUSR1)
        time.sleep(1.0)
        assert proc.poll() is None
    log = (tmp_path / "analysis_node.log").read_text()
    assert "most recent call first" in log, log
    assert "node_main.py" in log, log  # the main thread, spinning
    assert proc.returncode == 0  # and it still stops cleanly on SIGINT


def test_a_node_that_ignores_sigint_is_asked_for_its_stacks_then_killed(
    tmp_path, monkeypatch, capsys
):
    monkeypatch.setattr(up_children, "_STOP_GRACE_S", 1.0)
    log = open(tmp_path / "hung.log", "w")
    proc = subprocess.Popen(
        [sys.executable, "-c", _HUNG], stdout=log, stderr=subprocess.STDOUT, text=True
    )
    try:
        _wait_until_catches(proc.pid, signal.SIGUSR1)
        killed = stop_children([Child("drive_node", proc)])
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.wait()
        log.close()
    assert killed == ["drive_node"] and proc.returncode == -signal.SIGKILL
    said = capsys.readouterr().err
    assert "drive_node did not stop within 1 s of SIGINT; the stacks of its threads follow" in said
    dump = (tmp_path / "hung.log").read_text()
    assert "most recent call first" in dump and "hung_in_teardown" in dump, dump


def test_a_sim_node_stopped_while_its_first_run_compiles_ends_within_ups_grace(ros_env, tmp_path):
    # A first run in a checkout compiles the physics for 20-30 s. A service call then waits in
    # the sim's executor for the worker; stopped then, the node used to wait out the request
    # (30 s) and then the compile, and `up` killed it.
    env = {**ros_env, "NUMBA_CACHE_DIR": str(tmp_path / "numba")}  # empty: the first run's compile
    name, proc, log = start_node("sim_node", tmp_path, env, "start_paused:=true")
    client = None
    try:
        client = subprocess.Popen(
            lifetime.command(
                [sys.executable, "-m", "conveyor_twin.cli.main", "resume", "--timeout", "60"]
            ),
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
        )
        log_path = tmp_path / f"{name}.log"
        wait_until(
            lambda: "sim/resume: waits for the physics, being prepared" in log_path.read_text(),
            "the resume to wait in the sim's executor",
        )
        assert "physics ready in" not in log_path.read_text()  # still compiling
        proc.send_signal(signal.SIGINT)
        code = proc.wait(timeout=up_children._STOP_GRACE_S)
        said = client.communicate(timeout=30)[0]
    finally:
        for p in (proc, client):
            if p is not None and p.poll() is None:
                p.kill()
                p.wait()
        log.close()
    text = (tmp_path / f"{name}.log").read_text()
    assert code == 0 and "Traceback" not in text, text
    assert "refused: the simulation is shutting down" in said, said
