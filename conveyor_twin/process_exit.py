"""A process that has used the compiled physics ends without the interpreter's last garbage
collection.

At exit the interpreter collects every object still alive, and after the physics has run that is
numba's whole type system: 0.43-0.47 s per process on these hosts, in every sweep worker (the
sweep waits for its workers to end), at the end of every ``conveyor-twin`` command, and in every
node's shutdown (``up`` waits for all four). With the survivors frozen first (``gc.freeze``) that
collection finds nothing to walk, and the process ends in 0.03-0.05 s. Nothing is lost by it: the
modules are still torn down and their objects freed by reference counting, and the operating
system takes back the memory of what sits in reference cycles. What this code writes is closed as
it is written (``with`` blocks, ``write_text``), not by a cycle's finalizer at exit.
"""

from __future__ import annotations

import atexit
import gc

_registered = False


def skip_final_collection() -> None:
    """Freeze the objects alive at exit, so that the interpreter's last collection skips them.

    Registered once per process, as an exit handler; the other exit handlers (a recording's flush
    on exit, say) run as before."""
    global _registered
    if not _registered:
        atexit.register(gc.freeze)
        _registered = True
