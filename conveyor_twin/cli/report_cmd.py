"""conveyor-twin report: docs/validation.md from sweep results (each SPEC §3 claim beside the
twin's number)."""

from __future__ import annotations


def add_parser(sub) -> None:
    p = sub.add_parser(
        "report",
        help="write the validation report (Markdown + figures) from sweep directories",
        description="Reads the stored points of one or more `conveyor-twin sweep` directories "
        "(e.g. one at 40 N and one at 80 N, and optionally sweeps of a calibrated "
        "parameters file) and writes the claims of SPEC §3 beside the twin's numbers, the "
        "linear modal analysis and the calibration options. Beside the report it writes the "
        "redrawn figures (figures/, or --figures DIR) and a compact copy of each sweep "
        "(data/<sweep>/) to regenerate it from; an existing one of those files is replaced only "
        "if the report already at --out was made by report and refers to it, or with "
        "--overwrite.",
    )
    p.add_argument(
        "--sweep",
        action="append",
        required=True,
        metavar="DIR",
        help="a sweep directory (repeatable)",
    )
    p.add_argument(
        "--out",
        default="docs/validation.md",
        metavar="FILE",
        help="report file (default docs/validation.md; an existing file not made by report is "
        "refused)",
    )
    p.add_argument(
        "--overwrite",
        action="store_true",
        help="replace an existing --out file, and the figures and data files in the way, "
        "whatever made them",
    )
    p.add_argument(
        "--figures", metavar="DIR", help="where the PNGs go (default: figures/ beside the report)"
    )
    p.add_argument(
        "--calibrated",
        metavar="FILE",
        help="an alternative (calibrated) parameters file to include in the linear analysis",
    )
    p.set_defaults(run=run)


def run(args) -> int:
    from conveyor_twin.sweep.report import generate

    parts = ["conveyor-twin report"] + [f"--sweep {d}" for d in args.sweep] + [f"--out {args.out}"]
    if args.figures:
        parts.append(f"--figures {args.figures}")
    if args.calibrated:
        parts.append(f"--calibrated {args.calibrated}")
    path = generate(
        args.sweep,
        args.out,
        args.figures,
        args.calibrated,
        " ".join(parts),
        overwrite=args.overwrite,
        how="pass --overwrite",
    )
    print(f"report: wrote {path}")
    return 0
