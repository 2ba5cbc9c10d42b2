"""WARN lines with a burst limit, for inputs a client can send as fast as it likes (a Modbus
request, a setpoint message): each refusal is logged until a burst fills the window, then one line
counts those left out, so a flooding client cannot flood the log."""

from __future__ import annotations

import time
from typing import Any, Callable

#: the most WARN lines in one window
BURST = 5
#: the window, s of the given clock
WINDOW_S = 1.0


class ThrottledWarnings:
    """``warning(message)`` through ``logger`` (rclpy's node logger or a logging.Logger), at most
    :data:`BURST` lines per :data:`WINDOW_S`."""

    def __init__(self, logger: Any, clock: Callable[[], float] = time.monotonic):
        self._logger = logger
        self._clock = clock
        self._window_start = -float("inf")
        self._in_window = 0
        self._left_out = 0

    def warning(self, message: str) -> None:
        now = self._clock()
        if now - self._window_start >= WINDOW_S:
            self._window_start, self._in_window = now, 0
        if self._in_window >= BURST:
            self._left_out += 1
            return
        self._in_window += 1
        if self._left_out:
            message += f" ({self._left_out} more not logged: more than {BURST} in {WINDOW_S:g} s)"
            self._left_out = 0
        self._logger.warning(message)
