"""viz_node in save mode, fed over real DDS by benchmarks/viz_synthetic_twin.py (known sinusoids).

Two viz_nodes record the same run: one with the defaults (200 Hz topics), one with fast_topics
(the 1000 Hz topics). Read back with rerun.chunk.RrdReader: every documented entity is present,
sample counts are duration x rate, values are what was published.
"""

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from conveyor_twin.viz import entities as E
from conveyor_twin.viz.readback import Recording
from ros_graph import private_env

ROOT = Path(__file__).resolve().parents[1]
DURATION_S = 4.0
RTF = 0.25  # simulated seconds per wall second: three processes on two (shared) cores must keep up
#: best-effort DDS may drop samples under load; at most this fraction (or one sample) may be
#: missing
LOSS = 0.03
MAGNIFICATION = 20.0


def _expect(times, rate_hz: float, what: str, end_s: float, offset: int = 1) -> None:
    """``times`` hold one sample per 1/rate from the first received one to ``end_s``.

    The count is taken over the span actually received: a best-effort reader that matches the
    writer a moment after the writer matched it misses the first samples (DDS discovery runs both
    ways, at its own pace on a loaded machine), which says nothing about this node. That span must
    start within the first simulated second and end at the last sample.
    """
    assert times[0] <= 1.0 and times[-1] == pytest.approx(end_s, abs=1.0 / rate_hz), (
        f"{what}: received {times[0]:.3f}..{times[-1]:.3f} s"
    )
    expected = (
        math.floor(times[-1] * rate_hz + 1e-6) - math.floor(times[0] * rate_hz + 1e-6) + offset
    )  # slots
    allowed = max(1, math.ceil(LOSS * expected))
    assert expected - allowed <= len(times) <= expected, (
        f"{what}: {len(times)} samples, expected {expected} (<= {allowed} lost)"
    )


def _viz(env, name: str, path: Path, *extra: str) -> subprocess.Popen:
    return subprocess.Popen(
        [
            sys.executable,
            "-m",
            "conveyor_twin.nodes.viz_node",
            "--ros-args",
            "-r",
            f"__node:={name}",
            "-p",
            f"rerun_mode:=save={path}",
            "-p",
            f"displacement_magnification:={MAGNIFICATION}",
            # a deep queue rides out the scheduler stalls of a loaded 2-core machine
            "-p",
            "queue_depth:=1000",
            *extra,
        ],
        cwd=ROOT,
        env=env,
        stderr=subprocess.PIPE,
        text=True,
    )


