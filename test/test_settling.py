"""The settling criterion (physics/settling.py): the change still to come, extrapolated from the
blocks, and when a run counts as steady."""

import math
from types import SimpleNamespace

import numpy as np
import pytest

from conveyor_twin.physics.settling import (
    MAX_RATIO,
    RESTING_THROW,
    BlockLengths,
    Settling,
    SteadyDetector,
)
from conveyor_twin.physics.simulation import Record, presynchronised
from conveyor_twin.physics import steady
from conveyor_twin.physics.steady import Settled, measurement, run_steady, settle
from conveyor_twin.physics.window import Window

LIMIT = 1.0e-3


def _remaining(values):
    s = Settling()
    for v in values:
        s.add(v)
    return s.remaining()


def _geometric(ratio, n, start=1e-4):
    return [LIMIT + start * ratio**k for k in range(n)]


@pytest.mark.parametrize("ratio", [0.3, 0.5, 0.9])
def test_a_monotone_geometric_approach_has_exactly_its_distance_from_the_limit_to_come(ratio):
    values = _geometric(ratio, 6)
    assert _remaining(values) == pytest.approx(abs(values[-1] - LIMIT), rel=1e-9)


@pytest.mark.parametrize("ratio", [-0.3, -0.5, -0.9])
def test_a_swing_about_the_limit_counts_as_a_slow_approach_never_as_less(ratio):
    values = _geometric(ratio, 6)
    q = abs(ratio)
    last = abs(values[-1] - values[-2])
    assert _remaining(values) == pytest.approx(last * q / (1.0 - q), rel=1e-9)
    assert _remaining(values) > abs(values[-1] - LIMIT)


def test_fewer_than_three_blocks_give_no_estimate():
    assert _remaining([]) == math.inf
    assert _remaining(_geometric(0.5, 2)) == math.inf


def test_a_monotone_approach_slower_than_the_cap_counts_19_last_changes():
    values = _geometric(0.99, 5)
    last = abs(values[-1] - values[-2])
    assert MAX_RATIO / (1.0 - MAX_RATIO) == pytest.approx(19.0)
    assert _remaining(values) == pytest.approx(19.0 * last, rel=1e-9)


def test_a_sequence_that_stops_changing_has_nothing_to_come():
    assert _remaining([1.0, 2.0, 2.0]) == 0.0
    # a step after a pause is taken as the start of a slow approach
    assert _remaining([2.0, 2.0, 2.5]) == pytest.approx(0.5 * 19.0)


def _window(amplitude_m, tau_m=2e-3, speed=160.0):
    return SimpleNamespace(
        trough=SimpleNamespace(amplitude_m=amplitude_m), tau_amplitude_m=tau_m, speed_rad_s=speed
    )


def _blocks_until_steady(amplitudes, tolerance=0.005):
    d = SteadyDetector(tolerance)
    for n, a in enumerate(amplitudes, start=1):
        if d.add(_window(a)):
            return n
    return None


def test_a_trough_swinging_by_a_fortieth_of_the_tolerance_is_steady_at_the_fourth_block():
    # +-0.0125 %: each change is 0.025 % of the amplitude, 19 of them 0.475 %, below the 0.5 %
    swing = [LIMIT * (1.0 + 1.25e-4 * (-1) ** k) for k in range(10)]
    assert _blocks_until_steady(swing) == 4


def test_a_trough_swinging_by_a_tenth_of_the_tolerance_is_never_steady():
    # +-0.05 %, the scatter seen at 2 kg / 135 rad/s: 19 changes of 0.1 % exceed the 0.5 %
    swing = [LIMIT * (1.0 + 5e-4 * (-1) ** k) for k in range(40)]
    assert _blocks_until_steady(swing) is None


def test_a_monotone_approach_is_steady_once_its_tail_is_within_the_tolerance():
    # 10 % off, halving per block: the tail after block n is 0.1 * 0.5**(n-1) of the limit,
    # below 0.5 % from n = 6 on; two such blocks in a row: steady at block 7
    approach = [LIMIT * (1.0 + 0.1 * 0.5**k) for k in range(20)]
    assert _blocks_until_steady(approach) == 7


def test_a_settling_time_that_is_not_whole_blocks_ends_on_it_without_a_sliver_of_a_block():
    """1.02 s in 0.5 s blocks: the last block is 0.52 s, not a 0.02 s one shorter than a period
    (the periodic start leaves settling times that are not whole blocks)."""
    sim = presynchronised({"feed_mass_kg": 1.0}, 160.0, 0.1)
    assert not settle(sim, 1.02, tolerance=1e-12).steady
    assert sim.time_s == pytest.approx(1.02, abs=1e-9)


