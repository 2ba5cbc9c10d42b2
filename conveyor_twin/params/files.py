"""ROS 2 parameters files, read by rcl's own rules (ROS-free).

A file maps node names to ``ros__parameters``. As rcl (and so rclpy) reads it:
- a key is a node's fully qualified name; one without a leading '/' is in the root namespace
  (``sim_node`` is ``/sim_node`` only), and mappings without ``ros__parameters`` nest namespaces
  (``line2: {sim_node: {ros__parameters: ...}}`` is ``/line2/sim_node``);
- ``*`` stands for one name token and ``**`` for any number of them: ``/**`` is every node,
  ``/**/sim_node`` every sim_node in any namespace;
- parameters nested in mappings are named with dots (``group.name``);
- every matching section applies, in file order, a later one overriding an earlier one.
The nodes, the CLI's offline commands and ``up`` all read files through this module, so that a
value is what rclpy would give the node. Checks on top of rcl's rules (one-line ConfigErrors
naming what was wrong): a section whose node name is none of the twin's nodes, and a parameter
no node it applies to declares.
"""

from __future__ import annotations

import functools

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Mapping

from conveyor_twin.errors import ConfigError
from conveyor_twin.params.spec import known_names

#: rclpy-owned parameters a parameters file may set for any node
ROS_OWNED = ("use_sim_time",)
_PARAMS_KEY = "ros__parameters"


@dataclass(frozen=True)
class Section:
    """One node section of a parameters file."""

    key: str  # as written (nested keys joined with '/')
    pattern: str  # fully qualified, with wildcards
    parameters: dict[str, Any]

    @property
    def node_token(self) -> str:
        return self.pattern.rsplit("/", 1)[-1]

    def applies_to(self, node_fqn: str) -> bool:
        return _regex(self.pattern).fullmatch(node_fqn) is not None


def node_fqn(namespace: str, name: str) -> str:
    """``/ns/name`` of a node ``name`` in ``namespace`` ('' or '/' is the root)."""
    return f"/{namespace.strip('/')}/{name}" if namespace.strip("/") else f"/{name}"


def _regex(pattern: str) -> re.Pattern:
    out = ""
    for token in pattern.strip("/").split("/"):
        out += (
            "(/[^/]+)*" if token == "**" else "/[^/]+" if token == "*" else "/" + re.escape(token)
        )
    return re.compile(out)


