"""What every client command of a running twin shares: its session, its options and its replies.

Each joins the ROS graph of the environment (ROS_DOMAIN_ID ...) in the twin's namespace
(``--namespace``, default ``$ROS_NAMESPACE``), does one thing with a timeout and leaves. A twin
that does not answer in time is one line on stderr and exit status 1; a request the twin refuses (a
bad feed mass, a drive that cannot start, an unknown parameter) is its reason on stderr and exit 2.
"""

from __future__ import annotations

import sys
from typing import Callable

from conveyor_twin.cli.common import add_namespace_argument, positive_float
from conveyor_twin.nodes.client import TwinUnreachable, session


def add_client_command(sub, name: str, help_text: str, run: Callable, description=None):
    """The subparser of one client command: --timeout, --namespace, ``run(args, client)`` in a
    session."""
    p = sub.add_parser(name, help=help_text, description=description or help_text)
    p.add_argument(
        "--timeout",
        type=positive_float,
        default=5.0,
        metavar="S",
        help="how long to wait for the twin, s (default 5)",
    )
    add_namespace_argument(p)
    p.set_defaults(run=_guarded(run))
    return p


def _guarded(run: Callable) -> Callable:
    def wrapper(args) -> int:
        try:
            with session(args.namespace, args.timeout) as client:
                return run(args, client)
        except TwinUnreachable as exc:
            where = f" in namespace {args.namespace}" if args.namespace else ""
            print(
                f"conveyor-twin {args.command}: error: {exc}: is the twin running{where}? "
                "(start it with `conveyor-twin up`)",
                file=sys.stderr,
            )
            return 1

    return wrapper


def refused(args, reason: str) -> int:
    print(f"conveyor-twin {args.command}: refused: {reason}", file=sys.stderr)
    return 2


def usage_error(args, message: str) -> int:
    print(f"conveyor-twin {args.command}: error: {message}", file=sys.stderr)
    return 2
