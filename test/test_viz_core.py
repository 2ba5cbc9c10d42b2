"""The ROS-free visualisation core: decimation, mode parsing, schematic geometry,
recorder -> .rrd -> back.
"""

import math
from pathlib import Path

import numpy as np
import pytest
import rerun as rr

from conveyor_twin.errors import ConfigError
from conveyor_twin.params.sim import SIM_PARAMS
from conveyor_twin.params.spec import load_node_params
from conveyor_twin.params.viz import VIZ_PARAMS
from conveyor_twin.viz import entities as E
from conveyor_twin.viz.blueprint import build_blueprint
from conveyor_twin.viz.decimation import Decimator, MovingAverage
from conveyor_twin.viz.readback import Recording
from conveyor_twin.viz.recorder import TwinRecorder
from conveyor_twin.viz.scene import SERIES_STYLE
from conveyor_twin.viz.schematic import FEED_LAYER_SPACING_M, N_FEED_LAYERS, Geometry
from conveyor_twin.viz.rerun_mode import DEFAULT_CONNECT_URL, Outputs, parse_mode

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def geometry():
    return Geometry.from_sim_params(load_node_params(SIM_PARAMS, "sim_node"))


@pytest.fixture(scope="module")
def viz_params():
    return load_node_params(VIZ_PARAMS, "viz_node")


# --------------------------------------------------------------------------- decimation
def test_decimator_keeps_one_sample_per_slot_of_simulation_time():
    d = Decimator(250.0)
    kept = [k for k in range(4001) if d.accept(k / 1000.0)]  # 4 s at 1000 Hz
    assert len(kept) == 4 * 250 + 1
    assert set(np.diff(kept)) == {4}  # evenly spaced: every 4th stamp, float noise notwithstanding


def test_decimator_passes_slower_input_untouched():
    d = Decimator(250.0)
    assert all(d.accept(k / 200.0) for k in range(801))


def test_decimator_refuses_out_of_order_samples_but_restarts_after_a_reset():
    d = Decimator(10.0)
    assert d.accept(5.0)
    assert not d.accept(4.95)  # another topic's sample arriving late: not a new slot
    assert d.accept(5.1)
    assert d.accept(0.0)  # back by more than 1 s: a sim reset


def test_moving_average_of_a_sinusoid_over_whole_periods_is_its_mean():
    avg = MovingAverage(0.5)
    f = 26.0
    mean = None
    for k in range(3001):
        t = k / 1000.0
        mean = avg.add(t, 0.35 + 0.2 * math.sin(2 * math.pi * f * t))
    # the 0.5 s window holds 13 whole periods (500 samples): the swing cancels to float precision
    assert mean == pytest.approx(0.35, abs=1e-12)


# --------------------------------------------------------------------------- rerun_mode
@pytest.mark.parametrize(
    "text, display, expected",
    [
        ("auto", False, Outputs(serve=True)),
        ("auto", True, Outputs(spawn=True)),
        ("spawn", False, Outputs(spawn=True)),
        ("serve, save=/tmp/a.rrd", True, Outputs(serve=True, save=("/tmp/a.rrd",))),
        ("connect", False, Outputs(connect=(DEFAULT_CONNECT_URL,))),
        (
            "connect=rerun+http://10.0.0.2:9877/proxy,save=b.rrd,save=c.rrd",
            False,
            Outputs(connect=("rerun+http://10.0.0.2:9877/proxy",), save=("b.rrd", "c.rrd")),
        ),
        ("off", True, Outputs()),
    ],
)
def test_rerun_mode_items_combine(text, display, expected):
    assert parse_mode(text, display=display) == expected


@pytest.mark.parametrize(
    "text, words",
    [
        ("bogus", "unknown"),
        ("off,save=a.rrd", "cannot be combined"),
        ("save", "needs a path"),
        ("save=a.rrd,save=a.rrd", "twice"),
        ("connect=http://127.0.0.1:9876", "must start with"),
        ("serve=1", "takes no value"),
        (" , ", "empty"),
    ],
)
def test_bad_rerun_mode_is_refused_with_a_one_line_reason(text, words):
    with pytest.raises(ConfigError) as err:
        parse_mode(text, display=False)
    assert words in str(err.value) and "\n" not in str(err.value)


# --------------------------------------------------------------------------- schematic geometry
def test_geometry_comes_from_the_sim_parameters(geometry):
    assert geometry.vibrator_shafts_m == ((0.231, 0.045), (0.155, 0.177))
    assert geometry.unbalance_radii_m == (0.02, 0.02)
    assert math.degrees(geometry.vibration_angle_rad) == pytest.approx(30.0)
    assert geometry.length_m == pytest.approx(5 * 0.35)