def test_a_settling_time_the_periodic_start_leaves_shorter_than_a_period_is_spent_unjudged():
    """--settle 0.2 at 4 kg/150 rad/s: the periodic start takes all but a sliver, which holds no
    vibration period (the run used to end in "the measurement window is shorter than one
    vibration period", naming the wrong window)."""
    sim = presynchronised({"feed_mass_kg": 4.0}, 150.0, 0.1)
    assert not settle(sim, 0.02).steady
    assert sim.time_s == pytest.approx(0.02, abs=1e-9)
    point = run_steady({"feed_mass_kg": 4.0}, 150.0, settle_max_s=0.2, measure_s=0.5)
    assert not point["settled"] and point["settle_time_s"] == pytest.approx(0.2, abs=1e-3)
    assert point["trough_amplitude_m"] == pytest.approx(0.257e-3, rel=0.02)


def _block_lengths(feed_mass_kg, speed_rad_s, seconds, start_throw_number=math.nan):
    sim = presynchronised({"feed_mass_kg": feed_mass_kg}, speed_rad_s, 0.1)
    lengths = []
    advance = sim.advance

    def recorded(length, every):
        lengths.append(round(length, 9))
        return advance(length, every)

    sim.advance = recorded
    never = settle(sim, seconds, tolerance=1e-12, start_throw_number=start_throw_number)
    assert not never.steady  # every block taken
    return lengths


def test_a_resting_feed_settles_in_half_blocks_after_its_first_and_a_hopping_one_in_whole_ones():
    # throw number 0.29 in the first block at 4 kg / 150 rad/s, 5.1 at 1 kg / 163 rad/s
    assert _block_lengths(4.0, 150.0, 2.0) == [0.5] + [0.25] * 6
    assert _block_lengths(1.0, 163.0, 2.0) == [0.5] * 4


def test_a_start_known_to_rest_is_judged_on_half_blocks_from_its_first_until_the_feed_hops():
    assert _block_lengths(4.0, 150.0, 2.0, start_throw_number=0.3) == [0.25] * 8
    # told wrongly: at 1 kg / 163 rad/s the first half block shows the feed hopping
    # (the last 0.25 s: what the 2 s leave after 0.25 + 3 x 0.5, not a half block)
    assert _block_lengths(1.0, 163.0, 2.0, start_throw_number=0.3) == [0.25] + [0.5] * 3 + [0.25]


def test_a_resting_feeds_half_blocks_start_with_the_first_blocks_second_half(monkeypatch):
    """At 4 kg/150 rad/s the first 0.5 s block shows the feed resting: the detector starts afresh
    on 0.25 s blocks, and the first of them is that block's second half, judged before anything
    more is simulated."""
    judged = []  # (simulated time when judged, window length)
    sim = presynchronised({"feed_mass_kg": 4.0}, 150.0, 0.1)

    class Recording(steady.SteadyDetector):
        def add(self, w):
            judged.append((sim.time_s, w.duration_s))
            return super().add(w)

    monkeypatch.setattr(steady, "SteadyDetector", Recording)
    assert not settle(sim, 1.5, tolerance=1e-12).steady
    period = 2.0 * math.pi / 150.0
    assert judged[0][0] == pytest.approx(0.5, abs=1e-9)
    assert 0.25 - period - 1e-4 < judged[0][1] <= 0.25
    assert [t for t, _ in judged] == pytest.approx([0.5, 0.75, 1.0, 1.25, 1.5], abs=1e-9)


def test_a_resting_feed_settled_in_half_blocks_measures_what_a_10_s_settle_does():
    values = {"feed_mass_kg": 4.0}
    quick = run_steady(values, 150.0)
    slow = run_steady(values, 150.0, settle_max_s=10.0, tolerance=1e-12)
    assert quick["settled"]  # 1.42 s: the periodic start's 0.42 s and four half blocks
    assert quick["settle_time_s"] == pytest.approx(1.419, abs=1e-3)
    assert not slow["settled"] and slow["settle_time_s"] == pytest.approx(10.0, abs=1e-3)
    for name in ("trough_amplitude_m", "tau_amplitude_m", "transport_velocity_m_s"):
        assert quick[name] == pytest.approx(slow[name], rel=2e-3), name


