"""Fixtures shared by the whole suite."""
import os
import random

import pytest

# One private ROS graph for the session, set before any test module imports rclpy: every test's own
# node and every process a test starts with env=os.environ land on it, off other sessions' graphs.
os.environ["ROS_DOMAIN_ID"] = str(random.randint(1, 200))
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"


def pytest_configure(config):
    config.addinivalue_line("markers", "slow: takes more than about 30 s (deselect with -m 'not slow')")


@pytest.fixture
def ros_env():
    """A copy of os.environ that keeps ROS traffic on this machine and off other tests' graphs.

    Pass it as ``env=`` to every process a test starts; a test that also joins the graph itself
    must use the same ``ROS_DOMAIN_ID`` (set it in os.environ before ``rclpy.init``).
    """
    env = os.environ.copy()
    env["ROS_DOMAIN_ID"] = str(random.randint(1, 200))
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    return env
