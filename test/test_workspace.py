"""The feed's work array: its runs do not overlap, and each particle run starts on a cache line."""

import numpy as np

from conveyor_twin.physics import layout as L
from conveyor_twin.physics import workspace as WS
from conveyor_twin.physics.feed import feed_workspace
from conveyor_twin.physics.rk4 import RK4_STAGES

#: bytes per cache line
LINE_BYTES = 64


def _particle_runs():
    """(name, start, length) of every run of W that the particle loops load and store."""
    yield "state", WS.W_Y, WS.N_FEED
    for r in range(RK4_STAGES):
        blk = WS.W_S + r * WS.N_BLOCK
        for row, start in (("eta", WS.B_ETA), ("eta_d", WS.B_ETA_D), ("xi_d", WS.B_XI_D)):
            yield f"stage {r} {row}", blk + start + L.N_COLUMNS, L.N_PARTICLES
        acc = WS.W_A + r * WS.N_ACC
        yield f"acc {r} xi", acc + WS.A_XI, L.N_PARTICLES
        yield f"acc {r} eta", acc + WS.A_ETA, L.N_PARTICLES
    yield "normal forces", WS.W_F, WS.N_FORCES
    yield "tangential forces", WS.W_T, WS.N_FORCES


def test_every_particle_run_of_the_work_array_starts_on_a_cache_line():
    for _ in range(8):  # numba's allocator alternates between 32-byte offsets
        W = feed_workspace()
        assert W.size == WS.N_W
        for name, start, _ in _particle_runs():
            assert (W.ctypes.data + start * W.itemsize) % LINE_BYTES == 0, name


def test_the_runs_of_the_work_array_do_not_overlap():
    owner = np.full(WS.N_W, "", dtype=object)
    for r in range(RK4_STAGES):  # whole stage rows, surface and phantom layer included
        blk = WS.W_S + r * WS.N_BLOCK
        for row in (WS.B_ETA, WS.B_ETA_D, WS.B_XI_D):
            for i in range(blk + row, blk + row + WS.N_PADDED):
                assert owner[i] == "", (r, row, owner[i])
                owner[i] = f"stage {r}"
    runs = [(n, s, k) for n, s, k in _particle_runs() if not n.startswith("stage")]
    runs.append(("impulse f", WS.W_IMPULSE_F, L.N_COLUMNS))
    runs.append(("impulse t", WS.W_IMPULSE_T, L.N_COLUMNS))
    for name, start, length in runs:
        assert start + length <= WS.N_W, name
        for i in range(start, start + length):
            assert owner[i] == "", (name, owner[i])
            owner[i] = name
