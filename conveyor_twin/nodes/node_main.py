"""The one ``main()`` of the twin's nodes: parameters checked before rclpy, one-line errors, spin, shutdown.

rcl reports a bad parameters file with a multi-line log and a traceback, and rclpy refuses a wrongly
typed override with one. So each node's section of the shipped file and of every ``--params-file`` is
validated with the ParamSpec validator (plus the node's own combination check) before
``rclpy.init``; the shipped values become the declared defaults, so a node started without arguments
runs with config/conveyor_twin.yaml. Any :class:`ConfigError` becomes ``<node>: error: <message>`` on
stderr and exit status 2.

A node module uses it as::

    def main(args=None):
        node_main.run(NODE_NAME, MY_PARAMS, MyNode, args, check=my_combination_check)

where ``MyNode(defaults)`` declares ``node_main.with_defaults(MY_PARAMS, defaults)``.
"""
from __future__ import annotations

import dataclasses
import sys
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, NoReturn, Sequence

from conveyor_twin.errors import ConfigError
from conveyor_twin.params.spec import ParamSpec, default_params_path, load_params_file, validate

#: rclpy-owned parameters a parameters file may set for any node
ROS_OWNED = ("use_sim_time",)

#: ``check(validated_values)`` raises ConfigError for a combination the single-value ranges let through
Check = Callable[[Mapping[str, Any]], object]


def params_files(argv: Sequence[str]) -> list[str]:
    """The ``--params-file`` arguments inside ``--ros-args`` sections of ``argv``."""
    files, in_ros, it = [], False, iter(argv)
    for token in it:
        if token == "--ros-args":
            in_ros = True
        elif token == "--":
            in_ros = False
        elif in_ros and token == "--params-file":
            files.append(next(it, ""))
    return files


def file_values(path: str | Path, node_name: str, specs: Iterable[ParamSpec],
                check: Check | None = None) -> dict[str, Any]:
    """The validated values a parameters file sets for ``node_name`` (rclpy-owned ones left out)."""
    where = f"{Path(path).name}: "
    values = {k: v for k, v in load_params_file(path, node_name).items() if k not in ROS_OWNED}
    validated = validate(specs, values, where=where)
    if check is not None:
        try:
            check(validated)
        except ConfigError as exc:
            raise ConfigError(where + str(exc)) from None
    return {k: validated[k] for k in values}


def shipped_defaults(node_name: str, specs: Iterable[ParamSpec], check: Check | None = None) -> dict[str, Any]:
    """The node's values in the shipped parameters file ({} when none is installed)."""
    try:
        path = default_params_path()
    except ConfigError:
        return {}  # no shipped file installed: the ParamSpec defaults are the same values
    return file_values(path, node_name, specs, check)


def with_defaults(specs: Iterable[ParamSpec], defaults: Mapping[str, Any] | None) -> list[ParamSpec]:
    """``specs`` with their defaults replaced by ``defaults`` where given."""
    defaults = defaults or {}
    return [dataclasses.replace(s, default=defaults[s.name]) if s.name in defaults else s for s in specs]


def fail(node_name: str, message: str) -> NoReturn:
    print(f"{node_name}: error: {message}", file=sys.stderr)
    sys.exit(2)


def run(node_name: str, specs: Sequence[ParamSpec], make_node: Callable[[dict[str, Any]], Any],
        args: Sequence[str] | None = None, check: Check | None = None) -> None:
    """Check parameters, ``rclpy.init``, spin ``make_node(shipped_defaults)``, shut down cleanly."""
    import rclpy
    from rclpy.executors import ExternalShutdownException

    argv = sys.argv if args is None else args
    try:
        defaults = shipped_defaults(node_name, specs, check)
        for path in params_files(argv):
            file_values(path, node_name, specs, check)
    except ConfigError as exc:
        fail(node_name, str(exc))
    try:
        rclpy.init(args=args)
    except RuntimeError as exc:  # rclpy's RCLError, e.g. a parameters file rcl cannot parse
        fail(node_name, str(exc).splitlines()[0])
    node = None
    try:
        node = make_node(defaults)
        rclpy.spin(node)
    except ConfigError as exc:
        fail(node_name, str(exc))
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:
        # A shutdown by signal (SIGTERM, SIGINT) can race a message take inside rclpy and surface as
        # a RuntimeError from spin (seen under load; cf. ros/joint_state_publisher#117): the node is
        # stopping anyway. With the context still up it is a real error and keeps its traceback.
        if rclpy.ok():
            raise
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
