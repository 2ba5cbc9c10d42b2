"""Parameters of the simulated machine (paper Table 1, SPEC §2) and of ``sim_node``.

The defaults here are only the fallback and the documentation: the values the twin runs with come
from ``config/conveyor_twin.yaml`` (section ``sim_node``), which holds every Table 1 value.
"""

from conveyor_twin.params.diagnostics import DIAGNOSTICS_PERIOD
from conveyor_twin.params.spec import ParamSpec

P = ParamSpec

#: The machine: paper Table 1 and the SPEC §2 decisions. Units in the names, SI throughout.
MODEL_PARAMS = (
    P("trough_mass_kg", 28.0, "mass of the trough m_r", 1e-3, 1e4, symbol="m_r"),
    P(
        "trough_inertia_kg_m2",
        2.56,
        "central moment of inertia of the trough J_r",
        1e-6,
        1e4,
        symbol="J_r",
    ),
    P(
        "eliminator_mass_kg",
        26.0,
        "mass of the eliminator m_e (its mass entry m_w in eq. 4)",
        1e-3,
        1e4,
        symbol="m_e",
    ),
    P(
        "eliminator_inertia_kg_m2",
        0.9,
        "central moment of inertia of the eliminator J_e",
        0.0,
        1e4,
        symbol="J_e",
    ),
    P(
        "eliminator_stiffness_n_m",
        320002.0,
        "stiffness of the eliminator suspension k_tau",
        1.0,
        1e9,
        symbol="k_tau",
    ),
    P(
        "eliminator_damping_speed_product_n_per_m",
        298.0,
        "b_tau * |phi1_dot|: eliminator damping b_tau = value / |phi1_dot| in N s/m (Table 1: "
        "298/phi1)",
        0.0,
        1e7,
        symbol="b_tau",
    ),
    P(
        "suspension_stiffness_x_n_m",
        71040.0,
        "horizontal stiffness k_x of each of the two suspension springs",
        0.0,
        1e9,
        symbol="k_x",
    ),
    P(
        "suspension_stiffness_y_n_m",
        71040.0,
        "vertical stiffness k_y of each of the two suspension springs",
        0.0,
        1e9,
        symbol="k_y",
    ),
    P(
        "suspension_damping_x_speed_product_n_per_m",
        1582.0,
        "b_x * |phi1_dot|: damping b_x = value / |phi1_dot| in N s/m per spring (Table 1: "
        "1582/phi1)",
        0.0,
        1e8,
        symbol="b_x",
    ),
    P(
        "suspension_damping_y_speed_product_n_per_m",
        1582.0,
        "b_y * |phi1_dot|: damping b_y = value / |phi1_dot| in N s/m per spring (Table 1: "
        "1582/phi1)",
        0.0,
        1e8,
        symbol="b_y",
    ),
    P(
        "damping_speed_floor_rad_s",
        10.0,
        "floor on |phi1_dot| in the speed-dependent damping, so that start-up from rest stays "
        "finite",
        1e-3,
        1e4,
    ),
    P(
        "spring_offset_l1_m",
        0.177,
        "horizontal distance l_1 of the front spring from the mass centre",
        0.0,
        10.0,
        symbol="l_1",
    ),
    P(
        "spring_offset_l2_m",
        0.177,
        "horizontal distance l_2 of the rear spring from the mass centre",
        0.0,
        10.0,
        symbol="l_2",
    ),
    P(
        "spring_depth_h_m",
        0.0,
        "vertical distance h of the springs below the mass centre",
        -10.0,
        10.0,
        symbol="h",
    ),
    P(
        "vibrator1_offset_a_m",
        0.231,
        "horizontal position a_1 of vibrator 1's shaft",
        -10.0,
        10.0,
        symbol="a_1",
    ),
    P(
        "vibrator1_height_h_m",
        0.045,
        "vertical position h_1 of vibrator 1's shaft",
        -10.0,
        10.0,
        symbol="h_1",
    ),
    P(
        "vibrator2_offset_a_m",
        0.155,
        "horizontal position a_2 of vibrator 2's shaft",
        -10.0,
        10.0,
        symbol="a_2",
    ),
    P(
        "vibrator2_height_h_m",
        0.177,
        "vertical position h_2 of vibrator 2's shaft",
        -10.0,
        10.0,
        symbol="h_2",
    ),
    P(
        "unbalance_radius_1_m",
        0.02,
        "radius e_1 of vibrator 1's unbalance",
        1e-5,
        1.0,
        symbol="e_1",
    ),
    P(
        "unbalance_radius_2_m",
        0.02,
        "radius e_2 of vibrator 2's unbalance",
        1e-5,
        1.0,
        symbol="e_2",
    ),
    P(
        "unbalance_mass_40n_kg",
        0.0415,
        "unbalance mass m_1 = m_2 of the nominal 40 N excitation",
        0.0,
        10.0,
        symbol="m_1",
    ),
    P(
        "unbalance_mass_80n_kg",
        0.083,
        "unbalance mass m_1 = m_2 of the nominal 80 N excitation",
        0.0,
        10.0,
        symbol="m_2",
    ),
    P(
        "rotor_inertia_1_kg_m2",
        0.001,
        "central moment of inertia J_1 of vibrator 1's rotor",
        1e-7,
        10.0,
        symbol="J_1",
    ),
    P(
        "rotor_inertia_2_kg_m2",
        0.001,
        "central moment of inertia J_2 of vibrator 2's rotor",
        1e-7,
        10.0,
        symbol="J_2",
    ),
    P(
        "bearing_damping_1_n_m_s",
        0.0009,
        "linear bearing resistance b_s1 (torque b_s1 * phi1_dot)",
        0.0,
        10.0,
        symbol="b_s1",
    ),
    P(
        "bearing_damping_2_n_m_s",
        0.0009,
        "linear bearing resistance b_s2 (torque b_s2 * phi2_dot)",
        0.0,
        10.0,
        symbol="b_s2",
    ),
    P(
        "breakdown_torque_n_m",
        5.0,
        "break-down torque M_ut of each motor (Kloss, eq. 11)",
        0.0,
        1e4,
        symbol="M_ut",
    ),
    P(
        "vibration_angle_deg",
        30.0,
        "direction beta of the vibration (and of tau) from the horizontal",
        0.0,
        90.0,
        symbol="beta",
    ),
    P("column_spacing_m", 0.35, "distance d between the feed columns", 0.0, 10.0, symbol="d"),
    P(
        "feed_surface_height_m",
        0.12,
        "height H of the trough surface above the trough mass centre",
        -10.0,
        10.0,
        symbol="H",
    ),
    P(
        "contact_stiffness_n_m",
        1.0e8,
        "Hertz-Stajerman contact stiffness k (eq. 7)",
        1.0,
        1e12,
        symbol="k_s",
    ),
    P("contact_exponent", 1.0, "Hertz-Stajerman exponent p (eq. 7)", 1.0, 3.0, symbol="p"),
    P("restitution_coefficient", 0.13, "restitution coefficient R (eq. 7)", 0.0, 1.0, symbol="R"),
    P(
        "friction_coefficient",
        0.4,
        "Coulomb friction coefficient mu (eq. 8)",
        0.0,
        10.0,
        symbol="mu",
    ),
    P(
        "friction_regularisation_m_s",
        1.0e-3,
        "slip speed below which sgn() of eq. 8 is replaced by a linear ramp (numerical "
        "regularisation)",
        1e-7,
        1.0,
    ),
    P("gravity_m_s2", 9.81, "gravitational acceleration g", 0.0, 100.0, symbol="g"),
    P(
        "eliminator_stop_enabled",
        False,
        "model the eliminator's end stops (the real stroke is limited)",
    ),
    P(
        "eliminator_stroke_m",
        0.012,
        "free stroke of the eliminator each side before the stop",
        1e-5,
        1.0,
    ),
    P("eliminator_stop_stiffness_n_m", 1.0e7, "stiffness of the eliminator's end stop", 1.0, 1e12),
)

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
        "paper's plain setting)",
        1,
        1000,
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
    P("chunk_duration_s", 0.01, "simulated time integrated per worker-thread chunk", 1e-4, 1.0),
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