def _flatten(mapping: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for name, value in mapping.items():
        if isinstance(value, dict):
            out.update(_flatten(value, f"{prefix}{name}."))
        else:
            out[f"{prefix}{name}"] = value
    return out


def read_text(path: str | Path, unreadable: str) -> str:
    """The text of a file the user gave. ConfigError, one line, ``unreadable: <reason>`` when it
    cannot be read or is not UTF-8 (the parameters, scenario and points files are UTF-8 whatever
    the locale, so that a file reads the same on every machine)."""
    try:
        data = Path(path).read_bytes()
    except OSError as exc:
        raise ConfigError(f"{unreadable}: {exc.strerror or exc}") from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise ConfigError(
            f"{unreadable}: not UTF-8 text (byte 0x{data[exc.start]:02x} on line {line})"
        ) from None


@functools.cache
def _unique_key_loader():
    """PyYAML's safe loader, refusing a key given twice in one mapping (it keeps the last, so a
    second ``name:`` or ``feed_mass_kg:`` would silently win)."""
    import yaml

    class UniqueKeyLoader(yaml.SafeLoader):
        def construct_mapping(self, node, deep=False):
            seen = set()
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":
                    continue  # <<: *base merges its keys, which the mapping's own may override
                key = self.construct_object(key_node, deep=deep)
                try:
                    twice = key in seen
                except TypeError:  # unhashable: PyYAML's own error says so
                    break
                if twice:
                    raise yaml.constructor.ConstructorError(
                        problem=f"key {key!r} given twice", problem_mark=key_node.start_mark
                    )
                seen.add(key)
            return super().construct_mapping(node, deep)

    return UniqueKeyLoader


def read_yaml(path: Path, unreadable: str, invalid: str) -> Any:
    """The YAML document in ``path``. ConfigError, one line: ``unreadable: <reason>`` when the
    file cannot be read (:func:`read_text`), ``invalid[ at line N][: key 'k' given twice]`` when
    it is not YAML or gives a key twice (the files of the twin: parameters, scenarios)."""
    import yaml

    text = read_text(path, unreadable)
    try:
        return yaml.load(text, Loader=_unique_key_loader())
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        at = f" at line {mark.line + 1}" if mark is not None else ""
        twice = getattr(exc, "problem", "") or ""
        raise ConfigError(f"{invalid}{at}" + (f": {twice}" if "twice" in twice else "")) from None


def read_sections(path: str | Path) -> list[Section]:
    """The node sections of a parameters file, in file order; ConfigError for a broken file."""
    path = Path(path)
    doc = read_yaml(
        path,
        f"cannot read parameters file '{path}'",
        f"parameters file '{path}' is not valid YAML",
    )
    if not isinstance(doc, dict):
        raise ConfigError(f"parameters file '{path}' must map node names to '{_PARAMS_KEY}'")
    sections: list[Section] = []

    def walk(mapping: Mapping, keys: list[str]) -> None:
        for key, value in mapping.items():
            written = "/".join([*keys, str(key)])
            if not isinstance(value, dict):
                raise ConfigError(
                    f"parameters file '{path}': section '{written}' must contain a "
                    f"'{_PARAMS_KEY}' mapping"
                )
            if _PARAMS_KEY in value:
                if not isinstance(value[_PARAMS_KEY], dict) or len(value) > 1:
                    raise ConfigError(
                        f"parameters file '{path}': section '{written}' must contain a "
                        f"'{_PARAMS_KEY}' mapping and nothing else"
                    )
                pattern = "/" + "/".join(k.strip("/") for k in [*keys, str(key)])
                sections.append(Section(written, pattern, _flatten(value[_PARAMS_KEY])))
            else:
                walk(value, [*keys, str(key)])

    walk(doc, [])
    return sections


def node_values(sections: Iterable[Section], node_fqn: str) -> dict[str, Any]:
    """What the file sets for the node ``node_fqn`` (rcl's rules: matching sections, in order)."""
    values: dict[str, Any] = {}
    for section in sections:
        if section.applies_to(node_fqn):
            values.update(section.parameters)
    return values


def check_names(
    path: str | Path, sections: Iterable[Section], known: Mapping[str, Iterable[str]]
) -> None:
    """Refuse a section for none of the ``known`` nodes (name -> its parameter names), and a
    parameter none of the nodes it applies to declares."""
    known = {name: set(params) | set(ROS_OWNED) for name, params in known.items()}
    where = f"{Path(path).name}: "
    for section in sections:
        names = [
            n for n in known if section.applies_to(f"{section.pattern.rsplit('/', 1)[0]}/{n}")
        ]
        if not names:
            raise ConfigError(
                f"{where}unknown node section '{section.key}'; known nodes: "
                f"{', '.join(sorted(known))} (or '/**' for all)"
            )
        declared = set().union(*(known[n] for n in names))
        unknown = sorted(set(section.parameters) - declared)
        if unknown:
            raise ConfigError(
                f"{where}unknown parameter '{unknown[0]}' in section '{section.key}'; "
                f"{known_names(unknown[0], declared - set(ROS_OWNED))}"
            )


def values_for(
    path: str | Path, node_fqn: str, own: Iterable[str], known: Mapping[str, Iterable[str]]
) -> dict[str, Any]:
    """The checked values a file sets for one node: :func:`check_names`, then the ones it declares
    (``own``) among those the file's matching sections set (wildcard sections may set others')."""
    sections = read_sections(path)
    check_names(path, sections, known)
    own = set(own)
    return {k: v for k, v in node_values(sections, node_fqn).items() if k in own}
