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
import signal
import subprocess
import sys
import time

from conveyor_twin import lifetime
from conveyor_twin.cli import dds_scope
from conveyor_twin.cli.common import positive_float, ros_namespace
from conveyor_twin.cli.up_children import Child, exit_text, stop_children
from conveyor_twin.cli.up_graph import TwinClaim, hints, twin_on_graph
from conveyor_twin.cli.up_nodes import (
    NODES,
    check_ports_free,
    listening_ports,
    node_command,
    node_values,
    twin_ports,
)
from conveyor_twin.cli.up_scenario import DEMO, prepare_scenario
from conveyor_twin.errors import ConfigError
from conveyor_twin.nodes import interface as I

_POLL_S = 0.2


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


def _nodes(args) -> list[tuple[str, bool]]:
    return [
        (name, sim_time) for name, sim_time in NODES if not (name == "viz_node" and args.no_viz)
    ]


def _check_viz(rerun: str | None, params: str | None, namespace: str):
    """viz_node's outputs as it will get them (spec, shipped file, ``params``, ``--rerun``),
    checked as the node checks them, so that a bad ``--rerun`` stops ``up`` before any node."""
    from conveyor_twin.viz.rerun_mode import check_viz_values, parse_mode

    values = node_values(I.VIZ_NODE, params, namespace)
    if rerun is not None:
        values["rerun_mode"] = rerun
    check_viz_values(values)
    return parse_mode(values["rerun_mode"])


def run(args) -> int:
    if args.params is not None and not os.path.isfile(args.params):
        why = "is a directory" if os.path.isdir(args.params) else "not found"
        print(f"conveyor-twin up: error: parameters file '{args.params}' {why}", file=sys.stderr)
        return 2
    params = os.path.abspath(args.params) if args.params is not None else None
    ports = {}
    staged = None
    try:
        if params is not None:
            from conveyor_twin.params.twin import check_twin_file

            # every node of the twin, started or not: a file for the whole twin (the shipped one)
            # has a viz_node section, which --no-viz leaves unused
            check_twin_file(params, args.namespace, [name for name, _ in NODES])
        for name, _ in _nodes(args):
            ports[name] = twin_ports(name, params, args.namespace, args.port_offset)
        viz_outputs = None
        if not args.no_viz:
            viz_outputs = _check_viz(args.rerun, params, args.namespace)
        elif args.rerun is not None:
            from conveyor_twin.viz.rerun_mode import parse_mode

            parse_mode(args.rerun)
        staged = None if args.idle else prepare_scenario(args.scenario, params, args.namespace)
        # a scenario's parameters may move or switch off the drive's Modbus server
        overlay = staged.overlay if staged is not None else None
        listening = listening_ports(viz_outputs, params, args.namespace, ports, overlay)
    except ConfigError as exc:
        if staged is not None:
            staged.stop()
        print(f"conveyor-twin up: error: {exc}", file=sys.stderr)
        return 2
    env, dds_note = dds_scope.node_environment(
        os.environ, args.network, dds_scope.shipped_profile()
    )
    user_environ = dict(os.environ)
    # up's own graph look-up and scenario player talk DDS as its nodes do
    os.environ.update(env)
    claim = TwinClaim(args.namespace, os.environ)
    holder = claim.claim()
    running = (
        I.fully_qualified(args.namespace, I.SIM_NODE)
        if holder is not None
        else twin_on_graph(args.namespace)
    )
    if running is not None:
        if staged is not None:
            staged.stop()
        claim.release()
        by = ""
        if holder is not None:  # -1: the holder had not written its pid yet
            who = f"conveyor-twin up pid {holder}" if holder > 0 else "another conveyor-twin up"
            by = f", run by {who} on this machine"
        print(
            f"conveyor-twin up: error: {running} is already on the graph (ROS_DOMAIN_ID="
            f"{os.environ.get('ROS_DOMAIN_ID', '0')}{by}): start this twin in another namespace "
            "(--namespace NS) or stop that one",
            file=sys.stderr,
        )
        return 2
    try:
        # after the look for a twin of this name: its ports are taken, and it is the better answer
        check_ports_free(listening)
    except ConfigError as exc:
        if staged is not None:
            staged.stop()
        claim.release()
        print(f"conveyor-twin up: error: {exc}", file=sys.stderr)
        return 2
    try:
        return _run_twin(args, env, params, ports, staged, dds_note, user_environ)
    finally:
        claim.release()


def _run_twin(args, env, params, ports, staged, dds_note, user_environ) -> int:
    stop_requested: list[str] = []

    def on_signal(signum, frame):
        stop_requested.append(signal.Signals(signum).name)

    previous = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    children: list[Child] = []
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
            children.append(Child(name, process))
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
                f"conveyor-twin up: error: {failed.name} {exit_text(failed.process.returncode)}; "
                "stopping the twin",
                file=sys.stderr,
            )
        if staged is not None:
            staged.stop()
        killed = stop_children(children)
    finally:
        if staged is not None:
            staged.stop()
        stop_children(children)  # also after an unexpected error: never leave a node running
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
