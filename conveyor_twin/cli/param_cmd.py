"""conveyor-twin param: list, get, set or describe a twin node's parameters, as ros2 param does."""

from __future__ import annotations

import json
import re
from typing import Any

from conveyor_twin.cli.client_session import add_client_command, refused, usage_error
from conveyor_twin.nodes.client import TwinClient

#: rcl_interfaces/ParameterType values -> the words ros2 param uses
_TYPE_NAMES = {
    1: "bool",
    2: "integer",
    3: "double",
    4: "string",
    5: "byte array",
    6: "bool array",
    7: "integer array",
    8: "double array",
    9: "string array",
}
_DOUBLE, _DOUBLE_ARRAY = 3, 8
#: how a user writes a double that is no finite number
_NOT_FINITE = re.compile(r"[+-]?(nan|inf|infinity)", re.IGNORECASE)
#: ParamSpec kind -> the declared type _typed widens integers for
_DECLARED_TYPES = {float: _DOUBLE, list: _DOUBLE_ARRAY}


def add_parser(sub) -> None:
    p = add_client_command(
        sub,
        "param",
        "list, get, set or describe a node's parameters (as ros2 param)",
        _param,
        "The twin nodes' parameters through their parameter services. VALUE is read as YAML "
        "(1.0 double, 2 integer, true bool, [1.0, 2.0] array, text string); an integer is taken "
        "as a double where the parameter is one.",
    )
    p.add_argument("verb", choices=("list", "get", "set", "describe"))
    p.add_argument(
        "node",
        metavar="NODE",
        help="node name (sim_node, drive_node, ...; relative to --namespace)",
    )
    p.add_argument("name", nargs="?", metavar="NAME", help="parameter name (get, set, describe)")
    p.add_argument("value", nargs="?", metavar="VALUE", help="new value (set)")


def twin_spec(node: str, name: str):
    """The ParamSpec of parameter ``name`` of the twin's node ``node`` (sim_node, /line2/sim_node,
    ...), or None for a node or name not of the twin."""
    from conveyor_twin.params.twin import TWIN_PARAMS

    specs = TWIN_PARAMS.get(node.rpartition("/")[2], ())
    return next((s for s in specs if s.name == name), None)


def spec_refusal(spec, value: Any) -> str | None:
    """Why the twin's node refuses ``value`` for ``spec``'s parameter, judged here as the node
    judges it, so that a bad value needs no running twin; None where the spec alone does not
    refuse it: a read-only parameter (the node says so first), a value allowed alone (the node
    may still refuse the combination)."""
    from conveyor_twin.errors import ConfigError
    from conveyor_twin.params.spec import validate_value

    if not spec.dynamic:
        return None
    try:
        validate_value(spec, value)
    except ConfigError as exc:
        return str(exc)
    return None


def _param(args, client: TwinClient) -> int:
    from conveyor_twin.nodes.names import node_name_error

    # first: rclpy would refuse the name of the node's parameter services with a traceback
    error = node_name_error(args.node, args.namespace)
    if error is not None:
        return usage_error(args, f"node name {args.node!r} is not valid: {error}")
    if args.verb == "list":
        if args.name is not None:
            return usage_error(args, "param list takes only NODE")
        for name in client.list_parameters(args.node):
            print(name)
        return 0
    if args.name is None:
        return usage_error(args, f"param {args.verb} needs NODE and NAME")
    if (args.verb == "set") != (args.value is not None):
        return usage_error(
            args,
            "param set needs NODE NAME VALUE"
            if args.verb == "set"
            else f"param {args.verb} takes NODE NAME only",
        )
    spec = twin_spec(args.node, args.name) if args.verb == "set" else None
    if spec is not None:
        reason = spec_refusal(spec, _typed(args.value, _DECLARED_TYPES.get(spec.kind, 0)))
        if reason is not None:
            return refused(args, reason)
    # rclpy answers an undeclared name with no descriptor at all (or one of type NOT_SET)
    descriptor = next(iter(client.describe_parameters(args.node, [args.name])), None)
    if descriptor is None or descriptor.type == 0:
        return refused(
            args,
            f"parameter '{args.name}' is not declared on {client.fqn(args.node)} "
            f"(see `conveyor-twin param list {args.node}`)",
        )
    if args.verb == "get":
        value = client.get_parameters(args.node, [args.name])[args.name]
        print(f"{args.name} = {_show(value)} ({_TYPE_NAMES.get(descriptor.type, '?')})")
        return 0
    if args.verb == "describe":
        print(describe_text(descriptor))
        return 0
    value = _typed(args.value, descriptor.type)
    result = client.set_parameter(args.node, args.name, value)
    if not result.successful:
        return refused(args, result.reason)
    print(f"{args.name} = {_show(value)} set on {client.fqn(args.node)}")
    return 0


def _typed(text: str, declared_type: int) -> Any:
    """VALUE as ros2 param reads it (YAML), an integer widened where a double is declared."""
    import yaml

    try:
        value = yaml.safe_load(text)
    except yaml.YAMLError:
        value = text
    if value is None:
        value = text
    if declared_type == _DOUBLE and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    if declared_type == _DOUBLE and isinstance(value, str) and _NOT_FINITE.fullmatch(value):
        return float(value)  # refused as not finite, not as a string (YAML spells them .nan)
    if declared_type == _DOUBLE_ARRAY and isinstance(value, list):
        return [float(v) if isinstance(v, int) and not isinstance(v, bool) else v for v in value]
    return value


def _show(value: Any) -> str:
    return json.dumps(value) if isinstance(value, (list, str)) else repr(value)


def describe_text(d) -> str:
    """A ParameterDescriptor in the layout of ``ros2 param describe``."""
    lines = [
        f"Parameter name: {d.name}",
        f"  Type: {_TYPE_NAMES.get(d.type, '?')}",
        f"  Description: {d.description}",
        "  Constraints:",
    ]
    if d.read_only:
        lines.append("    Read only: true")
    for r in d.floating_point_range:
        lines += [f"    Min value: {r.from_value!r}", f"    Max value: {r.to_value!r}"]
    for r in d.integer_range:
        lines += [f"    Min value: {r.from_value}", f"    Max value: {r.to_value}"]
    if d.additional_constraints:
        lines.append(f"    {d.additional_constraints}")
    return "\n".join(lines)
