"""conveyor-twin up: the whole twin (sim, drive, analysis, visualisation), one process a node, as ros2 launch would.

sim_node publishes /clock; the other nodes run with use_sim_time. Ctrl-C, SIGTERM or --duration stop
all nodes, sim_node first: SIGINT, as ros2 launch sends, to a node whose rclpy is up; SIGTERM to one
still starting (a SIGINT there is a KeyboardInterrupt traceback from the middle of its imports);
SIGKILL for one that hangs. A node that ends on its own stops the twin. The exit status is 0 only if every node
ended cleanly.
"""
from __future__ import annotations

import importlib.util
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass

from conveyor_twin import lifetime
from conveyor_twin.cli import dds_scope
from conveyor_twin.cli.common import positive_float

#: the scenario `up` plays without --scenario or --idle (under config/scenarios/)
DEMO = "demo.yaml"
#: (executable module under conveyor_twin.nodes, runs on simulation time)
NODES = (("sim_node", False), ("drive_node", True), ("analysis_node", True), ("viz_node", True))
_POLL_S = 0.2
#: how long a node may take to stop
_STOP_GRACE_S = 10.0

_HINTS = """\
talk to it from another shell (same ROS_DOMAIN_ID={domain}):
  conveyor-twin start                        run the drive
  conveyor-twin set-frequency 50.9           frequency setpoint, Hz (--unit rad_s: synchronous speed)
  conveyor-twin stop                         ramp the drive down to standstill
  conveyor-twin reset-fault                  clear a drive fault
  conveyor-twin set-feed-mass 2.0            feed mass, kg
  conveyor-twin status [--watch]             time, real-time factor, drive, speeds, amplitude, transport
Ctrl-C stops the twin."""


def add_parser(sub) -> None:
    p = sub.add_parser("up", help="run the whole twin (sim, drive, analysis, visualisation)",
                       description=__doc__.splitlines()[0].split(": ", 1)[1])
    p.add_argument("--duration", type=positive_float, metavar="S", help="stop after S wall seconds")
    p.add_argument("--params", metavar="FILE", help="ROS 2 parameters file for all nodes (default: the shipped one)")
    p.add_argument("--rerun", metavar="MODE", help="viz_node's rerun_mode (spawn, serve, connect[=URL], "
                                                   "save=PATH[,overwrite], off; comma-separated)")
    p.add_argument("--no-viz", action="store_true", help="do not start the visualisation node")
    start = p.add_mutually_exclusive_group()
    start.add_argument("--scenario", metavar="FILE",
                       help="play this scenario file on the live twin (default: the shipped demo, "
                            f"config/scenarios/{DEMO})")
    start.add_argument("--idle", action="store_true",
                       help="start at rest with the drive stopped and play nothing")
    p.add_argument("--network", action="store_true",
                   help="let DDS use the network as the environment says (default: this host only, sockets on "
                        "127.0.0.1, unless ROS_AUTOMATIC_DISCOVERY_RANGE or a Fast DDS profile is set)")
    p.set_defaults(run=run)


@dataclass
class _Child:
    name: str
    process: subprocess.Popen
    stopped: bool = False  # stopped while still starting (SIGTERM's default action ends it)

    @property
    def clean(self) -> bool:
        code = self.process.returncode
        return code == 0 or (self.stopped and code == -signal.SIGTERM)


def _rclpy_handles_signals(pid: int) -> bool:
    """Whether the process catches SIGTERM: rclpy.init installs that handler, Python alone does not."""
    try:
        with open(f"/proc/{pid}/status") as f:
            caught = next(int(line.split()[1], 16) for line in f if line.startswith("SigCgt:"))
    except (OSError, StopIteration, ValueError):
        return True  # no /proc: assume a running node
    return bool(caught & (1 << (signal.SIGTERM - 1)))


def _yaml_string(text: str) -> str:
    """A -p value rcl reads as a string (a bare 'off' would be YAML's false)."""
    return "'" + text.replace("'", "''") + "'"


def node_command(name: str, sim_time: bool, params: str | None, rerun: str | None,
                 overlay: str | None = None) -> list[str]:
    cmd = [sys.executable, "-m", f"conveyor_twin.nodes.{name}", "--ros-args"]
    if params is not None:
        cmd += ["--params-file", params]
    if overlay is not None and name != "viz_node":
        cmd += ["--params-file", overlay]
    if sim_time:
        cmd += ["-p", "use_sim_time:=true"]
    if name == "viz_node" and rerun is not None:
        cmd += ["-p", f"rerun_mode:={_yaml_string(rerun)}"]
    return cmd


