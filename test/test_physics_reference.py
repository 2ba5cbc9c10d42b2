"""The physics gives, bit for bit, the states the code at bd895d0 gave.

The fixture test/data/physics_reference.npz was written by
``python tools/physics_reference.py --out test/data/physics_reference.npz`` before the physics
files were split by concept. Each working point takes another path through the kernels
(multirate with and without the free-flight step, the non-linear contact law and the
eliminator's end stop, the monolithic scheme, the empty machine).
"""
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))
import physics_reference  # noqa: E402

FIXTURE = np.load(ROOT / "test" / "data" / "physics_reference.npz")


@pytest.mark.parametrize("name", sorted(physics_reference.WORKING_POINTS))
def test_state_after_n_steps_equals_the_stored_reference_exactly(name):
    result = physics_reference.run(name)
    for key, value in result.items():
        ref = FIXTURE[f"{name}/{key}"]
        assert value.shape == ref.shape, key
        # exact: not a tolerance; a reordered sum would already differ in the last bit
        diff = np.max(np.abs(value - ref))
        assert np.array_equal(value, ref), f"{name}/{key}: max |diff| {diff:.3g}"


def test_reference_working_points_exercise_the_paths_they_are_named_after():
    stop = FIXTURE["multirate_4kg_pow_stop_160/record"]
    from conveyor_twin.physics import layout as L

    # beyond the 1.5 mm stroke: the stop acts
    assert np.abs(stop[:, L.REC_Q + L.TAU]).max() > 0.0015
    flying = FIXTURE["multirate_substeps_0.3kg_80N_165/record"]
    assert np.isfinite(flying).all() and np.ptp(flying[:, L.REC_FEED_V]) > 0.0
