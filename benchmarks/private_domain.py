"""The ROS domain a benchmark's own twin runs on: never the user's, never another test's.

``CT_BENCH_DOMAIN_ID`` names it when set: a test that runs a benchmark passes the domain it drew
from its pytest-xdist worker's share (test/ros_graph.py), since a domain drawn here could be the
one a test on the other worker is using (a soak's drive once answered that test's Modbus probe).
Otherwise a random one of 1-200, away from the default domain 0.
"""

from __future__ import annotations

import os
import random

#: the environment variable that names the domain
DOMAIN_VARIABLE = "CT_BENCH_DOMAIN_ID"


def private_domain_id() -> str:
    """``CT_BENCH_DOMAIN_ID`` if set, else a random domain id of 1-200."""
    return os.environ.get(DOMAIN_VARIABLE) or str(random.randint(1, 200))
