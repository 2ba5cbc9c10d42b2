"""`conveyor-twin up --scenario` plays a scenario on the live twin through its ROS interfaces; its
phases agree with the headless run of the same file. Real node processes on an isolated graph."""

import json
import signal
import subprocess
import time

import pytest
import yaml

from conveyor_twin.runner.playback import Playback
from conveyor_twin.runner.scenario import load_scenario
from test_cli_clients import CLI, cli
from processes import ROOT

LIVE = {
    "name": "live and headless",
    "start": {"synchronous_speed_rad_s": 160.0, "feed_mass_kg": 1.0},
    "duration_s": 6.0,
    "events": [{"at_s": 3.0, "feed_mass_kg": 2.0}],
    "phases": [
        {"name": "before", "from_s": 1.0, "to_s": 3.0},
        {"name": "after", "from_s": 4.5, "to_s": 6.0},
    ],
    "expect": [{"phase": "before", "synchronised": True}],
}


def wait_for_line(path, text, process, timeout_s):
    deadline = time.monotonic() + timeout_s
    while text not in path.read_text():
        assert process.poll() is None, path.read_text()
        assert time.monotonic() < deadline, f"no '{text}' within {timeout_s} s: {path.read_text()}"
        time.sleep(0.5)


def play_live(args, env, tmp_path, until):
    out, err = tmp_path / "up.out", tmp_path / "up.err"
    with open(out, "w") as o, open(err, "w") as e:
        up = subprocess.Popen(
            [*CLI, "up", *args, "--no-viz", "--duration", "600"],
            cwd=ROOT,
            env=env,
            stdout=o,
            stderr=e,
        )
        try:
            wait_for_line(out, until, up, 400.0)
            up.send_signal(signal.SIGINT)
            assert up.wait(timeout=60) == 0, err.read_text()
        finally:
            if up.poll() is None:
                up.kill()
                up.wait()
    assert "Traceback" not in err.read_text(), err.read_text()
    return out.read_text()


@pytest.mark.slow
def test_live_phases_agree_with_the_headless_run_of_the_same_file(ros_env, tmp_path):
    path = tmp_path / "live.yaml"
    path.write_text(yaml.safe_dump(LIVE))
    text = play_live(["--scenario", str(path)], ros_env, tmp_path, "played to")
    live = {
        p["name"]: p
        for p in (
            json.loads(line.split(" phase ", 1)[1])
            for line in text.splitlines()
            if line.startswith("conveyor-twin up: phase ")
        )
    }
    assert "1/1 expectations hold" in text
    headless = {p["name"]: p for p in Playback(load_scenario(path)).run().phases}
    for name in ("before", "after"):
        a, b = live[name], headless[name]
        print(
            name,
            {
                k: (a[k], b[k])
                for k in (
                    "speed_rad_s",
                    "trough_amplitude_m",
                    "tau_amplitude_m",
                    "transport_velocity_m_s",
                )
            },
        )
        # the sim starts paused until the player hears it: every sample of the phase is there
        # (a player that met the twin late had measured from 2.1 s on, 1.5 % off)
        phase = next(p for p in LIVE["phases"] if p["name"] == name)
        assert a["samples"] == round((phase["to_s"] - phase["from_s"]) * 200)  # joint_states
        assert a["synchronised"] and b["synchronised"]
        assert a["drive_output_hz"] == pytest.approx(b["drive_output_hz"], rel=1e-9)
        # Before the step both integrate the same start with the same supply: only the sampling
        # differs (joint_states at 200 Hz live, 1 kHz headless). After it, the live feed mass
        # arrives through the parameter service some chunks after 3.0 s, so its transient is
        # shifted by up to ~0.1 s within a 3 s time constant.
        rel = 0.01 if name == "before" else 0.05
        assert a["speed_rad_s"] == pytest.approx(b["speed_rad_s"], abs=0.02)
        assert a["trough_amplitude_m"] == pytest.approx(b["trough_amplitude_m"], rel=rel)
        assert a["trough_direction_deg"] == pytest.approx(b["trough_direction_deg"], abs=0.5)
        assert a["tau_amplitude_m"] == pytest.approx(b["tau_amplitude_m"], rel=rel)
        # the live value: the particles' travel over the phase, not cut to whole periods
        assert a["transport_velocity_m_s"] == pytest.approx(b["transport_velocity_m_s"], rel=0.10)


