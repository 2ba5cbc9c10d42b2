"""A progress bar on stderr with the time left, estimated from this run's throughput.

On a terminal the bar redraws in place; otherwise (a log file, a test) each finished point is one
line. Points taken over from an earlier run count as done but not into the throughput.
"""

from __future__ import annotations

import sys
import time


def _clock(seconds: float) -> str:
    seconds = int(round(seconds))
    h, rest = divmod(seconds, 3600)
    m, s = divmod(rest, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"


class Progress:
    def __init__(
        self,
        total: int,
        already_done: int = 0,
        stream=None,
        width: int = 28,
        enabled: bool = True,
        label: str = "sweep",
        unit: str = "points",
    ):
        self.total = total
        self.done = already_done
        self.reused = already_done
        self.stream = stream if stream is not None else sys.stderr
        self.width = width
        self.enabled = enabled
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.t0 = time.monotonic()
        self.label, self.unit = label, unit

    @property
    def computed(self) -> int:
        return self.done - self.reused

    def eta_s(self) -> float | None:
        """Seconds left at this run's rate so far; None before the first point of this run."""
        if self.computed <= 0:
            return None
        elapsed = time.monotonic() - self.t0
        return elapsed / self.computed * (self.total - self.done)

    def line(self, note: str = "") -> str:
        frac = self.done / self.total if self.total else 1.0
        filled = int(round(frac * self.width))
        bar = "#" * filled + "." * (self.width - filled)
        eta = self.eta_s()
        left = "--" if eta is None else _clock(eta)
        text = (
            f"{self.label} [{bar}] {self.done}/{self.total} {self.unit}, elapsed "
            f"{_clock(time.monotonic() - self.t0)}, ~{left} left"
        )
        return f"{text}  {note}" if note else text

    def start(self) -> None:
        if self.enabled:
            self._emit(
                self.line(f"({self.reused} taken over from an earlier run)" if self.reused else "")
            )

    def advance(self, note: str = "") -> None:
        self.done += 1
        if self.enabled:
            self._emit(self.line(note))

    def update(self, done: int, note: str = "") -> None:
        """Set how much is done (for work that is not counted in points)."""
        self.done = done
        if self.enabled:
            self._emit(self.line(note))

    def finish(self) -> None:
        if self.enabled and self.tty:
            self.stream.write("\n")
            self.stream.flush()

    def _emit(self, text: str) -> None:
        if self.tty:
            self.stream.write("\r\x1b[2K" + text)
        else:
            self.stream.write(text + "\n")
        self.stream.flush()
