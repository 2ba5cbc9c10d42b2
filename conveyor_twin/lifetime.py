"""Child processes end with their parent, however the parent ends (kill -9 included).

Linux's PR_SET_PDEATHSIG has the kernel signal a process when its parent dies. It is set from
inside the child: in a Python child with :func:`die_with_parent`, and for any other program by
starting it through this module (``python -m conveyor_twin.lifetime PARENT_PID [--new-group] --
CMD...``), which sets it and then execs the program (the setting survives exec). That launcher is
also safe from a process with threads (an rclpy node), where a ``preexec_fn`` is not.

The kernel sends the signal when the *thread* that started the child ends, so start children from
the main thread. Elsewhere than Linux there is no such setting and a child can outlive its parent.
The signal comes once: a node checks :func:`orphaned` when its rclpy is set up, since a signal that
lands during that set-up can be lost (``cli/up_children.py`` meets the same for SIGINT).
"""

from __future__ import annotations

import os
import signal
import sys

_PR_SET_PDEATHSIG = 1
_PR_GET_PDEATHSIG = 2


def die_with_parent(parent_pid: int, sig: int = signal.SIGTERM) -> None:
    """Have the kernel send ``sig`` to this process when its parent ``parent_pid`` ends.

    A parent that already ended before this was set (the child was slow to start) gets the same
    answer at once.
    """
    try:
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, int(sig))
    except (OSError, AttributeError):
        return  # not Linux: nothing to set
    if os.getppid() != parent_pid:
        os.kill(os.getpid(), sig)


def death_signal() -> int:
    """The signal this process is set to get when its parent ends (0: none, or not Linux)."""
    try:
        import ctypes

        sig = ctypes.c_int(0)
        if ctypes.CDLL(None, use_errno=True).prctl(_PR_GET_PDEATHSIG, ctypes.byref(sig)) != 0:
            return 0
    except (OSError, AttributeError):
        return 0
    return sig.value


def orphaned(parent_pid: int) -> bool:
    """Whether this process, set to end with its parent, has lost ``parent_pid``: its death signal
    came and did not end it (a node setting up rclpy can lose a signal), so it must end itself."""
    return os.getppid() != parent_pid and death_signal() != 0


def command(cmd: list[str], new_group: bool = False) -> list[str]:
    """``cmd`` started so that it ends when this process does (and in its own process group)."""
    return [
        sys.executable,
        "-m",
        "conveyor_twin.lifetime",
        str(os.getpid()),
        *(["--new-group"] if new_group else []),
        "--",
        *cmd,
    ]


def main(argv: list[str]) -> None:
    parent, rest = int(argv[0]), argv[1:]
    if rest[:1] == ["--new-group"]:
        os.setpgid(0, 0)  # a terminal's Ctrl-C goes to the parent, which passes it on in order
        rest = rest[1:]
    cmd = rest[1:]  # after "--"
    die_with_parent(parent)
    os.execvp(cmd[0], cmd)


if __name__ == "__main__":
    main(sys.argv[1:])