def test_up_refuses_a_broken_scenario_in_one_line_before_starting_nodes(ros_env, tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("name: x\nduration_s: 5\nevents: [{at_s: 1, setpoint_hz: -3}]\n")
    run = cli(ros_env, "up", "--scenario", str(path), "--no-viz")
    assert run.returncode == 2
    assert run.stderr.strip() == (
        f"conveyor-twin up: error: {path}: events[0].setpoint_hz: -3 is out of range; "
        "allowed: a finite number >= 0"
    )
    assert "started" not in run.stdout


def test_a_scenario_with_waits_is_left_to_the_headless_player(ros_env, tmp_path):
    path = tmp_path / "wait.yaml"
    path.write_text("name: x\nduration_s: 5\nevents: [{at_s: 1, wait: steady}]\n")
    run = cli(ros_env, "up", "--scenario", str(path), "--no-viz")
    assert run.returncode == 2 and "conveyor-twin run" in run.stderr


@pytest.mark.slow
def test_up_without_arguments_plays_the_demo_with_the_trough_moving_from_the_start(
    ros_env, tmp_path
):
    text = play_live([], ros_env, tmp_path, "phase {")
    assert "playing scenario 'demo - self-attuning conveyor'" in text
    first = json.loads(text.split("conveyor-twin up: phase ", 1)[1].splitlines()[0])
    # pre-synchronised at the plateau: the first phase (10-20 s) conveys at once
    assert first["name"] == "0.3kg" and first["synchronised"]
    assert first["trough_amplitude_m"] > 3e-3 and first["trough_direction_deg"] == pytest.approx(
        30.0, abs=2.0
    )


def test_live_samples_become_a_record_with_unwrapped_angles_and_the_travel_gives_the_velocity():
    import math

    from conveyor_twin.nodes.scenario_player import record_from_samples, transport_velocity
    from conveyor_twin.physics import layout as L

    w = 160.0
    joints = {}
    for k in range(0, 1000, 5):  # 200 Hz for 1 s, wrapped to [-pi, pi) as sim_node publishes
        t = k * 1e-3
        angle = (w * t + math.pi) % (2 * math.pi) - math.pi
        joints[k] = (
            [1e-3 * math.cos(w * t), 0.0, 0.0, angle, angle, 0.0],
            [0.0, 0.0, 0.0, w, w, 0.0],
        )
    record = record_from_samples(joints)
    assert record.q[-1, L.PHI1] == pytest.approx(w * 0.995, rel=1e-9)  # unwrapped
    assert record.t[1] - record.t[0] == pytest.approx(5e-3)
    # mean particle position 0.30 m -> 0.65 m over 1 s, samples lost in between
    assert transport_velocity({0: 0.30, 470: 0.5, 1000: 0.65}) == pytest.approx(0.35)
    assert transport_velocity({5: 0.3}) is None


def test_a_playback_stopped_early_judges_only_the_phases_it_measured():
    from conveyor_twin.nodes.scenario_player import playback_verdict

    sc = load_scenario(ROOT / "config" / "scenarios" / "demo.yaml")
    measured = {"0.3kg": {"transport_velocity_m_s": 0.37}}
    assert playback_verdict(sc, measured, 36.08, finished=False) == (
        "scenario 'demo - self-attuning conveyor' stopped at t = 36.08 s, before its end at 80 s "
        "(1/4 phases measured): 1/1 expectations hold"
    )
    # at the scenario's end the phases it did not measure fail
    assert playback_verdict(sc, measured, 80.0, finished=True) == (
        "scenario 'demo - self-attuning conveyor' played to t = 80.00 s: "
        "1/4 expectations hold; FAILED"
    )
    # stopped while the sim still prepared its physics: no simulation time yet
    assert playback_verdict(sc, {}, -1.0, finished=False) == (
        "scenario 'demo - self-attuning conveyor' stopped before its first /clock, before its end "
        "at 80 s (0/4 phases measured): 0/0 expectations hold"
    )
    # a measured phase outside its band fails, stopped early or not
    outside = {"0.3kg": {"transport_velocity_m_s": 0.1}}
    assert playback_verdict(sc, outside, 20.1, finished=False).endswith(
        ": 0/1 expectations hold; FAILED"
    )


def test_up_stopped_while_a_first_run_compiles_the_physics_stops_every_node_cleanly(
    ros_env, tmp_path
):
    # a fresh clone's `./run-twin --duration 25` ended "nodes that did not end cleanly: sim_node
    # (-9)": the sim's executor waited in the player's sim/resume until killed
    env = {**ros_env, "NUMBA_CACHE_DIR": str(tmp_path / "numba")}  # empty: the first run's compile
    out, err = tmp_path / "up.out", tmp_path / "up.err"
    with open(out, "w") as o, open(err, "w") as e:
        up = subprocess.Popen(
            [*CLI, "up", "--no-viz", "--duration", "600"], cwd=ROOT, env=env, stdout=o, stderr=e
        )
        try:
            wait_for_line(err, "sim/resume: waits for the physics, being prepared", up, 60.0)
            up.send_signal(signal.SIGINT)
            code = up.wait(timeout=60)
        finally:
            if up.poll() is None:
                up.kill()
                up.wait()
    said, logged = out.read_text(), err.read_text()
    assert "physics ready in" not in logged  # stopped while it compiled
    assert code == 0 and "all nodes stopped" in said, said + logged
    assert "(0/4 phases measured): 0/0 expectations hold" in said
    assert "Traceback" not in logged and "did not stop" not in logged, logged
