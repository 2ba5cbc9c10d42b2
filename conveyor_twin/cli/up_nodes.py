"""The nodes of a twin and the command line that starts each (``conveyor-twin up``).

launch/twin.launch.py starts the same :data:`NODES` on a ROS install.
"""

from __future__ import annotations

import sys

from conveyor_twin.errors import ConfigError

#: (executable module under conveyor_twin.nodes, follows /clock), the clock source first. Only the
#: drive needs /clock (its ramp ticks on simulation time); analysis and viz take the time their
#: samples carry, and a /clock subscription would wake them 100 times a second for nothing.
NODES = (("sim_node", False), ("drive_node", True), ("analysis_node", False), ("viz_node", False))
#: the twin's TCP ports, moved by --port-offset
PORT_PARAMS = {
    "drive_node": ("modbus_port",),
    "viz_node": ("serve_grpc_port", "serve_web_port", "spawn_port"),
}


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


def node_values(name: str, params: str | None, namespace: str, overlay: str | None = None) -> dict:
    """The node's parameter values as it will start with them: its spec, the shipped file,
    ``params``, then a scenario's ``overlay`` (as node_main reads them; ``--ros-args -p``
    overrides are the node's own)."""
    from conveyor_twin.nodes.node_main import file_values, shipped_defaults
    from conveyor_twin.params.twin import TWIN_PARAMS

    specs = TWIN_PARAMS[name]
    values = {s.name: s.default for s in specs}
    values.update(shipped_defaults(name, specs))
    for path in (params, overlay):
        if path is not None:
            values.update(file_values(path, name, specs, namespace=namespace))
    return values


def listening_ports(
    viz_outputs,
    params: str | None,
    namespace: str,
    ports: dict[str, dict[str, int]],
    overlay: str | None = None,
) -> list[tuple[str, str, str, int]]:
    """(node, parameter, host, port) of every TCP port the twin's nodes will open a server on:
    the drive's Modbus server if enabled, the viewer's serve ports per ``viz_outputs`` (None: no
    viz_node); ``ports``: the --port-offset moves (:func:`twin_ports`)."""
    drive = {
        **node_values("drive_node", params, namespace, overlay),
        **ports.get("drive_node", {}),
    }
    out = []
    if drive["modbus_enabled"]:
        out.append(
            ("drive_node", "modbus_port", drive["modbus_bind_address"], drive["modbus_port"])
        )
    if viz_outputs is not None:
        # the overlay is not the viewer's (node_command passes it to the other nodes only)
        viz = {**node_values("viz_node", params, namespace), **ports.get("viz_node", {})}
        # spawn_port is not checked: a viewer already listening there is reused (viz/sinks.py)
        names = ("serve_grpc_port", "serve_web_port") if viz_outputs.serve else ()
        out += [("viz_node", n, viz["bind_host"], viz[n]) for n in names]
    return out


def check_ports_free(listening: list[tuple[str, str, str, int]]) -> None:
    """ConfigError naming the first port another program already listens on (a bind attempt, as
    the node's server makes it): refused before any node starts, not by the node after the rest
    are up."""
    import errno

    from conveyor_twin.tcp_ports import bind_refusal

    for node, name, host, port in listening:
        exc = bind_refusal(host, port)
        # anything else wrong with the address is said by the node's own start
        if exc is not None and exc.errno == errno.EADDRINUSE:
            raise ConfigError(
                f"{node}'s {name} {host}:{port} is in use (another twin or program listens "
                "there); give --port-offset N or stop that one"
            )
