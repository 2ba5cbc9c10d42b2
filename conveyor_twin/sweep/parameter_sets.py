"""Sweep directories grouped by parameter set: Table 1 as shipped, or a separately named file.

Within a set, the sweeps of both excitations are merged and analysed together (summary.py), so
that the claims (claims.py) and the report (report.py) see one set of data per parameter set.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass, field
from pathlib import Path

from conveyor_twin.errors import ConfigError
from conveyor_twin.sweep import summary as S
from conveyor_twin.sweep.outputs import SUMMARY_FILE, load_ramps
from conveyor_twin.sweep.store import PointStore


@dataclass
class ParameterSet:
    label: str  # "Table 1" or the calibrated file's name
    tag: str  # file-name tag of its figures ('' for Table 1)
    values: dict
    params_file: str
    note: str
    sweeps: list[dict] = field(default_factory=list)  # summary.json of each sweep
    directories: list[Path] = field(default_factory=list)
    records: dict = field(default_factory=dict)
    ramps: list[dict] = field(default_factory=list)
    analysis: dict | None = None


def load_sweeps(directories) -> list[ParameterSet]:
    sets: dict[str, ParameterSet] = {}
    for d in directories:
        d = Path(d)
        try:
            doc = json.loads((d / SUMMARY_FILE).read_bytes().decode("utf-8"))
        except (OSError, ValueError):  # not JSON, or not UTF-8
            raise ConfigError(
                f"{d} is not a finished sweep directory (no readable "
                f"{SUMMARY_FILE}); "
                "run `conveyor-twin sweep --out DIR` first"
            ) from None
        table1 = doc["parameter_set"]["table1"]
        label = "Table 1" if table1 else Path(doc["params_file"]).stem
        if not table1 and Path(doc["params_file"]).name == "conveyor_twin.yaml":
            # the shipped file with options changed on the command line (e.g. --eliminator-stop)
            changed = doc["parameter_set"].get("differences", {})
            label = "Table 1 with " + ", ".join(f"{k} = {v['value']}" for k, v in changed.items())
        if label not in sets:
            sets[label] = ParameterSet(
                label,
                "" if table1 else _tag(label),
                dict(doc["sim_values"]),
                doc["params_file"],
                doc.get("calibration_note", ""),
            )
        ps = sets[label]
        ps.sweeps.append(doc)
        ps.directories.append(d)
        ps.records.update(PointStore(d).records)
        ps.ramps.extend(load_ramps(d))
    out = sorted(sets.values(), key=lambda p: (p.label != "Table 1", p.label))
    for ps in out:
        ps.analysis = S.analyse(ps.records.values(), ps.values)
    return out


def _tag(label: str) -> str:
    """The figures' file-name tag of a set: 'Table 1 with eliminator_stop_enabled = True' ->
    'with_eliminator_stop_enabled', 'Table 1 with x = 0.5' -> 'with_x_0.5', a file's stem as is."""
    text = label.removeprefix("Table 1 ").replace(" = True", "")
    return re.sub(r"[^A-Za-z0-9.]+", "_", text).strip("_")
