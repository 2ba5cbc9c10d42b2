"""The twin's ROS interface contract: names, QoS profiles, stamps and the diagnostics builder.

Every node, the CLI clients and the tests take the names from here, so that a topic, a joint or
a status name is spelled in one place. Topic and service names are relative (they resolve under
the node's namespace); ``/diagnostics`` is absolute, as diagnostic aggregators expect, and its
statuses carry the fully qualified node name. ``/clock`` is absolute in the code; a namespaced
twin remaps it (:func:`namespace_remaps`) so each twin keeps its own simulation time.
It imports rclpy and the message packages only inside the functions that need them, so the
CLI can name things (``--help``) without loading ROS. Interfaces: docs/architecture.md.
"""

from __future__ import annotations

from typing import Iterable

from conveyor_twin.params.files import node_fqn
from conveyor_twin.physics import layout as L

#: REP-103 frame of every stamped sample: x along the transport direction, z up
FRAME_ID = "conveyor_base"

# --- topics and services (relative, except the two absolute ones) -------------------------------
CLOCK = "/clock"
DIAGNOSTICS = "/diagnostics"
PARAMETER_EVENTS = "/parameter_events"
TROUGH_DISPLACEMENT = "trough/displacement"
ELIMINATOR_TAU = "eliminator/tau"
FEED_VELOCITY = "feed/velocity"
FEED_PARTICLES = "feed/particles"
JOINT_STATES = "joint_states"
FOUNDATION_FORCE = "foundation/force"
FREQUENCY_SETPOINT = "drive/frequency_setpoint"
OUTPUT_FREQUENCY = "drive/output_frequency"
MOTOR_SUPPLY = "drive/motor_supply"
VIBRATION = "analysis/vibration"
TRANSPORT_VELOCITY = "analysis/transport_velocity"
SPECTRUM = "analysis/spectrum"
CHARACTERISTIC = "analysis/characteristic"
#: what the twin's own nodes read: std_msgs/Float64MultiArray, one message per chunk (per group
#: of chunks when fast-forwarding) holding every sample the SPEC streams carried in it, one table
#: per stream (``nodes/batched.py``)
BATCHED = "batched/samples"
#: the streams in every batch
BATCHED_STREAMS = ("displacement", "joint_state", "particles")
DRIVE_SERVICES = {"start": "drive/start", "stop": "drive/stop", "reset-fault": "drive/reset_fault"}
SIM_SERVICES = {name: f"sim/{name}" for name in ("pause", "resume", "step", "reset")}
#: the services whose request must not be sent twice: a second sim/step steps again, a second
#: sim/reset restarts the run again from where the first left it, a second drive/reset_fault
#: answers "no fault" for a fault the first one cleared. A client sends every other request of the
#: twin again while its answer is late (nodes/client.py).
SENT_ONCE = frozenset({SIM_SERVICES["step"], SIM_SERVICES["reset"], DRIVE_SERVICES["reset-fault"]})

# --- node names and their diagnostics ----------------------------------------------------------
SIM_NODE = "sim_node"
DRIVE_NODE = "drive_node"
ANALYSIS_NODE = "analysis_node"
VIZ_NODE = "viz_node"
#: what each node reports on /diagnostics, after ``<fully qualified node name>: ``
STATUS_WHAT = {SIM_NODE: "simulation", DRIVE_NODE: "VFD", ANALYSIS_NODE: "camera"}

# --- joints ------------------------------------------------------------------------------------
JOINT_NAMES = tuple(L.JOINT_NAMES)
VIBRATOR_JOINTS = ("vibrator_1", "vibrator_2")
ELIMINATOR_JOINT = "eliminator_tau"
#: drive/motor_supply: velocity [w_ss, w_ut] under these names
SUPPLY_NAMES = ("synchronous_speed", "breakdown_speed")


