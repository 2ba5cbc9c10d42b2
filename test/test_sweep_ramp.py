"""The Fig. 8 ramp-down: the supply is lowered uniformly, the trough is filmed and FFT'd the
camera's way."""

import math

import numpy as np
import pytest

from conveyor_twin.errors import ConfigError
from conveyor_twin.params.analysis import ANALYSIS_PARAMS
from conveyor_twin.params.spec import load_node_params
from conveyor_twin.physics.simulation import Simulation
from conveyor_twin.sweep.ramp import RampSettings, parse_ramp, run_ramp


def test_a_short_ramp_gives_camera_windows_at_the_vibrators_measured_speed():
    # below the second resonance: near it a ramp this fast rings at the natural frequency instead
    analysis = load_node_params(
        ANALYSIS_PARAMS, "analysis_node", overrides={"window_s": 0.5, "noise_std_m": 0.0}
    )
    rs = RampSettings(
        excitation_n=80,
        feed_mass_kg=0.3,
        start_rad_s=150.0,
        stop_rad_s=146.0,
        rate_rad_s2=4.0,
        settle_max_s=0.0,
    )
    r = run_ramp((Simulation().values, analysis, rs))
    assert r["duration_s"] == pytest.approx(1.0, abs=0.01)
    tr = r["trace"]
    # a staircase of 0.05 s chunks centred on the line 166 - 4 t: within half a chunk's change of
    # it
    line = 150.0 - 4.0 * np.array(tr["time_s"])
    assert np.max(np.abs(np.array(tr["omega_ss_rad_s"]) - line)) <= 4.0 * 0.025 + 1e-9
    assert np.all(np.diff(tr["omega_ss_rad_s"]) <= 0.0)
    # 100 Hz frames over 1 s, 0.5 s windows overlapping by half: 3 windows
    assert len(r["windows"]) == 3
    t, speed = np.array(tr["time_s"]), np.array(tr["speed_rad_s"])
    for w in r["windows"]:
        inside = (t > w["time_s"] - 0.5) & (t <= w["time_s"])
        assert w["speed_rad_s"] == pytest.approx(float(np.mean(speed[inside])), abs=0.5)
        assert 1e-5 < w["amplitude_m"] < 0.05
        assert w["direction_deg"] == pytest.approx(30.0, abs=3.0)
    ch = r["characteristic"]
    assert sum(ch["counts"]) == sum(w["accepted"] for w in r["windows"]) >= 1
    assert r["sweep_per_window_hz"] == pytest.approx(4.0 * 0.5 / (2 * math.pi))
    assert r["analysis"]["camera_rate_hz"] == 100.0


@pytest.mark.parametrize("text", ["172", "a:b", "1:2:3:4", "172:nan"])
def test_bad_ramp_specs_are_refused(text):
    with pytest.raises(ConfigError):
        parse_ramp(text)


def test_a_ramp_must_go_down_at_a_positive_rate():
    with pytest.raises(ConfigError):
        RampSettings(start_rad_s=100.0, stop_rad_s=172.0)
    with pytest.raises(ConfigError):
        RampSettings(rate_rad_s2=0.0)
    assert parse_ramp("172:100") == (172.0, 100.0, None)
    assert parse_ramp("172:0:0.25") == (172.0, 0.0, 0.25)


def test_a_stored_ramp_is_measured_again_after_the_camera_or_fft_code_changes(monkeypatch):
    from conveyor_twin.sweep import ramp

    files = {p.name for p in ramp.ramp_code_files()}
    assert {"camera.py", "spectrum.py", "characteristic.py", "ramp.py"} <= files
    values = Simulation().values
    rs = RampSettings(start_rad_s=161.0, stop_rad_s=160.0)
    fp = ramp.ramp_fingerprint(values, rs, {"frame_rate_hz": 100.0})
    assert ramp.ramp_fingerprint(values, rs, {"frame_rate_hz": 100.0}) == fp
    assert ramp.ramp_fingerprint(values, rs, {"frame_rate_hz": 50.0}) != fp
    monkeypatch.setattr(ramp, "ramp_code_digest", lambda: "other code")
    assert ramp.ramp_fingerprint(values, rs, {"frame_rate_hz": 100.0}) != fp
