"""``conveyor-twin up`` and the ROS graph it joins: a twin of the same name already there, and
what a client in another shell needs to reach this one (the hints ``up`` prints).

Two looks for a twin of the same name. On this machine, every ``up`` holds a lock named after its
domain and namespace for as long as it runs: certain and at once, and the kernel drops it with the
process. For a twin elsewhere on the graph (another host, or a sim_node started without ``up``),
``up`` watches the graph's node names for a few seconds: discovery has no end marker, so that look
can miss a twin on a machine too loaded to answer in time.
"""

from __future__ import annotations

import fcntl
import os
import shlex
import shutil
import sys
import tempfile
import time
from pathlib import Path

#: how long ``up`` looks for a twin of the same name already on the graph: at least the first
#: figure (discovery takes a moment), up to the second while other nodes are still being
#: discovered (a busy graph on a loaded machine names its nodes over several seconds)
_GRAPH_LOOK_S = (2.0, 8.0)
#: the graph counts as discovered once no new node has appeared for this long
_GRAPH_SETTLED_S = 2.0
#: the environment a client needs to find this twin
_GRAPH_ENV = (
    "ROS_DOMAIN_ID",
    "ROS_AUTOMATIC_DISCOVERY_RANGE",
    "ROS_STATIC_PEERS",
    "RMW_IMPLEMENTATION",
)

#: (command, what it does): each line pastes into a shell as it is
_HINTS = (
    ("conveyor-twin start", "run the drive"),
    (
        "conveyor-twin set-frequency 50.9",
        "frequency setpoint, Hz (--unit rad_s: synchronous speed)",
    ),
    ("conveyor-twin stop", "ramp the drive down to standstill (reset-fault clears a fault)"),
    ("conveyor-twin set-feed-mass 2.0", "feed mass, kg"),
    ("conveyor-twin pause", "hold simulation time (resume, step [--duration S], reset)"),
    ("conveyor-twin set-rtf 1.0", "real-time factor (0: as fast as possible)"),
    ("conveyor-twin param list sim_node", "parameters (param get|set|describe NODE NAME [VALUE])"),
    ("conveyor-twin status --json", "time, real-time factor, drive, speeds, amplitude (--watch)"),
    ("conveyor-twin record --out twin_bag --duration 10", "record the topics to a rosbag2 (MCAP)"),
)


class TwinClaim:
    """This machine's lock on one twin name (domain and namespace), held while ``up`` runs.

    ``claim()`` returns None once the lock is held, or the pid of the ``up`` that holds it. With
    discovery off (``ROS_AUTOMATIC_DISCOVERY_RANGE=OFF``) twins on one host do not meet, so there
    is nothing to claim; a lock directory this user cannot write leaves the graph look alone."""

    def __init__(self, namespace: str, environ) -> None:
        self._file = None
        self._off = environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE", "").upper() == "OFF"
        name = f"domain-{environ.get('ROS_DOMAIN_ID', '') or '0'}{namespace.replace('/', '-')}"
        self.path = Path(tempfile.gettempdir()) / "conveyor-twin" / f"{name}.lock"

    def claim(self) -> int | None:
        if self._off:
            return None
        try:
            self.path.parent.mkdir(mode=0o1777, exist_ok=True)
            handle = open(self.path, "a+")
        except OSError:
            return None
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            handle.seek(0)
            holder = handle.read().strip()
            handle.close()
            return int(holder) if holder.isdigit() else -1
        handle.truncate(0)
        handle.write(f"{os.getpid()}\n")
        handle.flush()
        self._file = handle
        return None

    def release(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None


def twin_on_graph(namespace: str, look_s: tuple[float, float] = _GRAPH_LOOK_S) -> str | None:
    """The fully qualified name of a sim_node already on the graph in ``namespace``, or None.

    ``look_s``: (at least, at most) seconds to look."""
    from conveyor_twin.nodes import interface as I
    from conveyor_twin.nodes.client import session

    with session(namespace, name="conveyor_twin_up") as client:
        sim = client.fqn(I.SIM_NODE)
        start = time.monotonic()
        seen, changed = client.node_names(), start

        def decided() -> bool:
            nonlocal seen, changed
            names, now = client.node_names(), time.monotonic()
            if names != seen:
                seen, changed = names, now
            minimum, maximum = look_s
            return (
                sim in names
                or (now - start >= minimum and now - changed >= _GRAPH_SETTLED_S)
                or now - start >= maximum
            )

        client.spin_until(decided, look_s[1] + 1.0)
        return sim if sim in client.node_names() else None


def hints(namespace: str, environ=None) -> str:
    """What to paste into another shell: the graph's environment (the user's, ``environ``) and the
    namespace spelled out."""
    environ = os.environ if environ is None else environ
    env = {k: environ[k] for k in _GRAPH_ENV if environ.get(k)}
    env.setdefault("ROS_DOMAIN_ID", "0")
    ns = f" --namespace {namespace}" if namespace else ""
    # the command as this shell found it: a venv's console script may not be on a new shell's PATH
    prog = (
        "conveyor-twin"
        if shutil.which("conveyor-twin")
        else f"{shlex.quote(sys.executable)} -m conveyor_twin.cli.main"
    )
    lines = [
        "talk to it from another shell (each line pastes as it is):",
        "  export " + " ".join(f"{k}={shlex.quote(v)}" for k, v in env.items()),
    ]
    lines += [
        f"  {command.replace('conveyor-twin', prog, 1) + ns:<56} # {what}"
        for command, what in _HINTS
    ]
    return "\n".join(lines + ["Ctrl-C stops the twin."])
