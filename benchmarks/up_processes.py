"""The node processes of a `conveyor-twin up` a benchmark started, by node name (psutil), for
the CPU and memory each uses."""

from __future__ import annotations


def node_processes(up_pid: int, names) -> dict:
    """``{node name: psutil.Process}`` of the children of ``up_pid`` running those nodes."""
    import psutil

    found = {}
    for child in psutil.Process(up_pid).children():
        cmd = " ".join(child.cmdline())
        for name in names:
            if f"conveyor_twin.nodes.{name}" in cmd:
                found[name] = child
    return found
