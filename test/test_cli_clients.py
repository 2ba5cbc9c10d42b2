"""`conveyor-twin up` and the client commands, each a real process, on an isolated ROS graph."""

import signal
import subprocess
import time

import psutil
import pytest

from processes import CLI, ROOT, one_line, run_captured

CLIENT_TIMEOUT_S = "20"  # discovery on a busy machine; an absent twin is tested with a short one


def cli(env, *args, timeout=90):
    return run_captured([*CLI, *args], env, timeout)


@pytest.mark.parametrize(
    "args",
    [
        ["start"],
        ["stop"],
        ["reset-fault"],
        ["set-frequency", "50"],
        ["set-feed-mass", "2.0"],
        ["status"],
        ["status", "--json"],
        ["pause"],
        ["resume"],
        ["step", "--duration", "0.1"],
        ["reset"],
        ["set-rtf", "1.0"],
        ["param", "list", "sim_node"],
        ["param", "get", "drive_node", "pole_pairs"],
    ],
)
def test_a_client_without_a_twin_says_so_in_one_line_and_exits_1(ros_env, args):
    run = cli(ros_env, *args, "--timeout", "1")
    assert run.returncode == 1, run.stderr
    line = one_line(run.stderr)
    assert line.startswith(f"conveyor-twin {args[0]}: error: ") and "is the twin running?" in line


def test_a_client_takes_its_namespace_from_ros_namespace(ros_env):
    run = cli({**ros_env, "ROS_NAMESPACE": "line7"}, "start", "--timeout", "1")
    assert run.returncode == 1
    assert (
        "no /line7/drive/start service within 1 s: is the twin running in namespace /line7?"
        in run.stderr
    )
    run = cli(ros_env, "start", "--namespace", "7line")
    assert run.returncode == 2 and "is not a ROS namespace" in one_line(run.stderr)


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
    params.write_text(
        "drive_node:\n  ros__parameters:\n    accel_time_s: 2.0\n    decel_time_s: 2.0\n"
    )
    out, err = open(tmp_path / "up.out", "w"), open(tmp_path / "up.err", "w")
    up = subprocess.Popen(
        [*CLI, "up", "--idle", "--params", str(params), "--rerun", "off", "--duration", "300"],
        cwd=ROOT,
        env=ros_env,
        stdout=out,
        stderr=err,
    )
    try:
        wait_for(
            lambda: "Ctrl-C stops the twin" in (tmp_path / "up.out").read_text(), "up's greeting"
        )
        children = psutil.Process(up.pid).children()
        assert len(children) == 4  # sim, drive, analysis, viz

        status = cli(ros_env, "status", "--timeout", CLIENT_TIMEOUT_S)
        assert status.returncode == 0, status.stderr
        assert "simulation  running" in status.stdout and "drive       stopped" in status.stdout, (
            status.stdout
        )

        run = cli(ros_env, "start", "--timeout", CLIENT_TIMEOUT_S)
        assert run.returncode == 0 and "running" in run.stdout, run.stderr
        run = cli(
            ros_env, "set-frequency", "160", "--unit", "rad_s", "--timeout", CLIENT_TIMEOUT_S
        )
        assert run.returncode == 0, run.stderr
        assert one_line(run.stdout).startswith(
            "frequency setpoint 50.9296 Hz sent (synchronous speed 160 rad/s with 2 pole pairs)"
        )

        def drive_at_setpoint():
            s = cli(ros_env, "status", "--timeout", CLIENT_TIMEOUT_S).stdout
            return "output 50.930 Hz" in s and "at_reference" in s

        wait_for(drive_at_setpoint, "the drive at 50.93 Hz", timeout_s=120.0)

        run = cli(ros_env, "set-feed-mass", "-1", "--timeout", CLIENT_TIMEOUT_S)
        assert run.returncode == 2
        assert one_line(run.stderr) == (
            "conveyor-twin set-feed-mass: refused: parameter 'feed_mass_kg' = -1.0 is "
            "below the minimum; allowed: a finite double in [0.0001, 50]"
        )
        run = cli(ros_env, "set-feed-mass", "1.5", "--timeout", CLIENT_TIMEOUT_S)
        assert run.returncode == 0, run.stderr
        wait_for(
            lambda: (
                "feed        1.5 kg"
                in cli(ros_env, "status", "--timeout", CLIENT_TIMEOUT_S).stdout
            ),
            "the feed mass in the status",
        )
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


def test_up_stops_the_twin_and_exits_1_when_a_node_fails(ros_env):
    # --ros-args go to every node as they are (up itself does not judge them)
    run = cli(
        ros_env,
        *("up", "--idle", "--no-viz", "--duration", "120"),
        *("--ros-args", "-p", "feed_mass_kg:=-1.0"),
        timeout=120,
    )
    assert run.returncode == 1
    assert "sim_node: error: parameter 'feed_mass_kg' = -1.0 is below the minimum" in run.stderr
    assert (
        "conveyor-twin up: error: sim_node exited with status 2; stopping the twin" in run.stderr
    )
    assert "Traceback" not in run.stderr


