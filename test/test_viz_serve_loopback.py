"""viz_node's serve mode listens on loopback only (Rerun's own helpers would bind every interface).

Also: the web viewer answers, the node stops its web viewer with it, and bad outputs are one-line
errors with exit status 2.
"""

import os
import re
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import psutil
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
from processes import stop_process  # noqa: E402
from ros_graph import private_env

ROOT = Path(__file__).resolve().parents[1]
LOOPBACK = {"127.0.0.1", "::1"}


def _env():
    return private_env(PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _viz(*params: str) -> list[str]:
    args = [sys.executable, "-m", "conveyor_twin.nodes.viz_node", "--ros-args"]
    for p in params:
        args += ["-p", p]
    return args


def _listening(procs) -> set[tuple[str, int, int]]:
    """(address, port, pid) of every listening TCP socket of ``procs``."""
    out = set()
    for p in procs:
        for c in p.net_connections(kind="tcp"):
            if c.status == psutil.CONN_LISTEN:
                out.add((c.laddr.ip, c.laddr.port, p.pid))
    return out


def _proc_net_tcp_listeners(port: int) -> set[str]:
    """Local addresses (hex, as the kernel writes them) of listening sockets on ``port``, all
    processes."""
    found = set()
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        with open(table) as f:
            next(f)
            for line in f:
                fields = line.split()
                address, port_hex = fields[1].rsplit(":", 1)
                if fields[3] == "0A" and int(port_hex, 16) == port:  # 0A = TCP_LISTEN
                    found.add(address)
    return found


@pytest.fixture
def served():
    grpc_port, web_port = _free_port(), _free_port()
    proc = subprocess.Popen(
        _viz("rerun_mode:=serve", f"serve_grpc_port:={grpc_port}", f"serve_web_port:={web_port}"),
        cwd=ROOT,
        env=_env(),
        stderr=subprocess.PIPE,
        text=True,
    )
    url, lines = None, []
    deadline = time.monotonic() + 60.0
    while url is None and time.monotonic() < deadline:
        line = proc.stderr.readline()
        if not line:
            break
        lines.append(line)
        found = re.search(r"open (http://\S+) in a browser", line)
        url = found.group(1) if found else None
    try:
        assert url is not None, "".join(lines)
        yield proc, url, grpc_port, web_port
    finally:
        stop_process(proc, timeout_s=30.0)
        proc.stderr.close()


def test_serve_mode_listens_on_loopback_only(served):
    proc, url, grpc_port, web_port = served
    node = psutil.Process(proc.pid)
    children = node.children(recursive=True)
    listening = _listening([node, *children])
    ports = {port for _, port, _ in listening}
    assert {grpc_port, web_port} <= ports, listening
    assert {address for address, _, _ in listening} <= LOOPBACK, listening
    # the kernel's own table agrees: both ports listen on 127.0.0.1 (0100007F) and nothing else
    assert _proc_net_tcp_listeners(grpc_port) == {"0100007F"}
    assert _proc_net_tcp_listeners(web_port) == {"0100007F"}
    assert url.startswith(
        f"http://127.0.0.1:{web_port}/?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3A{grpc_port}%2Fproxy"
    )
    with urllib.request.urlopen(f"http://127.0.0.1:{web_port}/", timeout=10) as page:
        assert page.status == 200 and b"<html" in page.read(4096).lower()


def test_stopping_the_node_stops_its_web_viewer(served):
    proc, _, _, web_port = served
    web = [
        c
        for c in psutil.Process(proc.pid).children(recursive=True)
        if any(conn.laddr.port == web_port for conn in c.net_connections(kind="tcp"))
    ]
    assert len(web) == 1
    proc.send_signal(signal.SIGINT)
    assert proc.wait(timeout=30) == 0
    assert not web[0].is_running() or web[0].status() == psutil.STATUS_ZOMBIE


@pytest.mark.parametrize(
    "params, words",
    [
        (("rerun_mode:=bogus",), "rerun_mode item 'bogus' is unknown"),
        (("rerun_mode:='off,save=/tmp/x.rrd'",), "cannot be combined"),
        (
            ("rerun_mode:='spawn,serve'", "spawn_port:=9876", "serve_grpc_port:=9876"),
            "need different ports",
        ),
    ],
)
def test_bad_outputs_are_one_line_errors(params, words):
    r = subprocess.run(
        _viz(*params), cwd=ROOT, env=_env(), capture_output=True, text=True, timeout=60
    )
    assert r.returncode == 2
    assert (
        r.stderr.count("\n") == 1
        and r.stderr.startswith("viz_node: error: ")
        and words in r.stderr
    )


def test_a_port_in_use_is_a_one_line_error():
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        r = subprocess.run(
            _viz(
                "rerun_mode:=serve", f"serve_grpc_port:={port}", f"serve_web_port:={_free_port()}"
            ),
            cwd=ROOT,
            env=_env(),
            capture_output=True,
            text=True,
            timeout=60,
        )
    assert r.returncode == 2
    assert r.stderr.startswith(f"viz_node: error: serve_grpc_port 127.0.0.1:{port} cannot be used")
