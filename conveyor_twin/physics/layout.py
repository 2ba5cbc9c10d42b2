"""The state layout (46 DOF, 92 states) and the parameter vector, named once.

Kernels index the state and parameter arrays only through these names. They are structural
integers (numba reads them as compile-time constants, which is what we want for a layout);
physical constants never live here — they travel in the parameter vector ``p``.

State ``s`` (length :data:`N_STATE`)::

    s[X, Y, ALPHA, PHI1, PHI2, TAU]            generalised coordinates q of the machine
    s[N_Q + i]                                 their velocities (V_X ... V_TAU)
    s[XI + k], s[ETA + k]                      feed particle k: along the trough / vertical, m
    s[XI_DOT + k], s[ETA_DOT + k]              their velocities
    k = layer * N_COLUMNS + column             column 0 at -2d ... column 4 at +2d;
                                               layer 0 on the trough
                                               (layer-major: a layer's five columns are contiguous)

x, y: trough mass-centre displacement (y vertical; ROS z). alpha: pitch, counter-clockwise.
phi1: vibrator 1 angle relative to the trough, counter-clockwise; phi2: vibrator 2, clockwise
(counter-rotation), so both speeds are positive in operation. tau: eliminator displacement
relative to the trough along the vibration direction beta. eta: from the stacked static position
(just touching), so a particle at rest sits at eta = -(weight it carries)/k.
"""

# --- generalised coordinates of the machine
X, Y, ALPHA, PHI1, PHI2, TAU = range(6)
N_Q = 6
V_X, V_Y, V_ALPHA, V_PHI1, V_PHI2, V_TAU = range(N_Q, 2 * N_Q)
N_MACHINE = 2 * N_Q

# --- feed particles
N_COLUMNS = 5
N_LAYERS = 4
N_PARTICLES = N_COLUMNS * N_LAYERS
XI = N_MACHINE
ETA = XI + N_PARTICLES
XI_DOT = ETA + N_PARTICLES
ETA_DOT = XI_DOT + N_PARTICLES
N_STATE = ETA_DOT + N_PARTICLES

#: The reaction of the feed on the machine acts on x, y and alpha only: a feed-reaction vector
#: q_feed has these N_FEED_FORCE entries, indexed by X, Y, ALPHA (the first three coordinates).
N_FEED_FORCE = ALPHA + 1

JOINT_NAMES = (
    "trough_x",
    "trough_z",
    "trough_pitch",
    "vibrator_1",
    "vibrator_2",
    "eliminator_tau",
)


def particle_index(column: int, layer: int) -> int:
    return layer * N_COLUMNS + column


# --- the parameter vector p (paper symbols; SI units)
(
    P_M_R,
    P_J_R,
    P_M_E,
    P_J_E,
    P_K_TAU,
    P_B_TAU_NUM,
    P_K_X,
    P_K_Y,
    P_B_X_NUM,
    P_B_Y_NUM,
    P_SPEED_FLOOR,
    P_L1,
    P_L2,
    P_H,
    P_A1,
    P_H1,
    P_A2,
    P_H2,
    P_E1,
    P_E2,
    P_M1,
    P_M2,
    P_J1,
    P_J2,
    P_BS1,
    P_BS2,
    P_M_UT,
    P_BETA,
    P_D,
    P_H_SURF,
    P_K_S,
    P_P_EXP,
    P_R,
    P_MU,
    P_V_REG,
    P_G,
    P_STOP_ON,
    P_STROKE,
    P_K_STOP,
    P_M_N,
    P_FEED_ON,
    P_OMEGA_SS,
    P_OMEGA_UT,
    P_COS_BETA,
    P_SIN_BETA,
) = range(45)
N_P = 45

#: Parameter-vector slot of each model parameter (its name in config/conveyor_twin.yaml).
MODEL_SLOTS = {
    "trough_mass_kg": P_M_R,
    "trough_inertia_kg_m2": P_J_R,
    "eliminator_mass_kg": P_M_E,
    "eliminator_inertia_kg_m2": P_J_E,
    "eliminator_stiffness_n_m": P_K_TAU,
    "eliminator_damping_speed_product_n_per_m": P_B_TAU_NUM,
    "suspension_stiffness_x_n_m": P_K_X,
    "suspension_stiffness_y_n_m": P_K_Y,
    "suspension_damping_x_speed_product_n_per_m": P_B_X_NUM,
    "suspension_damping_y_speed_product_n_per_m": P_B_Y_NUM,
    "damping_speed_floor_rad_s": P_SPEED_FLOOR,
    "spring_offset_l1_m": P_L1,
    "spring_offset_l2_m": P_L2,
    "spring_depth_h_m": P_H,
    "vibrator1_offset_a_m": P_A1,
    "vibrator1_height_h_m": P_H1,
    "vibrator2_offset_a_m": P_A2,
    "vibrator2_height_h_m": P_H2,
    "unbalance_radius_1_m": P_E1,
    "unbalance_radius_2_m": P_E2,
    "rotor_inertia_1_kg_m2": P_J1,
    "rotor_inertia_2_kg_m2": P_J2,
    "bearing_damping_1_n_m_s": P_BS1,
    "bearing_damping_2_n_m_s": P_BS2,
    "breakdown_torque_n_m": P_M_UT,
    "column_spacing_m": P_D,
    "feed_surface_height_m": P_H_SURF,
    "contact_stiffness_n_m": P_K_S,
    "contact_exponent": P_P_EXP,
    "restitution_coefficient": P_R,
    "friction_coefficient": P_MU,
    "friction_regularisation_m_s": P_V_REG,
    "gravity_m_s2": P_G,
    "eliminator_stroke_m": P_STROKE,
    "eliminator_stop_stiffness_n_m": P_K_STOP,
}

# --- a recorded sample (one row of the arrays the integrators return)
REC_Q = 0  # the six coordinates q
REC_QD = N_Q  # their velocities
REC_FEED_V = N_MACHINE  # mean horizontal velocity of the 20 particles
REC_XI = REC_FEED_V + 1  # xi of the 20 particles
REC_ETA = REC_XI + N_PARTICLES  # eta of the 20 particles
N_REC = REC_ETA + N_PARTICLES
