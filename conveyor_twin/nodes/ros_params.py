"""ParamSpec -> rclpy parameters: declare with descriptors, validate changes in one place."""

from __future__ import annotations

from typing import Any, Callable, Iterable, Mapping

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    ParameterType,
    SetParametersResult,
)
from rclpy.node import Node

from conveyor_twin.errors import ConfigError
from conveyor_twin.params.files import ROS_OWNED
from conveyor_twin.params.spec import ParamSpec, known_names, validate_value

_ROS_TYPES = {
    float: ParameterType.PARAMETER_DOUBLE,
    int: ParameterType.PARAMETER_INTEGER,
    bool: ParameterType.PARAMETER_BOOL,
    str: ParameterType.PARAMETER_STRING,
    list: ParameterType.PARAMETER_DOUBLE_ARRAY,
}


def _from_ros(spec: ParamSpec, value: Any) -> Any:
    """rclpy hands an empty YAML list over untyped (None) and arrays as array('d'). Any other
    value is passed on as it came, for the validator to refuse by its type (a string array set
    with `ros2 param set`, say)."""
    if spec.kind is list:
        if value is None:
            return []
        if isinstance(value, (list, tuple)) or hasattr(value, "typecode"):
            return list(value)
    return value


def descriptor(spec: ParamSpec) -> ParameterDescriptor:
    """The spec as rclpy sees it: type, description, read-only and the range (what describe
    shows)."""
    d = ParameterDescriptor(
        name=spec.name,
        type=_ROS_TYPES[spec.kind],
        description=spec.description + (f" [{spec.symbol}]" if spec.symbol else ""),
        additional_constraints=f"allowed: {spec.allowed()}",
        read_only=not spec.dynamic,
    )
    if spec.kind is float and spec.minimum is not None and spec.maximum is not None:
        d.floating_point_range = [
            FloatingPointRange(from_value=float(spec.minimum), to_value=float(spec.maximum))
        ]
    elif spec.kind is int and spec.minimum is not None and spec.maximum is not None:
        d.integer_range = [
            IntegerRange(from_value=int(spec.minimum), to_value=int(spec.maximum), step=1)
        ]
    return d


def declare_and_read(node: Node, specs: Iterable[ParamSpec]) -> dict[str, Any]:
    """Declare every spec on ``node`` and return the validated values.

    Raises :class:`ConfigError` naming the first bad value (e.g. from a ``--params-file``).
    """
    # rclpy would refuse an override outside the descriptor's range with a traceback of its own;
    # each override (what rcl made of the params files and -p, by its own rules) is judged by the
    # ParamSpec validator first, so the message is one line naming the value and what is allowed.
    overrides = getattr(node, "_parameter_overrides", {})
    values: dict[str, Any] = {}
    for spec in specs:
        if spec.name in overrides:
            validate_value(spec, _from_ros(spec, overrides[spec.name].value))
        try:
            param = node.declare_parameter(spec.name, spec.default, descriptor(spec))
        except Exception as exc:  # noqa: BLE001 - rclpy raises several types for a wrongly typed override
            raise ConfigError(
                f"parameter '{spec.name}': {exc}; allowed: {spec.allowed()}"
            ) from None
        values[spec.name] = validate_value(spec, _from_ros(spec, param.value))
    return values


def refusal(node_fqn: str, by_name: Mapping[str, ParamSpec], params) -> str | None:
    """Why a set-parameters request is refused (one line naming the parameter), or None."""
    for p in params:
        spec = by_name.get(p.name)
        if spec is None:
            if p.name in ROS_OWNED:
                continue
            return (
                f"parameter '{p.name}' is not a parameter of {node_fqn}; "
                f"{known_names(p.name, by_name)}"
            )
        if not spec.dynamic:
            return f"parameter '{p.name}' cannot change while the node runs (read-only)"
        try:
            validate_value(spec, _from_ros(spec, p.value))
        except ConfigError as exc:
            return str(exc)
    return None


def on_change(
    node: Node, specs: Iterable[ParamSpec], apply: Callable[[Mapping[str, Any]], None]
) -> None:
    """Judge every set-parameters request with the ParamSpec validator, then ``apply(changes)``.

    ``apply`` may raise :class:`ConfigError` to refuse a combination; its message is the reason.
    """
    by_name = {s.name: s for s in specs}
    rclpy_set = node.set_parameters_atomically

    # The parameter services call this method. rclpy itself would judge the range first (with a
    # reason that does not say what is allowed) and refuse an undeclared name by raising an
    # exception that names no parameter; so the request is judged here, before rclpy sees it.
    def set_parameters_atomically(params):
        reason = refusal(node.get_fully_qualified_name(), by_name, params)
        if reason is not None:
            return SetParametersResult(successful=False, reason=reason)
        return rclpy_set(params)

    node.set_parameters_atomically = set_parameters_atomically

    def callback(params) -> SetParametersResult:
        changes = {
            p.name: validate_value(by_name[p.name], _from_ros(by_name[p.name], p.value))
            for p in params
            if p.name in by_name
        }
        if changes:
            try:
                apply(changes)
            except ConfigError as exc:
                return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    node.add_on_set_parameters_callback(callback)
