"""Samples buffered per entity and sent to Rerun as columns: one ``send_columns`` per entity and
flush is far cheaper than one ``log`` per sample.

Every buffer is indexed by the ``sim_time`` timeline and empties itself when sent.
"""

from __future__ import annotations

import numpy as np
import rerun as rr

from conveyor_twin.viz import entities as E


def _times(t: list[float]) -> list[rr.TimeColumn]:
    return [rr.TimeColumn(E.TIMELINE, duration=np.asarray(t))]


class _Samples:
    """Samples of one entity waiting to be sent: times and one value each."""

    __slots__ = ("path", "t", "values")

    def __init__(self, path: str):
        self.path = path
        self.t: list[float] = []
        self.values: list = []

    def add(self, t: float, value) -> None:
        self.t.append(t)
        self.values.append(value)

    def send(self, rec: rr.RecordingStream) -> None:
        if self.t:
            rec.send_columns(self.path, indexes=_times(self.t), columns=self._columns())
            self.t.clear()
            self.values.clear()


class Scalars(_Samples):
    """The samples of one time series."""

    __slots__ = ()

    def _columns(self):
        return rr.Scalars.columns(scalars=np.asarray(self.values, dtype=np.float64))


class FeedPoints(_Samples):
    """Frames of the feed's particles (the positions of one frame a value)."""

    __slots__ = ()

    def __init__(self):
        super().__init__(E.FEED)

    def _columns(self):
        return rr.Points2D.columns(positions=np.vstack(self.values)).partition(
            [len(p) for p in self.values]
        )


def _z_rotation(angles) -> np.ndarray:
    """Quaternions (x, y, z, w) of rotations by ``angles`` about the drawing's normal."""
    half = 0.5 * np.asarray(angles, dtype=float)
    zero = np.zeros_like(half)
    return np.c_[zero, zero, np.sin(half), np.cos(half)]


class Frames:
    """Frames of the animated schematic: the machine's pose (already magnified), the unbalances'
    angles and the springs' strips."""

    def __init__(self):
        self._clear()

    def _clear(self) -> None:
        self.t: list[float] = []
        self.trough: list[tuple[float, float, float]] = []  # x, z, pitch
        self.tau: list[float] = []
        self.phi: list[tuple[float, float]] = []
        self.springs: list[np.ndarray] = []

    def add(self, t: float, trough, tau: float, phi, springs) -> None:
        self.t.append(t)
        self.trough.append(trough)
        self.tau.append(tau)
        self.phi.append(phi)
        self.springs.extend(springs)

    def send(self, rec: rr.RecordingStream, direction) -> None:
        """``direction``: the eliminator's line of travel in the trough frame."""
        if not self.t:
            return
        n = len(self.t)
        times = _times(self.t)
        pose = np.asarray(self.trough)
        rec.send_columns(
            E.TROUGH,
            indexes=times,
            columns=rr.Transform3D.columns(
                translation=np.c_[pose[:, :2], np.zeros(n)], quaternion=_z_rotation(pose[:, 2])
            ),
        )
        travel = np.outer(self.tau, direction)
        rec.send_columns(
            E.ELIMINATOR,
            indexes=times,
            columns=rr.Transform3D.columns(translation=np.c_[travel, np.zeros(n)]),
        )
        phi = np.asarray(self.phi)
        # phi1 turns counter-clockwise, phi2 clockwise (counter-rotation):
        # u2 = (cos phi2, -sin phi2)
        for path, angle in zip(E.UNBALANCES, (phi[:, 0], -phi[:, 1])):
            rec.send_columns(
                path, indexes=times, columns=rr.Transform3D.columns(quaternion=_z_rotation(angle))
            )
        springs = self.springs
        rec.send_columns(
            E.SPRINGS,
            indexes=times,
            columns=rr.LineStrips2D.columns(strips=springs).partition([len(springs) // n] * n),
        )
        self._clear()
