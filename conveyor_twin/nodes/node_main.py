"""The one ``main()`` of the twin's nodes: parameters checked before rclpy, one-line errors, spin,
shutdown.

rcl reports a bad parameters file with a multi-line log and a traceback, and rclpy refuses a
wrongly typed override with one. So what the shipped file and every ``--params-file`` set for
this node (by rcl's rules, for the node's name and namespace after ``-r __ns:=``/``__node:=``
remaps) is validated with the ParamSpec validator (plus the node's own combination check) before
``rclpy.init``, and a section for no node of the twin or an unknown parameter is refused; the
shipped values become the declared defaults, so a node started without arguments runs with
config/conveyor_twin.yaml. Any :class:`ConfigError` becomes ``<node>: error: <message>`` on stderr
and exit status 2.

A node module uses it as::

    def main(args=None):
        node_main.run(NODE_NAME, MY_PARAMS, MyNode, args, check=my_combination_check)

where ``MyNode(defaults)`` declares ``node_main.with_defaults(MY_PARAMS, defaults)``.
"""

from __future__ import annotations

import dataclasses
import faulthandler
import os
import signal
import sys
import warnings
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, NoReturn, Sequence

from conveyor_twin import lifetime
from conveyor_twin.errors import ConfigError
from conveyor_twin.params import files
from conveyor_twin.params.spec import ParamSpec, default_params_path, validate
from conveyor_twin.params.twin import parameter_names
from conveyor_twin.process_exit import skip_final_collection

#: ``check(validated_values)`` raises ConfigError for a combination the single-value ranges let
#: through
Check = Callable[[Mapping[str, Any]], object]


def _ros_args(argv: Sequence[str]) -> list[tuple[str, str]]:
    """(option, value) pairs inside the ``--ros-args`` sections of ``argv``."""
    pairs, in_ros, it = [], False, iter(argv)
    for token in it:
        if token == "--ros-args":
            in_ros = True
        elif token == "--":
            in_ros = False
        elif in_ros and token in ("--params-file", "-r", "--remap", "-p", "--param"):
            pairs.append((token, next(it, "")))
    return pairs


def params_files(argv: Sequence[str]) -> list[str]:
    """The ``--params-file`` arguments inside ``--ros-args`` sections of ``argv``."""
    return [value for option, value in _ros_args(argv) if option == "--params-file"]


def resolved_name(node_name: str, argv: Sequence[str]) -> tuple[str, str]:
    """(namespace, name) of the node after the ``__ns``/``__node`` remaps in ``argv``."""
    namespace, name = "", node_name
    for option, rule in _ros_args(argv):
        if option not in ("-r", "--remap") or ":=" not in rule:
            continue
        source, target = rule.split(":=", 1)
        node, _, source = source.rpartition(":")
        if node and node != node_name:
            continue  # a rule for another node
        if source == "__ns":
            namespace = target
        elif source in ("__node", "__name"):
            name = target
    return namespace, name


def file_values(
    path: str | Path,
    node_name: str,
    specs: Iterable[ParamSpec],
    check: Check | None = None,
    namespace: str = "",
) -> dict[str, Any]:
    """The validated values a parameters file sets for ``node_name`` in ``namespace``."""
    where = f"{Path(path).name}: "
    specs = list(specs)
    own = [s.name for s in specs]
    # a remapped name is a node of the twin too (its sections are found by that name)
    known = {**parameter_names(), node_name: own}
    values = files.values_for(path, files.node_fqn(namespace, node_name), own, known)
    validated = validate(specs, values, where=where)
    if check is not None:
        try:
            check(validated)
        except ConfigError as exc:
            raise ConfigError(where + str(exc)) from None
    return {k: validated[k] for k in values}


def shipped_defaults(
    node_name: str, specs: Iterable[ParamSpec], check: Check | None = None
) -> dict[str, Any]:
    """The node's values in the shipped parameters file ({} when none is installed).

    They are the node's defaults in every namespace: this file is read here, not handed to rcl
    (whose rules would give its root sections to root nodes only).
    """
    try:
        path = default_params_path()
    except ConfigError:
        return {}  # no shipped file installed: the ParamSpec defaults are the same values
    return file_values(path, node_name, specs, check)


def with_defaults(
    specs: Iterable[ParamSpec], defaults: Mapping[str, Any] | None
) -> list[ParamSpec]:
    """``specs`` with their defaults replaced by ``defaults`` where given."""
    defaults = defaults or {}
    return [
        dataclasses.replace(s, default=defaults[s.name]) if s.name in defaults else s
        for s in specs
    ]


