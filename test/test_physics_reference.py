"""The physics gives, bit for bit, the states of the stored reference; and the reference before
the speed-ups of issue 12 within a stated tolerance.

The fixture test/data/physics_reference.npz was written by
``python tools/physics_reference.py --out test/data/physics_reference.npz`` after the speed-ups of
issue 12 (they round differently: the surface's Hermite weights are formed once per sample, the
cos/sin of the pitch are shared by the surface and the next machine step, the linear contact law
evaluates the contact above each particle again instead of reading it back, the cos/sin of the
angles are carried from step to step by angle addition, the machine's RK4 stages are tuples).
test/data/physics_reference_864d6d9.npz is the fixture as the code at 864d6d9 (and bd895d0, before
the physics files were split by concept) wrote it. Each working point takes another path through
the kernels (multirate with and without the free-flight step, the non-linear contact law and the
eliminator's end stop, the monolithic scheme, the empty machine, the resting feed's fewer
sub-steps; that last point was added with them, so the fixture of 864d6d9 has no such point).
"""

import sys
from pathlib import Path

import numpy as np
import pytest

from conveyor_twin.physics.simulation import Simulation

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))
import physics_reference  # noqa: E402

FIXTURE = np.load(ROOT / "test" / "data" / "physics_reference.npz")
BEFORE_ISSUE_12 = np.load(ROOT / "test" / "data" / "physics_reference_864d6d9.npz")
#: Largest allowed difference from the code at 864d6d9 over the fixture's runs (<= 0.05 s), in the
#: units of each entry (m, rad, m/s, rad/s, N). The convergence study (docs/convergence.md) puts
#: the discretisation error of the default numerics at ~1e-4 of the trough amplitude (~1e-7 m);
#: a rounding change must stay far below that, and below a nanometre.
ROUNDING_TOLERANCE = 1e-9


def _against(fixture, name):
    """(key, computed, stored, largest difference) of every array of working point ``name``."""
    for key, value in physics_reference.run(name).items():
        ref = fixture[f"{name}/{key}"]
        assert value.shape == ref.shape, key
        yield key, value, ref, np.max(np.abs(value - ref))


@pytest.mark.parametrize("name", sorted(physics_reference.WORKING_POINTS))
def test_state_after_n_steps_equals_the_stored_reference_exactly(name):
    for key, value, ref, diff in _against(FIXTURE, name):
        # exact: not a tolerance; a reordered sum would already differ in the last bit
        assert np.array_equal(value, ref), f"{name}/{key}: max |diff| {diff:.3g}"


def test_reference_working_points_exercise_the_paths_they_are_named_after():
    stop = FIXTURE["multirate_4kg_pow_stop_160/record"]
    from conveyor_twin.physics import layout as L

    # beyond the 1.5 mm stroke: the stop acts
    assert np.abs(stop[:, L.REC_Q + L.TAU]).max() > 0.0015
    flying = FIXTURE["multirate_substeps_0.3kg_80N_165/record"]
    assert np.isfinite(flying).all() and np.ptp(flying[:, L.REC_FEED_V]) > 0.0
    # the resting feed's fewer sub-steps change the run: the trough's motion by less than 1e-3
    # of its amplitude (7.5e-8 m of 3.7e-4 m in 0.05 s)
    resting = FIXTURE["multirate_resting_4kg_40N_150/record"]
    values, feed, omega_ss, seconds = physics_reference.WORKING_POINTS[
        "multirate_resting_4kg_40N_150"
    ]
    sim = Simulation({**values, "contact_steps_per_period": 0.0}, feed=feed)
    sim.presynchronise(omega_ss, 0.9 * omega_ss)
    four = sim.advance(seconds, physics_reference.RECORD_EVERY_S).data
    trough = slice(L.REC_Q + L.X, L.REC_Q + L.Y + 1)
    difference = np.max(np.abs(resting[:, trough] - four[:, trough]))
    assert 0.0 < difference < 1e-3 * np.max(np.abs(four[:, trough]))


@pytest.mark.parametrize(
    "name",
    # the points that code could run (its fixture has no resting-feed sub-steps)
    sorted(n for n in physics_reference.WORKING_POINTS if f"{n}/state" in BEFORE_ISSUE_12),
)
def test_state_after_n_steps_agrees_with_the_code_before_issue_12_to_rounding(name):
    for key, _, _, diff in _against(BEFORE_ISSUE_12, name):
        assert diff <= ROUNDING_TOLERANCE, f"{name}/{key}: max |diff| {diff:.3g}"
