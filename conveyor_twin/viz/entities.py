"""Rerun entity paths of the twin's recording, named once (docs/rerun.md documents each one)."""

#: The one timeline: simulation time from the message stamps.
TIMELINE = "sim_time"

APPLICATION_ID = "conveyor_twin"

# --- animated schematic, frame conveyor_base (x along transport, z up), metres
SCHEMATIC = "schematic"
BASE = "schematic/base"
GROUND = "schematic/base/ground"
NOTE = "schematic/base/note"
SPRINGS = "schematic/base/springs"
FEED = "schematic/base/feed"
TROUGH = "schematic/base/trough"
ELIMINATOR_GUIDE = "schematic/base/trough/eliminator_guide"
ELIMINATOR = "schematic/base/trough/eliminator"
VIBRATORS = ("schematic/base/trough/vibrator_1", "schematic/base/trough/vibrator_2")
UNBALANCES = tuple(v + "/unbalance" for v in VIBRATORS)

# --- time series (Scalars)
TROUGH_X = "plots/trough/x"
TROUGH_Z = "plots/trough/z"
TAU = "plots/eliminator/tau"
VELOCITY_INSTANT = "plots/velocity/instantaneous"
VELOCITY_AVERAGE = "plots/velocity/average"
VELOCITY_ANALYSIS = "plots/velocity/analysis_estimate"
SPEED_VIBRATORS = ("plots/speed/vibrator_1", "plots/speed/vibrator_2")
SPEED_SYNCHRONOUS = "plots/speed/synchronous"
SPEED_BREAKDOWN = "plots/speed/breakdown"
DRIVE_SETPOINT = "plots/drive/frequency_setpoint"
DRIVE_OUTPUT = "plots/drive/output_frequency"
FEED_MASS = "plots/feed/mass"
REAL_TIME_FACTOR = "plots/sim/real_time_factor"
DOMINANT_FREQUENCY = "plots/analysis/dominant_frequency"
AMPLITUDE = "plots/analysis/amplitude"
DIRECTION = "plots/analysis/direction"

# --- analysis charts (BarChart) and the status text
SPECTRUM = "analysis/spectrum"
CHARACTERISTIC = "analysis/characteristic"
STATUS = "status"

#: Entities that carry data on the timeline (checked by the recording test and listed in
#: docs/rerun.md).
TEMPORAL = (
    TROUGH,
    ELIMINATOR,
    *UNBALANCES,
    SPRINGS,
    FEED,
    TROUGH_X,
    TROUGH_Z,
    TAU,
    VELOCITY_INSTANT,
    VELOCITY_AVERAGE,
    VELOCITY_ANALYSIS,
    *SPEED_VIBRATORS,
    SPEED_SYNCHRONOUS,
    SPEED_BREAKDOWN,
    DRIVE_SETPOINT,
    DRIVE_OUTPUT,
    FEED_MASS,
    REAL_TIME_FACTOR,
    DOMINANT_FREQUENCY,
    AMPLITUDE,
    DIRECTION,
    SPECTRUM,
    CHARACTERISTIC,
    STATUS,
)

#: Entities whose content is static (geometry, styles), logged once and again when it changes.
STATIC = (BASE, GROUND, NOTE, ELIMINATOR_GUIDE, *VIBRATORS)