def test_the_drawn_force_line_of_the_shafts_passes_through_the_mass_centre(geometry):
    (a1, h1), (a2, h2) = geometry.vibrator_shafts_m
    n = geometry.direction
    # shafts' joining line perpendicular to beta; their midpoint on the beta line through the
    # centre
    assert abs(np.dot([a1 - a2, h1 - h2], n)) < 1e-3
    mid = np.array([(a1 + a2) / 2, (h1 + h2) / 2])
    assert abs(mid[0] * n[1] - mid[1] * n[0]) < 1e-3


def test_feed_is_wrapped_over_the_trough_relative_to_it_and_vibrations_are_magnified(geometry):
    L = geometry.length_m
    columns = np.repeat((np.arange(5) - 2) * 0.35, N_FEED_LAYERS)
    layers = np.tile(np.arange(N_FEED_LAYERS), 5)
    nominal_z = geometry.feed_surface_height_m + FEED_LAYER_SPACING_M * layers
    transported = 3.0  # m along the endless trough
    trough_x, eta, mag = 0.002, 0.001, 20.0
    xy = geometry.feed_positions(columns + transported + trough_x, nominal_z + eta, trough_x, mag)
    rel = xy[:, 0] - mag * trough_x
    assert np.all((rel >= -L / 2) & (rel < L / 2))
    expected = np.mod(columns + transported + L / 2, L) - L / 2
    assert np.allclose(rel, expected, atol=1e-12)
    assert np.allclose(xy[:, 1], nominal_z + mag * eta, atol=1e-12)


def test_springs_join_the_ground_to_the_trough_points(geometry):
    x, z, pitch = 0.04, 0.02, 0.01
    c, s = math.cos(pitch), math.sin(pitch)
    for strip, (px, pz) in zip(geometry.springs(x, z, pitch), geometry.spring_points_m):
        assert np.allclose(strip[0], [px, geometry.ground_z_m])
        assert np.allclose(strip[-1], [c * px - s * pz + x, s * px + c * pz + z])


def test_eliminator_is_centred_on_the_mass_centre_and_aligned_with_beta(geometry):
    outline = geometry.eliminator_outline()[:4]
    assert np.allclose(outline.mean(axis=0), 0.0, atol=1e-12)
    long_side = outline[0] - outline[1]
    assert np.allclose(long_side / np.linalg.norm(long_side), geometry.direction)


# --------------------------------------------------------------------------- recorder -> .rrd
A, W = 2.5e-3, 166.0
BETA = math.radians(30.0)


