"""``up``'s lock on a twin name on this machine (cli/up_graph.TwinClaim): one holder per domain and
namespace, the holder's pid for the refusal, released with its holder. No ROS."""

import os
import subprocess
import sys

import pytest

from conveyor_twin.cli.up_graph import TwinClaim


@pytest.fixture
def lock_dir(tmp_path, monkeypatch):
    monkeypatch.setenv("TMPDIR", str(tmp_path))
    import tempfile

    monkeypatch.setattr(tempfile, "tempdir", None)  # gettempdir() reads TMPDIR again
    return tmp_path


def test_a_second_claim_on_one_name_gets_the_holders_pid(lock_dir):
    first = TwinClaim("/line_a", {"ROS_DOMAIN_ID": "7"})
    assert first.claim() is None
    assert TwinClaim("/line_a", {"ROS_DOMAIN_ID": "7"}).claim() == os.getpid()
    first.release()
    again = TwinClaim("/line_a", {"ROS_DOMAIN_ID": "7"})
    assert again.claim() is None
    again.release()


def test_claims_on_other_namespaces_or_domains_do_not_meet(lock_dir):
    held = [TwinClaim("/line_a", {"ROS_DOMAIN_ID": "7"})]
    assert held[0].claim() is None
    for ns, domain in (("/line_b", "7"), ("", "7"), ("/line_a", "8"), ("/line_a/x", "7")):
        held.append(TwinClaim(ns, {"ROS_DOMAIN_ID": domain}))
        assert held[-1].claim() is None, (ns, domain)
    for claim in held:
        claim.release()


def test_the_root_namespace_and_an_unset_domain_are_domain_0(lock_dir):
    first = TwinClaim("", {})
    assert first.claim() is None
    assert TwinClaim("", {"ROS_DOMAIN_ID": "0"}).claim() == os.getpid()
    first.release()


def test_with_discovery_off_nothing_is_claimed(lock_dir):
    env = {"ROS_DOMAIN_ID": "7", "ROS_AUTOMATIC_DISCOVERY_RANGE": "OFF"}
    a, b = TwinClaim("/line_a", env), TwinClaim("/line_a", env)
    assert a.claim() is None and b.claim() is None
    assert not a.path.exists()


def test_a_killed_holder_leaves_the_name_free(lock_dir):
    code = (
        "import sys, time\n"
        "from conveyor_twin.cli.up_graph import TwinClaim\n"
        "claim = TwinClaim('/line_a', {'ROS_DOMAIN_ID': '7'})\n"
        "assert claim.claim() is None\n"
        "print('held', flush=True)\n"
        "time.sleep(60)\n"
    )
    holder = subprocess.Popen(
        [sys.executable, "-c", code],
        env={**os.environ, "TMPDIR": str(lock_dir)},
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert holder.stdout.readline().strip() == "held"
        assert TwinClaim("/line_a", {"ROS_DOMAIN_ID": "7"}).claim() == holder.pid
    finally:
        holder.kill()
        holder.wait(10)
        holder.stdout.close()
    after = TwinClaim("/line_a", {"ROS_DOMAIN_ID": "7"})
    assert after.claim() is None
    after.release()
