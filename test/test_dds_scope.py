"""DDS stays on this host unless the user says otherwise (issue 11, case 7)."""

import ipaddress
import subprocess
from pathlib import Path

import psutil

from conveyor_twin.cli.dds_scope import PROFILE_VARS, RANGE, node_environment, shipped_profile
from test_cli_clients import CLI, CLIENT_TIMEOUT_S, cli, wait_for
from processes import ROOT

PROFILE = Path("/share/conveyor_twin/config/fastdds_loopback.xml")


def test_without_a_users_choice_the_nodes_get_the_loopback_profile():
    env, note = node_environment({"PATH": "/bin"}, network=False, profile=PROFILE)
    assert env[RANGE] == "SYSTEM_DEFAULT" and all(env[v] == str(PROFILE) for v in PROFILE_VARS)
    assert "every socket on 127.0.0.1" in note and env["PATH"] == "/bin"


def test_a_users_range_or_profile_is_kept_and_network_changes_nothing():
    assert node_environment({RANGE: "SUBNET"}, False, PROFILE)[0] == {RANGE: "SUBNET"}
    mine = {PROFILE_VARS[0]: "/home/me/dds.xml"}
    assert node_environment(mine, False, PROFILE)[0] == {**mine, RANGE: "LOCALHOST"}
    other_rmw = {"RMW_IMPLEMENTATION": "rmw_cyclonedds_cpp"}
    assert node_environment(other_rmw, False, PROFILE)[0][RANGE] == "LOCALHOST"
    assert node_environment({}, False, None)[0] == {RANGE: "LOCALHOST"}  # profile not installed
    assert node_environment({"X": "1"}, True, PROFILE)[0] == {"X": "1"}


def test_the_profile_is_shipped_beside_the_parameters_file():
    assert shipped_profile() is not None and shipped_profile().name == "fastdds_loopback.xml"


def _sockets(procs):
    out = set()
    for p in procs:
        for c in p.net_connections(kind="inet"):
            out.add((c.laddr.ip, c.laddr.port, p.pid))
    return out


def _on_this_host(ip):
    address = ipaddress.ip_address(ip)
    return address.is_loopback or address.is_multicast  # a group joined on the loopback interface


def test_up_by_default_binds_every_node_socket_on_loopback_and_the_clients_still_reach_it(
    ros_env, tmp_path
):
    env = {k: v for k, v in ros_env.items() if k not in (RANGE, *PROFILE_VARS)}
    out = open(tmp_path / "up.out", "w")
    up = subprocess.Popen(
        [*CLI, "up", "--rerun", "off", "--duration", "300"],
        cwd=ROOT,
        env=env,
        stdout=out,
        stderr=subprocess.STDOUT,
    )
    try:
        wait_for(
            lambda: "Ctrl-C stops the twin" in (tmp_path / "up.out").read_text(), "up's greeting"
        )
        assert (
            "DDS: this host only, every socket on 127.0.0.1" in (tmp_path / "up.out").read_text()
        )
        nodes = psutil.Process(up.pid).children()
        assert len(nodes) == 4
        # a client in another shell with the usual LOCALHOST setting finds the twin
        status = cli(ros_env, "status", "--timeout", CLIENT_TIMEOUT_S)
        assert status.returncode == 0, status.stderr
        sockets = _sockets(nodes)
        assert {pid for _, _, pid in sockets} == {p.pid for p in nodes}, (
            sockets
        )  # each node is on DDS
        assert all(_on_this_host(ip) for ip, _, _ in sockets), sorted(sockets)
    finally:
        up.send_signal(2)
        up.wait(timeout=120)
        out.close()