def _feed_twin(rec: TwinRecorder, duration_s: float) -> None:
    """Synthetic samples at the sim's rates, straight into the recorder."""
    rec.on_frequency_setpoint(26.4)
    rec.on_motor_supply(0.0, W, 0.9 * W)
    rec.on_feed_mass(1.0)
    for k in range(round(duration_s * 1000) + 1):
        t = k / 1000.0
        s = math.sin(W * t)
        x, z, tau = A * math.cos(BETA) * s, A * math.sin(BETA) * s, 4 * A * s
        rec.on_trough(t, x, z)
        rec.on_tau(t, tau)
        if k % 5 == 0:
            rec.on_joints(
                t,
                dict(
                    trough_x=x,
                    trough_z=z,
                    trough_pitch=1e-4 * s,
                    vibrator_1=W * t,
                    vibrator_2=W * t,
                    eliminator_tau=tau,
                ),
                dict(vibrator_1=W, vibrator_2=W),
            )
            rec.on_particles(
                t,
                [(c - 2) * 0.35 + 0.35 * t for c in range(5) for _ in range(4)],
                [0.12 + j * 0.01 for _ in range(5) for j in range(4)],
            )
        if k % 20 == 0:
            rec.on_output_frequency(26.4)
        if k % 100 == 0:
            rec.on_vibration(t, W / (2 * math.pi), A, 30.0)
            rec.on_transport_velocity(t, 0.35)
            f = np.linspace(0.0, 50.0, 64)
            rec.on_spectrum(t, f, A * np.exp(-((f - 26.4) ** 2)))
            rec.on_characteristic(t, W - np.arange(k // 100 + 1), np.full(k // 100 + 1, A))
        if k % 1000 == 0:
            rec.on_real_time_factor(t, 0.9)
        if k == 1500:
            rec.on_feed_mass(2.0)
        if k % 200 == 0:
            rec.flush()


@pytest.fixture(scope="module")
def recording(tmp_path_factory, geometry, viz_params):
    path = tmp_path_factory.mktemp("viz") / "core.rrd"
    stream = rr.RecordingStream(E.APPLICATION_ID, recording_id="test_viz_core")
    stream.set_sinks(
        rr.FileSink(str(path)), default_blueprint=build_blueprint(geometry, 0.5, 30.0)
    )
    rec = TwinRecorder(stream, viz_params, geometry, velocity_from_particles=True)
    _feed_twin(rec, 3.0)
    rec.close()
    stream.disconnect()
    return Recording(path)


def test_recording_holds_every_entity_and_the_blueprint(recording):
    assert set(E.TEMPORAL) <= recording.entities()
    assert set(E.STATIC) <= recording.static_entities()
    assert recording.blueprint_count >= 1


def test_sample_counts_are_duration_times_rate(recording):
    # 3 s; series 250 Hz on 1000 Hz input, 200 Hz input passes; schematic 50 Hz;
    # held 10 Hz (+ changes)
    counts = {path: len(recording.scalars(path)[0]) for path in SERIES_STYLE}
    assert counts[E.TROUGH_X] == counts[E.TAU] == 3 * 250 + 1
    assert counts[E.SPEED_VIBRATORS[0]] == 3 * 200 + 1
    assert counts[E.VELOCITY_INSTANT] == 3 * 200  # differences of 601 particle samples
    assert counts[E.DOMINANT_FREQUENCY] == 3 * 10 + 1
    assert 3 * 10 <= counts[E.DRIVE_OUTPUT] <= 3 * 10 + 2
    assert 3 * 10 + 1 <= counts[E.FEED_MASS] <= 3 * 10 + 3  # + the change at 1.5 s
    assert len(recording.rows(E.TROUGH, "Transform3D:translation")[0]) == 3 * 50 + 1
    assert len(recording.rows(E.FEED, "Points2D:positions")[0]) == 3 * 50 + 1
    assert len(recording.rows(E.SPECTRUM, "BarChart:values")[0]) == 3 * 5 + 1
    assert len(recording.rows(E.STATUS, "TextDocument:text")[0]) == 3 * 2 + 1


def test_values_are_what_was_fed(recording, viz_params):
    t, x = recording.scalars(E.TROUGH_X)
    assert np.max(np.abs(x - A * math.cos(BETA) * np.sin(W * t))) < 1e-12
    t, tau = recording.scalars(E.TAU)
    assert np.max(np.abs(tau - 4 * A * np.sin(W * t))) < 1e-12
    # the feed moves at 0.35 m/s: the particle-derived velocity is exact, so is its average
    _, v = recording.scalars(E.VELOCITY_INSTANT)
    assert np.allclose(v, 0.35, atol=1e-9)
    _, v = recording.scalars(E.VELOCITY_AVERAGE)
    assert np.allclose(v, 0.35, atol=1e-9)
    t, m = recording.scalars(E.FEED_MASS)
    assert set(m[t < 1.5]) == {1.0} and set(m[t > 1.5]) == {2.0}
    mag = viz_params["displacement_magnification"]
    t, moves = recording.rows(E.TROUGH, "Transform3D:translation")
    moves = np.array(moves)[:, 0, :]  # one translation a row
    assert np.allclose(moves[:, 0], mag * A * math.cos(BETA) * np.sin(W * t), atol=1e-7)  # float32
    t, q = recording.rows(E.UNBALANCES[0], "Transform3D:quaternion")
    q = np.array(q)[:, 0, :]
    angle = 2 * np.arctan2(q[:, 2], q[:, 3])
    assert np.allclose(np.mod(angle - W * t + math.pi, 2 * math.pi) - math.pi, 0.0, atol=1e-5)
    t, charts = recording.bars(E.CHARACTERISTIC)
    speeds, amplitudes = charts[-1]  # logged at 3.0 s: the 31 points fed so far, sorted by speed
    assert np.array_equal(speeds, W - np.arange(31)[::-1]) and np.all(amplitudes == A)
    _, spectra = recording.bars(E.SPECTRUM)
    f, a = spectra[-1]
    assert np.allclose(a, A * np.exp(-((f - 26.4) ** 2)), rtol=1e-12)


def test_the_newest_chart_is_logged_even_inside_a_decimation_slot(tmp_path, geometry, viz_params):
    stream = rr.RecordingStream(E.APPLICATION_ID)
    stream.set_sinks(rr.FileSink(str(tmp_path / "charts.rrd")))
    rec = TwinRecorder(stream, viz_params, geometry)
    for i in range(3):  # three characteristics 10 ms apart: one 5 Hz slot
        rec.on_characteristic(1.0 + 0.01 * i, [160.0 - j for j in range(i + 1)], [A] * (i + 1))
    rec.close()
    stream.disconnect()
    t, charts = Recording(tmp_path / "charts.rrd").bars(E.CHARACTERISTIC)
    assert list(t) == [1.0, 1.02] and len(charts[-1][0]) == 3


def test_status_names_the_current_values(recording):
    _, texts = recording.texts(E.STATUS)
    assert (
        "| feed mass | 2 kg |" in texts[-1]
        and "166.0 / 166.0 rad/s" in texts[-1]
        and "x20" in texts[-1]
    )
