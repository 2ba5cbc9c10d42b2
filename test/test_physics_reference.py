"""The physics gives, bit for bit, the states of the stored reference on the CPU it was written
for; and the earlier references within a stated tolerance.

The fixture test/data/physics_reference.npz was written by
``python tools/physics_reference.py --out test/data/physics_reference.npz`` on an AMD EPYC
(znver3, AVX2), with the compile target it names (physics/kernel.compile_target): numba compiles
for the CPU it runs on, and another one vectorises and contracts differently, so exactness holds
on that target only. test/data/physics_reference_8ec7b75.npz is the same code's fixture as the
AVX-512 hosts of 2026-12-24 wrote it (from 8ec7b75, after the speed-ups of issue 12: the surface's
Hermite weights formed once per sample, the cos/sin of the pitch shared by the surface and the
next machine step, the linear contact law evaluating the contact above each particle again, the
cos/sin of the angles carried by angle addition, the machine's RK4 stages as tuples), and
test/data/physics_reference_864d6d9.npz the fixture as the code at 864d6d9 (and bd895d0, before
the physics files were split by concept) wrote it, before those speed-ups. Each working point
takes another path through the kernels (multirate with and without the free-flight step, the
non-linear contact law and the eliminator's end stop, the monolithic scheme, the empty machine,
the resting feed's fewer sub-steps; that last point was added with them, so the fixture of
864d6d9 has no such point).
"""

import sys
from pathlib import Path

import numpy as np
import pytest

from conveyor_twin.physics.kernel import compile_target
from conveyor_twin.physics.simulation import Simulation

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))
import physics_reference  # noqa: E402

DATA = ROOT / "test" / "data"
FIXTURE = np.load(DATA / "physics_reference.npz")
#: the compile target the fixture was written for (physics/kernel.compile_target)
WRITTEN_FOR = tuple(str(v) for v in FIXTURE["compile_target"])
#: the earlier fixtures, by the commit that wrote them
EARLIER = {
    "8ec7b75": np.load(DATA / "physics_reference_8ec7b75.npz"),
    "864d6d9": np.load(DATA / "physics_reference_864d6d9.npz"),
}
#: Largest allowed difference from an earlier fixture over its runs (<= 0.05 s), in the units of
#: each entry (m, rad, m/s, rad/s, N) and relative to its size above 1 (a contact force of 32 N
#: moves by 2e-9 N with a 5e-13 m change in its compression). The convergence study
#: (docs/convergence.md) puts the discretisation error of the default numerics at ~1e-4 of the
#: trough amplitude (~1e-7 m); a rounding change (other code, or another CPU) must stay far below
#: that, and below a nanometre.
ROUNDING_TOLERANCE = 1e-9


def _against(fixture, name):
    """(key, computed, stored, largest difference) of every array of working point ``name``."""
    for key, value in physics_reference.run(name).items():
        ref = fixture[f"{name}/{key}"]
        assert value.shape == ref.shape, key
        yield key, value, ref, np.max(np.abs(value - ref))


def test_fixture_names_the_target_it_was_compiled_for():
    triple, cpu, features = WRITTEN_FOR
    assert triple and cpu and features.startswith("+")


@pytest.mark.parametrize("name", sorted(physics_reference.WORKING_POINTS))
def test_state_after_n_steps_equals_the_stored_reference_exactly(name):
    here = compile_target()
    if here != WRITTEN_FOR:
        pytest.skip(
            f"the fixture is exact for {WRITTEN_FOR[1]} only; this CPU compiles for {here[1]} "
            "(the rounding tests below hold here)"
        )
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
    "earlier, name",
    # the points each earlier code could run (864d6d9 had no resting-feed sub-steps)
    [
        (earlier, name)
        for earlier, fixture in EARLIER.items()
        for name in sorted(physics_reference.WORKING_POINTS)
        if f"{name}/state" in fixture
    ],
)
def test_state_after_n_steps_agrees_with_each_earlier_reference_to_rounding(earlier, name):
    for key, value, ref, diff in _against(EARLIER[earlier], name):
        allowed = ROUNDING_TOLERANCE * (1.0 + np.abs(ref))
        assert np.all(np.abs(value - ref) <= allowed), (
            f"{earlier}: {name}/{key}: max |diff| {diff:.3g}"
        )


@pytest.mark.parametrize("given", ["physics_reference.npz", "physics_reference"])
def test_writing_the_fixture_refuses_an_existing_file_without_overwrite(tmp_path, capsys, given):
    # numpy adds .npz to a name without it: that file is the one that must not be replaced
    existing = tmp_path / "physics_reference.npz"
    existing.write_bytes(b"the previous fixture")
    assert physics_reference.main(["--out", str(tmp_path / given)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "exists" in err[0] and "--overwrite" in err[0], err
    assert existing.read_bytes() == b"the previous fixture"
