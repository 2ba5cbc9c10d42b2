"""Two twins on one ROS domain, each `conveyor-twin up --namespace`, driven and recorded apart.

One pair of twins for the module (twin_pair.py; real processes, real DDS): /line_a and /line_b,
each with its own clock (/line_a/clock, /line_b/clock; no /clock at the root). The tests drive
them to different setpoints with the CLI, check that each twin's status and camera follow its own
drive and that no clock ever goes backwards, then exercise every client verb on /line_a (ending
with sim/reset, which sets that clock back on purpose) and record /line_b to a rosbag2 bag read
back with a reader that did not write it (mcap-ros2-support; the writer is rosbags).
"""

import json
import math
import os
import re
import signal
import subprocess
import sys

import pytest
import yaml
from sensor_msgs.msg import JointState

from conveyor_twin.nodes import interface as I
from processes import CLI, ROOT, one_line, run_captured
from ros_graph import stamp_s
from twin_pair import NAMESPACES, RTF, TIMEOUT, cli, ok, running_twins, spin, status, wait_for

SETPOINT_HZ = {"/line_a": 45.0, "/line_b": 50.93}
POLE_PAIRS = 2
SLIP = (
    0.1  # the drive's breakdown_slip (shipped): the vibrators run between (1 - SLIP) w_ss and w_ss
)
STATUS_KEYS = (
    "sim_time_s",
    "real_time_factor",
    "drive_state",
    "drive_output_hz",
    "vibrator_speeds_rad_s",
    "feed_mass_kg",
    "trough_amplitude_m",
    "transport_velocity_m_s",
)


@pytest.fixture(scope="module")
def twins(graph, tmp_path_factory):
    with running_twins(graph, tmp_path_factory.mktemp("twins")) as t:
        yield t


def test_a_second_twin_of_the_same_name_is_refused_in_one_line(twins):
    run = cli(twins.env, "up", "--namespace", "/line_a", "--no-viz", "--duration", "30")
    assert run.returncode == 2
    assert one_line(run.stderr).startswith(
        "conveyor-twin up: error: /line_a/sim_node is already on the graph"
    )
    assert f"run by conveyor-twin up pid {twins.ups['/line_a'].pid} on this machine" in run.stderr


def test_the_graph_look_finds_a_twin_by_its_sim_node_without_the_lock(twins):
    # the look for a twin up did not start here (another host, ros2 run); 6 s for discovery
    code = (
        "from conveyor_twin.cli.up_graph import twin_on_graph\n"
        "print(twin_on_graph('/line_b', (6.0, 6.0)), twin_on_graph('/line_c', (1.0, 1.0)))\n"
    )
    run = run_captured([sys.executable, "-c", code], twins.env, 60)
    assert run.returncode == 0, run.stderr
    assert run.stdout.split() == ["/line_b/sim_node", "None"]


