"""The paper's figures drawn from sweep records (matplotlib, Agg: no display needed).

- :func:`velocity_figure`: transport velocity vs actual speed, one curve per feed mass, and the
  resonance zone magnified beside it (Figs. 3/4 at 40 N, Fig. 5 at 80 N)
- :func:`amplitude_figure`: trough and eliminator amplitude vs speed (log scale), with the linear
  natural frequencies and the Frahm frequency
- :func:`load_figure`: velocity vs feed mass at fixed speeds (Fig. 9)
- :func:`characteristic_figure`: the ramp-down characteristic measured the camera's way beside the
  steady-state and linear curves (Fig. 8)

Continuations are told apart by line style (independent solid, up dash-dot, down dashed); points
that did not settle are hollow, points that did not synchronise are crosses and join no curve.
"""

from __future__ import annotations

import math
import threading
from pathlib import Path

import numpy as np

from conveyor_twin.sweep import paper
from conveyor_twin.sweep.attune import curves
from conveyor_twin.sweep.grid import DOWN, INDEPENDENT, UP

STYLE = {INDEPENDENT: ("-", "o"), UP: ("-.", "^"), DOWN: ("--", "v")}


def import_in_background() -> None:
    """Start importing matplotlib (about 1 s) in a thread of its own, for a process that draws
    later and has a core free now: drawing then waits for that import instead of making it."""
    threading.Thread(target=_import_quietly, name="matplotlib import", daemon=True).start()


def _import_quietly() -> None:
    try:
        _pyplot()
    except ImportError:  # the drawing's own import then says what is missing
        pass


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _colours(masses):
    plt = _pyplot()
    cmap = plt.get_cmap("viridis")
    n = max(1, len(masses) - 1)
    return {m: cmap(0.85 * i / n) for i, m in enumerate(masses)}


def _plot_curves(
    ax, records, excitation_n, quantity, scale, colours, continuations, label_masses=True
):
    for cont in continuations:
        ls, marker = STYLE[cont]
        for c in curves(records, excitation_n, cont, quantity):
            label = f"{c.feed_mass_kg:g} kg" + ("" if len(continuations) == 1 else f" ({cont})")
            ax.plot(
                c.speed_rad_s,
                c.value * scale,
                ls=ls,
                marker=marker,
                ms=3,
                lw=1.2,
                color=colours[c.feed_mass_kg],
                label=label if label_masses else None,
            )
        sel = [
            r
            for r in records
            if int(r["excitation_n"]) == excitation_n
            and r["continuation"] == cont
            and not r.get("error")
        ]
        loose = [r for r in sel if r.get("synchronised") and not r.get("settled")]
        if loose:
            ax.scatter(
                [r["speed_rad_s"] for r in loose],
                [r[quantity] * scale for r in loose],
                s=30,
                facecolors="white",
                edgecolors=[colours[float(r["feed_mass_kg"])] for r in loose],
                zorder=3,
            )
        slipping = [
            r for r in sel if not r.get("synchronised") and math.isfinite(r["speed_rad_s"])
        ]
        if slipping:
            ax.scatter(
                [r["speed_rad_s"] for r in slipping],
                [r[quantity] * scale for r in slipping],
                marker="x",
                s=25,
                color=[colours[float(r["feed_mass_kg"])] for r in slipping],
                zorder=3,
            )


def zoom_range(records, excitation_n, fraction: float = 0.25, pad_rad_s: float = 1.0):
    """Speeds where some curve's velocity is at least ``fraction`` of the largest: the resonance
    zone."""
    sel = [
        r
        for r in records
        if int(r["excitation_n"]) == excitation_n
        and not r.get("error")
        and math.isfinite(r["transport_velocity_m_s"])
        and math.isfinite(r["speed_rad_s"])
    ]
    if not sel:
        return None
    top = max(r["transport_velocity_m_s"] for r in sel)
    if top <= 0.0:
        return None
    zone = [r["speed_rad_s"] for r in sel if r["transport_velocity_m_s"] >= fraction * top]
    return (min(zone) - pad_rad_s, max(zone) + pad_rad_s)


def _marks(ax, marks):
    """Vertical lines at named speeds, only those within the plotted range (they must not widen
    it)."""
    lo, hi = ax.get_xlim()
    for x, label, style in marks:
        if x is not None and math.isfinite(x) and lo <= x <= hi:
            ax.axvline(x, color="0.4", ls=style, lw=0.8)
            ax.annotate(
                label,
                (x, 0.99),
                xycoords=("data", "axes fraction"),
                rotation=90,
                va="top",
                ha="right",
                fontsize=7,
                color="0.3",
                annotation_clip=True,
            )


