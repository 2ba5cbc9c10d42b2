"""The layouts of the kernels' work arrays (the state and parameter vectors are in layout.py).

The feed kernels work on one flat array W with fixed offsets: with compile-time offsets LLVM can
prove that the pieces do not overlap, and the particle loops vectorise. The offsets are
structural integers, like those of layout.py.
"""

from conveyor_twin.physics.layout import N_COLUMNS, N_PARTICLES
from conveyor_twin.physics.rk4 import RK4_STAGES

# --- trig: cos and sin of the three angles of the machine, as the machine kernels receive them
TRIG_C_ALPHA, TRIG_S_ALPHA, TRIG_C_PHI1, TRIG_S_PHI1, TRIG_C_PHI2, TRIG_S_PHI2 = range(6)
N_TRIG = TRIG_S_PHI2 + 1
#: a trig carry (integrator state between chunks, trig.py): the trig entries, then the machine
#: steps since they were last evaluated exactly
TRIG_AGE = N_TRIG
N_TRIG_CARRY = TRIG_AGE + 1

# --- a surface array, shape (N_SURF, N_COLUMNS): the trough surface under each column
SURF_XI, SURF_ETA, SURF_XI_D, SURF_ETA_D, SURF_ARM_X, SURF_ARM_Y = range(6)
N_SURF = SURF_ARM_Y + 1

# --- a Hermite table, shape (2 n_sub + 1, N_HERMITE_ROWS, N_HERMITE): the weights of the surface's
# cubic Hermite interpolation at each sample time of a machine step (surface_interpolation.py), of
# the value (row HERMITE_VALUE) and of the rate (row HERMITE_RATE); the four weights take the start
# value, start rate, end value and end rate
HERMITE_VALUE, HERMITE_RATE = 0, 1
N_HERMITE_ROWS = HERMITE_RATE + 1
N_HERMITE = 4

# --- a feed state [xi, eta, xi_dot, eta_dot] x 20 (the particles' part of the state vector)
FEED_XI, FEED_ETA, FEED_XI_D, FEED_ETA_D = 0, N_PARTICLES, 2 * N_PARTICLES, 3 * N_PARTICLES
N_FEED = 4 * N_PARTICLES

# --- where the runs of W begin: every particle run (of a stage row, an acceleration block, the
# forces) starts on a 64-byte cache line, and W itself does (feed.feed_workspace), so that the
# particles' vector loads and stores do not straddle lines. Padded so (the layout alone: the same
# arithmetic, the same bits), the multirate integrator ran 4-9 % faster at the working point and
# 2-4 % with the feed resting (benchmarks/physics_pairs.py).
#: doubles per cache line
LINE = 8


def lined_up(n: int) -> int:
    """``n`` entries rounded up to whole cache lines."""
    return -(-n // LINE) * LINE


# --- a stage block: what the forces depend on, eta, eta_dot and xi_dot, with the trough surface
# under each column put in front of the particles, so that what particle i rests on (the surface
# for layer 0, else particle i - N_COLUMNS) is always N_COLUMNS entries before it: the contact loop
# reads both sides of every contact at fixed offsets, without gathering them first. Behind the
# particles a phantom layer far above the top one (PHANTOM_ETA, set once by feed.feed_workspace;
# never in contact), so that the contact above every particle is read the same way too. No stage
# needs xi (no force depends on it; its derivative is the stage's xi_dot). Each of the three rows
# starts ROW_LEAD entries into its lines, so that its particles start on one.
N_PADDED = N_COLUMNS + N_PARTICLES + N_COLUMNS
#: eta of the phantom layer, m: the contacts of the top layer with it never close
PHANTOM_ETA = 1e30
ROW_LEAD = lined_up(N_COLUMNS) - N_COLUMNS
N_ROW = lined_up(ROW_LEAD + N_PADDED)
B_ETA = ROW_LEAD  # eta: the surface under the 5 columns, then the particles
B_ETA_D = B_ETA + N_ROW  # eta_dot, likewise
B_XI_D = B_ETA_D + N_ROW  # xi_dot, likewise
N_BLOCK = 3 * N_ROW

# --- an acceleration block: xi_ddot and eta_ddot of the 20 particles
A_XI, A_ETA = 0, lined_up(N_PARTICLES)
N_ACC = 2 * A_ETA

# --- W: the feed state being advanced, the RK4 stage blocks and their accelerations, and the
# normal and tangential force of each contact on its upper body (padded with zeros: nothing rests
# on the top layer)
N_FORCES = lined_up(N_PARTICLES + N_COLUMNS)
W_Y = 0
W_S = lined_up(W_Y + N_FEED)  # stage block r at W_S + r * N_BLOCK
W_A = W_S + RK4_STAGES * N_BLOCK  # acceleration block r at W_A + r * N_ACC
W_F = W_A + RK4_STAGES * N_ACC
W_T = W_F + N_FORCES
#: the layer-0 forces summed over a step with the RK4 weights
W_IMPULSE_F = W_T + N_FORCES
W_IMPULSE_T = W_IMPULSE_F + N_COLUMNS
N_W = W_IMPULSE_T + N_COLUMNS

# --- rest limits, shape (N_REST, N_LAYERS): for the contact under each layer, the largest
# compression and rate of compression at which it counts as resting (contact_resolution.py)
REST_DELTA, REST_RATE = 0, 1
N_REST = REST_RATE + 1
