"""Write docs/steady_40N.md (the closing-note table of issue 2) from a stored 40 N sweep.

    python tools/steady_table.py /work/sweeps2/fig3_40N            # rewrite docs/steady_40N.md
    python tools/steady_table.py DIR --out other.md

Cells: measured speed / transport velocity / trough amplitude / eliminator amplitude, for the
whole-number speeds 150-175 rad/s and the feed masses 0.3, 1, 2, 4 kg.
"""
import argparse
import csv
import json
from pathlib import Path

OUT = Path(__file__).resolve().parents[1] / "docs" / "steady_40N.md"
MASSES = (0.3, 1.0, 2.0, 4.0)
SPEEDS = range(150, 176)


def render(sweep: Path) -> str:
    with (sweep / "sweep.csv").open() as f:
        rows = {(float(r["feed_mass_kg"]), float(r["omega_ss_rad_s"])): r for r in csv.DictReader(f)
                if r["continuation"] == "independent" and r["excitation_n"] == "40"}
    command = json.loads((sweep / "summary.json").read_text())["command"]
    used = [rows[(m, float(w))] for w in SPEEDS for m in MASSES]
    unsettled = [f"{float(r['feed_mass_kg']):g} kg/{float(r['omega_ss_rad_s']):g} rad/s" for r in used
                 if r["settled"] != "true"]
    unsynchronised = sum(r["synchronised"] != "true" for r in used)
    lines = ["# Steady states at 40 N, 150-175 rad/s (Table 1, default numerics)", "",
             "Each cell: measured speed (rad/s) / transport velocity (m/s) / trough amplitude along the vibration "
             f"(mm) / eliminator tau amplitude (mm). Written by `tools/steady_table.py {sweep}` from `{command}`; "
             f"{len(used) - unsynchronised} of {len(used)} points synchronised, "
             + (f"not detectably steady within the settle limit: {', '.join(unsettled)}" if unsettled
                else "every point detectably steady")
             + "; started pre-synchronised; eliminator end stop off.", "",
             "| omega_ss rad/s | " + " | ".join(f"{m:g} kg" for m in MASSES) + " |",
             "|---|" + "---|" * len(MASSES)]
    for w in SPEEDS:
        cells = []
        for m in MASSES:
            r = rows[(m, float(w))]
            cells.append(f"{float(r['speed_rad_s']):.2f} / {float(r['transport_velocity_m_s']):.3f} / "
                         f"{float(r['trough_amplitude_m']) * 1e3:.2f} / {float(r['tau_amplitude_m']) * 1e3:.2f}")
        lines.append(f"| {w} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sweep", type=Path, help="sweep directory with sweep.csv and summary.json")
    ap.add_argument("--out", type=Path, default=OUT)
    args = ap.parse_args()
    args.out.write_text(render(args.sweep))
