"""The node processes of ``conveyor-twin up``: how each ends, and how all are stopped.

A node whose rclpy is up gets SIGINT, as ros2 launch sends; one still starting gets SIGTERM (a
SIGINT there is a KeyboardInterrupt traceback from the middle of its imports); one that hangs,
SIGKILL. A node that outlives its SIGINT's grace is first asked for the stacks of its threads
(SIGUSR1, ``node_main``), so that the log shows where it hung.
"""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from dataclasses import dataclass

from conveyor_twin.cli.up_nodes import NODES

#: how long a node may take to stop
_STOP_GRACE_S = 10.0


@dataclass
class Child:
    name: str
    process: subprocess.Popen
    stopped: bool = False  # stopped while still starting (SIGTERM's default action ends it)

    @property
    def clean(self) -> bool:
        code = self.process.returncode
        return code == 0 or (self.stopped and code == -signal.SIGTERM)


def _catches(pid: int, sig: signal.Signals) -> bool:
    """Whether the process catches ``sig`` (True where /proc cannot tell: a running node)."""
    try:
        with open(f"/proc/{pid}/status") as f:
            caught = next(int(line.split()[1], 16) for line in f if line.startswith("SigCgt:"))
    except (OSError, StopIteration, ValueError):
        return True
    return bool(caught & (1 << (sig - 1)))


def _rclpy_handles_signals(pid: int) -> bool:
    """Whether the process catches SIGTERM: rclpy.init installs that handler, Python alone does
    not."""
    return _catches(pid, signal.SIGTERM)


def exit_text(code: int) -> str:
    return (
        f"was killed by {signal.Signals(-code).name}" if code < 0 else f"exited with status {code}"
    )


def stop_children(children: list[Child]) -> list[str]:
    """Stop every running child, one after the other and the sim first; the names of those that
    needed SIGKILL.

    With the sim gone no sample (and, on simulation time, no drive tick) is in flight, so the
    others are stopped idle: a signal during a busy rclpy message take can end a node with a
    RuntimeError instead of a clean exit. One at a time, because Fast DDS 2.14 can livelock a
    node deleting its participant while a peer's endpoints go away: the deletion spins holding
    the lock that the discovery callback for the peer's removal needs to finish (seen in gdb, a
    node tearing down while another did; node_main's deadline then ends it with status 1).
    """
    killed = []
    first = [c for c in children if c.name == NODES[0][0]]
    for stage in ([c] for c in first + [c for c in children if c not in first]):
        running = [c for c in stage if c.process.poll() is None]
        for c in running:
            if _rclpy_handles_signals(c.process.pid):
                c.process.send_signal(signal.SIGINT)
            else:
                c.stopped = True
                c.process.send_signal(signal.SIGTERM)
        _wait(running)
        # a SIGINT that lands while a node is still setting up rclpy can be lost; rclpy handles
        # SIGTERM too
        late = [c for c in running if c.process.poll() is None]
        for c in late:
            if not c.stopped and _catches(c.process.pid, signal.SIGUSR1):
                what = f"{c.name} did not stop within {_STOP_GRACE_S:g} s of SIGINT"
                print(
                    f"conveyor-twin up: {what}; the stacks of its threads follow",
                    file=sys.stderr,
                    flush=True,
                )
                c.process.send_signal(signal.SIGUSR1)  # dumped in its handler, before SIGTERM's
            c.stopped = True
            c.process.send_signal(signal.SIGTERM)
        _wait(late)
        for c in late:
            if c.process.poll() is None:
                c.process.kill()
                c.process.wait()
                killed.append(c.name)
    return killed


def _wait(children: list[Child]) -> None:
    deadline = time.monotonic() + _STOP_GRACE_S
    while any(c.process.poll() is None for c in children) and time.monotonic() < deadline:
        time.sleep(0.05)
