"""A diverging state is reported as a typed error and the last good state is kept."""

import numpy as np
import pytest

from conveyor_twin.errors import DivergenceError
from conveyor_twin.physics.simulation import Simulation

# RK4 is unstable for omega*dt > 2.8: a 1e12 N/m contact on 15 g particles at dt = 1e-4 s diverges
# with the sub-steps fixed (contact_steps_per_period 0; else the feed takes 3900 a step)
UNSTABLE = {
    "contact_stiffness_n_m": 1.0e12,
    "time_step_s": 1.0e-4,
    "feed_mass_kg": 0.3,
    "contact_steps_per_period": 0.0,
}


@pytest.mark.parametrize("integrator, substeps", [("multirate", 1), ("monolithic", 1)])
def test_divergence_raises_with_the_last_good_time_and_keeps_a_finite_state(integrator, substeps):
    sim = Simulation({**UNSTABLE, "integrator": integrator, "contact_substeps": substeps})
    sim.presynchronise(160.0, 144.0)
    with pytest.raises(DivergenceError) as exc:
        sim.advance(0.5, 1e-3)
    assert np.all(np.isfinite(sim.state))
    assert 0.0 <= exc.value.last_good_time_s == sim.time_s < 0.5
    assert "last good state is kept" in str(exc.value)


def test_a_state_set_to_nan_is_caught_on_the_first_step():
    sim = Simulation()
    sim.state[0] = np.nan
    with pytest.raises(DivergenceError):
        sim.advance(1e-4, 1e-5)
