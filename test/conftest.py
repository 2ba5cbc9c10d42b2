"""Fixtures shared by the whole suite."""

import os

import pytest

from ros_graph import private_env

# One private ROS graph for the session, set before any test joins a graph: every test's own
# node and every process a test starts with env=os.environ land on it, off other sessions' graphs.
os.environ.update(
    {k: private_env()[k] for k in ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE")}
)


def pytest_configure(config):
    config.addinivalue_line(
        "markers", "slow: takes more than about 30 s (deselect with -m 'not slow')"
    )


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
