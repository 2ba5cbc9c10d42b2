"""Two twins on one ROS domain for test_several_twins.py: each `conveyor-twin up --namespace`
(/line_a and /line_b, half real time, fast drive ramps), a probe on their clocks and the camera's
restarts, and the CLI calls the tests drive them with."""

import contextlib
import json
import subprocess
import time
from pathlib import Path

from rcl_interfaces.msg import Log
from rosgraph_msgs.msg import Clock

from processes import CLI, ROOT, run_captured, stop_process
from ros_graph import GraphNode, latched, stamp_s

NAMESPACES = ("/line_a", "/line_b")
TIMEOUT = "30"  # client discovery on a busy machine
RTF = 0.5
#: the first twin's --port-offset (Modbus on 5120), the second's the next
PORT_OFFSET = 100


def cli(env, *args, timeout=120):
    return run_captured([*CLI, *args], env, timeout)


def ok(run):
    assert run.returncode == 0, (run.stdout, run.stderr)
    return run.stdout


def status(env, ns):
    return json.loads(ok(cli(env, "status", "--json", "--namespace", ns, "--timeout", TIMEOUT)))


def wait_for(condition, what, timeout_s=240.0):
    deadline = time.monotonic() + timeout_s
    while True:
        value = condition()
        if value:
            return value
        assert time.monotonic() < deadline, f"timed out waiting for {what}"
        time.sleep(1.0)


class Twins:
    def __init__(self, env, tmp):
        self.env, self.tmp = env, tmp
        self.ups = {}
        self.probe = self.node = None

    def out(self, ns):
        return (self.tmp / f"up{ns.replace('/', '_')}.out").read_text()

    def err(self, ns):
        return (self.tmp / f"up{ns.replace('/', '_')}.err").read_text()


def spin(t, seconds):
    t.client.spin_until(lambda: False, seconds)


@contextlib.contextmanager
def running_twins(graph: dict, tmp: Path):
    """Both twins up (on the environment ``graph``, their output in ``tmp``) and the probe on
    their clocks; on leaving, both stopped and checked to end cleanly."""
    params = tmp / "fast_ramps.yaml"
    params.write_text(
        "/**/drive_node:\n  ros__parameters:\n    accel_time_s: 2.0\n    decel_time_s: 2.0\n"
    )
    t = Twins(graph, tmp)
    files = []
    try:
        for i, ns in enumerate(NAMESPACES):
            out = open(tmp / f"up{ns.replace('/', '_')}.out", "w")
            err = open(tmp / f"up{ns.replace('/', '_')}.err", "w")
            files += [out, err]
            # half real time: two twins and this test share two cores with whatever else runs
            t.ups[ns] = subprocess.Popen(
                [
                    *CLI,
                    "up",
                    "--idle",
                    "--namespace",
                    ns,
                    # each twin's own TCP ports (Modbus; Rerun is off), clear of the shipped
                    # ones that twins of other modules, run beside these, listen on
                    "--port-offset",
                    str(PORT_OFFSET + i),
                    "--params",
                    str(params),
                    "--no-viz",
                    "--duration",
                    "900",
                    "--ros-args",
                    "-p",
                    f"real_time_factor:={RTF}",
                ],
                cwd=ROOT,
                env=graph,
                stdout=out,
                stderr=err,
            )
            wait_for(
                lambda: "Ctrl-C stops the twin" in t.out(ns) or t.ups[ns].poll() is not None,
                f"up {ns}'s greeting",
                120.0,
            )
            assert t.ups[ns].poll() is None, t.err(ns)
        t.probe = GraphNode("twins_probe", timeout_s=60.0)
        t.node, t.client = t.probe.node, t.probe.client
        t.clocks = {topic: [] for topic in ("/line_a/clock", "/line_b/clock")}
        for topic, samples in t.clocks.items():
            t.node.create_subscription(
                Clock, topic, lambda m, s=samples: s.append(stamp_s(m.clock)), 5000
            )
        t.restarts = []
        t.node.create_subscription(
            Log,
            "/rosout",
            lambda m: t.restarts.append(f"{m.name}: {m.msg}") if "restarts" in m.msg else None,
            latched(1000),  # the twins' logs of the 10 s before the probe too (/rosout's lifespan)
        )
        yield t
    finally:
        if t.probe is not None:
            t.probe.close()
        codes = {ns: stop_process(up, 60.0) for ns, up in t.ups.items()}
        for f in files:
            f.close()
        for ns in t.ups:
            assert "Traceback" not in t.err(ns), t.err(ns)
        assert codes == {ns: 0 for ns in t.ups}, codes
