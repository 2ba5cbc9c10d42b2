"""Children started through conveyor_twin.lifetime end with their parent, even on kill -9."""

import os
import signal
import subprocess
import sys
import time

import psutil

from conveyor_twin import lifetime

_CHILD = "import time; time.sleep(301)"
# A parent that starts one long-lived child through the launcher, prints its pid and waits.
_PARENT = f"""
import subprocess, sys, time
from conveyor_twin import lifetime
child = subprocess.Popen(lifetime.command([sys.executable, "-c", {_CHILD!r}], new_group=True))
print(child.pid, flush=True)
time.sleep(300)
"""


def _wait_gone(pid, timeout_s=30.0):
    deadline = time.monotonic() + timeout_s
    while psutil.pid_exists(pid) and psutil.Process(pid).status() != psutil.STATUS_ZOMBIE:
        assert time.monotonic() < deadline, f"process {pid} outlived its parent"
        time.sleep(0.05)


def test_a_launched_child_is_the_program_itself_and_ends_when_its_parent_is_killed():
    parent = subprocess.Popen([sys.executable, "-c", _PARENT], stdout=subprocess.PIPE, text=True)
    try:
        pid = int(parent.stdout.readline())
        child = psutil.Process(pid)
        deadline = time.monotonic() + 30.0
        # until the program itself runs: not the parent's fork, not the launcher
        while child.cmdline()[-1:] != [_CHILD] or "conveyor_twin.lifetime" in child.cmdline():
            assert time.monotonic() < deadline, child.cmdline()
            time.sleep(0.05)
        assert child.ppid() == parent.pid
        assert os.getpgid(pid) == pid  # its own process group
        parent.send_signal(signal.SIGKILL)
        parent.wait()
        _wait_gone(pid)
    finally:
        parent.kill()
        parent.wait()
        parent.stdout.close()


def test_a_child_whose_parent_is_already_gone_ends_at_once():
    # the parent pid given is not this process's parent: as if it had died before the setting
    child = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "conveyor_twin.lifetime",
            "1",
            "--",
            sys.executable,
            "-c",
            "import time; time.sleep(300)",
        ]
    )
    assert child.wait(timeout=30) == -signal.SIGTERM


def test_the_launch_command_names_this_process_as_the_parent():
    cmd = lifetime.command(["rerun", "--serve-web"])
    assert cmd[:4] == [sys.executable, "-m", "conveyor_twin.lifetime", str(os.getpid())]
    assert cmd[-3:] == ["--", "rerun", "--serve-web"]


_SWEEP_PARENT = """
import time
from conveyor_twin.sweep.backends import ProcessBackend
backend = ProcessBackend(2)
for _ in range(2):
    backend.submit(time.sleep, 300, lambda outcome: None)
print("ready", flush=True)
time.sleep(300)
"""


def test_the_sweeps_worker_processes_end_when_the_sweep_is_killed():
    parent = subprocess.Popen(
        [sys.executable, "-c", _SWEEP_PARENT], stdout=subprocess.PIPE, text=True
    )
    try:
        assert parent.stdout.readline().strip() == "ready"
        workers = [
            c
            for c in psutil.Process(parent.pid).children()
            if "multiprocessing.spawn" in " ".join(c.cmdline())
        ]
        assert len(workers) == 2, [c.cmdline() for c in psutil.Process(parent.pid).children()]
        parent.send_signal(signal.SIGKILL)
        parent.wait()
        for worker in workers:
            _wait_gone(worker.pid)
    finally:
        parent.kill()
        parent.wait()
        parent.stdout.close()


# A child set to end with its parent whose death signal is lost (ignored here, as rclpy's set-up
# can lose one): lifetime.orphaned tells it that its parent is gone.
_DEAF_CHILD = """
import os, signal, sys, time
from conveyor_twin import lifetime
signal.signal(signal.SIGTERM, signal.SIG_IGN)
parent = os.getppid()
assert lifetime.death_signal() == signal.SIGTERM and not lifetime.orphaned(parent)
print("ready", flush=True)
deadline = time.monotonic() + 60.0
while not lifetime.orphaned(parent):
    assert time.monotonic() < deadline
    time.sleep(0.05)
open(sys.argv[1], "w").write("orphaned")
"""
_DEAF_PARENT = """
import subprocess, sys, time
from conveyor_twin import lifetime
child = subprocess.Popen(
    lifetime.command([sys.executable, "-c", sys.argv[1], sys.argv[2]]),
    stdout=subprocess.PIPE,
    text=True,
)
assert child.stdout.readline().strip() == "ready"
print(child.pid, flush=True)
time.sleep(300)
"""


def test_a_child_whose_death_signal_was_lost_knows_it_is_orphaned(tmp_path):
    flag = tmp_path / "flag"
    parent = subprocess.Popen(
        [sys.executable, "-c", _DEAF_PARENT, _DEAF_CHILD, str(flag)],
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        pid = int(parent.stdout.readline())
        parent.send_signal(signal.SIGKILL)
        parent.wait()
        _wait_gone(pid)
        assert flag.read_text() == "orphaned"
    finally:
        parent.kill()
        parent.wait()
        parent.stdout.close()


def test_a_process_not_set_to_end_with_its_parent_is_never_orphaned():
    assert lifetime.death_signal() == 0
    assert not lifetime.orphaned(os.getppid() + 1)


def test_a_node_whose_teardown_hangs_ends_after_the_deadline_with_its_stacks():
    hang = (
        "import time\n"
        "from conveyor_twin.nodes import node_main\n"
        "node_main.bound_teardown(0.5)\n"
        "time.sleep(120)  # a teardown that never returns, as in Fast DDS's participant deletion\n"
    )
    t0 = time.monotonic()
    r = subprocess.run([sys.executable, "-c", hang], capture_output=True, text=True, timeout=60)
    assert r.returncode == 1
    assert time.monotonic() - t0 < 30.0  # not the 120 s of the hang
    # faulthandler's dump: the timeout, then where the hang is (line 4: the sleep)
    assert r.stderr.startswith("Timeout (0:00:00.500000)!")
    assert 'File "<string>", line 4' in r.stderr


def test_a_teardown_within_the_deadline_exits_as_it_would():
    quick = "from conveyor_twin.nodes import node_main\nnode_main.bound_teardown(30.0)\n"
    r = subprocess.run([sys.executable, "-c", quick], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and r.stderr == ""