@pytest.mark.parametrize(
    "text, args, message",
    [
        (
            "drive_nod:\n  ros__parameters:\n    max_frequency_hz: 10.0\n",
            [],
            "conveyor-twin up: error: bad.yaml: unknown node section 'drive_nod'; known nodes: ",
        ),
        (
            "sim_node:\n  ros__parameters:\n    feed_mass_kg: -1.0\n",
            [],
            "conveyor-twin up: error: bad.yaml: sim_node: parameter 'feed_mass_kg' = -1.0 is "
            "below the minimum",
        ),
        (
            "drive_node:\n  ros__parameters:\n    max_frequency_hz: 10.0\n",
            ["--namespace", "/line2"],
            "conveyor-twin up: error: bad.yaml: section 'drive_node' applies to no node of this "
            "twin",
        ),
        (
            "/**:\n  ros__parameters:\n    use_sim_time: false\n",
            ["--port-offset", "60000"],
            "conveyor-twin up: error: --port-offset 60000 moves serve_grpc_port to 69876",
        ),
        (
            "/**:\n  ros__parameters:\n    use_sim_time: false\n",
            ["--rerun", "bogus"],
            "conveyor-twin up: error: rerun_mode item 'bogus' is unknown; allowed: spawn, serve",
        ),
        (
            "/**:\n  ros__parameters:\n    use_sim_time: false\n",
            ["--rerun", "save=", "--no-viz"],
            "conveyor-twin up: error: rerun_mode item 'save=' needs a path",
        ),
        (
            "viz_node:\n  ros__parameters:\n    rerun_mode: 'spawn,serve'\n",
            [],
            "conveyor-twin up: error: spawn and serve need different ports (spawn_port = "
            "serve_grpc_port = 9876)",
        ),
    ],
)
def test_up_refuses_a_bad_parameters_file_in_one_line_before_starting_anything(
    ros_env, tmp_path, text, args, message
):
    params = tmp_path / "bad.yaml"
    params.write_text(text)
    run = cli(ros_env, "up", "--params", str(params), "--duration", "60", *args, timeout=60)
    assert run.returncode == 2 and run.stdout == ""
    assert one_line(run.stderr).startswith(message)


def test_up_refuses_a_port_in_use_before_it_starts_a_node(ros_env):
    import socket

    # the drive started beside the sim and the analysis, found the port taken and stopped them
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        offset = str(port - 5020)  # the shipped modbus_port moved onto the taken one
        run = cli(ros_env, "up", "--idle", "--no-viz", "--port-offset", offset, "--duration", "5")
    assert run.returncode == 2 and run.stdout == ""
    assert one_line(run.stderr) == (
        f"conveyor-twin up: error: drive_node's modbus_port 127.0.0.1:{port} is in use (another "
        "twin or program listens there); give --port-offset N or stop that one"
    )


def test_up_names_a_directory_given_as_its_parameters_file(ros_env, tmp_path):
    run = cli(ros_env, "up", "--params", str(tmp_path), "--duration", "5", timeout=60)
    assert run.returncode == 2 and run.stdout == ""
    assert one_line(run.stderr) == (
        f"conveyor-twin up: error: parameters file '{tmp_path}' is a directory"
    )


def test_up_with_a_duration_ends_by_itself(ros_env):
    # the shipped file, whose viz_node section --no-viz leaves unused (it was refused)
    shipped = str(ROOT / "config" / "conveyor_twin.yaml")
    run = cli(
        ros_env, "up", "--idle", "--no-viz", "--params", shipped, "--duration", "6", timeout=120
    )
    assert run.returncode == 0, run.stderr
    assert "all nodes stopped" in run.stdout and "Traceback" not in run.stderr


def test_up_puts_each_node_in_the_namespace_on_its_clock_with_moved_ports():
    from conveyor_twin.cli.up_nodes import node_command, twin_ports

    ports = twin_ports("viz_node", None, "/line2", 10)
    assert ports == {"serve_grpc_port": 9886, "serve_web_port": 9100, "spawn_port": 9886}
    assert (
        twin_ports("sim_node", None, "/line2", 10) == {}
        and twin_ports("viz_node", None, "", 0) == {}
    )
    cmd = node_command("viz_node", True, None, "off", "/line2", ports, ["-p", "queue_depth:=50"])
    args = cmd[cmd.index("--ros-args") + 1 :]
    assert args == [
        "-r",
        "__ns:=/line2",
        "-r",
        "/clock:=/line2/clock",
        "-p",
        "use_sim_time:=true",
        "-p",
        "rerun_mode:='off'",
        "-p",
        "serve_grpc_port:=9886",
        "-p",
        "serve_web_port:=9100",
        "-p",
        "spawn_port:=9886",
        "-p",
        "queue_depth:=50",
    ]  # the user's --ros-args last: they win
    root = node_command("sim_node", False, None, None)
    assert root[root.index("--ros-args") + 1 :] == []  # the root twin keeps /clock


def test_up_reuses_a_viewer_on_spawn_port_and_checks_only_the_ports_it_serves():
    from conveyor_twin.cli.up_nodes import listening_ports
    from conveyor_twin.viz.rerun_mode import parse_mode

    # a viewer left by an earlier twin listens on spawn_port: viz_node reuses it
    spawn = [p for _, p, _, _ in listening_ports(parse_mode("spawn"), None, "", {})]
    assert spawn == ["modbus_port"]
    served = [p for _, p, _, _ in listening_ports(parse_mode("serve"), None, "", {})]
    assert served == ["modbus_port", "serve_grpc_port", "serve_web_port"]


def test_up_judges_the_ports_with_the_scenarios_drive_parameters(ros_env, tmp_path):
    import socket

    # the scenario switches the drive's Modbus server off: its taken port is none of the twin's
    scenario = tmp_path / "s.yaml"
    scenario.write_text(
        "name: no_modbus\nduration_s: 1.0\nstart: {synchronous_speed_rad_s: 160.0}\n"
        "parameters: {drive_node: {modbus_enabled: false}}\n"
    )
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        offset = str(busy.getsockname()[1] - 5020)
        args = ("--no-viz", "--scenario", str(scenario), "--port-offset", offset)
        run = cli(ros_env, "up", *args, "--duration", "4", timeout=120)
    assert run.returncode == 0, run.stderr
    assert "is in use" not in run.stderr
