"""Fixtures shared by the whole suite."""

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from ros_graph import private_env

# One private ROS graph for the session, set before any test joins a graph: every test's own
# node and every process a test starts with env=os.environ land on it, off other sessions' graphs.
os.environ.update(
    {k: private_env()[k] for k in ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE")}
)

# Tests send SIGINT to the processes they start, as a user's Ctrl-C would. A suite started in the
# background by a non-interactive shell (`./run-tests &` in a script) inherits SIGINT ignored, and
# so would every process it starts (pytest-xdist's workers, and theirs): Python then raises no
# KeyboardInterrupt in them, and a Ctrl-C test fails for a reason that is not the code's.
if signal.getsignal(signal.SIGINT) == signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)


def pytest_configure(config):
    config.addinivalue_line(
        "markers", "slow: takes more than about 30 s (deselect with -m 'not slow')"
    )
    if config.pluginmanager.hasplugin("xdist"):
        config.pluginmanager.register(_ModuleScheduling())


#: the test modules whose processes listen on the shipped TCP ports (`up`'s Modbus 5020 and Rerun
#: ports, the installed nodes' defaults): under pytest-xdist they run on one worker, one after
#: another, or two workers would contend for a port
SHIPPED_PORT_MODULES = frozenset(
    {
        "test_cli_clients.py",
        "test_dds_scope.py",
        "test_fault_children.py",
        "test_packaging.py",
        "test_soak.py",
        "test_up_scenario.py",
    }
)


class _ModuleScheduling:
    """pytest-xdist's ``--dist loadfile`` (run-tests) with :data:`SHIPPED_PORT_MODULES` as one
    file: each module's tests stay on one worker, so its module-scoped fixtures (a running twin)
    are set up once, and the modules on the shipped ports take turns. Also for ``--dist load``,
    what a bare ``-n 2`` means: split test by test, a module would start its twin on each
    worker."""

    def pytest_xdist_make_scheduler(self, config, log):
        if config.getvalue("dist") not in ("load", "loadfile"):
            return None
        from xdist.scheduler import LoadScopeScheduling

        class Scheduling(LoadScopeScheduling):
            def _split_scope(self, nodeid):
                module = nodeid.split("::")[0]
                return "shipped ports" if Path(module).name in SHIPPED_PORT_MODULES else module

        return Scheduling(config, log)


@pytest.fixture
def ros_env():
    """A copy of os.environ that keeps ROS traffic on this machine and off other tests' graphs.

    Pass it as ``env=`` to every process a test starts; a test that also joins the graph itself
    uses the ``graph`` fixture instead.
    """
    return private_env()


@pytest.fixture(scope="module")
def graph():
    """A ROS graph of the module's own: rclpy initialised on a private domain, whose environment
    (yielded) the module's processes get."""
    import rclpy

    saved = dict(os.environ)
    os.environ.update(private_env())
    rclpy.init()
    try:
        yield dict(os.environ)
    finally:
        rclpy.try_shutdown()
        os.environ.clear()
        os.environ.update(saved)


@pytest.fixture(scope="session")
def sweep_dir(tmp_path_factory):
    """A finished sweep of one point (no settling, 0.1 s measured, no figures), for the tests of
    the commands that read one; tests that change it work on a copy."""
    d = tmp_path_factory.mktemp("sweep") / "sw"
    point = ["--feed-mass", "1", "--omega-ss", "160", "--settle", "0", "--measure", "0.1"]
    run = subprocess.run(
        [sys.executable, "-m", "conveyor_twin.cli.main", "sweep", *point, "--out", str(d)]
        + ["--no-figures", "--no-progress"],
        cwd=Path(__file__).resolve().parents[1],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert run.returncode == 0, run.stderr
    return d
