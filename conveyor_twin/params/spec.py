"""Parameter descriptors and the one place where parameter values are validated.

Every node parameter is declared once as a :class:`ParamSpec` (in ``params/<node>.py``). The ROS
nodes turn the specs into ``ParameterDescriptor`` s; the CLI and the tests load the same YAML file
through :func:`load_params_file` (by rcl's rules: params/files.py). Both paths validate with
:func:`validate_value`, so a value is judged the same way whether it comes from a file, the command
line or ``ros2 param set``.
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping

from conveyor_twin.errors import ConfigError

_TYPE_NAMES = {float: "double", int: "integer", bool: "bool", str: "string", list: "double array"}


@dataclass(frozen=True)
class ParamSpec:
    """One parameter: name (with its unit), default, meaning and what is allowed."""

    name: str
    default: Any
    description: str
    minimum: float | None = None
    maximum: float | None = None
    choices: tuple | None = None
    #: may change while the node runs (through the parameter services)
    dynamic: bool = False
    #: the symbol of the paper's Table 1, where there is one
    symbol: str = ""

    @property
    def kind(self) -> type:
        return type(self.default)

    def allowed(self) -> str:
        """What is allowed, in words, for error messages and descriptors."""
        kind = _TYPE_NAMES[self.kind]
        if self.choices is not None:
            return f"one of {', '.join(repr(c) for c in self.choices)}"
        if self.minimum is not None and self.maximum is not None:
            return f"a finite {kind} in [{self.minimum:g}, {self.maximum:g}]"
        if self.minimum is not None:
            return f"a finite {kind} >= {self.minimum:g}"
        if self.maximum is not None:
            return f"a finite {kind} <= {self.maximum:g}"
        return f"a {kind}"


def _check_number(spec: ParamSpec, value: Any, where: str) -> None:
    if not math.isfinite(value):
        raise ConfigError(
            f"{where}parameter '{spec.name}' = {value!r} is not finite; allowed: {spec.allowed()}"
        )
    if spec.minimum is not None and value < spec.minimum:
        raise ConfigError(
            f"{where}parameter '{spec.name}' = {value!r} is below the minimum; allowed: "
            f"{spec.allowed()}"
        )
    if spec.maximum is not None and value > spec.maximum:
        raise ConfigError(
            f"{where}parameter '{spec.name}' = {value!r} is above the maximum; allowed: "
            f"{spec.allowed()}"
        )


def validate_value(spec: ParamSpec, value: Any, where: str = "") -> Any:
    """Return ``value`` if ``spec`` allows it, else raise :class:`ConfigError` naming both.

    Types are strict in the way rclpy is: an integer literal is refused for a double parameter
    (write ``71040.0``), and a bool is never taken for a number.
    """
    kind = spec.kind
    if kind is float:
        if isinstance(value, bool) or not isinstance(value, float):
            hint = (
                f" (write {float(value)!r}, not {value!r})"
                if isinstance(value, int) and not isinstance(value, bool)
                else ""
            )
            raise ConfigError(
                f"{where}parameter '{spec.name}' = {value!r} must be a double{hint}; allowed: "
                f"{spec.allowed()}"
            )
        _check_number(spec, value, where)
    elif kind is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(
                f"{where}parameter '{spec.name}' = {value!r} must be an integer; allowed: "
                f"{spec.allowed()}"
            )
        _check_number(spec, value, where)
    elif kind is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{where}parameter '{spec.name}' = {value!r} must be true or false")
    elif kind is str:
        if not isinstance(value, str):
            raise ConfigError(
                f"{where}parameter '{spec.name}' = {value!r} must be a string; allowed: "
                f"{spec.allowed()}"
            )
    elif kind is list:
        if not isinstance(value, (list, tuple)) or any(
            isinstance(v, bool) or not isinstance(v, float) for v in value
        ):
            raise ConfigError(
                f"{where}parameter '{spec.name}' = {value!r} must be a list of doubles"
            )
        for v in value:
            _check_number(spec, v, where)
        value = list(value)
    if spec.choices is not None and value not in spec.choices:
        raise ConfigError(
            f"{where}parameter '{spec.name}' = {value!r} is not allowed; allowed: {spec.allowed()}"
        )
    return value


def known_names(name: str, known: Iterable[str]) -> str:
    """What an unknown parameter ``name`` is told: the known names it is a misspelling of, or all
    of them (a node of the twin declares up to 40: the whole list buries a typo's answer)."""
    known = sorted(known)
    close = difflib.get_close_matches(name, known, n=3, cutoff=0.8)
    if close:
        return "did you mean " + " or ".join(f"'{c}'" for c in close) + "?"
    return f"known: {', '.join(known)}"


def validate(
    specs: Iterable[ParamSpec], values: Mapping[str, Any], where: str = ""
) -> dict[str, Any]:
    """Defaults overlaid with ``values``; unknown names and bad values raise
    :class:`ConfigError`."""
    by_name = {s.name: s for s in specs}
    unknown = sorted(set(values) - set(by_name))
    if unknown:
        raise ConfigError(
            f"{where}unknown parameter '{unknown[0]}'; {known_names(unknown[0], by_name)}"
        )
    out = {name: spec.default for name, spec in by_name.items()}
    for name, value in values.items():
        out[name] = validate_value(by_name[name], value, where)
    return out


def field_defaults(specs: Iterable[ParamSpec]) -> Callable[[str], Any]:
    """``default(name)``: the dataclass field of parameter ``name`` holding its spec's default, for
    a core config whose fields are parameters; a list default is held as a tuple, which a frozen
    config can keep and no two instances share."""
    by_name = {s.name: s for s in specs}

    def default(name: str) -> Any:
        value = by_name[name].default
        return field(default=tuple(value) if isinstance(value, list) else value)

    return default


def load_params_file(path: str | Path, node_name: str, namespace: str = "") -> dict[str, Any]:
    """What a ROS 2 parameters file sets for the twin's node ``node_name`` in ``namespace``.

    Read by rcl's rules (``/**``, ``/**/node``, ``/ns/node``, ``node``: params/files.py); a
    broken file, a section for no node of the twin or an unknown parameter raise
    :class:`ConfigError` with the file and the problem on one line.
    """
    from conveyor_twin.params import files
    from conveyor_twin.params.twin import parameter_names

    known = parameter_names()
    return files.values_for(path, files.node_fqn(namespace, node_name), known[node_name], known)


def default_params_path() -> Path:
    """The shipped ``config/conveyor_twin.yaml`` (source tree, or installed share directory)."""
    here = Path(__file__).resolve().parent.parent
    candidates = [here.parent / "config" / "conveyor_twin.yaml"]
    try:
        from ament_index_python.packages import get_package_share_directory

        candidates.append(
            Path(get_package_share_directory("conveyor_twin")) / "config" / "conveyor_twin.yaml"
        )
    except Exception:  # noqa: BLE001 - no ament index in a plain checkout is normal
        pass
    import sys

    candidates.append(
        Path(sys.prefix) / "share" / "conveyor_twin" / "config" / "conveyor_twin.yaml"
    )
    for c in candidates:
        if c.is_file():
            return c
    raise ConfigError(
        "the shipped parameters file config/conveyor_twin.yaml was not found; pass --params FILE"
    )


def load_node_params(
    specs: Iterable[ParamSpec],
    node_name: str,
    path: str | Path | None = None,
    overrides: Mapping[str, Any] | None = None,
    namespace: str = "",
) -> dict[str, Any]:
    """Validated parameters of one node: shipped (or given) file, then ``overrides``."""
    specs = list(specs)
    file_path = Path(path) if path is not None else default_params_path()
    values = load_params_file(file_path, node_name, namespace)
    merged = validate(specs, values, where=f"{file_path.name}: ")
    if overrides:
        merged.update(validate(specs, {**{k: merged[k] for k in merged}, **overrides}))
    return merged
