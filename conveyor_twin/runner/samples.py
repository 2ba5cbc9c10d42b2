"""The samples of a chunk, stream by stream, as tables (ROS-free).

sim_node publishes each row of a table as one message of the stream's SPEC topic, and the whole
table, one message per batch, on the stream's batched topic (``nodes/interface.BATCHED``) that the
twin's own nodes read: so a batch carries exactly the values the single messages carry. Column 0
of every table is the sample's simulation time in seconds; the columns of each stream are named
in :data:`COLUMNS` (the batched message repeats them, comma-separated, in its layout).
"""

from __future__ import annotations

import numpy as np

from conveyor_twin.physics import layout as L
from conveyor_twin.physics.simulation import Record

#: what trough/displacement, eliminator/tau and feed/velocity carry
DISPLACEMENT_COLUMNS = (
    "t_s",
    "trough_x_m",
    "trough_z_m",
    "eliminator_tau_m",
    "eliminator_tau_velocity_m_s",
    "eliminator_spring_force_n",
    "feed_velocity_m_s",
)
#: the positions and velocities of joint_states (the efforts are on joint_states only)
JOINT_STATE_COLUMNS = (
    ("t_s",)
    + tuple(f"{n}_position" for n in L.JOINT_NAMES)
    + tuple(f"{n}_velocity" for n in L.JOINT_NAMES)
)
#: feed/particles: x then z of the 20 particles in display order (index = column * 4 + layer)
PARTICLE_COLUMNS = (
    ("t_s",)
    + tuple(f"particle_{i}_x_m" for i in range(L.N_PARTICLES))
    + tuple(f"particle_{i}_z_m" for i in range(L.N_PARTICLES))
)
COLUMNS = {
    "displacement": DISPLACEMENT_COLUMNS,
    "joint_state": JOINT_STATE_COLUMNS,
    "particles": PARTICLE_COLUMNS,
    "clock": ("t_s",),
}


def tables(runner, record: Record, streams) -> dict[str, np.ndarray]:
    """``{stream: (n, len(COLUMNS[stream]))}`` of the samples that ``runner``'s sampling plan
    gives each of ``streams`` in ``record``."""
    plan, t = runner.plan, record.t
    chosen = {s: plan.select(s, t) for s in streams}
    out = {}
    if "clock" in chosen:
        out["clock"] = t[chosen["clock"], None]
    if "displacement" in chosen or "joint_state" in chosen:
        q = runner.coordinates(record)
    if "displacement" in chosen:
        i = chosen["displacement"]
        tau = q[i, L.TAU]
        out["displacement"] = np.column_stack(
            [
                t[i],
                q[i, L.X],
                q[i, L.Y],
                tau,
                record.qd[i, L.TAU],
                -runner.sim.p[L.P_K_TAU] * tau,
                record.feed_velocity[i],
            ]
        )
    if "joint_state" in chosen:
        i = chosen["joint_state"]
        out["joint_state"] = np.column_stack([t[i], q[i], record.qd[i]])
    if "particles" in chosen:
        i = chosen["particles"]
        xs, zs = runner.particle_positions(Record(t[i], record.data[i]))
        out["particles"] = np.column_stack([t[i], xs, zs])
    return out