def _exit_text(code: int) -> str:
    return f"was killed by {signal.Signals(-code).name}" if code < 0 else f"exited with status {code}"


def _stop(children: list[_Child]) -> list[str]:
    """Stop every running child, the sim first; the names of those that needed SIGKILL.

    With the sim gone no sample (and, on simulation time, no drive tick) is in flight, so the
    others are stopped idle: a signal during a busy rclpy message take can end a node with a
    RuntimeError instead of a clean exit.
    """
    killed = []
    first = [c for c in children if c.name == NODES[0][0]]
    for stage in (first, [c for c in children if c not in first]):
        running = [c for c in stage if c.process.poll() is None]
        for c in running:
            if _rclpy_handles_signals(c.process.pid):
                c.process.send_signal(signal.SIGINT)
            else:
                c.stopped = True
                c.process.send_signal(signal.SIGTERM)
        _wait(running)
        # a SIGINT that lands while a node is still setting up rclpy can be lost; rclpy handles SIGTERM too
        late = [c for c in running if c.process.poll() is None]
        for c in late:
            c.stopped = True
            c.process.send_signal(signal.SIGTERM)
        _wait(late)
        for c in late:
            if c.process.poll() is None:
                c.process.kill()
                c.process.wait()
                killed.append(c.name)
    return killed


def _wait(children: list[_Child]) -> None:
    deadline = time.monotonic() + _STOP_GRACE_S
    while any(c.process.poll() is None for c in children) and time.monotonic() < deadline:
        time.sleep(0.05)


def run(args) -> int:
    if args.params is not None and not os.path.isfile(args.params):
        print(f"conveyor-twin up: error: parameters file '{args.params}' not found", file=sys.stderr)
        return 2
    params = os.path.abspath(args.params) if args.params is not None else None
    from conveyor_twin.cli.up_scenario import prepare_scenario

    staged = None if args.idle else prepare_scenario(args.scenario, params)
    stop_requested: list[str] = []

    def on_signal(signum, frame):
        stop_requested.append(signal.Signals(signum).name)

    previous = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    children: list[_Child] = []
    env, dds_note = dds_scope.node_environment(os.environ, args.network, dds_scope.shipped_profile())
    failed = None
    killed: list[str] = []
    try:
        for name, sim_time in NODES:
            if name == "viz_node" and args.no_viz:
                continue
            if importlib.util.find_spec(f"conveyor_twin.nodes.{name}") is None:
                print(f"conveyor-twin up: {name} is not built (no conveyor_twin.nodes.{name}); starting without it",
                      file=sys.stderr)
                continue
            overlay = staged.overlay if staged is not None else None
            # own process group (Ctrl-C is ours to pass on, sim first); ends with this process
            process = subprocess.Popen(
                lifetime.command(node_command(name, sim_time, params, args.rerun, overlay), new_group=True),
                env=env)
            children.append(_Child(name, process))
        print(f"conveyor-twin up: started {', '.join(f'{c.name} (pid {c.process.pid})' for c in children)}")
        print(dds_note)
        print(_HINTS.format(domain=os.environ.get("ROS_DOMAIN_ID", "0")), flush=True)
        if staged is not None:
            staged.play()
        deadline = None if args.duration is None else time.monotonic() + args.duration
        while not stop_requested and failed is None:
            if deadline is not None and time.monotonic() >= deadline:
                break
            failed = next((c for c in children if c.process.poll() is not None), None)
            time.sleep(_POLL_S)
        if failed is not None:
            print(f"conveyor-twin up: error: {failed.name} {_exit_text(failed.process.returncode)}; "
                  "stopping the twin", file=sys.stderr)
        if staged is not None:
            staged.stop()
        killed = _stop(children)
    finally:
        if staged is not None:
            staged.stop()
        _stop(children)  # also after an unexpected error: never leave a node running
        for s, handler in previous.items():
            signal.signal(s, handler)
    for name in killed:
        print(f"conveyor-twin up: {name} did not stop and was killed", file=sys.stderr)
    bad = [f"{c.name} ({c.process.returncode})" for c in children if not c.clean]
    if bad:
        print(f"conveyor-twin up: error: nodes that did not end cleanly: {', '.join(bad)}", file=sys.stderr)
    if bad or failed is not None:
        return 1
    print("conveyor-twin up: all nodes stopped")
    return 0
