"""A run split into chunks (as sim_node advances) repeats the unsplit run bit for bit."""

import numpy as np
import pytest

from conveyor_twin.physics.simulation import Simulation


@pytest.mark.parametrize(
    "values, seconds",
    [
        ({"feed_mass_kg": 1.0}, 0.6),  # default: sub-steps and free flight
        ({"feed_mass_kg": 1.0, "integrator": "monolithic", "contact_substeps": 1}, 0.1),
    ],
)
def test_a_run_split_into_chunks_repeats_the_unsplit_run_exactly(values, seconds):
    whole, split = Simulation(values), Simulation(values)
    for sim in (whole, split):
        sim.presynchronise(160.0, 144.0)
    ref = whole.advance(seconds, 1e-3)
    chunks = [split.advance(0.01, 1e-3) for _ in range(int(round(seconds / 0.01)))]
    assert np.array_equal(np.concatenate([c.data for c in chunks]), ref.data)
    assert np.array_equal(split.state, whole.state) and np.array_equal(split.q_feed, whole.q_feed)
