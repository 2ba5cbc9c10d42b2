"""A `sweep --dask` address that is not HOST:PORT: one line naming it and what is allowed, exit
status 2, as an unreachable scheduler is (distributed itself raises a ValueError from inside its
connection attempt)."""

import subprocess
import sys

import pytest

from conveyor_twin.errors import ConfigError
from conveyor_twin.sweep.backends import DaskBackend

ALLOWED = (
    "allowed: [SCHEME://]HOST:PORT of a dask scheduler, SCHEME one of tcp, tls, ws, wss, ucx "
    "(default tcp), e.g. 127.0.0.1:8786"
)


@pytest.mark.parametrize(
    "address, why",
    [
        ("notanaddress", "no port"),
        ("localhost:abc", "port 'abc' is not a number in 1-65535"),
        ("127.0.0.1:99999", "port '99999' is not a number in 1-65535"),
        ("tcp://:8786", "no host"),
        ("htp://127.0.0.1:8786", "unknown scheme 'htp'"),
        ("::1:8786", "an IPv6 host needs brackets, as in [::1]:8786"),
    ],
)
def test_a_malformed_dask_address_is_a_config_error_saying_why(address, why):
    with pytest.raises(ConfigError) as refused:
        DaskBackend(address, timeout_s=1.0)
    assert str(refused.value) == f"--dask {address!r} is not HOST:PORT ({why}); {ALLOWED}"


def test_a_sweep_on_a_malformed_dask_address_ends_in_one_line_and_exit_2(tmp_path):
    out = tmp_path / "sw"
    run = subprocess.run(
        [
            *(sys.executable, "-m", "conveyor_twin.cli.main", "sweep"),
            *("--feed-mass", "1", "--omega-ss", "160", "--settle", "0", "--measure", "0.1"),
            *("--dask", "notanaddress", "--out", str(out), "--no-progress"),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert run.returncode == 2, run.stderr
    assert run.stderr.strip().splitlines() == [
        f"conveyor-twin sweep: error: --dask 'notanaddress' is not HOST:PORT (no port); {ALLOWED}"
    ]
    assert not out.exists()
