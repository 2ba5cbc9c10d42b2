"""Geometry of the 2-D machine schematic (plain numpy, no Rerun, no ROS).

Everything is in metres, in the frame ``conveyor_base`` (x along the transport, z up) or in the
trough frame (origin at the trough's mass centre, same axes at rest). The positions the model
fixes (shafts, spring points, feed surface, vibration direction) come from the sim's parameters;
the outlines around them are drawing choices, and the unbalance arms are drawn longer than the
real radius so that their turning is visible.

Displacements are drawn magnified (``magnification``); the feed's transport along the trough is
not (it is not a vibration), and it is wrapped over the drawn trough length because the model's
trough is endless.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

#: feed/particles layout (docs/architecture.md): index = column * N_FEED_LAYERS + layer, and the
#: published z carries a nominal stacking of FEED_LAYER_SPACING_M per layer.
N_FEED_COLUMNS = 5
N_FEED_LAYERS = 4
FEED_LAYER_SPACING_M = 0.01

# Drawing choices (not model data).
_WALL_HEIGHT_M = 0.07
_FLOOR_THICKNESS_M = 0.02
_BODY_MARGIN_M = 0.08
_SPRING_LENGTH_M = 0.2
_SPRING_COILS = 6
_SPRING_HALF_WIDTH_M = 0.025
_ELIMINATOR_SIZE_M = (0.12, 0.07)  # along beta, across beta
_STOP_HALF_WIDTH_M = 0.03
_HOUSING_RADIUS_M = 0.04
#: the unbalance arms are drawn this many times the real radius e
ARM_SCALE = 2.0


@dataclass(frozen=True)
class Geometry:
    """The positions the schematic is drawn from (names and units as in the sim's parameters)."""

    vibrator_shafts_m: tuple[tuple[float, float], tuple[float, float]]  # (a_i, h_i), trough frame
    unbalance_radii_m: tuple[float, float]  # e_i
    spring_offsets_m: tuple[float, float]  # l_1 (front, +x), l_2 (rear, -x)
    spring_depth_m: float  # h, below the mass centre
    vibration_angle_rad: float  # beta
    feed_surface_height_m: float  # H
    column_spacing_m: float  # d
    eliminator_stroke_m: float  # free stroke each side (drawn as the guide's end stops)
    trough_length_m: float = 0.0  # drawn length; 0 = N_FEED_COLUMNS * column spacing

    #: sim parameter names this geometry is read from
    SIM_PARAMETERS = (
        "vibrator1_offset_a_m",
        "vibrator1_height_h_m",
        "vibrator2_offset_a_m",
        "vibrator2_height_h_m",
        "unbalance_radius_1_m",
        "unbalance_radius_2_m",
        "spring_offset_l1_m",
        "spring_offset_l2_m",
        "spring_depth_h_m",
        "vibration_angle_deg",
        "feed_surface_height_m",
        "column_spacing_m",
        "eliminator_stroke_m",
    )

    @classmethod
    def from_sim_params(cls, p: Mapping[str, Any], trough_length_m: float = 0.0) -> "Geometry":
        return cls(
            vibrator_shafts_m=(
                (float(p["vibrator1_offset_a_m"]), float(p["vibrator1_height_h_m"])),
                (float(p["vibrator2_offset_a_m"]), float(p["vibrator2_height_h_m"])),
            ),
            unbalance_radii_m=(float(p["unbalance_radius_1_m"]), float(p["unbalance_radius_2_m"])),
            spring_offsets_m=(float(p["spring_offset_l1_m"]), float(p["spring_offset_l2_m"])),
            spring_depth_m=float(p["spring_depth_h_m"]),
            vibration_angle_rad=math.radians(float(p["vibration_angle_deg"])),
            feed_surface_height_m=float(p["feed_surface_height_m"]),
            column_spacing_m=float(p["column_spacing_m"]),
            eliminator_stroke_m=float(p["eliminator_stroke_m"]),
            trough_length_m=float(trough_length_m),
        )

    # --- derived sizes
    @property
    def length_m(self) -> float:
        return (
            self.trough_length_m
            if self.trough_length_m > 0.0
            else N_FEED_COLUMNS * self.column_spacing_m
        )

    @property
    def direction(self) -> np.ndarray:
        """Unit vector of the vibration direction beta (the eliminator's line) in the trough
        frame."""
        return np.array([math.cos(self.vibration_angle_rad), math.sin(self.vibration_angle_rad)])

    @property
    def spring_points_m(self) -> np.ndarray:
        """Where the two suspension springs hold the trough, trough frame: (l_1, -h),
        (-l_2, -h)."""
        l1, l2 = self.spring_offsets_m
        return np.array([[l1, -self.spring_depth_m], [-l2, -self.spring_depth_m]])

    @property
    def ground_z_m(self) -> float:
        return -self.spring_depth_m - _SPRING_LENGTH_M

    def arm_length_m(self, i: int) -> float:
        return ARM_SCALE * self.unbalance_radii_m[i]

    def view_bounds(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """(x range, z range) that frames the machine with room for magnified motion."""
        half = 0.5 * self.length_m + 0.1
        top = (
            self.feed_surface_height_m
            + max(_WALL_HEIGHT_M, N_FEED_LAYERS * FEED_LAYER_SPACING_M)
            + 0.12
        )
        top = max(top, max(h for _, h in self.vibrator_shafts_m) + _HOUSING_RADIUS_M + 0.05)
        return (-half, half), (self.ground_z_m - 0.05, top)

    # --- static outlines (trough frame unless said otherwise)
    def trough_outline(self) -> list[np.ndarray]:
        """The channel (side wall with the feed floor) and the body that carries springs and
        vibrators."""
        half = 0.5 * self.length_m
        H = self.feed_surface_height_m
        bottom = H - _FLOOR_THICKNESS_M
        channel = _rectangle(-half, half, bottom, H + _WALL_HEIGHT_M)
        floor = np.array([[-half, H], [half, H]])
        l1, l2 = self.spring_offsets_m
        body = _rectangle(-l2 - _BODY_MARGIN_M, l1 + _BODY_MARGIN_M, -self.spring_depth_m, bottom)
        return [channel, floor, body]

    def ground_outline(self) -> list[np.ndarray]:
        """Base line and the spring seats, conveyor_base frame."""
        half = 0.5 * self.length_m
        z = self.ground_z_m
        strips = [np.array([[-half, z], [half, z]])]
        for x, _ in self.spring_points_m:
            strips.append(
                np.array(
                    [
                        [x - 0.05, z],
                        [x + 0.05, z],
                        [x + 0.03, z - 0.02],
                        [x - 0.03, z - 0.02],
                        [x - 0.05, z],
                    ]
                )
            )
        return strips

    def eliminator_outline(self) -> np.ndarray:
        """The eliminator block centred on the trough's mass centre, its long side along beta."""
        a, b = 0.5 * _ELIMINATOR_SIZE_M[0], 0.5 * _ELIMINATOR_SIZE_M[1]
        n = self.direction
        m = np.array([-n[1], n[0]])
        corners = [a * n + b * m, -a * n + b * m, -a * n - b * m, a * n - b * m, a * n + b * m]
        return np.array(corners)

    def eliminator_guide(self, magnification: float) -> list[np.ndarray]:
        """The line through the mass centre along which the eliminator slides, with its end stops
        where the block's ends are at the free stroke (magnified like the travel)."""
        n = self.direction
        m = np.array([-n[1], n[0]])
        reach = 0.5 * _ELIMINATOR_SIZE_M[0] + magnification * self.eliminator_stroke_m
        strips = [np.array([-reach * n, reach * n])]
        for side in (-1.0, 1.0):
            centre = side * reach * n
            strips.append(
                np.array([centre - _STOP_HALF_WIDTH_M * m, centre + _STOP_HALF_WIDTH_M * m])
            )
        return strips

    def housing(self) -> np.ndarray:
        """A vibrator housing (circle about its shaft), in the vibrator's frame."""
        a = np.linspace(0.0, 2.0 * math.pi, 49)
        return _HOUSING_RADIUS_M * np.c_[np.cos(a), np.sin(a)]

    # --- moving parts
    def springs(self, x: float, z: float, pitch: float) -> list[np.ndarray]:
        """The two suspension springs, ground to trough, for the trough at an (already magnified)
        pose."""
        tops = _to_base(self.spring_points_m, x, z, pitch)
        return [
            _zigzag(np.array([px, self.ground_z_m]), top)
            for (px, _), top in zip(self.spring_points_m, tops)
        ]

    def feed_positions(
        self, px: np.ndarray, pz: np.ndarray, trough_x: float, magnification: float
    ) -> np.ndarray:
        """Display positions (N x 2, conveyor_base) of the published feed particles.

        The position along the trough, relative to the trough, is wrapped over the drawn length and
        not magnified; the trough's own displacement and the particles' vertical deviation from
        their nominal stacking are magnified like the rest of the machine.
        """
        px = np.asarray(px, dtype=float)
        pz = np.asarray(pz, dtype=float)
        L = self.length_m
        rel = np.mod(px - trough_x + 0.5 * L, L) - 0.5 * L
        nominal = self.feed_surface_height_m + FEED_LAYER_SPACING_M * (
            np.arange(px.size) % N_FEED_LAYERS
        )
        return np.c_[rel + magnification * trough_x, nominal + magnification * (pz - nominal)]


def _rectangle(x0: float, x1: float, z0: float, z1: float) -> np.ndarray:
    return np.array([[x0, z0], [x1, z0], [x1, z1], [x0, z1], [x0, z0]])


def _zigzag(start: np.ndarray, end: np.ndarray) -> np.ndarray:
    """A coil spring from ``start`` to ``end``: straight ends, ``_SPRING_COILS`` zigzags."""
    start = np.asarray(start, dtype=float)
    end = np.asarray(end, dtype=float)
    d = end - start
    length = math.hypot(d[0], d[1])
    if length == 0.0:
        return np.array([start, end])
    u = d / length
    w = np.array([-u[1], u[0]])
    k = 2 * _SPRING_COILS
    s = np.linspace(0.15, 0.85, k + 1)
    side = np.r_[0.0, (-1.0) ** np.arange(k - 1), 0.0]
    mid = start + np.outer(s * length, u) + np.outer(side * _SPRING_HALF_WIDTH_M, w)
    return np.vstack([start, mid, end])


def _to_base(points: np.ndarray, x: float, z: float, pitch: float) -> np.ndarray:
    """Trough-frame points to conveyor_base for the trough at (x, z) pitched by ``pitch``
    (counter-clockwise)."""
    c, s = math.cos(pitch), math.sin(pitch)
    p = np.asarray(points, dtype=float)
    return np.c_[c * p[:, 0] - s * p[:, 1] + x, s * p[:, 0] + c * p[:, 1] + z]
