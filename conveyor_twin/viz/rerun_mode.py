"""``rerun_mode``, the viz node's choice of outputs: its grammar and the combinations it refuses.

Apart from the sinks (viz/sinks.py, which imports Rerun) so that ``conveyor-twin up`` can check
``--rerun`` before it starts a node, without Rerun's half second of import.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any, Mapping

from conveyor_twin.errors import ConfigError

_URL_SCHEMES = ("rerun://", "rerun+http://", "rerun+https://")
DEFAULT_CONNECT_URL = "rerun+http://127.0.0.1:9876/proxy"
_ITEMS = "spawn, serve, connect[=URL], save=PATH, overwrite (with save), off, auto"


@dataclass(frozen=True)
class Outputs:
    """The outputs ``rerun_mode`` asks for."""

    spawn: bool = False
    serve: bool = False
    connect: tuple[str, ...] = ()
    save: tuple[str, ...] = ()
    #: a save=PATH may replace an existing file (asked for with the item 'overwrite')
    overwrite: bool = False

    @property
    def off(self) -> bool:
        return not (self.live or self.save)

    @property
    def live(self) -> bool:
        """A viewer watches the recording as it is made (not only files)."""
        return bool(self.spawn or self.serve or self.connect)


def display_available() -> bool:
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def parse_mode(text: str, display: bool | None = None) -> Outputs:
    """``rerun_mode`` -> :class:`Outputs`; :class:`ConfigError` names a bad item."""
    if display is None:
        display = display_available()
    spawn = serve = off = overwrite = False
    connect: list[str] = []
    save: list[str] = []
    items = [item.strip() for item in text.split(",") if item.strip()]
    if not items:
        raise ConfigError(f"parameter 'rerun_mode' is empty; allowed: {_ITEMS}")
    for item in items:
        key, sep, value = item.partition("=")
        key = key.strip().lower()
        value = value.strip()
        if key in ("spawn", "serve", "off", "auto", "overwrite") and sep:
            raise ConfigError(f"rerun_mode item '{item}' takes no value")
        if key == "auto":
            spawn, serve = (spawn or display), (serve or not display)
        elif key == "spawn":
            spawn = True
        elif key == "serve":
            serve = True
        elif key == "off":
            off = True
        elif key == "overwrite":
            overwrite = True
        elif key == "connect":
            url = value or DEFAULT_CONNECT_URL
            if not url.startswith(_URL_SCHEMES) or not url.rstrip("/").endswith("/proxy"):
                raise ConfigError(
                    f"rerun_mode item '{item}': the URL must start with one of "
                    f"{', '.join(_URL_SCHEMES)} and end with /proxy"
                )
            if url in connect:
                raise ConfigError(f"rerun_mode names '{item}' twice")
            connect.append(url)
        elif key == "save":
            if not value:
                raise ConfigError(f"rerun_mode item '{item}' needs a path: save=PATH.rrd")
            if value in save:
                raise ConfigError(f"rerun_mode names '{item}' twice")
            save.append(value)
        else:
            raise ConfigError(f"rerun_mode item '{item}' is unknown; allowed: {_ITEMS}")
    if overwrite and not save:
        raise ConfigError("rerun_mode item 'overwrite' applies to save=PATH, and there is none")
    outputs = Outputs(
        spawn=spawn, serve=serve, connect=tuple(connect), save=tuple(save), overwrite=overwrite
    )
    if off and not outputs.off:
        raise ConfigError("rerun_mode 'off' cannot be combined with other outputs")
    return outputs


def check_viz_values(values: Mapping[str, Any]) -> None:
    """The combinations of viz_node's parameters that single-value ranges let through."""
    outputs = parse_mode(values["rerun_mode"])
    if outputs.spawn and outputs.serve and values["spawn_port"] == values["serve_grpc_port"]:
        raise ConfigError(
            f"spawn and serve need different ports (spawn_port = serve_grpc_port = "
            f"{values['spawn_port']})"
        )