def test_half_blocks_while_the_first_block_rests_and_whole_ones_for_good_once_the_feed_hops():
    resting, hopping = RESTING_THROW - 0.01, RESTING_THROW
    blocks = BlockLengths(0.5)
    assert blocks.after(resting) and blocks.length_s == 0.25  # the detector starts afresh
    assert not blocks.after(resting) and blocks.length_s == 0.25
    assert blocks.after(hopping) and blocks.length_s == 0.5  # afresh again, on whole blocks
    assert not blocks.after(resting) and blocks.length_s == 0.5  # never back
    blocks = BlockLengths(0.5)
    assert not blocks.after(hopping) and blocks.length_s == 0.5  # the first block counts
    assert not blocks.after(resting) and blocks.length_s == 0.5


def test_a_start_known_to_rest_takes_half_blocks_from_the_first_and_whole_ones_once_it_hops():
    resting, hopping = RESTING_THROW - 0.01, RESTING_THROW
    blocks = BlockLengths(0.5, start_throw_number=resting)
    assert blocks.length_s == 0.25
    assert not blocks.after(resting) and blocks.length_s == 0.25  # nothing starts afresh
    assert blocks.after(hopping) and blocks.length_s == 0.5
    for unknown_or_hopping in (math.nan, hopping):
        blocks = BlockLengths(0.5, start_throw_number=unknown_or_hopping)
        assert blocks.length_s == 0.5  # a whole first block, judged as without a start
        assert blocks.after(resting) and blocks.length_s == 0.25


def test_a_steady_run_is_measured_from_the_two_blocks_that_proved_it_steady():
    """The working point (whole blocks): the window is the two 0.5 s blocks the criterion judged
    steady and 1 s more, and measures what the 2 s after them measure."""
    sim = presynchronised({"feed_mass_kg": 1.0}, 160.0, 0.1)
    settled = settle(sim, 20.0)
    assert settled.steady and settled.proof[-1].t[-1] == pytest.approx(sim.time_s, abs=1e-12)
    settle_time = sim.time_s
    assert settled.proof[0].t[0] == pytest.approx(settle_time - 1.0 + 1e-4, abs=1e-9)
    after = sim.advance(2.0, 1e-4)  # what a measurement after the settling time would take
    sim2 = presynchronised({"feed_mass_kg": 1.0}, 160.0, 0.1)
    reused = measurement(sim2, settle(sim2, 20.0), 2.0, 1e-4)  # the same run, from its proof
    assert sim2.time_s == pytest.approx(settle_time + 1.0, abs=1e-9)  # 1 s simulated, not 2
    assert len(reused.t) == 20_000 and np.all(np.diff(reused.t) > 0)
    assert reused.t[-1] - reused.t[0] == pytest.approx(2.0 - 1e-4, abs=1e-9)
    a, b = Window.of(reused), Window.of(after)
    for name in ("tau_amplitude_m", "transport_velocity_m_s", "speed_rad_s"):
        assert getattr(a, name) == pytest.approx(getattr(b, name), rel=5e-3), name
    assert a.trough.amplitude_m == pytest.approx(b.trough.amplitude_m, rel=5e-3)


def test_a_measurement_shorter_than_the_proof_takes_its_tail_and_an_unsteady_one_runs_whole():
    sim = presynchronised({"feed_mass_kg": 4.0}, 150.0, 0.1)
    proof = sim.advance(1.0, 1e-4)
    t = sim.time_s
    tail = measurement(sim, Settled(True, (proof,)), 0.6, 1e-4)
    assert sim.time_s == t  # nothing simulated
    assert np.array_equal(tail.t, proof.t[-6000:]) and np.array_equal(
        tail.data, proof.data[-6000:]
    )
    fresh = measurement(sim, Settled(False), 0.6, 1e-4)
    assert sim.time_s == pytest.approx(t + 0.6, abs=1e-9) and len(fresh.t) == 6000
    # the same proof in two blocks, the window's start in the first
    split = (Record(proof.t[:7000], proof.data[:7000]), Record(proof.t[7000:], proof.data[7000:]))
    assert np.array_equal(measurement(sim, Settled(True, split), 0.6, 1e-4).data, tail.data)
    assert sim.time_s == pytest.approx(t + 0.6, abs=1e-9)  # nothing more simulated
    # a proof sampled at another interval than the window's is not mixed into it
    coarse = measurement(sim, Settled(True, (proof,)), 0.6, 2e-4)
    assert sim.time_s == pytest.approx(t + 1.2, abs=1e-9) and len(coarse.t) == 3000
