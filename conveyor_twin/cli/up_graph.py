"""``conveyor-twin up`` and the ROS graph it joins: a twin of the same name already there, and
what a client in another shell needs to reach this one (the hints ``up`` prints)."""

from __future__ import annotations

import os
import shlex
import shutil
import sys
import time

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


def twin_on_graph(namespace: str) -> str | None:
    """The fully qualified name of a sim_node already on the graph in ``namespace``, or None."""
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
            minimum, maximum = _GRAPH_LOOK_S
            return (
                sim in names
                or (now - start >= minimum and now - changed >= _GRAPH_SETTLED_S)
                or now - start >= maximum
            )

        client.spin_until(decided, _GRAPH_LOOK_S[1] + 1.0)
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
