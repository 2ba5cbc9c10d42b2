"""The short soak and storm of benchmarks/soak.py, as CI runs it (the README quotes a long one)."""

import json
import sys
from pathlib import Path

import pytest

from processes import ROOT, run_captured


@pytest.mark.slow
def test_a_short_soak_and_storm_keep_the_ramps_and_the_clock_and_end_cleanly(ros_env):
    soak = [sys.executable, str(ROOT / "benchmarks" / "soak.py")]
    # on this worker's domain: one the soak drew itself was once the other worker's, whose Modbus
    # tests then read the soak's drive
    env = {**ros_env, "CT_BENCH_DOMAIN_ID": ros_env["ROS_DOMAIN_ID"]}
    run = run_captured([*soak, "--minutes", "0.25", "--storm-s", "10", "--json"], env, 600)
    assert run.returncode == 0, run.stderr
    r = json.loads(run.stdout.strip().splitlines()[-1])
    assert r["ros_domain_id"] == ros_env["ROS_DOMAIN_ID"]
    ramp = r["storm"]["ramp"]
    assert ramp["violations"] == 0 and ramp["samples"] > 50, ramp
    # ramps of the shipped drive: 60 Hz in 10 s both ways, to the stamps' rounding
    assert ramp["max_rise_hz_s"] <= 6.0 * (1 + 1e-6) and ramp["max_fall_hz_s"] <= 6.0 * (1 + 1e-6)
    assert r["storm"]["clock_monotonic"] and r["storm"]["drive_fault"] == ""
    assert r["storm"]["setpoints_sent"] > 1000
    assert set(r["soak"]["rss"]) == {"sim_node", "drive_node", "analysis_node", "viz_node"}
    assert r["soak"]["joint_states_received"] > 0 and r["recording_bytes"] > 0
    assert r["up_exit_status"] == 0
    # a clean run leaves nothing behind (the recording alone is MiBs a minute)
    assert not r["directory_kept"] and not Path(r["directory"]).exists()
