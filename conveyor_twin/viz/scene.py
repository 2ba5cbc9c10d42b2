"""What the recording shows before any sample: the schematic's static parts and each time
series' name and colour (logged static, once, and again when the geometry or the magnification
changes)."""

from __future__ import annotations

import numpy as np
import rerun as rr

from conveyor_twin.viz import entities as E
from conveyor_twin.viz.schematic import ARM_SCALE, N_FEED_COLUMNS, N_FEED_LAYERS, Geometry

#: Display style of each time series: entity -> (legend name, RGB).
SERIES_STYLE: dict[str, tuple[str, tuple[int, int, int]]] = {
    E.TROUGH_X: ("x", (31, 119, 180)),
    E.TROUGH_Z: ("z", (214, 39, 40)),
    E.TAU: ("tau", (44, 160, 44)),
    E.VELOCITY_INSTANT: ("instantaneous (mean of 20 particles)", (180, 180, 180)),
    E.VELOCITY_AVERAGE: ("moving average", (31, 119, 180)),
    E.VELOCITY_ANALYSIS: ("analysis estimate (camera)", (255, 127, 14)),
    E.SPEED_VIBRATORS[0]: ("vibrator 1", (31, 119, 180)),
    E.SPEED_VIBRATORS[1]: ("vibrator 2", (255, 127, 14)),
    E.SPEED_SYNCHRONOUS: ("synchronous (drive)", (40, 40, 40)),
    E.SPEED_BREAKDOWN: ("break-down (drive)", (150, 150, 150)),
    E.DRIVE_SETPOINT: ("setpoint", (150, 150, 150)),
    E.DRIVE_OUTPUT: ("output", (40, 40, 40)),
    E.DOMINANT_FREQUENCY: ("dominant vibration frequency (analysis)", (214, 39, 40)),
    E.FEED_MASS: ("feed mass", (140, 86, 75)),
    E.REAL_TIME_FACTOR: ("real-time factor", (148, 103, 189)),
    E.AMPLITUDE: ("amplitude along the vibration direction", (214, 39, 40)),
    E.DIRECTION: ("direction from the horizontal", (44, 160, 44)),
}

_TROUGH_COLOR = (60, 60, 60)
_ELIMINATOR_COLOR = (44, 160, 44)
_SPRING_COLOR = (120, 120, 120)
_VIBRATOR_COLORS = ((31, 119, 180), (255, 127, 14))
_FEED_LAYER_COLORS = ((140, 86, 75), (176, 118, 90), (205, 150, 110), (230, 185, 140))
_FEED_RADIUS_M = 0.005


def log_static(
    rec: rr.RecordingStream, g: Geometry, magnification: float, velocity_from_particles: bool
) -> None:
    """Everything static; ``velocity_from_particles``: the instantaneous velocity is derived from
    the particles' motion (its legend says so)."""
    # The 2-D view's y axis points down; one flip here lets everything below use z up.
    rec.log(E.BASE, rr.Transform3D(scale=[1.0, -1.0, 1.0]), static=True)
    rec.log(
        E.GROUND,
        rr.LineStrips2D(g.ground_outline(), colors=[_TROUGH_COLOR], radii=0.004),
        static=True,
    )
    rec.log(
        E.TROUGH,
        rr.LineStrips2D(g.trough_outline(), colors=[_TROUGH_COLOR], radii=[0.004, 0.007, 0.004]),
        static=True,
    )
    rec.log(
        E.ELIMINATOR,
        rr.LineStrips2D([g.eliminator_outline()], colors=[_ELIMINATOR_COLOR], radii=0.005),
        static=True,
    )
    rec.log(
        E.SPRINGS,
        rr.LineStrips2D.from_fields(colors=[_SPRING_COLOR], radii=0.003),
        static=True,
    )
    for i, (vib, unb) in enumerate(zip(E.VIBRATORS, E.UNBALANCES)):
        color = _VIBRATOR_COLORS[i]
        rec.log(vib, rr.Transform3D(translation=[*g.vibrator_shafts_m[i], 0.0]), static=True)
        rec.log(vib, rr.LineStrips2D([g.housing()], colors=[color], radii=0.003), static=True)
        arm = g.arm_length_m(i)
        rec.log(
            unb,
            rr.Arrows2D(origins=[[0.0, 0.0]], vectors=[[arm, 0.0]], colors=[color], radii=0.004),
            static=True,
        )
    layers = np.arange(N_FEED_COLUMNS * N_FEED_LAYERS) % N_FEED_LAYERS
    rec.log(
        E.FEED,
        rr.Points2D.from_fields(
            colors=[_FEED_LAYER_COLORS[k] for k in layers],
            radii=[_FEED_RADIUS_M] * len(layers),
        ),
        static=True,
    )
    for path, (name, color) in SERIES_STYLE.items():
        if path == E.VELOCITY_INSTANT and velocity_from_particles:
            name = "mean of the 20 particles between two samples"
        rec.log(path, rr.SeriesLines(names=name, colors=[color], widths=1.5), static=True)
    log_scaled(rec, g, magnification)


def log_scaled(rec: rr.RecordingStream, g: Geometry, magnification: float) -> None:
    """The static parts that depend on the magnification: the note and the eliminator's
    stops."""
    rec.log(
        E.ELIMINATOR_GUIDE,
        rr.LineStrips2D(g.eliminator_guide(magnification), colors=[(120, 170, 120)], radii=0.003),
        static=True,
    )
    _, (_, z1) = g.view_bounds()
    text = (
        f"displacements x{magnification:g} (not to scale); unbalance arms x{ARM_SCALE:g}; "
        f"feed wrapped over {g.length_m:g} m of trough"
    )
    rec.log(
        E.NOTE,
        rr.Points2D(
            [[0.0, z1 - 0.03]],
            radii=0.001,
            labels=[text],
            show_labels=True,
            colors=[(0, 0, 0)],
        ),
        static=True,
    )
