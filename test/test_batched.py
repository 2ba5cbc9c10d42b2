"""The batched streams: a chunk's tables carry what the SPEC topics carry, through one message."""

import numpy as np
import pytest

from conveyor_twin.nodes import batched
from conveyor_twin.params.sim import SIM_PARAMS
from conveyor_twin.params.spec import load_node_params
from conveyor_twin.physics import layout as L
from conveyor_twin.runner import samples
from conveyor_twin.runner.twin import TwinRunner

SPEED = 160.0


@pytest.fixture(scope="module")
def chunk():
    values = load_node_params(
        SIM_PARAMS, "sim_node", overrides={"initial_synchronous_speed_rad_s": SPEED}
    )
    runner = TwinRunner(values)
    records = [runner.chunk() for _ in range(3)]
    return runner, records[-1]


def test_each_stream_has_its_rate_and_its_named_columns(chunk):
    runner, record = chunk
    tables = samples.tables(runner, record, samples.COLUMNS)
    chunk_s = runner.plan.chunk_s
    for stream, rate_hz in (
        ("displacement", 1000.0),
        ("joint_state", 200.0),
        ("particles", 200.0),
        ("clock", 100.0),
    ):
        table = tables[stream]
        assert table.shape == (round(rate_hz * chunk_s), len(samples.COLUMNS[stream]))
        # stamps on the stream's own grid, inside the chunk
        assert np.all(np.diff(table[:, 0]) == pytest.approx(1.0 / rate_hz, abs=1e-9))
        assert record.t[0] - 1e-12 <= table[0, 0] and table[-1, 0] <= record.t[-1] + 1e-12


def test_the_tables_hold_the_published_conventions_bit_for_bit(chunk):
    runner, record = chunk
    tables = samples.tables(runner, record, ("displacement", "joint_state", "particles"))
    q = runner.coordinates(record)
    i = runner.plan.select("displacement", record.t)
    d = tables["displacement"]
    assert np.array_equal(d[:, 1], q[i, L.X]) and np.array_equal(d[:, 2], q[i, L.Y])
    assert np.array_equal(d[:, 4], record.qd[i, L.TAU])
    assert np.array_equal(d[:, 5], -runner.sim.p[L.P_K_TAU] * q[i, L.TAU])
    assert np.array_equal(d[:, 6], record.feed_velocity[i])
    j = runner.plan.select("joint_state", record.t)
    assert np.array_equal(tables["joint_state"][:, 1:], np.column_stack([q[j], record.qd[j]]))
    xs, zs = runner.particle_positions(record)
    k = runner.plan.select("particles", record.t)
    assert np.array_equal(tables["particles"][:, 1:], np.column_stack([xs[k], zs[k]]))
    # presynchronised at 160 rad/s: the vibrator speed columns are the speeds
    speeds = tables["joint_state"][:, 1 + L.N_Q + L.PHI1]
    assert speeds == pytest.approx(SPEED, rel=0.01)


def test_only_the_asked_streams_are_built(chunk):
    runner, record = chunk
    assert set(samples.tables(runner, record, ("clock",))) == {"clock"}


def test_the_tables_go_through_one_message_unchanged_and_name_their_columns(chunk):
    from std_msgs.msg import Float64MultiArray

    runner, record = chunk
    tables = samples.tables(runner, record, ("displacement", "joint_state", "particles"))
    msg = batched.fill(Float64MultiArray(), tables)
    labels = [d.label.split(":") for d in msg.layout.dim]
    assert [s for s, _ in labels] == list(tables)
    assert [c.split(",") for _, c in labels] == [list(samples.COLUMNS[s]) for s in tables]
    back = batched.read(msg)
    assert all(np.array_equal(back[s], tables[s]) for s in tables)
    # the reused message takes batches of other lengths and other streams
    shorter = batched.read(batched.fill(msg, {"particles": tables["particles"][:1]}))
    assert list(shorter) == ["particles"]
    assert np.array_equal(shorter["particles"], tables["particles"][:1])


def test_a_batch_whose_layout_does_not_fit_its_data_is_refused_in_one_line(chunk):
    from std_msgs.msg import Float64MultiArray

    runner, record = chunk
    tables = samples.tables(runner, record, ("joint_state",))
    msg = batched.fill(Float64MultiArray(), tables)
    rows = len(tables["joint_state"])
    msg.data = msg.data[:-1]
    with pytest.raises(ValueError) as info:
        batched.read(msg)
    assert str(info.value) == (
        f"table 'joint_state' of {rows} x 13 runs past the {rows * 13 - 1} values"
    )
    msg.layout.dim[0].stride = 12
    with pytest.raises(ValueError, match="^table 'joint_state' has 12 columns; expected 13$"):
        batched.read(msg)
    msg = batched.fill(Float64MultiArray(), tables)
    msg.data.append(0.0)
    with pytest.raises(ValueError, match=f"^the tables hold {rows * 13} of the {rows * 13 + 1} "):
        batched.read(msg)