#: how long a node may take to tear down (destroy its entities, leave DDS) before it ends anyway
TEARDOWN_DEADLINE_S = 20.0


def bound_teardown(deadline_s: float = TEARDOWN_DEADLINE_S) -> None:
    """End this process, with the stacks of its threads on stderr and exit status 1, if it is
    still here ``deadline_s`` from now.

    A drive_node whose parent was killed once spun at 94 % of a core for over an hour inside Fast
    DDS (``DomainParticipant::set_listener`` in ``rmw_fastrtps_shared_cpp::destroy_participant``,
    from ``destroy_node``): nobody was left to kill it. faulthandler's watchdog is a C thread, so
    it fires however the teardown hangs, in DDS or in the interpreter's exit.
    """
    faulthandler.dump_traceback_later(deadline_s, exit=True)


#: how rclpy's RuntimeWarning begins when rmw_fastrtps drops a service's answer (nodes/client.py,
#: RESEND_AFTER_S)
LOST_ANSWER = "failed to send response"


def log_lost_answers(logger) -> None:
    """Each answer rmw_fastrtps drops as one WARN line of ``logger`` instead of Python's two lines
    (rclpy's warning and its source line); other warnings are shown as before."""
    shown = warnings.showwarning

    def show(message, category, filename, lineno, file=None, line=None):
        if issubclass(category, RuntimeWarning) and str(message).startswith(LOST_ANSWER):
            logger.warning(
                f"a service's answer was lost ({message}): the client had not been matched yet; "
                "the twin's clients ask again or read the value back"
            )
        else:
            shown(message, category, filename, lineno, file, line)

    # every loss, not only the first from rclpy's line
    warnings.filterwarnings("always", message=LOST_ANSWER, category=RuntimeWarning)
    warnings.showwarning = show


def fail(node_name: str, message: str) -> NoReturn:
    print(f"{node_name}: error: {message}", file=sys.stderr)
    sys.exit(2)


def run(
    node_name: str,
    specs: Sequence[ParamSpec],
    make_node: Callable[[dict[str, Any]], Any],
    args: Sequence[str] | None = None,
    check: Check | None = None,
) -> None:
    """Check parameters, ``rclpy.init``, spin ``make_node(shipped_defaults)``, shut down
    cleanly."""
    import rclpy
    from rclpy.executors import ExternalShutdownException

    from conveyor_twin.nodes.executor import InlineExecutor

    skip_final_collection()
    parent = os.getppid()
    argv = sys.argv if args is None else args
    namespace, name = resolved_name(node_name, argv)
    try:
        defaults = shipped_defaults(node_name, specs, check)
        for path in params_files(argv):
            file_values(path, name, specs, check, namespace)
    except ConfigError as exc:
        fail(node_name, str(exc))
    # rclpy's SIGINT handler shuts the context down (spin then ends), then calls the Python handler
    # it found: the default one would also raise KeyboardInterrupt wherever the interpreter is,
    # even inside a finaliser ("Exception ignored in ... Future.__del__"). With this one, Ctrl-C
    # and `up`'s SIGINT end the node through the context alone.
    signal.signal(signal.SIGINT, lambda signum, frame: None)
    # SIGUSR1 writes the stacks of every thread to stderr, from the signal handler itself (no
    # Python code has to run, so also in a node hung inside rclpy or DDS); `up` asks for it when a
    # node does not stop
    faulthandler.register(signal.SIGUSR1, all_threads=True)
    try:
        rclpy.init(args=args)
    except RuntimeError as exc:  # rclpy's RCLError, e.g. a parameters file rcl cannot parse
        fail(node_name, str(exc).splitlines()[0])
    node = None
    executor = InlineExecutor()
    try:
        node = make_node(defaults)
        log_lost_answers(node.get_logger())
        executor.add_node(node)
        # a parent that died while rclpy was being set up can have its death signal lost there
        if not lifetime.orphaned(parent):
            executor.spin()
    except ConfigError as exc:
        fail(node_name, str(exc))
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:
        # A shutdown by signal (SIGTERM, SIGINT) can race a message take inside rclpy and surface
        # as a RuntimeError from spin (seen under load; cf. ros/joint_state_publisher#117): the
        # node is stopping anyway. With the context still up it is a real error and keeps its
        # traceback.
        if rclpy.ok():
            raise
    finally:
        bound_teardown()
        executor.shutdown()
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
