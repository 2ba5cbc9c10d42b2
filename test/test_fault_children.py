"""No process of the twin outlives its parent (issue 11, case 4): viz_node's web viewer under
serve, the nodes under `up`; and `up` says which node died."""

import signal
import socket
import subprocess
import time

import psutil

from test_cli_clients import CLI, wait_for
from processes import ROOT
from processes import stop_process
import test_viz_serve_loopback
from test_viz_serve_loopback import _env, _free_port
from test_viz_serve_loopback import _viz as _viz_cmd

#: the fixture of a serve-mode viz_node (process, ports), taken over from the serve tests
served = test_viz_serve_loopback.served


def _gone(proc: psutil.Process) -> bool:
    try:
        return proc.status() == psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return True


def _survivors(family: list[psutil.Process]) -> list[str]:
    """The processes of ``family`` still running: pid, status and command line, to say which."""
    out = []
    for p in family:
        try:
            if not _gone(p):
                out.append(f"{p.pid} {p.status()} {' '.join(p.cmdline())[:160]}")
        except psutil.NoSuchProcess:
            pass
    return out


def _port_free(port: int) -> bool:
    """Whether a new server can listen on the port (as viz_node checks it: TIME_WAIT aside)."""
    with socket.socket() as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind(("127.0.0.1", port))
        except OSError:
            return False
    return True


def _web_viewer(node_pid: int, web_port: int) -> psutil.Process:
    """The one child of the node that listens on the web viewer's port."""
    found = [
        c
        for c in psutil.Process(node_pid).children(recursive=True)
        if any(s.laddr.port == web_port for s in c.net_connections(kind="tcp"))
    ]
    assert len(found) == 1, found
    return found[0]


def test_a_killed_viz_node_under_serve_takes_its_web_viewer_with_it_and_frees_the_port(served):
    proc, _, grpc_port, web_port = served
    web = _web_viewer(proc.pid, web_port)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    wait_for(lambda: _gone(web), "the web viewer to end with its node", 20.0)
    wait_for(lambda: _port_free(web_port) and _port_free(grpc_port), "the ports to be free", 20.0)


def test_up_killed_outright_takes_every_node_and_the_web_viewer_with_it(ros_env, tmp_path):
    web_port, grpc_port = _free_port(), _free_port()
    params = tmp_path / "twin.yaml"
    params.write_text(
        f"viz_node:\n  ros__parameters:\n    serve_web_port: {web_port}\n"
        f"    serve_grpc_port: {grpc_port}\n"
    )
    out = open(tmp_path / "up.out", "w")
    up = subprocess.Popen(
        [*CLI, "up", "--params", str(params), "--rerun", "serve", "--duration", "300"],
        cwd=ROOT,
        env=ros_env,
        stdout=out,
        stderr=subprocess.STDOUT,
    )
    try:
        wait_for(lambda: not _port_free(web_port), "the web viewer under up", 90.0)
        family = psutil.Process(up.pid).children(recursive=True)
        names = " ".join(" ".join(p.cmdline()) for p in family)
        for node in ("sim_node", "drive_node", "analysis_node", "viz_node"):
            assert f"conveyor_twin.nodes.{node}" in names
        up.send_signal(signal.SIGKILL)
        up.wait()
        deadline = time.monotonic() + 60.0
        while not all(_gone(p) for p in family):
            assert time.monotonic() < deadline, (
                f"up's family outlived it by 60 s: {_survivors(family)}"
            )
            time.sleep(0.5)
        assert _port_free(web_port) and _port_free(grpc_port)
    finally:
        up.kill()
        up.wait()
        out.close()


def test_up_says_which_node_died_and_how_and_exits_1(ros_env, tmp_path):
    err = open(tmp_path / "up.err", "w")
    up = subprocess.Popen(
        [*CLI, "up", "--no-viz", "--duration", "300"],
        cwd=ROOT,
        env=ros_env,
        stdout=subprocess.DEVNULL,
        stderr=err,
    )
    try:

        def drive():
            return [
                p
                for p in psutil.Process(up.pid).children()
                if "conveyor_twin.nodes.drive_node" in " ".join(p.cmdline())
            ]

        wait_for(lambda: drive(), "drive_node under up", 60.0)
        time.sleep(1.0)
        drive()[0].send_signal(signal.SIGKILL)
        assert up.wait(timeout=120) == 1
    finally:
        up.kill()
        up.wait()
        err.close()
    text = (tmp_path / "up.err").read_text()
    assert (
        "conveyor-twin up: error: drive_node was killed by SIGKILL; stopping the twin" in text
    ), text
    assert "drive_node (-9)" in text and "Traceback" not in text


def test_the_web_viewer_has_analytics_off_and_writes_nothing_of_rerun_under_home(tmp_path):
    home = tmp_path / "home"
    home.mkdir()
    env = {k: v for k, v in _env().items() if not k.startswith("XDG_")}
    env["HOME"] = str(home)
    web_port, grpc_port = _free_port(), _free_port()
    proc = subprocess.Popen(
        [
            *_viz_cmd(
                "rerun_mode:=serve", f"serve_grpc_port:={grpc_port}", f"serve_web_port:={web_port}"
            )
        ],
        cwd=ROOT,
        env=env,
        stderr=subprocess.DEVNULL,
    )
    try:
        wait_for(lambda: not _port_free(web_port), "the web viewer", 60.0)
        viewer = _web_viewer(proc.pid, web_port)
        assert viewer.environ()["XDG_CONFIG_HOME"].endswith("rerun_analytics_off")
        time.sleep(2.0)  # the viewer writes its first-run file at start-up
        assert [p for p in home.rglob("*") if "rerun" in str(p)] == []  # (~/.ros is ROS's own log)
    finally:
        stop_process(proc)