class _Node:
    """What BatchedInput asks of a node: its subscriptions, kept to be fed by hand."""

    def __init__(self):
        self.callbacks, self.destroyed = {}, []

    def create_subscription(self, msg_type, topic, callback, qos):
        self.callbacks[topic] = callback
        return topic

    def destroy_subscription(self, subscription):
        self.destroyed.append(subscription)


def _stamped(t_s: float):
    from geometry_msgs.msg import Vector3Stamped

    msg = Vector3Stamped()
    batched.I.stamp(msg.header.stamp, t_s)
    return msg


def displacement_batch(t_s: np.ndarray, x_m=0.0):
    """A batched/samples message of trough displacements at ``t_s`` (x ``x_m``, the rest 0)."""
    from std_msgs.msg import Float64MultiArray

    table = np.zeros((len(t_s), len(samples.COLUMNS["displacement"])))
    table[:, 0] = t_s
    table[:, 1] = x_m
    return batched.fill(Float64MultiArray(), {"displacement": table})


def _handing_over(spec_taken: bool = True):
    """A BatchedInput of displacements on a stand-in node: (node, the times taken, SPEC sample
    callback, batch callback); SPEC samples count as taken (their stamp) unless told not to."""
    node, taken = _Node(), []
    inputs = batched.BatchedInput(node, {"displacement": lambda t: taken.extend(t[:, 0])})
    inputs.spec(
        "displacement",
        None,
        "trough/displacement",
        None,
        lambda m: taken.append(batched.I.seconds(m.header.stamp)) if spec_taken else None,
    )
    return node, taken, node.callbacks["trough/displacement"], node.callbacks[batched.I.BATCHED]


def test_the_hand_over_from_spec_samples_run_ahead_neither_repeats_a_sample_nor_goes_back():
    # The SPEC samples reached 1.120 s before the batch of 1.081-1.100 s was taken (topics keep
    # no order between them), then a SPEC sample comes late, then batches of 20 samples go on.
    node, taken, spec, batch = _handing_over()
    ms = np.arange(1001, 1181) * 1e-3
    for t in ms[ms <= 1.1205]:
        spec(_stamped(t))
    for first in (1.081, 1.101, 1.121, 1.141):
        batch(displacement_batch(first + np.arange(20) * 1e-3))
        if first == 1.081:
            spec(_stamped(1.121))
    assert node.destroyed == ["trough/displacement"]
    np.testing.assert_allclose(taken, ms[ms <= 1.1605], atol=1e-9)
    assert np.all(np.diff(taken) > 0)


def test_a_reset_while_handing_over_passes_the_new_batches_uncut():
    # SPEC samples reached 2.0 s, the first batch (1.900-1.999 s) held only those, then the
    # simulation was reset: its batches from 0 s are new samples, not repeats of the SPEC ones
    _, taken, spec, batch = _handing_over(spec_taken=False)
    spec(_stamped(2.0))
    for first in (1.9, 0.001, 0.101):
        batch(displacement_batch(first + np.arange(100) * 1e-3))
    np.testing.assert_allclose(taken, np.arange(1, 201) * 1e-3, atol=1e-9)


def test_the_hand_over_on_the_sample_grid_gives_each_sample_once_whatever_its_stamp_rounding():
    # a stamp is whole nanoseconds: for about a quarter of the 10 kHz grid's times the stamp read
    # back in seconds lies below the row's own time, which then passed as newer and came twice
    grid = 1e-5 * 10 * np.arange(10000, 10200)  # 1.0000-1.0199 s, as the sim's records make it
    rounded_down = 0
    for k in range(5, 180):
        _, taken, spec, batch = _handing_over()
        for t in grid[: k + 1]:
            spec(_stamped(t))
        rounded_down += batched.I.seconds(_stamped(grid[k]).header.stamp) < grid[k]
        batch(displacement_batch(grid[k - 4 : k + 16]))
        assert len(taken) == k + 16, k
        np.testing.assert_allclose(taken, grid[: k + 16], atol=1e-9)
    assert rounded_down > 10  # the grid holds the case


def test_a_reset_inside_the_first_batch_passes_the_rows_after_it_uncut():
    # SPEC samples reached 2.0 s; the first batch holds 1.951-2.0 s (repeats), then the reset's
    # 0.001-0.050 s (new samples, below the last SPEC time)
    _, taken, spec, batch = _handing_over(spec_taken=False)
    spec(_stamped(2.0))
    before, after = 1.951 + np.arange(50) * 1e-3, 0.001 + np.arange(50) * 1e-3
    batch(displacement_batch(np.concatenate([before, after])))
    batch(displacement_batch(0.051 + np.arange(50) * 1e-3))
    np.testing.assert_allclose(taken, np.arange(1, 101) * 1e-3, atol=1e-9)
