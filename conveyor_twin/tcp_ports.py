"""Whether a server could listen on a TCP address: the one bind attempt the Modbus server, the
viewers and `up` make before they start one (pymodbus and the viewers only log such a failure)."""

from __future__ import annotations

import socket


def bind_refusal(host: str, port: int) -> OSError | None:
    """The error a server binding ``host:port`` would meet (a host that does not resolve, an
    address in use or not this machine's), or None. SO_REUSEADDR as asyncio's server sets it: a
    port a previous run left in TIME_WAIT is free."""
    try:
        found = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)
    except socket.gaierror as exc:
        return exc
    family, kind, proto, _, address = found[0]
    with socket.socket(family, kind, proto) as probe:
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            probe.bind(address)
        except OSError as exc:
            return exc
    return None
