"""The trough surface under the feed's five columns, for one state or along a record, and what
each particle rests on: the geometry the contacts are measured from."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from conveyor_twin.physics import layout as L
from conveyor_twin.physics.feed import surface_kinematics
from conveyor_twin.physics.workspace import N_SURF, SURF_ETA, SURF_ETA_D

if TYPE_CHECKING:  # simulation.py imports this module
    from conveyor_twin.physics.simulation import Record


def surface_at(s: np.ndarray, p: np.ndarray) -> np.ndarray:
    """The trough surface under the columns in state ``s``: rows SURF_XI ... SURF_ARM_Y
    (workspace.py), one column each."""
    surf = np.zeros((N_SURF, L.N_COLUMNS))
    surface_kinematics(s[L.X], s[L.Y], s[L.ALPHA], s[L.V_X], s[L.V_Y], s[L.V_ALPHA], p, surf)
    return surf


def bodies_below(surface: np.ndarray, particles: np.ndarray) -> np.ndarray:
    """What each particle rests on, in the same quantity: ``particles`` (last axis: the 20 in
    state order, layer j of column k at j * 5 + k) and ``surface`` (last axis: the trough surface
    under the 5 columns) give, per particle, the surface under its column for layer 0 and the
    particle below it otherwise. A contact's compression is
    ``bodies_below(surface_eta, eta) - eta``."""
    return np.concatenate([surface, particles[..., : L.N_PARTICLES - L.N_COLUMNS]], axis=-1)


def surface_under_columns(record: Record, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Height and vertical velocity of the trough surface under each column, (n, 5) each."""
    surf = np.zeros((N_SURF, L.N_COLUMNS))
    eta = np.empty((len(record.t), L.N_COLUMNS))
    eta_d = np.empty_like(eta)
    for n, (q, qd) in enumerate(zip(record.q, record.qd)):
        surface_kinematics(q[L.X], q[L.Y], q[L.ALPHA], qd[L.X], qd[L.Y], qd[L.ALPHA], p, surf)
        eta[n] = surf[SURF_ETA]
        eta_d[n] = surf[SURF_ETA_D]
    return eta, eta_d
