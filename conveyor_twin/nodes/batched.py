"""The batched samples message: several tables of samples in one std_msgs/Float64MultiArray.

One ``batched/samples`` message per chunk (per group of chunks when fast-forwarding) carries, for
each stream, every sample its SPEC topics carried in that stretch: ``layout.dim[k]`` describes
table k (``label`` = ``"<stream>:<column>,<column>,..."``, ``size`` = rows, ``stride`` =
columns; ``runner.samples.COLUMNS``), the tables follow each other row-major in ``data``.
The data go in and out as one buffer copy: building or reading them costs no Python work per
sample. :class:`BatchedInput` is how a node of the twin reads them.
"""

from __future__ import annotations

import array
import math
from typing import Callable, Mapping

import numpy as np
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

from conveyor_twin.nodes import interface as I
from conveyor_twin.runner.samples import COLUMNS


def fill(msg: Float64MultiArray, tables: Mapping[str, np.ndarray]) -> Float64MultiArray:
    """Put ``{stream: (rows, columns)}`` into ``msg`` in place."""
    dims = msg.layout.dim
    if [d.label for d in dims] != [_label(s) for s in tables]:
        dims[:] = [
            MultiArrayDimension(label=_label(s), size=0, stride=len(COLUMNS[s])) for s in tables
        ]
    for d, table in zip(dims, tables.values()):
        d.size = len(table)
    data = np.concatenate([np.ravel(t) for t in tables.values()]) if tables else np.empty(0)
    msg.data = array.array("d", data.astype(np.float64, copy=False).tobytes())
    return msg


def _label(stream: str) -> str:
    return f"{stream}:{','.join(COLUMNS[stream])}"


def read(msg: Float64MultiArray) -> dict[str, np.ndarray]:
    """The tables of the known streams in ``msg``; ValueError naming what is wrong if the
    layout does not describe the data."""
    data = np.frombuffer(msg.data, dtype=np.float64)
    out, start = {}, 0
    for d in msg.layout.dim:
        stream = d.label.partition(":")[0]
        stop = start + d.size * d.stride
        if stream in COLUMNS and d.stride != len(COLUMNS[stream]):
            raise ValueError(
                f"table '{stream}' has {d.stride} columns; expected {len(COLUMNS[stream])}"
            )
        if stop > len(data):
            raise ValueError(
                f"table '{stream}' of {d.size} x {d.stride} runs past the {len(data)} values"
            )
        if stream in COLUMNS:
            out[stream] = data[start:stop].reshape(d.size, d.stride)
        start = stop
    if start != len(data):
        raise ValueError(f"the tables hold {start} of the {len(data)} values")
    return out


class BatchedInput:
    """Streams read the cheap way when the twin's sim_node is there, the SPEC way otherwise.

    A node names the streams it reads (``on_table[stream](table)``) and registers its SPEC-topic
    subscriptions for them with :meth:`spec`. At the first batch those are dropped: sim_node
    publishes a SPEC topic only while somebody reads it, so the twin's own nodes then cost it
    (and themselves) one message per chunk instead of one per sample and topic. Until then
    (another source, a bag replay, a test publisher) the SPEC topics are read as they always
    were. Topics keep no order between them: the SPEC samples may have run several batches ahead
    of the first batch taken, or be delivered after it. So a stream's batches are cut to what
    follows its last SPEC sample until one reaches past it, and SPEC samples delivered after the
    first batch are dropped: no sample arrives twice and time never goes back at the hand-over.
    """

    def __init__(self, node, on_table: Mapping[str, Callable[[np.ndarray], None]]):
        self._node, self._on_table = node, dict(on_table)
        self._spec: list = []
        # the newest SPEC sample's stamp in whole nanoseconds, as sent: a row's time compared in
        # seconds can come back from the stamp a rounding below itself and pass as newer
        self._latest_ns = {s: -math.inf for s in on_table}  # until the stream is handed over
        self._batch_end_s: dict[str, float] = {}  # the last row's time, until handed over
        self.batched = False
        node.create_subscription(Float64MultiArray, I.BATCHED, self._on_batch, I.batched_qos())

    def spec(self, stream: str, msg_type, topic: str, qos, callback: Callable) -> None:
        """Read ``topic`` (stamped messages of ``stream``) with ``callback`` until batches come."""

        def taken(msg) -> None:
            if self.batched:  # taken off the wire before its subscription went
                return
            latest, t = self._latest_ns, msg.header.stamp
            latest[stream] = max(latest[stream], t.sec * 1_000_000_000 + t.nanosec)
            callback(msg)

        self._spec.append(self._node.create_subscription(msg_type, topic, taken, qos))

    def _on_batch(self, msg: Float64MultiArray) -> None:
        try:
            tables = read(msg)
        except ValueError as exc:
            self._node.get_logger().warning(
                f"{I.BATCHED}: dropped ({exc})", throttle_duration_sec=10.0
            )
            return
        if not self.batched:
            self.batched = True
            for subscription in self._spec:
                self._node.destroy_subscription(subscription)
            self._spec = []
        if self._latest_ns:
            tables = self._after_spec(tables)
        for stream, on_table in self._on_table.items():
            table = tables.get(stream)
            if table is not None and len(table):
                on_table(table)

    def _after_spec(self, tables: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """``tables`` without the rows the SPEC topics already gave; a stream whose batch reaches
        past its last SPEC sample is handed over (later batches follow it, uncut), and so is one
        whose time goes back, from the previous batch's end or within the batch (the simulation
        was reset: its rows are new, whatever their time)."""
        out = dict(tables)
        for stream, latest_ns in list(self._latest_ns.items()):
            table = tables.get(stream)
            if table is None or not len(table):
                continue
            t = table[:, 0]
            reset = _first_reset(t, self._batch_end_s.get(stream, -math.inf))
            self._batch_end_s[stream] = t[-1]
            keep = np.rint(t * 1e9) > latest_ns  # in the rounding of interface.stamp
            keep[reset:] = True
            out[stream] = table[keep]
            if keep.any():
                self._handed_over(stream)
        return out

    def _handed_over(self, stream: str) -> None:
        del self._latest_ns[stream]
        del self._batch_end_s[stream]


def _first_reset(t: np.ndarray, previous_end_s: float) -> int:
    """The index of the first row of ``t`` whose time goes back (from ``previous_end_s`` or
    within ``t``: a reset), or ``len(t)`` if none does."""
    if t[0] < previous_end_s:
        return 0
    back = np.flatnonzero(np.diff(t) < 0.0)
    return int(back[0]) + 1 if len(back) else len(t)