def test_two_twins_follow_their_own_drives_on_their_own_clocks(twins):
    env = twins.env
    for ns in NAMESPACES:
        ok(cli(env, "start", "--namespace", ns, "--timeout", TIMEOUT))
        ok(
            cli(
                env, "set-frequency", str(SETPOINT_HZ[ns]), "--namespace", ns, "--timeout", TIMEOUT
            )
        )

    def settled(ns):
        s = status(env, ns)
        w_ss = 2 * math.pi * SETPOINT_HZ[ns] / POLE_PAIRS
        if s["drive_output_hz"] is None or abs(s["drive_output_hz"] - SETPOINT_HZ[ns]) > 1e-6:
            return None
        if s["camera_frequency_hz"] is None or s["vibrator_speeds_rad_s"] is None:
            return None
        if not all((1 - SLIP) * w_ss <= v <= w_ss for v in s["vibrator_speeds_rad_s"]):
            return None
        # the camera's 2 s window must hold the working point only (0.5 Hz bins)
        if abs(s["camera_frequency_hz"] - s["vibrator_speeds_rad_s"][0] / (2 * math.pi)) > 0.5:
            return None
        # At the right speed the vibrators may still be locking their phases, and the amplitude
        # with them: settled means the camera's amplitude held within 5 % over two polls.
        before, last_amplitude[ns] = last_amplitude.get(ns), s["camera_amplitude_m"]
        if before is None or abs(s["camera_amplitude_m"] - before) > 0.05 * before:
            return None
        return s

    last_amplitude = {}

    final = {
        ns: wait_for(lambda ns=ns: settled(ns), f"{ns} at its working point", 400.0)
        for ns in NAMESPACES
    }
    for ns, s in final.items():
        print(ns, s)
        assert s["drive_state"] == "at_reference"
        for key in STATUS_KEYS:
            assert s[key] is not None, key
        assert s["namespace"] == ns
        # the status's amplitude (RMS of trough/displacement) and the camera's agree
        assert s["trough_amplitude_m"] == pytest.approx(s["camera_amplitude_m"], rel=0.3)
    speeds = {ns: s["vibrator_speeds_rad_s"][0] for ns, s in final.items()}
    assert (
        speeds["/line_b"] - speeds["/line_a"] > 15.0
    )  # 45 vs 50.93 Hz: 141 vs 160 rad/s synchronous
    spin(twins, 2.0)
    # the root clock is none of theirs (another test on this machine may share the domain ID)
    root = {i.node_namespace for i in twins.node.get_publishers_info_by_topic("/clock")}
    assert root.isdisjoint(NAMESPACES), root
    for topic, samples in twins.clocks.items():
        assert len(samples) > 100, topic
        backwards = sum(b < a for a, b in zip(samples, samples[1:]))
        assert backwards == 0, f"{topic} went backwards {backwards} times"
    # Interleaved twins made the camera restart on time going back; a machine too busy to deliver
    # every best-effort sample makes it restart on a gap (reported, not the point here).
    gaps = [r for r in twins.restarts if "no sample from" in r]
    print(f"camera restarts on a gap in the input (samples dropped under load): {len(gaps)}")
    assert [r for r in twins.restarts if r not in gaps] == []


def test_diagnostics_name_each_twin_by_its_fully_qualified_nodes(twins):
    from diagnostic_msgs.msg import DiagnosticArray

    names = set()
    sub = twins.node.create_subscription(
        DiagnosticArray, "/diagnostics", lambda m: names.update(s.name for s in m.status), 100
    )
    try:
        expected = {
            I.status_name(f"{ns}/{n}", what)
            for ns in NAMESPACES
            for n, what in I.STATUS_WHAT.items()
        }
        assert twins.client.spin_until(lambda: expected <= names, 30.0), names
    finally:
        twins.node.destroy_subscription(sub)


def test_the_hints_up_prints_work_pasted_into_a_new_shell(twins):
    lines = twins.out("/line_a").splitlines()
    export = next(
        line.strip() for line in lines if line.strip().startswith("export ROS_DOMAIN_ID=")
    )
    hint = next(line.strip() for line in lines if " status --json " in line)
    assert "--namespace /line_a" in hint
    fresh = {
        k: v for k, v in os.environ.items() if not k.startswith("ROS_")
    }  # a new shell: no graph set
    command = f"{export}\n{hint.replace('--json', f'--json --timeout {TIMEOUT}')}"
    run = run_captured(["bash", "-c", command], fresh, 120)
    assert run.returncode == 0, run.stderr
    assert json.loads(run.stdout)["namespace"] == "/line_a"


