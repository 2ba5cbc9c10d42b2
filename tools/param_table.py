"""Write docs/parameters.md from the ParamSpec declarations (the one source of the parameters).

python tools/param_table.py            # rewrite docs/parameters.md
python tools/param_table.py --check    # exit 1 if it is out of date
"""

import argparse
import importlib
import sys
from pathlib import Path

SECTIONS = [
    ("sim_node", "conveyor_twin.params.sim", "SIM_PARAMS"),
    ("drive_node", "conveyor_twin.params.drive", "DRIVE_PARAMS"),
    ("analysis_node", "conveyor_twin.params.analysis", "ANALYSIS_PARAMS"),
    ("viz_node", "conveyor_twin.params.viz", "VIZ_PARAMS"),
]
OUT = Path(__file__).resolve().parents[1] / "docs" / "parameters.md"


def render() -> str:
    lines = [
        "# Parameters",
        "",
        "Generated from the `ParamSpec` declarations in `conveyor_twin/params/` by "
        "`tools/param_table.py`; the values the twin runs with are in "
        "`config/conveyor_twin.yaml`. *dynamic*: may be changed while the node runs (`ros2 param "
        "set`, or `conveyor-twin set-feed-mass`).",
        "",
    ]
    for node, module, name in SECTIONS:
        try:
            specs = getattr(importlib.import_module(module), name)
        except (ImportError, AttributeError):
            continue
        lines += [
            f"## {node}",
            "",
            "| name | default | allowed | dynamic | meaning |",
            "|---|---|---|---|---|",
        ]
        for s in specs:
            sym = f" [{s.symbol}]" if s.symbol else ""
            desc = s.description.replace("|", "\\|")
            lines.append(
                f"| `{s.name}` | `{s.default!r}` | {s.allowed()} | {'yes' if s.dynamic else ''} "
                f"| {desc}{sym} |"
            )
        lines.append("")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help=f"exit 1 if {OUT.name} is out of date")
    args = ap.parse_args(argv)
    text = render()
    if args.check:
        return 0 if OUT.exists() and OUT.read_text() == text else 1
    OUT.write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
