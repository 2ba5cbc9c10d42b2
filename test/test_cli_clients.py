"""`conveyor-twin up` and the client commands, each a real process, on an isolated ROS graph."""
import signal
import subprocess
import sys
import time

import psutil
import pytest

from test_sim_node import ROOT

CLI = [sys.executable, "-m", "conveyor_twin.cli.main"]
CLIENT_TIMEOUT_S = "20"  # discovery on a busy machine; an absent twin is tested with a short one


def cli(env, *args, timeout=90):
    return subprocess.run([*CLI, *args], cwd=ROOT, env=env, capture_output=True, text=True, timeout=timeout)


def one_line(stream):
    lines = stream.strip().splitlines()
    assert len(lines) == 1, stream
    return lines[0]


@pytest.mark.parametrize("args", [["start"], ["stop"], ["reset-fault"], ["set-frequency", "50"],
                                  ["set-feed-mass", "2.0"], ["status"]])
def test_a_client_without_a_twin_says_so_in_one_line_and_exits_1(ros_env, args):
    run = cli(ros_env, *args, "--timeout", "1")
    assert run.returncode == 1, run.stderr
    line = one_line(run.stderr)
    assert line.startswith(f"conveyor-twin {args[0]}: error: ") and "is the twin running?" in line


def test_a_bad_client_argument_is_a_usage_error(ros_env):
    run = cli(ros_env, "set-frequency", "--", "-3")
    assert run.returncode == 2 and "must be >= 0" in one_line(run.stderr)


def wait_for(condition, what, timeout_s=60.0):
    deadline = time.monotonic() + timeout_s
    while not condition():
        assert time.monotonic() < deadline, f"timed out waiting for {what}"
        time.sleep(0.5)


def test_up_runs_the_twin_the_clients_drive_it_and_ctrl_c_stops_everything(ros_env, tmp_path):
    params = tmp_path / "twin.yaml"
    params.write_text("drive_node:\n  ros__parameters:\n    accel_time_s: 2.0\n    decel_time_s: 2.0\n")
    out, err = open(tmp_path / "up.out", "w"), open(tmp_path / "up.err", "w")
    up = subprocess.Popen([*CLI, "up", "--idle", "--params", str(params), "--rerun", "off", "--duration", "300"],
                          cwd=ROOT, env=ros_env, stdout=out, stderr=err)
    try:
        wait_for(lambda: "Ctrl-C stops the twin" in (tmp_path / "up.out").read_text(), "up's greeting")
        children = psutil.Process(up.pid).children()
        assert len(children) == 4  # sim, drive, analysis, viz

        status = cli(ros_env, "status", "--timeout", CLIENT_TIMEOUT_S)
        assert status.returncode == 0, status.stderr
        assert "simulation  running" in status.stdout and "drive       stopped" in status.stdout, status.stdout

        run = cli(ros_env, "start", "--timeout", CLIENT_TIMEOUT_S)
        assert run.returncode == 0 and "running" in run.stdout, run.stderr
        run = cli(ros_env, "set-frequency", "160", "--unit", "rad_s", "--timeout", CLIENT_TIMEOUT_S)
        assert run.returncode == 0, run.stderr
        assert one_line(run.stdout).startswith("frequency setpoint 50.9296 Hz sent (synchronous speed 160 rad/s "
                                               "with 2 pole pairs)")

        def drive_at_setpoint():
            s = cli(ros_env, "status", "--timeout", CLIENT_TIMEOUT_S).stdout
            return "output 50.930 Hz" in s and "at_reference" in s
        wait_for(drive_at_setpoint, "the drive at 50.93 Hz", timeout_s=120.0)

        run = cli(ros_env, "set-feed-mass", "-1", "--timeout", CLIENT_TIMEOUT_S)
        assert run.returncode == 2
        assert one_line(run.stderr) == ("conveyor-twin set-feed-mass: refused: parameter 'feed_mass_kg' = -1.0 is "
                                        "below the minimum; allowed: a finite double in [0.0001, 50]")
        run = cli(ros_env, "set-feed-mass", "1.5", "--timeout", CLIENT_TIMEOUT_S)
        assert run.returncode == 0, run.stderr
        wait_for(lambda: "feed        1.5 kg" in cli(ros_env, "status", "--timeout", CLIENT_TIMEOUT_S).stdout,
                 "the feed mass in the status")
        run = cli(ros_env, "stop", "--timeout", CLIENT_TIMEOUT_S)
        assert run.returncode == 0, run.stderr
        run = cli(ros_env, "reset-fault", "--timeout", CLIENT_TIMEOUT_S)
        assert run.returncode == 0 and "no fault" in run.stdout, run.stderr
        assert up.poll() is None

        up.send_signal(signal.SIGINT)
        assert up.wait(timeout=60) == 0, (tmp_path / "up.err").read_text()
        for child in children:
            assert not child.is_running() or child.status() == psutil.STATUS_ZOMBIE
    finally:
        if up.poll() is None:
            up.kill()
            up.wait()
        out.close()
        err.close()
    assert "all nodes stopped" in (tmp_path / "up.out").read_text()
    assert "Traceback" not in (tmp_path / "up.err").read_text()


def test_up_stops_the_twin_and_exits_1_when_a_node_fails(ros_env, tmp_path):
    params = tmp_path / "bad.yaml"
    params.write_text("sim_node:\n  ros__parameters:\n    feed_mass_kg: -1.0\n")
    run = subprocess.run([*CLI, "up", "--idle", "--params", str(params), "--no-viz", "--duration", "120"], cwd=ROOT,
                         env=ros_env, capture_output=True, text=True, timeout=120)
    assert run.returncode == 1
    assert ("sim_node: error: bad.yaml: parameter 'feed_mass_kg' = -1.0 is below the minimum" in run.stderr)
    assert "conveyor-twin up: error: sim_node exited with status 2; stopping the twin" in run.stderr
    assert "Traceback" not in run.stderr


def test_up_with_a_duration_ends_by_itself(ros_env):
    run = subprocess.run([*CLI, "up", "--idle", "--no-viz", "--duration", "6"], cwd=ROOT, env=ros_env,
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    assert "all nodes stopped" in run.stdout and "Traceback" not in run.stderr
