"""One Vfd used from two threads: drive_node's rclpy executor and the Modbus server's (ROS-free).

Why a lock and not a command queue: a Modbus write must be validated against the drive's state
and answered (exception 3, the last good value kept) inside the same transaction, and a read must
show the state of one instant. A queue drained by the executor would delay every answer by up to
one executor cycle, or need a second copy of the validation rules in the server thread. Every Vfd
call takes microseconds, so holding a lock for the length of one call (or of one Modbus
transaction) never stalls the other thread noticeably.
"""

from __future__ import annotations

import functools
import threading
from typing import Any

from conveyor_twin.drive.vfd import Vfd


class SharedVfd:
    """The :class:`Vfd` interface, every method call and property read under :attr:`lock`.

    A caller that needs several reads or commands to see one state (a Modbus transaction) holds
    ``with shared.lock:`` around them; the lock is re-entrant, so the single calls inside it may
    use this object as usual.
    """

    def __init__(self, vfd: Vfd):
        self._vfd = vfd
        self.lock = threading.RLock()

    def __getattr__(self, name: str) -> Any:
        # Only called for names not found on SharedVfd itself: those of the wrapped Vfd.
        if name.startswith("_"):
            # The Vfd's internals stay its own (and no recursion on _vfd).
            raise AttributeError(name)
        with self.lock:
            value = getattr(self._vfd, name)
        if not callable(value):
            return value

        @functools.wraps(value)
        def locked(*args, **kwargs):
            with self.lock:
                return value(*args, **kwargs)

        return locked