def test_parameters_list_get_set_and_describe_with_ranges_and_named_refusals(twins):
    env, ns = twins.env, ("--namespace", "/line_a", "--timeout", TIMEOUT)
    names = ok(cli(env, "param", "list", "sim_node", *ns)).split()
    assert "feed_mass_kg" in names and "use_sim_time" in names
    described = ok(cli(env, "param", "describe", "sim_node", "feed_mass_kg", *ns))
    assert (
        "Type: double" in described
        and "Min value: 0.0001" in described
        and "Max value: 50.0" in described
    )
    assert "Read only: true" in ok(
        cli(env, "param", "describe", "sim_node", "trough_mass_kg", *ns)
    )
    assert ok(cli(env, "param", "set", "sim_node", "feed_mass_kg", "2", *ns)).startswith(
        "feed_mass_kg = 2.0 set on /line_a/sim_node"
    )
    assert (
        ok(cli(env, "param", "get", "sim_node", "feed_mass_kg", *ns)).strip()
        == "feed_mass_kg = 2.0 (double)"
    )
    assert (
        ok(cli(env, "param", "get", "drive_node", "pole_pairs", *ns)).strip()
        == "pole_pairs = 2 (integer)"
    )
    run = cli(env, "param", "set", "sim_node", "feed_mass_kg", "60.0", *ns)
    assert run.returncode == 2 and one_line(run.stderr) == (
        "conveyor-twin param: refused: parameter 'feed_mass_kg' = 60.0 is above the maximum; "
        "allowed: a finite double in [0.0001, 50]"
    )
    run = cli(env, "param", "set", "drive_node", "pole_pairs", "3", *ns)
    assert run.returncode == 2 and "read-only" in one_line(run.stderr)
    # the node's own refusal of an unknown name (ros2 param set gets the same)
    # (the probe is in the root namespace: it names the node fully)
    result = twins.client.set_parameter("/line_a/sim_node", "feed_mas_kg", 1.0)
    assert not result.successful
    assert result.reason.startswith(
        "parameter 'feed_mas_kg' is not a parameter of /line_a/sim_node; did you mean "
        "'feed_mass_kg'?"
    )
    # the other twin is untouched
    assert twins.client.get_parameters("/line_b/sim_node", ["feed_mass_kg"]) == {
        "feed_mass_kg": 1.0
    }


def test_pause_step_resume_set_rtf_and_reset_drive_the_right_simulation(twins):
    env, ns = twins.env, ("--namespace", "/line_a", "--timeout", TIMEOUT)
    assert "paused at t = " in ok(cli(env, "pause", *ns))
    t0 = status(env, "/line_a")["sim_time_s"]
    spin(twins, 1.5)
    t1 = status(env, "/line_a")
    assert t1["sim_state"] == "paused" and t1["sim_time_s"] == pytest.approx(t0, abs=1e-9)
    assert status(env, "/line_b")["sim_state"] == "running"
    stepped = ok(cli(env, "step", "--duration", "0.1", *ns))
    # chunk_duration_s 0.02 (shipped); the stretch, not the last chunk's 0.02 s as it said
    assert stepped.startswith(f"stepped 0.1 s (5 chunks of 0.02 s) to t = {t0 + 0.1:.6f} s")
    too_long = cli(env, "step", "--duration", "1e6", *ns)
    assert too_long.returncode == 2 and "allowed: at most 3000 (60 s)" in one_line(too_long.stderr)
    spin(twins, 1.5)
    assert status(env, "/line_a")["sim_time_s"] == pytest.approx(t0 + 0.1, abs=1e-6)
    run = cli(env, "set-rtf", "-1", *ns)
    assert run.returncode == 2 and "must be >= 0" in one_line(run.stderr)
    assert twins.client.get_parameters("/line_a/sim_node", ["real_time_factor"]) == {
        "real_time_factor": RTF
    }
    assert "real_time_factor = 0.8 set on /line_a/sim_node" in ok(cli(env, "set-rtf", "0.8", *ns))
    assert twins.client.get_parameters("/line_a/sim_node", ["real_time_factor"]) == {
        "real_time_factor": 0.8
    }
    assert twins.client.get_parameters("/line_b/sim_node", ["real_time_factor"]) == {
        "real_time_factor": RTF
    }
    assert "resumed at t = " in ok(cli(env, "resume", *ns))
    wait_for(
        lambda: status(env, "/line_a")["sim_time_s"] > t0 + 0.2, "/line_a to run again", 120.0
    )
    before = len(twins.clocks["/line_a/clock"])
    assert "reset to the initial state" in ok(cli(env, "reset", *ns))
    twins.client.spin_until(
        lambda: any(t < 0.1 for t in twins.clocks["/line_a/clock"][before:]), 30.0
    )
    assert min(twins.clocks["/line_a/clock"][before:]) < 0.1  # /line_a's time starts again
    assert twins.clocks["/line_b/clock"][-1] > 1.0  # /line_b's goes on


