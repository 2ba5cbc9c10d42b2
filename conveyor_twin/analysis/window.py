"""Sliding windows over a uniformly sampled record (the camera's frames).

A window of ``length`` frames is handed out every ``hop`` frames once it is full; the overlap
fraction of the paper-style analysis fixes the hop. The same rule is used for a live stream
(:class:`SlidingWindow`) and for a recorded array (:func:`window_starts`), so the node and the
offline tools cut a record into identical windows.
"""

from __future__ import annotations

import numpy as np

from conveyor_twin.errors import ConfigError

#: fewer frames than this cannot hold a tone plus the taper's main lobe clear of DC
MIN_WINDOW_FRAMES = 16


def window_frames(window_s: float, rate_hz: float, overlap: float) -> tuple[int, int]:
    """``(length, hop)`` in frames of a ``window_s`` window with ``overlap`` at ``rate_hz``."""
    if not (window_s > 0.0 and rate_hz > 0.0):
        raise ConfigError(
            f"window length {window_s!r} s and frame rate {rate_hz!r} Hz must be positive"
        )
    if not 0.0 <= overlap < 1.0:
        raise ConfigError(f"window overlap {overlap!r} must be in [0, 1)")
    length = int(round(window_s * rate_hz))
    if length < MIN_WINDOW_FRAMES:
        raise ConfigError(
            f"a {window_s:g} s window at {rate_hz:g} Hz holds {length} frames; at least "
            f"{MIN_WINDOW_FRAMES} are needed (window_s >= {MIN_WINDOW_FRAMES / rate_hz:g})"
        )
    hop = max(1, int(round(length * (1.0 - overlap))))
    return length, hop


def window_starts(n_frames: int, length: int, hop: int) -> range:
    """First-frame indices of the windows a record of ``n_frames`` yields."""
    if n_frames < length:
        return range(0)
    return range(0, n_frames - length + 1, hop)


class SlidingWindow:
    """Ring buffer of the last ``length`` frames of a live record.

    ``push`` returns every window that became due, oldest first, as ``(times, values)`` copies.
    """

    def __init__(self, length: int, hop: int, width: int):
        if length < 1 or hop < 1 or width < 1:
            raise ConfigError(f"window length {length}, hop {hop} and width {width} must be >= 1")
        self.length = length
        self.hop = hop
        self.width = width
        self._times = np.empty(length)
        self._values = np.empty((length, width))
        self.clear()

    def clear(self) -> None:
        """Forget the record (after a gap or a restart of the source)."""
        self._count = 0  # frames since the last clear
        self._write = 0
        self.windows_emitted = 0

    @property
    def fill(self) -> int:
        """Frames currently held (at most ``length``)."""
        return min(self._count, self.length)

    @property
    def state(self) -> str:
        """``'filling'`` until the first full window since the last clear, then ``'ready'``."""
        return "ready" if self._count >= self.length else "filling"

    def push(self, times: np.ndarray, values: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
        times = np.atleast_1d(np.asarray(times, dtype=float))
        values = np.asarray(values, dtype=float).reshape(len(times), self.width)
        out = []
        for t, v in zip(times, values):
            self._times[self._write] = t
            self._values[self._write] = v
            self._write = (self._write + 1) % self.length
            self._count += 1
            if self._count >= self.length and (self._count - self.length) % self.hop == 0:
                order = np.r_[self._write : self.length, 0 : self._write]
                out.append((self._times[order].copy(), self._values[order].copy()))
                self.windows_emitted += 1
        return out