# --- QoS ---------------------------------------------------------------------------------------
def latched_qos():
    """A state, not a stream: reliable, and a late subscriber gets the last value."""
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(
        depth=1,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL,
    )


def volatile_qos(depth: int, reliability):
    """A stream: volatile, the last ``depth`` samples kept, with ``reliability``."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile

    return QoSProfile(
        depth=depth,
        reliability=reliability,
        durability=DurabilityPolicy.VOLATILE,
        history=HistoryPolicy.KEEP_LAST,
    )


def sensor_qos(depth: int):
    """Sensor data (best effort, volatile) with a history deep enough for one burst of the sim."""
    from rclpy.qos import ReliabilityPolicy

    return volatile_qos(depth, ReliabilityPolicy.BEST_EFFORT)


def reliable_qos(depth: int):
    from rclpy.qos import ReliabilityPolicy

    return volatile_qos(depth, ReliabilityPolicy.RELIABLE)


def batched_qos():
    """The batched streams: reliable, so the camera sees every sample; a few seconds deep."""
    return reliable_qos(100)


# --- time --------------------------------------------------------------------------------------
def stamp(msg_time, t_s: float) -> None:
    """Write simulation time ``t_s`` (s) into a builtin_interfaces/Time in place."""
    msg_time.sec, msg_time.nanosec = divmod(int(round(t_s * 1e9)), 1_000_000_000)


def seconds(msg_time) -> float:
    """A builtin_interfaces/Time in seconds."""
    return msg_time.sec + msg_time.nanosec * 1e-9


# --- namespaces --------------------------------------------------------------------------------
fully_qualified = node_fqn


def status_name(node_fqn: str, what: str) -> str:
    """The /diagnostics status name of a node: ``/ns/sim_node: simulation``."""
    return f"{node_fqn}: {what}"


def namespace_remaps(namespace: str) -> list[str]:
    """``--ros-args`` remaps that put a node, and the /clock it publishes or follows, in
    ``namespace``.

    rcl applies a remap to every name the node resolves, absolute ones included, so the sim's
    publisher and rclpy's TimeSource subscription (both on ``/clock``) land on ``/ns/clock``.
    """
    if not namespace.strip("/"):
        return []
    return ["-r", f"__ns:=/{namespace.strip('/')}", "-r", f"{CLOCK}:={clock_topic(namespace)}"]


def clock_topic(namespace: str) -> str:
    """Where the twin in ``namespace`` publishes its simulation time."""
    return f"/{namespace.strip('/')}{CLOCK}" if namespace.strip("/") else CLOCK


#: what ``conveyor-twin record`` records by default (besides the clock and /diagnostics)
RECORDED_TOPICS = (
    TROUGH_DISPLACEMENT,
    ELIMINATOR_TAU,
    FEED_VELOCITY,
    FEED_PARTICLES,
    JOINT_STATES,
    FREQUENCY_SETPOINT,
    OUTPUT_FREQUENCY,
    MOTOR_SUPPLY,
    VIBRATION,
    TRANSPORT_VELOCITY,
    SPECTRUM,
    CHARACTERISTIC,
)


# --- diagnostics -------------------------------------------------------------------------------
def diagnostics(
    node,
    what: str,
    hardware_id: str,
    level: int,
    message: str,
    values: Iterable[tuple[str, str]],
    stamp_s: float | None = None,
):
    """A DiagnosticArray with one status of ``node`` named :func:`status_name`.

    Stamped with ``stamp_s`` (s) when given, else with the node clock.
    """
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

    status = DiagnosticStatus(
        name=status_name(node.get_fully_qualified_name(), what),
        hardware_id=hardware_id,
        level=level,
        message=message,
        values=[KeyValue(key=k, value=v) for k, v in values],
    )
    msg = DiagnosticArray(status=[status])
    if stamp_s is None:
        msg.header.stamp = node.get_clock().now().to_msg()
    else:
        stamp(msg.header.stamp, stamp_s)
    return msg