def test_record_writes_a_rosbag2_mcap_that_another_reader_reads_back(twins, tmp_path):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    bag = tmp_path / "line_b_bag"
    truth = {}  # joint_states the probe received, by stamp
    sub = twins.node.create_subscription(
        JointState,
        "/line_b/joint_states",
        lambda m: truth.setdefault(stamp_s(m.header.stamp), list(m.position)),
        I.reliable_qos(1000),
    )
    recorder = subprocess.Popen(
        [*CLI, "record", "--out", str(bag), "--namespace", "/line_b", "--duration", "8"],
        cwd=ROOT,
        env=twins.env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        while recorder.poll() is None:
            spin(twins, 0.5)
        out, err = recorder.communicate()
    finally:
        twins.node.destroy_subscription(sub)
        if recorder.poll() is None:
            recorder.send_signal(signal.SIGINT)
            recorder.wait(30)
    assert recorder.returncode == 0, err
    assert "written to" in out
    metadata = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert metadata["storage_identifier"] == "mcap" and metadata["version"] == 9
    counted = {
        t["topic_metadata"]["name"]: t["message_count"]
        for t in metadata["topics_with_message_count"]
    }
    (mcap_file,) = bag.glob("*.mcap")
    messages = {}
    with open(mcap_file, "rb") as f:
        for schema, channel, _, decoded in make_reader(
            f, decoder_factories=[DecoderFactory()]
        ).iter_decoded_messages():
            assert schema.encoding == "ros2msg" and channel.message_encoding == "cdr"
            messages.setdefault(channel.topic, []).append(decoded)
    assert {t: len(messages.get(t, [])) for t in counted} == counted
    assert {
        "/line_b/clock",
        "/line_b/joint_states",
        "/line_b/trough/displacement",
        "/diagnostics",
    } <= set(counted)
    assert not any(t.startswith("/line_a/") for t in counted)

    # Reliable streams: one message per period of simulation time (shipped rates), at most; a
    # publisher's history (depth 10) may still drop a few while the recorder is starved of CPU.
    for topic, rate_hz in (("/line_b/joint_states", 200.0), ("/line_b/clock", 100.0)):
        stamps = [
            stamp_s(m.header.stamp if hasattr(m, "header") else m.clock) for m in messages[topic]
        ]
        span = stamps[-1] - stamps[0]
        expected = span * rate_hz + 1
        print(
            f"{topic}: {len(stamps)} messages over {span:.3f} s of simulation time, "
            f"{expected:.0f} published"
        )
        assert span > 0.5, topic
        assert 0.9 * expected <= len(stamps) <= expected + 1e-6, topic
        assert all(b > a for a, b in zip(stamps, stamps[1:])), topic
    # A best-effort stream may lose samples on a busy machine, never invent them: at most one per
    # millisecond of simulation time, on the 1 kHz grid.
    stamps = [stamp_s(m.header.stamp) for m in messages["/line_b/trough/displacement"]]
    assert len(stamps) <= round((stamps[-1] - stamps[0]) * 1000.0) + 1
    assert all(abs(s * 1000.0 - round(s * 1000.0)) < 1e-6 for s in stamps)
    # The values are what was published: the probe's own copy of the same samples.
    recorded = {
        stamp_s(m.header.stamp): list(m.position) for m in messages["/line_b/joint_states"]
    }
    common = sorted(set(recorded) & set(truth))
    assert len(common) > 0.9 * len(recorded)
    assert all(recorded[s] == truth[s] for s in common)
    assert messages["/line_b/joint_states"][0].header.frame_id == I.FRAME_ID

    run = cli(twins.env, "record", "--out", str(bag), "--namespace", "/line_b", "--duration", "1")
    assert run.returncode == 2
    assert (
        one_line(run.stderr)
        == f"conveyor-twin record: error: {bag} exists already; not overwriting it "
        "(choose another --out)"
    )


def test_version_is_the_package_version():
    run = cli(dict(os.environ), "--version")
    version = re.search(r"<version>([^<]+)</version>", (ROOT / "package.xml").read_text()).group(1)
    assert run.returncode == 0 and run.stdout.strip() == f"conveyor-twin {version}"