def _stop(proc: subprocess.Popen) -> tuple[int, str]:
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
    try:
        _, err = proc.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        proc.kill()
        _, err = proc.communicate()
    return proc.returncode, err


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("viz_recording")
    env = private_env(PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    paths = {"default": tmp / "default.rrd", "fast": tmp / "fast.rrd"}
    viz = {
        "default": _viz(env, "viz_node", paths["default"]),
        "fast": _viz(env, "viz_fast", paths["fast"], "-p", "fast_topics:=true"),
    }
    started = time.monotonic()
    try:
        twin = subprocess.run(
            [
                sys.executable,
                str(ROOT / "benchmarks" / "viz_synthetic_twin.py"),
                "--duration",
                str(DURATION_S),
                "--rtf",
                str(RTF),
                "--wait-fast-topics",
            ],
            cwd=ROOT,
            env=env,
            capture_output=True,
            text=True,
            timeout=120,
        )
    finally:
        stopped = {name: _stop(proc) for name, proc in viz.items()}
    assert twin.returncode == 0, twin.stderr
    for name, (code, err) in stopped.items():
        assert code == 0, f"{name}: exit {code}: {err}"
    truth = json.loads(twin.stdout.strip().splitlines()[-1])
    # from the twin's start to the nodes' end: no sample reaches a node outside it
    truth["wall_s"] = time.monotonic() - started
    return truth, {name: Recording(path) for name, path in paths.items()}


def _fit_amplitude(t, y, omega):
    """Least-squares amplitude of y = a sin(wt) + b cos(wt)."""
    basis = np.c_[np.sin(omega * t), np.cos(omega * t)]
    (a, b), *_ = np.linalg.lstsq(basis, y, rcond=None)
    return math.hypot(a, b)


@pytest.mark.parametrize("which", ["default", "fast"])
def test_every_documented_entity_is_recorded(run, which):
    _, recordings = run
    rec = recordings[which]
    assert set(E.TEMPORAL) <= rec.entities(), sorted(set(E.TEMPORAL) - rec.entities())
    assert set(E.STATIC) <= rec.static_entities()
    assert rec.blueprint_count >= 1  # the default layout travels with the recording


def test_a_file_only_recording_is_sent_every_file_flush_period(run):
    # save= alone: one chunk per entity every file_flush_period_s (2 s shipped), not every
    # flush_period_s (0.2 s, for a watching viewer); the file sink keeps an index entry per chunk
    truth, recordings = run
    flushes = truth["wall_s"] / 2.0
    for path in (E.TROUGH_X, E.FEED, E.TROUGH):
        chunks = recordings["default"].chunk_count(path)
        assert 1 <= chunks <= flushes + 2, (path, chunks, truth["wall_s"])


def test_docs_name_every_entity():
    text = (ROOT / "docs" / "rerun.md").read_text()
    missing = [p for p in (*E.TEMPORAL, *E.STATIC) if f"`{p}`" not in text]
    assert not missing


def test_sample_counts_are_duration_times_rate(run):
    truth, recordings = run
    D = truth["duration_s"]
    assert D == DURATION_S
    default, fast = recordings["default"], recordings["fast"]
    # default: 200 Hz topics (series rate 250 Hz does not decimate them)
    for path in (E.TROUGH_X, E.TAU, E.SPEED_VIBRATORS[0]):
        _expect(default.scalars(path)[0], 200.0, path, D)
    # differences of particle samples, at the midpoints
    _expect(default.scalars(E.VELOCITY_INSTANT)[0], 200.0, "particle velocity", D - 0.0025)
    # fast_topics: 1000 Hz topics decimated to 250 Hz
    for path in (E.TROUGH_X, E.TAU, E.VELOCITY_INSTANT):
        _expect(fast.scalars(path)[0], 250.0, "fast " + path, D)
    for name, rec in recordings.items():
        _expect(rec.rows(E.TROUGH, "Transform3D:translation")[0], 50.0, name + " schematic", D)
        _expect(rec.rows(E.FEED, "Points2D:positions")[0], 50.0, name + " feed", D)
        _expect(
            rec.scalars(E.DOMINANT_FREQUENCY)[0], 10.0, name + " analysis", D
        )  # published at 10 Hz
        _expect(
            rec.bars(E.SPECTRUM)[0], 4.0, name + " spectrum", D
        )  # published at 4 Hz, under the 5 Hz cap
        # held values: logged when they arrive (change), then repeated once per 10 Hz slot
        _expect(rec.scalars(E.DRIVE_OUTPUT)[0], 10.0, name + " drive output", D, offset=2)


def test_trough_and_tau_are_the_published_sinusoids(run):
    truth, recordings = run
    A, w, beta = truth["amplitude_m"], truth["omega_rad_s"], truth["beta_rad"]
    for rec in recordings.values():
        t, x = rec.scalars(E.TROUGH_X)
        assert np.max(np.abs(x - A * math.cos(beta) * np.sin(w * t))) < w * A * 2e-9
        assert _fit_amplitude(t, x, w) == pytest.approx(A * math.cos(beta), rel=1e-6)
        t, z = rec.scalars(E.TROUGH_Z)
        assert _fit_amplitude(t, z, w) == pytest.approx(A * math.sin(beta), rel=1e-6)
        t, tau = rec.scalars(E.TAU)
        amplitude = truth["tau_ratio"] * A
        # stamps carry whole nanoseconds: a sample may sit up to 1 ns off its k/1000 s
        assert (
            np.max(np.abs(tau - amplitude * np.sin(w * t - truth["tau_phase_rad"])))
            < w * amplitude * 2e-9
        )
        t, v = rec.scalars(E.SPEED_VIBRATORS[1])
        assert np.all(v == w)


def test_schematic_moves_the_trough_by_the_magnified_displacement(run):
    truth, recordings = run
    A, w, beta = truth["amplitude_m"], truth["omega_rad_s"], truth["beta_rad"]
    for rec in recordings.values():
        t, moves = rec.rows(E.TROUGH, "Transform3D:translation")
        moves = np.array(moves)[:, 0, :]
        assert np.allclose(
            moves[:, 0], MAGNIFICATION * A * math.cos(beta) * np.sin(w * t), atol=1e-8
        )  # float32
        assert np.allclose(
            moves[:, 1], MAGNIFICATION * A * math.sin(beta) * np.sin(w * t), atol=1e-8
        )
        t, travel = rec.rows(E.ELIMINATOR, "Transform3D:translation")
        along = np.linalg.norm(np.array(travel)[:, 0, :2], axis=1)
        tau = truth["tau_ratio"] * A * np.sin(w * t - truth["tau_phase_rad"])
        assert np.allclose(along, MAGNIFICATION * np.abs(tau), atol=1e-7)


def test_feed_velocity_instantaneous_and_averaged(run):
    truth, recordings = run
    v_mean, v_swing, w = truth["v_mean_m_s"], truth["v_swing_m_s"], truth["omega_rad_s"]
    # default: from the particles' motion, x = v_mean t + v_swing (1 - cos wt) / w: between samples
    # dt apart the mean velocity at the midpoint t is v_mean + v_swing sin(wt) sin(w dt/2)
    # / (w dt/2)
    t, v = recordings["default"].scalars(E.VELOCITY_INSTANT)
    dt = 1.0 / 200.0
    consecutive = np.isclose(
        np.mod(t, dt), dt / 2, atol=1e-7
    )  # a lost sample widens dt (and moves t)
    assert consecutive.mean() >= 1.0 - LOSS
    u = w * dt / 2
    expected = v_mean + v_swing * np.sin(w * t) * math.sin(u) / u
    # stamps carry whole nanoseconds: dt may be off by 2 ns, 4e-7 of 5 ms
    assert np.max(np.abs(v - expected)[consecutive]) < 1e-6
    for which in ("default", "fast"):
        # the 1 s moving average removes the swing: what is left is the part period in the window,
        # at most 2 v_swing / (w * 1 s) = 0.0024 m/s, plus what lost samples bias (a few per mille)
        t, avg = recordings[which].scalars(E.VELOCITY_AVERAGE)
        assert np.max(np.abs(avg[t > 1.0] - v_mean)) < 0.01
    # fast_topics: feed/velocity as published
    t, v = recordings["fast"].scalars(E.VELOCITY_INSTANT)
    assert np.max(np.abs(v - (v_mean + v_swing * np.sin(w * t)))) < w * v_swing * 2e-9
    for rec in recordings.values():
        _, est = rec.scalars(E.VELOCITY_ANALYSIS)
        assert np.all(est == v_mean)


def test_drive_feed_mass_and_real_time_factor(run):
    truth, recordings = run
    f = truth["frequency_hz"]
    for rec in recordings.values():
        assert set(rec.scalars(E.DRIVE_SETPOINT)[1]) == {f}
        assert set(rec.scalars(E.DRIVE_OUTPUT)[1]) == {f}
        assert np.allclose(rec.scalars(E.SPEED_SYNCHRONOUS)[1], truth["omega_rad_s"], rtol=1e-12)
        assert np.allclose(rec.scalars(E.REAL_TIME_FACTOR)[1], truth["rtf"], rtol=1e-12)
        # asked from the sim's parameter service at start, then a parameter event at change_at
        t, m = rec.scalars(E.FEED_MASS)
        change = truth["change_at_s"]
        assert set(m[t < change - 0.1]) == {truth["feed_mass_kg"]}
        assert set(m[t > change + 0.5]) == {truth["feed_mass_2_kg"]}
        assert t[0] < change - 0.1


def test_analysis_charts_are_the_published_ones(run):
    truth, recordings = run
    A, f0 = truth["amplitude_m"], truth["frequency_hz"]
    for rec in recordings.values():
        _, spectra = rec.bars(E.SPECTRUM)
        f, a = spectra[-1]
        assert np.allclose(
            a, A * np.exp(-(((f - f0) / 1.5) ** 2)), rtol=1e-6, atol=1e-12
        )  # Point32: float32
        _, charts = rec.bars(E.CHARACTERISTIC)
        speeds, _ = charts[-1]
        assert len(speeds) == truth["characteristic_points"]
        assert np.all(np.diff(speeds) > 0)
        _, freq = rec.scalars(E.DOMINANT_FREQUENCY)
        assert np.allclose(freq, truth["omega_rad_s"] / (2 * math.pi))
        _, texts = rec.texts(E.STATUS)
        assert f"| real-time factor | {RTF:.2f} |" in texts[-1]
