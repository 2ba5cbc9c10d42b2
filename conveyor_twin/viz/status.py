"""The status table of the recording: the twin's state at a glance, as Markdown."""

from __future__ import annotations

import math
from typing import Mapping

from conveyor_twin.viz import entities as E


def status_markdown(
    t: float,
    held: Mapping[str, float],
    latest: Mapping[str, float],
    window_s: float,
    magnification: float,
) -> str:
    """The table at simulation time ``t``: ``held``, the held signals by entity path;
    ``latest``, the latest measured values by name; ``window_s``, the velocity's averaging
    window."""

    def fmt(value: float | None, spec: str, unit: str = "") -> str:
        return "–" if value is None or not math.isfinite(value) else f"{value:{spec}}{unit}"

    h = held.get
    last = latest.get
    amp = last("amplitude")
    rows = [
        ("simulation time", fmt(t, ".3f", " s")),
        ("real-time factor", fmt(h(E.REAL_TIME_FACTOR), ".2f")),
        (
            "drive setpoint / output",
            f"{fmt(h(E.DRIVE_SETPOINT), '.2f')} / {fmt(h(E.DRIVE_OUTPUT), '.2f', ' Hz')}",
        ),
        ("synchronous speed", fmt(h(E.SPEED_SYNCHRONOUS), ".1f", " rad/s")),
        (
            "vibrator speeds",
            f"{fmt(last('vibrator_1'), '.1f')} / {fmt(last('vibrator_2'), '.1f', ' rad/s')}",
        ),
        ("feed mass", fmt(h(E.FEED_MASS), ".3g", " kg")),
        (
            f"transport velocity (mean over {window_s:g} s / analysis)",
            f"{fmt(last('velocity_average'), '.3f')} / "
            f"{fmt(last('velocity_analysis'), '.3f', ' m/s')}",
        ),
        ("dominant frequency", fmt(last("frequency"), ".2f", " Hz")),
        (
            "amplitude, direction",
            f"{fmt(None if amp is None else amp * 1e3, '.2f', ' mm')} at "
            f"{fmt(last('direction'), '.1f', ' deg')}",
        ),
        ("schematic magnification", f"x{magnification:g}"),
    ]
    return "| | |\n|---|---|\n" + "\n".join(f"| {k} | {v} |" for k, v in rows)
