"""Parameters of ``sim_node``: the machine (``params/machine.py``), its operating point, the
integrator's numerics and the node's publishing and pacing; the twin runs with the values of
``config/conveyor_twin.yaml`` (section ``sim_node``), these defaults are its fallback.
"""

from conveyor_twin.params.diagnostics import DIAGNOSTICS_PERIOD
from conveyor_twin.params.machine import MODEL_PARAMS
from conveyor_twin.params.spec import ParamSpec

P = ParamSpec

#: Operating point and feed (changeable while the twin runs).
OPERATION_PARAMS = (
    P(
        "feed_mass_kg",
        1.0,
        "total feed mass m, split equally over the 20 particles",
        1e-4,
        50.0,
        dynamic=True,
    ),
    P(
        "excitation_n",
        40,
        "nominal excitation (selects the unbalance mass)",
        choices=(40, 80),
        dynamic=True,
    ),
)

#: Numerics of the integrator.
NUMERICS_PARAMS = (
    P("time_step_s", 1.0e-5, "fixed RK4 step of the machine (the paper's 1e-5 s)", 1e-8, 1e-3),
    P(
        "contact_substeps",
        4,
        "RK4 sub-steps of the feed particles inside each machine step (1 with 'monolithic' = the "
        "paper's plain setting); fewer where every contact rests: contact_steps_per_period",
        1,
        1000,
    ),
    P(
        "contact_steps_per_period",
        30.0,
        "multirate: in a machine step where every contact rests (closed, compression and its rate "
        "within 10 times those of its static load) the feed takes the fewest sub-steps, up to "
        "contact_substeps, that hold this many in the contact period 2 pi sqrt(m_n / k_s), and in "
        "any other step at least as many, up to 256 (more than contact_substeps for a feed under "
        "0.3 kg at the shipped step and stiffness); 0 = always contact_substeps",
        0.0,
        10000.0,
    ),
    P(
        "exact_free_flight",
        True,
        "multirate: in a machine step where no contact can close, move the feed by its exact free "
        "flight instead of the sub-steps (same result, fewer evaluations)",
    ),
    P(
        "integrator",
        "multirate",
        "'multirate': machine RK4 + particle sub-steps; 'monolithic': one RK4 over all 92 states",
        choices=("multirate", "monolithic"),
    ),
)

#: ROS-side behaviour of sim_node.
NODE_PARAMS = (
    P(
        "real_time_factor",
        1.0,
        "target simulated seconds per wall second (0 = as fast as possible)",
        0.0,
        1000.0,
        dynamic=True,
    ),
    P(
        "chunk_duration_s",
        0.02,
        "simulated time integrated per worker-thread chunk: how late the sim applies an input at "
        "most, and the span of each burst of samples; each chunk is a wake-up of the sim",
        1e-4,
        1.0,
    ),
    P(
        "displacement_rate_hz",
        1000.0,
        "rate (simulation time) of trough/displacement, eliminator/tau, feed/velocity",
        1.0,
        100000.0,
    ),
    P("joint_state_rate_hz", 200.0, "rate (simulation time) of joint_states", 1.0, 100000.0),
    P("particles_rate_hz", 200.0, "rate (simulation time) of feed/particles", 1.0, 100000.0),
    P("clock_rate_hz", 100.0, "rate (simulation time) of /clock", 1.0, 100000.0),
    P(
        "batch_period_s",
        0.1,
        "simulated time per batched/samples message (whole chunks; what the twin's own nodes "
        "read); fast-forwarding (real_time_factor 0) also the stretch every topic is published "
        "in at once, with /clock once at its end",
        1e-4,
        1.0,
    ),
    DIAGNOSTICS_PERIOD,
    P(
        "initial_synchronous_speed_rad_s",
        0.0,
        "synchronous speed until the drive sends one (0 = motors unpowered)",
        0.0,
        1000.0,
    ),
    P(
        "start_paused",
        False,
        "start paused at t = 0 until sim/resume (how `up --scenario` lets its player meet the "
        "twin before simulation time runs)",
    ),
    P(
        "supply_timeout_s",
        0.5,
        "simulation time after the stamp of the drive's last drive/motor_supply beyond which the "
        "motors are unpowered and coast (the drive sends one at each change of its output and at "
        "least every heartbeat_period_s)",
        0.001,
        3600.0,
    ),
)

SIM_PARAMS = MODEL_PARAMS + OPERATION_PARAMS + NUMERICS_PARAMS + NODE_PARAMS
