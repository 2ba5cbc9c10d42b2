"""conveyor-twin up: the whole twin (sim, drive, analysis, visualisation), one process a node,
as ros2 launch would.

sim_node publishes /clock; the other nodes run with use_sim_time. With ``--namespace NS`` every
node runs in NS and the twin's clock is /NS/clock (remapped for every node), so several twins share
a domain without sharing time; ``--port-offset N`` moves the twin's TCP ports (Modbus, Rerun) by N.
Ctrl-C, SIGTERM or --duration stop all nodes, sim_node first: SIGINT, as ros2 launch sends, to a
node whose rclpy is up; SIGTERM to one still starting (a SIGINT there is a KeyboardInterrupt
traceback from the middle of its imports); SIGKILL for one that hangs. A node that ends on its own
stops the twin. The exit status is 0 only if every node ended cleanly.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import shlex
import shutil
import signal
import subprocess
import sys
import time
from dataclasses import dataclass

from conveyor_twin import lifetime
from conveyor_twin.cli import dds_scope
from conveyor_twin.cli.common import positive_float, ros_namespace
from conveyor_twin.errors import ConfigError

#: the scenario `up` plays without --scenario or --idle (under config/scenarios/)
DEMO = "demo.yaml"
#: (executable module under conveyor_twin.nodes, runs on simulation time)
NODES = (("sim_node", False), ("drive_node", True), ("analysis_node", True), ("viz_node", True))
_POLL_S = 0.2
#: how long a node may take to stop
_STOP_GRACE_S = 10.0
#: how long ``up`` looks for a twin of the same name already on the graph: at least the first
#: figure (discovery takes a moment), up to the second while other nodes are still being
#: discovered (a busy graph on a loaded machine names its nodes over several seconds)
_GRAPH_LOOK_S = (2.0, 8.0)
#: the graph counts as discovered once no new node has appeared for this long
_GRAPH_SETTLED_S = 2.0
#: the twin's TCP ports, moved by --port-offset
PORT_PARAMS = {
    "drive_node": ("modbus_port",),
    "viz_node": ("serve_grpc_port", "serve_web_port", "spawn_port"),
}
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


def add_parser(sub) -> None:
    p = sub.add_parser(
        "up",
        help="run the whole twin (sim, drive, analysis, visualisation)",
        # the docstring's first paragraph; argparse joins its lines
        description=__doc__.split("\n\n", 1)[0].split(": ", 1)[1],
    )
    p.add_argument(
        "--duration", type=positive_float, metavar="S", help="stop after S wall seconds"
    )
    p.add_argument(
        "--params",
        metavar="FILE",
        help="ROS 2 parameters file for all nodes (default: the shipped one)",
    )
    p.add_argument(
        "--rerun",
        metavar="MODE",
        help="viz_node's rerun_mode (spawn, serve, connect[=URL], "
        "save=PATH[,overwrite], off; comma-separated)",
    )
    p.add_argument("--no-viz", action="store_true", help="do not start the visualisation node")
    start = p.add_mutually_exclusive_group()
    start.add_argument(
        "--scenario",
        metavar="FILE",
        help="play this scenario file on the live twin (default: the shipped demo, "
        f"config/scenarios/{DEMO})",
    )
    start.add_argument(
        "--idle", action="store_true", help="start at rest with the drive stopped and play nothing"
    )
    p.add_argument(
        "--network",
        action="store_true",
        help="let DDS use the network as the environment says (default: this host only, sockets "
        "on 127.0.0.1, unless ROS_AUTOMATIC_DISCOVERY_RANGE or a Fast DDS profile is set)",
    )
    p.add_argument(
        "--namespace",
        type=ros_namespace,
        default="",
        metavar="NS",
        help="run the twin in namespace NS, with its own clock /NS/clock (default: the root)",
    )
    p.add_argument(
        "--port-offset",
        type=int,
        default=0,
        metavar="N",
        help="add N to every TCP port of the twin (drive_node's modbus_port, viz_node's "
        "serve_grpc_port, serve_web_port, spawn_port), so that several twins can serve at "
        "once (default 0)",
    )
    p.add_argument(
        "--ros-args",
        dest="ros_args",
        nargs=argparse.REMAINDER,
        default=[],
        metavar="ARGS",
        help="the rest of the command line goes to every node, after up's own --ros-args",
    )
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
    """Whether the process catches SIGTERM: rclpy.init installs that handler, Python alone does
    not."""
    try:
        with open(f"/proc/{pid}/status") as f:
            caught = next(int(line.split()[1], 16) for line in f if line.startswith("SigCgt:"))
    except (OSError, StopIteration, ValueError):
        return True  # no /proc: assume a running node
    return bool(caught & (1 << (signal.SIGTERM - 1)))


def _yaml_string(text: str) -> str:
    """A -p value rcl reads as a string (a bare 'off' would be YAML's false)."""
    return "'" + text.replace("'", "''") + "'"


def node_command(
    name: str,
    sim_time: bool,
    params: str | None,
    rerun: str | None,
    namespace: str = "",
    ports: dict[str, int] | None = None,
    ros_args: list[str] | None = None,
    overlay: str | None = None,
) -> list[str]:
    from conveyor_twin.nodes.interface import namespace_remaps

    cmd = [
        sys.executable,
        "-m",
        f"conveyor_twin.nodes.{name}",
        "--ros-args",
        *namespace_remaps(namespace),
    ]
    if params is not None:
        cmd += ["--params-file", params]
    if overlay is not None and name != "viz_node":
        cmd += ["--params-file", overlay]
    if sim_time:
        cmd += ["-p", "use_sim_time:=true"]
    if name == "viz_node" and rerun is not None:
        cmd += ["-p", f"rerun_mode:={_yaml_string(rerun)}"]
    for parameter, port in (ports or {}).items():
        cmd += ["-p", f"{parameter}:={port}"]
    cmd += ros_args or []
    return cmd


def _exit_text(code: int) -> str:
    return (
        f"was killed by {signal.Signals(-code).name}" if code < 0 else f"exited with status {code}"
    )


def twin_ports(name: str, params: str | None, namespace: str, offset: int) -> dict[str, int]:
    """The node's TCP port parameters moved by ``offset`` ({} for offset 0: nothing to pass)."""
    if offset == 0 or name not in PORT_PARAMS:
        return {}
    from conveyor_twin.params.spec import load_node_params
    from conveyor_twin.params.twin import TWIN_PARAMS

    values = load_node_params(TWIN_PARAMS[name], name, params, namespace=namespace)
    ports = {p: values[p] + offset for p in PORT_PARAMS[name]}
    bad = {p: v for p, v in ports.items() if not 1 <= v <= 65535}
    if bad:
        raise ConfigError(
            f"--port-offset {offset} moves {', '.join(f'{p} to {v}' for p, v in bad.items())}; "
            "allowed: ports in [1, 65535]"
        )
    return ports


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
        # a SIGINT that lands while a node is still setting up rclpy can be lost; rclpy handles
        # SIGTERM too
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


def _nodes(args) -> list[tuple[str, bool]]:
    return [
        (name, sim_time) for name, sim_time in NODES if not (name == "viz_node" and args.no_viz)
    ]


def run(args) -> int:
    if args.params is not None and not os.path.isfile(args.params):
        print(
            f"conveyor-twin up: error: parameters file '{args.params}' not found", file=sys.stderr
        )
        return 2
    params = os.path.abspath(args.params) if args.params is not None else None
    ports = {}
    try:
        if params is not None:
            from conveyor_twin.params.twin import check_twin_file

            check_twin_file(params, args.namespace, [name for name, _ in _nodes(args)])
        for name, _ in _nodes(args):
            ports[name] = twin_ports(name, params, args.namespace, args.port_offset)
        from conveyor_twin.cli.up_scenario import prepare_scenario

        staged = None if args.idle else prepare_scenario(args.scenario, params, args.namespace)
    except ConfigError as exc:
        print(f"conveyor-twin up: error: {exc}", file=sys.stderr)
        return 2
    env, dds_note = dds_scope.node_environment(
        os.environ, args.network, dds_scope.shipped_profile()
    )
    user_environ = dict(os.environ)
    # up's own graph look-up and scenario player talk DDS as its nodes do
    os.environ.update(env)
    running = twin_on_graph(args.namespace)
    if running is not None:
        if staged is not None:
            staged.stop()
        print(
            f"conveyor-twin up: error: {running} is already on the graph (ROS_DOMAIN_ID="
            f"{os.environ.get('ROS_DOMAIN_ID', '0')}): start this twin in another namespace "
            "(--namespace NS) or stop that one",
            file=sys.stderr,
        )
        return 2
    stop_requested: list[str] = []

    def on_signal(signum, frame):
        stop_requested.append(signal.Signals(signum).name)

    previous = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    children: list[_Child] = []
    failed = None
    killed: list[str] = []
    try:
        for name, sim_time in _nodes(args):
            if importlib.util.find_spec(f"conveyor_twin.nodes.{name}") is None:
                print(
                    f"conveyor-twin up: {name} is not built (no conveyor_twin.nodes.{name}); "
                    "starting without it",
                    file=sys.stderr,
                )
                continue
            overlay = staged.overlay if staged is not None else None
            command = node_command(
                name,
                sim_time,
                params,
                args.rerun,
                args.namespace,
                ports[name],
                args.ros_args,
                overlay,
            )
            # own process group (Ctrl-C is ours to pass on, sim first); ends with this process
            process = subprocess.Popen(lifetime.command(command, new_group=True), env=env)
            children.append(_Child(name, process))
        print(
            "conveyor-twin up: started "
            f"{', '.join(f'{c.name} (pid {c.process.pid})' for c in children)}"
        )
        print(dds_note)
        print(hints(args.namespace, user_environ), flush=True)
        if staged is not None:
            staged.play()
        deadline = None if args.duration is None else time.monotonic() + args.duration
        while not stop_requested and failed is None:
            if deadline is not None and time.monotonic() >= deadline:
                break
            failed = next((c for c in children if c.process.poll() is not None), None)
            time.sleep(_POLL_S)
        if failed is not None:
            print(
                f"conveyor-twin up: error: {failed.name} {_exit_text(failed.process.returncode)}; "
                "stopping the twin",
                file=sys.stderr,
            )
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
        print(
            f"conveyor-twin up: error: nodes that did not end cleanly: {', '.join(bad)}",
            file=sys.stderr,
        )
    if bad or failed is not None:
        return 1
    print("conveyor-twin up: all nodes stopped")
    return 0
