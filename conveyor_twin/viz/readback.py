"""Read a saved recording (.rrd) back into numpy, per entity and component
(rerun.chunk.RrdReader)."""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path

import numpy as np
from rerun.chunk import RrdReader

from conveyor_twin.viz.entities import TIMELINE


class Recording:
    """The temporal and static rows of one recording, grouped by entity path (without the leading
    '/')."""

    def __init__(self, path: str | Path):
        reader = RrdReader(path)
        self.blueprint_count = len(reader.blueprints())
        self._temporal: dict[str, list] = defaultdict(list)
        self._static: dict[str, list] = defaultdict(list)
        for chunk in reader.stream():
            entity = chunk.entity_path.lstrip("/")
            batch = chunk.to_record_batch()
            if chunk.is_static:
                self._static[entity].append(batch)
            elif TIMELINE in batch.schema.names:
                self._temporal[entity].append(batch)

    def entities(self) -> set[str]:
        return set(self._temporal)

    def chunk_count(self, entity: str) -> int:
        """How many temporal chunks of ``entity`` the file holds."""
        return len(self._temporal.get(entity, []))

    def static_entities(self) -> set[str]:
        return set(self._static)

    def rows(self, entity: str, component: str) -> tuple[np.ndarray, list]:
        """(sim times in s, values) of ``component`` (e.g. 'Scalars:scalars'), sorted by time.

        Rows without the component are left out; each value is the row's component batch (a list).
        """
        times: list[np.ndarray] = []
        values: list = []
        for batch in self._temporal.get(entity, []):
            if component not in batch.schema.names:
                continue
            cells = batch.column(component).to_pylist()
            t = batch.column(TIMELINE).cast("int64").to_numpy(zero_copy_only=False) * 1e-9
            keep = [i for i, c in enumerate(cells) if c is not None]
            times.append(t[keep])
            values.extend(cells[i] for i in keep)
        if not times:
            return np.zeros(0), []
        t = np.concatenate(times)
        order = np.argsort(t, kind="stable")
        return t[order], [values[i] for i in order]

    def scalars(self, entity: str) -> tuple[np.ndarray, np.ndarray]:
        """(sim times, values) of a Scalars entity."""
        t, cells = self.rows(entity, "Scalars:scalars")
        return t, np.array([c[0] for c in cells], dtype=float)

    def bars(self, entity: str) -> tuple[np.ndarray, list[tuple[np.ndarray, np.ndarray]]]:
        """(sim times, [(abscissa, values)]) of a BarChart entity."""
        t, values = self.rows(entity, "BarChart:values")
        t_x, abscissa = self.rows(entity, "BarChart:abscissa")
        if not np.array_equal(t, t_x):
            raise ValueError(f"{entity}: values and abscissa are logged at different times")
        return t, [
            (np.array(x[0]["buffer"]), np.array(v[0]["buffer"])) for x, v in zip(abscissa, values)
        ]

    def texts(self, entity: str) -> tuple[np.ndarray, list[str]]:
        """(sim times, texts) of a TextDocument entity."""
        t, cells = self.rows(entity, "TextDocument:text")
        return t, [c[0] for c in cells]

    def static(self, entity: str, component: str):
        """The latest static value of ``component`` on ``entity``, or None."""
        for batch in reversed(self._static.get(entity, [])):
            if component in batch.schema.names:
                cells = [c for c in batch.column(component).to_pylist() if c is not None]
                if cells:
                    return cells[-1]
        return None
