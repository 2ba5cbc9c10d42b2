"""Waiting in a test for something another thread or process does (no ROS spinning)."""

import time


def wait_until(condition, what: str, timeout_s: float = 30.0) -> None:
    """Poll ``condition()`` until it is true; fail the test after ``timeout_s`` naming ``what``."""
    deadline = time.monotonic() + timeout_s
    while not condition():
        assert time.monotonic() < deadline, f"timed out waiting for {what}"
        time.sleep(0.02)