def velocity_figure(
    records, excitation_n: int, path: str | Path, title: str = "", marks=(), meeting=None
) -> Path:
    """Velocity vs speed, all masses; right: the resonance zone magnified. ``marks``: (speed,
    label, linestyle)."""
    plt = _pyplot()
    sel = [r for r in records if int(r["excitation_n"]) == excitation_n]
    masses = sorted({float(r["feed_mass_kg"]) for r in sel})
    conts = [c for c in (INDEPENDENT, UP, DOWN) if any(r["continuation"] == c for r in sel)]
    colours = _colours(masses)
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.6), gridspec_kw={"width_ratios": [1.2, 1]})
    zoom = zoom_range(records, excitation_n)
    for i, ax in enumerate(axes):
        _plot_curves(
            ax,
            records,
            excitation_n,
            "transport_velocity_m_s",
            1.0,
            colours,
            conts,
            label_masses=i == 0,
        )
        ax.set_xlabel("speed of the vibrators (measured), rad/s")
        ax.set_ylabel("transport velocity, m/s")
        ax.grid(True, alpha=0.3)
        if meeting is not None:
            ax.plot(
                [meeting["speed_rad_s"]],
                [meeting["velocity_m_s"]],
                marker="*",
                ms=12,
                color="crimson",
                zorder=4,
                label="twin's self-attuning point" if i == 0 else None,
            )
        if i == 1 and zoom is not None:
            ax.set_xlim(*zoom)
        ax.set_ylim(bottom=min(0.0, ax.get_ylim()[0]))
        _marks(ax, marks)
    axes[1].set_title("resonance zone magnified", fontsize=10)
    axes[0].legend(fontsize=8, loc="upper left")
    fig.suptitle(title or f"Transport velocity vs speed, {excitation_n} N")
    fig.tight_layout()
    return _save(fig, path)


def amplitude_figure(
    records, excitation_n: int, path: str | Path, title: str = "", marks=()
) -> Path:
    plt = _pyplot()
    sel = [r for r in records if int(r["excitation_n"]) == excitation_n]
    masses = sorted({float(r["feed_mass_kg"]) for r in sel})
    conts = [c for c in (INDEPENDENT, UP, DOWN) if any(r["continuation"] == c for r in sel)]
    colours = _colours(masses)
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.6), sharex=True)
    for ax, q, name in (
        (axes[0], "trough_amplitude_m", "trough amplitude along the vibration direction, mm"),
        (axes[1], "tau_amplitude_m", "eliminator amplitude tau, mm"),
    ):
        _plot_curves(ax, records, excitation_n, q, 1e3, colours, conts, label_masses=ax is axes[0])
        ax.set_yscale("log")
        ax.set_xlabel("speed of the vibrators (measured), rad/s")
        ax.set_ylabel(name)
        ax.grid(True, which="both", alpha=0.3)
        _marks(ax, marks)
    axes[0].legend(fontsize=8)
    fig.suptitle(title or f"Amplitudes vs speed, {excitation_n} N")
    fig.tight_layout()
    return _save(fig, path)


def load_figure(series, path: str | Path, title: str = "") -> Path:
    """``series``: list of (label, masses, velocities, linestyle)."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.6))
    for label, masses, vel, ls in series:
        m = np.array(masses, dtype=float)
        v = np.array([np.nan if x is None else x for x in vel], dtype=float)
        ax.plot(m, v, ls=ls, marker="o", label=label)
    ax.axhline(paper.ATTUNE_VELOCITY_M_S, color="0.5", lw=0.8, ls=":")
    ax.annotate(
        f"paper: {paper.ATTUNE_VELOCITY_M_S:g} m/s",
        (0.0, paper.ATTUNE_VELOCITY_M_S),
        xycoords=("axes fraction", "data"),
        fontsize=7,
        color="0.3",
        va="bottom",
    )
    ax.set_xlabel("feed mass, kg")
    ax.set_ylabel("transport velocity, m/s")
    ax.set_ylim(bottom=0.0)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(title or "Transport velocity vs load at fixed speeds (Fig. 9)")
    fig.tight_layout()
    return _save(fig, path)


def characteristic_figure(
    ramp: dict, steady_curve, linear_curve, path: str | Path, title: str = ""
) -> Path:
    """``steady_curve`` / ``linear_curve``: (speeds rad/s, amplitudes m) or None."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(8, 4.8))
    win = ramp["windows"]
    acc = [w for w in win if w["accepted"]]
    if acc:
        ax.scatter(
            [w["speed_rad_s"] for w in acc],
            [w["amplitude_m"] * 1e3 for w in acc],
            s=6,
            color="tab:blue",
            alpha=0.35,
            label="camera windows (100 Hz FFT)",
        )
    ch = ramp["characteristic"]
    if ch["speed_rad_s"]:
        ax.plot(
            ch["speed_rad_s"],
            np.array(ch["amplitude_m"]) * 1e3,
            color="tab:blue",
            lw=1.5,
            label=f"ramp-down characteristic ({ramp['settings']['rate_rad_s2']:g} rad/s^2)",
        )
    if steady_curve is not None and len(steady_curve[0]):
        ax.plot(
            steady_curve[0],
            np.asarray(steady_curve[1]) * 1e3,
            "o-",
            color="tab:red",
            ms=3,
            lw=1.2,
            label="steady state (sweep)",
        )
    if linear_curve is not None:
        ax.plot(
            linear_curve[0],
            np.asarray(linear_curve[1]) * 1e3,
            color="0.5",
            lw=0.8,
            ls=":",
            label="linear harmonic response",
        )
    s = ramp["settings"]
    ax.set_yscale("log")
    ax.set_xlabel("vibration frequency (measured), rad/s")
    ax.set_ylabel("trough amplitude along the vibration direction, mm")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(
        title
        or f"Amplitude-frequency characteristic, {s['excitation_n']} N, {s['feed_mass_kg']:g} kg"
    )
    fig.tight_layout()
    return _save(fig, path)


def _save(fig, path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    _pyplot().close(fig)
    return path
