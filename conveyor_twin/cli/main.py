"""``conveyor-twin``: one command for the twin, its clients, steady-state runs, sweeps, benchmarks.

A thin layer over the library: each subcommand lives in its own module under ``cli/`` with
``add_parser(subparsers)`` and ``run(args) -> int``. Importing them is cheap (no JIT, no rclpy):
the heavy imports happen inside ``run``, so ``--help`` answers at once. Typed core errors become
one line on stderr and exit status 2.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from conveyor_twin.errors import ConveyorTwinError
from conveyor_twin.process_exit import skip_final_collection

#: subcommand -> module under conveyor_twin.cli
COMMANDS = {
    "steady": "steady_cmd",
    "modes": "modes_cmd",
    "bench": "bench_cmd",
    "sweep": "sweep_cmd",
    "report": "report_cmd",
    "calibrate": "calibrate_cmd",
    "up": "up_cmd",
    "run": "run_cmd",
    "set-frequency": "client_cmd",
    "start": "client_cmd",
    "stop": "client_cmd",
    "reset-fault": "client_cmd",
    "set-feed-mass": "client_cmd",
    "pause": "client_cmd",
    "resume": "client_cmd",
    "step": "client_cmd",
    "reset": "client_cmd",
    "set-rtf": "client_cmd",
    # after client_cmd's verbs: `--help` lists the commands in the order they are loaded
    "param": "param_cmd",
    "status": "status_cmd",
    "record": "record_cmd",
}


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, as every other user error
        self.exit(2, f"{self.prog}: error: {message}\n")


def version() -> str:
    """The installed distribution's version (that of package.xml and setup.py)."""
    from importlib.metadata import PackageNotFoundError
    from importlib.metadata import version as installed

    try:
        return installed("conveyor_twin")
    except PackageNotFoundError:
        return "unknown (not installed)"


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="conveyor-twin", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"%(prog)s {version()}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    loaded = {}
    for name, module in COMMANDS.items():
        if module in loaded:
            continue
        try:
            mod = importlib.import_module(f"conveyor_twin.cli.{module}")
        except ModuleNotFoundError as exc:
            if exc.name != f"conveyor_twin.cli.{module}":
                raise
            continue  # not built yet
        loaded[module] = mod
        mod.add_parser(sub)
    parser.subcommands = sub.choices  # each command's parser, to name it in an error
    return parser


def main(argv=None) -> int:
    skip_final_collection()
    parser = build_parser()
    args, extra = parser.parse_known_args(argv)
    if extra:  # refused by the command's parser, so that the message names the command
        parser.subcommands[args.command].error(f"unrecognized arguments: {' '.join(extra)}")
    try:
        return int(args.run(args) or 0)
    except ConveyorTwinError as exc:
        print(f"conveyor-twin {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"conveyor-twin {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
