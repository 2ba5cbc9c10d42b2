"""Write docs/steady_40N.md (the closing-note table of issue 2) from a 40 N sweep's points.

    python tools/steady_table.py docs/data/steady_40N.csv          # rewrite docs/steady_40N.md
    python tools/steady_table.py docs/data/steady_40N.csv --check  # exit 1 if it is out of date
    python tools/steady_table.py DIR --data docs/data/steady_40N.csv  # keep a new sweep's points

The source is a sweep directory (sweep.csv, summary.json) or the compact CSV kept in the
repository (docs/data/: the points the table uses, its first line ``# <sweep command>``).
Cells: measured speed / transport velocity / trough amplitude / eliminator amplitude, for the
whole-number speeds 150-175 rad/s and the feed masses 0.3, 1, 2, 4 kg.
"""

import argparse
import csv
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "docs" / "steady_40N.md"
MASSES = (0.3, 1.0, 2.0, 4.0)
SPEEDS = range(150, 176)
COLUMNS = (
    "excitation_n",
    "feed_mass_kg",
    "omega_ss_rad_s",
    "speed_rad_s",
    "transport_velocity_m_s",
    "trough_amplitude_m",
    "tau_amplitude_m",
    "synchronised",
    "settled",
    "periodic_start",
)


def _shown(path: Path) -> str:
    """``path`` as a doc prints it: relative to the repository (no absolute paths in docs)."""
    try:
        return Path(path).resolve().relative_to(ROOT).as_posix()
    except ValueError:
        return Path(path).name


def load(source: Path) -> tuple[list[dict], str]:
    """The 40 N independent points of ``source`` and the sweep command that made them."""
    if source.is_dir():
        with (source / "sweep.csv").open() as f:
            rows = [
                r
                for r in csv.DictReader(f)
                if r["continuation"] == "independent" and r["excitation_n"] == "40"
            ]
        command = json.loads((source / "summary.json").read_text())["command"]
        return rows, command
    with source.open() as f:
        command = f.readline().removeprefix("#").strip()
        rows = list(csv.DictReader(line for line in f if not line.startswith("#")))
    return rows, command


def render(rows: list[dict], command: str, source: str) -> str:
    by_point = {(float(r["feed_mass_kg"]), float(r["omega_ss_rad_s"])): r for r in rows}
    used = [by_point[(m, float(w))] for w in SPEEDS for m in MASSES]
    unsettled = [
        f"{float(r['feed_mass_kg']):g} kg/{float(r['omega_ss_rad_s']):g} rad/s"
        for r in used
        if r["settled"] != "true"
    ]
    unsynchronised = sum(r["synchronised"] != "true" for r in used)
    lines = [
        "# Steady states at 40 N, 150-175 rad/s (Table 1, default numerics)",
        "",
        "Each cell: measured speed (rad/s) / transport velocity (m/s) / trough amplitude along "
        f"the vibration (mm) / eliminator tau amplitude (mm). Written by `python "
        f"tools/steady_table.py {source}` from the points of `{command}`; "
        f"{len(used) - unsynchronised} of {len(used)} points synchronised, "
        + (
            f"not detectably steady within the settle limit: {', '.join(unsettled)}"
            if unsettled
            else "every point detectably steady"
        )
        + "; started pre-synchronised"
        + (
            ", on the periodic response (periodic_start.py)"
            if all(r.get("periodic_start") == "true" for r in used)
            else ""
        )
        + "; eliminator end stop off.",
        "",
        "| omega_ss rad/s | " + " | ".join(f"{m:g} kg" for m in MASSES) + " |",
        "|---|" + "---|" * len(MASSES),
    ]
    for w in SPEEDS:
        cells = []
        for m in MASSES:
            r = by_point[(m, float(w))]
            cells.append(
                f"{float(r['speed_rad_s']):.2f} / {float(r['transport_velocity_m_s']):.3f} / "
                f"{float(r['trough_amplitude_m']) * 1e3:.2f} / "
                f"{float(r['tau_amplitude_m']) * 1e3:.2f}"
            )
        lines.append(f"| {w} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def write_data(rows: list[dict], command: str, out: Path) -> None:
    """The compact CSV of the points the table uses (to keep in the repository)."""
    keep = {(m, float(w)) for w in SPEEDS for m in MASSES}
    with out.open("w", newline="") as f:
        f.write(f"# {command}\n")
        w = csv.DictWriter(f, fieldnames=COLUMNS, extrasaction="ignore")
        w.writeheader()
        w.writerows(
            r for r in rows if (float(r["feed_mass_kg"]), float(r["omega_ss_rad_s"])) in keep
        )


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("source", type=Path, help="sweep directory, or the compact CSV of docs/data/")
    ap.add_argument("--out", type=Path, default=OUT)
    ap.add_argument("--check", action="store_true", help="exit 1 if --out is not what it renders")
    ap.add_argument("--data", type=Path, help="also write the compact CSV of the points used")
    args = ap.parse_args()
    wanted = args.source / "sweep.csv" if args.source.is_dir() else args.source
    if not wanted.is_file():
        ap.error(f"{wanted}: no such file (a sweep directory, or the compact CSV of docs/data/)")
    rows, command = load(args.source)
    text = render(rows, command, _shown(args.source))
    if args.data:
        write_data(rows, command, args.data)
    if args.check:
        if not args.out.is_file() or args.out.read_text() != text:
            print(
                f"{_shown(args.out)} is stale: run python tools/steady_table.py "
                f"{_shown(args.source)}",
                file=sys.stderr,
            )
            return 1
        return 0
    args.out.write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
