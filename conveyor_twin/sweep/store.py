"""Finished points on disk: ``DIR/points.jsonl``,
one JSON record a line, appended as points finish.

An interrupted sweep resumes from it: a point is done when a record with its key and the sweep's
fingerprint is stored (a chain point also needs the same predecessor). The last record of a key
wins; a line cut short by a kill is ignored. Points of other settings (another fingerprint) are
refused rather than mixed in.
"""

from __future__ import annotations

import csv
import json
import math
import os
from pathlib import Path

from conveyor_twin.errors import ConfigError
from conveyor_twin.params.files import read_text
from conveyor_twin.physics.steady import ENGINEERING_FIELDS
from conveyor_twin.physics.window import WINDOW_FIELDS

POINTS_FILE = "points.jsonl"
CSV_FILE = "sweep.csv"

#: sweep.csv columns, in order (the point's identity first, then what was measured; the
#: engineering outputs, as a scenario phase reports them, last)
CSV_COLUMNS = (
    "excitation_n",
    "feed_mass_kg",
    "omega_ss_rad_s",
    "continuation",
    "previous_omega_ss_rad_s",
    *WINDOW_FIELDS,
    "settled",
    "settle_time_s",
    "measure_s",
    "presynchronised",
    "periodic_start",
    "integrator",
    "time_step_s",
    "contact_substeps",
    "simulated_s",
    "wall_time_s",
    "error",
) + ENGINEERING_FIELDS


class PointStore:
    def __init__(self, directory: str | Path):
        self.directory = Path(directory)
        self.path = self.directory / POINTS_FILE
        self.records: dict[str, dict] = {}
        self.skipped_lines = 0
        if self.path.exists():
            self._load()

    def _load(self) -> None:
        # the store writes ASCII (json.dumps escapes the rest), so a line cut short by a kill
        # still decodes: a file that is not UTF-8 is none of a sweep's
        text = read_text(self.path, f"cannot read the stored points '{self.path}'")
        for line in text.splitlines():
            line = line.strip()
            if not line:
                continue
            try:
                rec = json.loads(line)
            except json.JSONDecodeError:
                self.skipped_lines += 1  # cut short by an interruption
                continue
            if isinstance(rec, dict) and "key" in rec:
                self.records[rec["key"]] = rec

    def check_fingerprint(self, fingerprint: str) -> None:
        other = {r.get("fingerprint") for r in self.records.values()} - {fingerprint}
        if other:
            raise ConfigError(
                f"{self.path} holds points of other settings (model, numerics, "
                "--settle/--measure/--tolerance/--harmonic-start or the physics code differ: "
                f"fingerprint {sorted(map(str, other))[0]} vs {fingerprint}); use another --out "
                "or remove it"
            )

    def done(self, spec, fingerprint: str) -> dict | None:
        """The stored record of ``spec`` if it counts as done under ``fingerprint``."""
        rec = self.records.get(spec.key)
        if rec is None or rec.get("fingerprint") != fingerprint:
            return None
        if rec.get("previous_omega_ss_rad_s") != spec.previous_omega_ss_rad_s:
            return None
        return rec

    def append(self, record: dict) -> None:
        self.directory.mkdir(parents=True, exist_ok=True)
        line = json.dumps(record, allow_nan=True)
        with self.path.open("a") as f:
            f.write(line + "\n")
            f.flush()
            os.fsync(f.fileno())
        self.records[record["key"]] = record

    def sorted_records(self) -> list[dict]:
        return sorted(self.records.values(), key=_order)


def _order(r: dict):
    return (r["excitation_n"], r["feed_mass_kg"], r["continuation"], r["omega_ss_rad_s"])


def write_csv(records: list[dict], path: str | Path) -> None:
    with Path(path).open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(CSV_COLUMNS)
        for r in sorted(records, key=_order):
            w.writerow([_cell(r.get(c)) for c in CSV_COLUMNS])


def _cell(v):
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "nan" if math.isnan(v) else repr(v)
    return v


def read_csv(path: str | Path) -> list[dict]:
    """sweep.csv back as records (numbers, bools and empty cells restored)."""
    out = []
    with Path(path).open(newline="") as f:
        for row in csv.DictReader(f):
            rec = {}
            for k, v in row.items():
                if v in ("true", "false"):
                    rec[k] = v == "true"
                elif v == "":
                    rec[k] = None if k == "previous_omega_ss_rad_s" else ""
                else:
                    try:
                        rec[k] = int(v) if k in ("excitation_n", "contact_substeps") else float(v)
                    except ValueError:
                        rec[k] = v
            out.append(rec)
    return out
