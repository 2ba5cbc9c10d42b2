"""Parameters of the variable-frequency drive (``drive_node``, core in
``conveyor_twin.drive.vfd``).

The defaults here are only the fallback and the documentation: the values the twin runs with come
from ``config/conveyor_twin.yaml`` (section ``drive_node``).
"""

from conveyor_twin.params.diagnostics import CLOCK_TIMEOUT, DIAGNOSTICS_PERIOD
from conveyor_twin.params.spec import ParamSpec

P = ParamSpec

#: The drive itself (the core ``VfdConfig`` takes exactly these).
VFD_PARAMS = (
    P(
        "max_frequency_hz",
        60.0,
        "maximum output frequency; also the end point of the ramp times",
        0.1,
        1000.0,
        dynamic=True,
    ),
    P(
        "min_frequency_hz",
        0.0,
        "minimum output frequency while running (a lower reference is raised to it)",
        0.0,
        1000.0,
        dynamic=True,
    ),
    P(
        "accel_time_s",
        10.0,
        "acceleration ramp: time from 0 Hz to max_frequency_hz",
        0.01,
        3600.0,
        dynamic=True,
    ),
    P(
        "decel_time_s",
        10.0,
        "deceleration ramp: time from max_frequency_hz to 0 Hz",
        0.01,
        3600.0,
        dynamic=True,
    ),
    # 36-51 rad/s synchronous speed (the first resonance zone, SPEC section 1) is 11.46-16.23 Hz
    # with 2 pole pairs; the band is rounded outwards so the zone's edges are skipped too.
    P(
        "skip_bands_hz",
        [11.4, 16.3],
        "frequency bands the output ramps through but never dwells in, flat list [lo1, hi1, lo2, "
        "hi2, ...] (empty = none)",
        0.0,
        1000.0,
        dynamic=True,
    ),
    P(
        "pole_pairs",
        2,
        "pole pairs of the vibrator motors: synchronous speed = 2*pi*f/pole_pairs",
        1,
        32,
    ),
    P(
        "breakdown_slip",
        0.1,
        "break-down slip s_k of the motors: breakdown speed = (1 - s_k) * synchronous speed",
        0.001,
        0.99,
        symbol="s_k",
    ),
    P(
        "stall_trip_time_s",
        5.0,
        "trip 'motor stalled' when the slip stays above breakdown_slip this long while "
        "running above min_frequency_hz (0 = off)",
        0.0,
        3600.0,
        dynamic=True,
    ),
    P(
        "setpoint_timeout_s",
        0.0,
        "setpoint watchdog: trip when no valid frequency setpoint arrived for this long "
        "while running (0 = off)",
        0.0,
        3600.0,
        dynamic=True,
    ),
    P(
        "speed_timeout_s",
        0.5,
        "a measured vibrator speed older than this suspends stall supervision "
        "(no simulation running)",
        0.001,
        3600.0,
    ),
)

#: ROS-side behaviour of drive_node.
NODE_PARAMS = (
    P(
        "update_rate_hz",
        100.0,
        "rate (node clock, simulation time with use_sim_time) of the ramp update and of "
        "drive/output_frequency and drive/motor_supply; the sim unpowers the motors between "
        "supplies further apart than its supply_timeout_s (0.5 s: at least 2 Hz)",
        1.0,
        10000.0,
    ),
    P(
        "heartbeat_period_s",
        0.1,
        "longest interval (node clock) between two drive/output_frequency and "
        "drive/motor_supply while the output holds (a change goes out at the next update; "
        "0 = every update); keep it well below the sim's supply_timeout_s (0.5 s)",
        0.0,
        10.0,
    ),
    DIAGNOSTICS_PERIOD,
    P(
        "initial_frequency_hz",
        0.0,
        "output frequency the drive starts running at, as if ramped there "
        "(0 = stopped until drive/start); pairs with sim_node's initial_synchronous_speed_rad_s",
        0.0,
        1000.0,
    ),
    CLOCK_TIMEOUT,
)

#: The drive's Modbus TCP server (``conveyor_twin.drive.modbus_server``; register map:
#: docs/modbus.md).
MODBUS_PARAMS = (
    P("modbus_enabled", True, "serve the drive's register map over Modbus TCP"),
    P(
        "modbus_bind_address",
        "127.0.0.1",
        "address the Modbus TCP server listens on (0.0.0.0: every "
        "interface; keep the loopback unless a PLC on another machine needs it)",
    ),
    P(
        "modbus_port",
        5020,
        "TCP port of the Modbus server (502 is the standard one and needs root); "
        "one port per twin",
        1,
        65535,
    ),
    P(
        "modbus_timeout_s",
        0.0,
        "communication watchdog: while the drive runs on a Modbus run command and no "
        "Modbus request arrives for this long (wall clock), take modbus_timeout_action (0 = off)",
        0.0,
        3600.0,
    ),
    P(
        "modbus_timeout_action",
        "ramp_to_stop",
        "what the communication watchdog does: ramp_to_stop, or fault "
        "(trip 'communication timeout', fault code 3)",
        choices=("ramp_to_stop", "fault"),
    ),
)

DRIVE_PARAMS = VFD_PARAMS + NODE_PARAMS + MODBUS_PARAMS
