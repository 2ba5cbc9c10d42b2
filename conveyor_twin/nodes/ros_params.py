"""ParamSpec -> rclpy parameters: declare with descriptors, validate changes in one place."""
from __future__ import annotations

from typing import Any, Callable, Iterable, Mapping

from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType,
                                SetParametersResult)
from rclpy.node import Node

from conveyor_twin.errors import ConfigError
from conveyor_twin.params.spec import ParamSpec, validate_value

_ROS_TYPES = {float: ParameterType.PARAMETER_DOUBLE, int: ParameterType.PARAMETER_INTEGER,
              bool: ParameterType.PARAMETER_BOOL, str: ParameterType.PARAMETER_STRING,
              list: ParameterType.PARAMETER_DOUBLE_ARRAY}


def _from_ros(spec: ParamSpec, value: Any) -> Any:
    """rclpy hands an empty YAML list over untyped (None) and arrays as array('d')."""
    if spec.kind is list:
        return [] if value is None else [float(v) for v in value]
    return value


def descriptor(spec: ParamSpec) -> ParameterDescriptor:
    d = ParameterDescriptor(name=spec.name, type=_ROS_TYPES[spec.kind],
                            description=spec.description + (f" [{spec.symbol}]" if spec.symbol else ""),
                            additional_constraints=f"allowed: {spec.allowed()}",
                            read_only=not spec.dynamic)
    # Ranges are checked by validate_value (which also refuses NaN); the descriptor ranges are
    # informative only, so that the refusal reason is always ours and names the value.
    if spec.kind is float and spec.minimum is not None and spec.maximum is not None:
        d.floating_point_range = [FloatingPointRange(from_value=float(spec.minimum), to_value=float(spec.maximum))]
    elif spec.kind is int and spec.minimum is not None and spec.maximum is not None:
        d.integer_range = [IntegerRange(from_value=int(spec.minimum), to_value=int(spec.maximum), step=1)]
    return d


def declare_and_read(node: Node, specs: Iterable[ParamSpec]) -> dict[str, Any]:
    """Declare every spec on ``node`` and return the validated values.

    Raises :class:`ConfigError` naming the first bad value (e.g. from a ``--params-file``).
    """
    values: dict[str, Any] = {}
    for spec in specs:
        d = descriptor(spec)
        # The range is left out at declaration: rclpy would reject an out-of-range override with a
        # traceback; validate_value below refuses it with a one-line message instead.
        d.floating_point_range = []
        d.integer_range = []
        try:
            param = node.declare_parameter(spec.name, spec.default, d)
        except Exception as exc:  # noqa: BLE001 - rclpy raises several types for a wrongly typed override
            raise ConfigError(f"parameter '{spec.name}': {exc}; allowed: {spec.allowed()}") from None
        values[spec.name] = validate_value(spec, _from_ros(spec, param.value))
    return values


def on_change(node: Node, specs: Iterable[ParamSpec],
              apply: Callable[[Mapping[str, Any]], None]) -> None:
    """Install a set-parameters callback: validate, refuse read-only ones, then ``apply(changes)``.

    ``apply`` may raise :class:`ConfigError` to refuse a combination; its message is the reason.
    """
    by_name = {s.name: s for s in specs}

    def callback(params) -> SetParametersResult:
        changes: dict[str, Any] = {}
        for p in params:
            spec = by_name.get(p.name)
            if spec is None:
                continue  # use_sim_time and other rclpy-owned parameters
            if not spec.dynamic:
                return SetParametersResult(successful=False,
                                           reason=f"parameter '{p.name}' cannot change while the node runs")
            try:
                changes[p.name] = validate_value(spec, _from_ros(spec, p.value))
            except ConfigError as exc:
                return SetParametersResult(successful=False, reason=str(exc))
        if changes:
            try:
                apply(changes)
            except ConfigError as exc:
                return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    node.add_on_set_parameters_callback(callback)
