"""Parameters of ``viz_node`` (live Rerun visualisation of the twin).

Rates are in simulation time: the node keeps at most one sample per 1/rate of simulated time and
stream, whatever the sim publishes, so that the viewer gets what it can show and no more.
"""

from conveyor_twin.params.spec import ParamSpec

P = ParamSpec

#: Where the recording goes.
OUTPUT_PARAMS = (
    P(
        "rerun_mode",
        "auto",
        "comma-separated Rerun outputs: 'spawn' (native viewer, needs a display), 'serve' (gRPC "
        "server + web viewer), 'connect' or 'connect=URL' (stream to a running viewer), "
        "'save=PATH' (.rrd file; an existing file is refused unless the item 'overwrite' is given "
        "too), 'off'; 'auto' = spawn when a display is available, else serve",
    ),
    P(
        "bind_host",
        "127.0.0.1",
        "address the serve-mode gRPC server and web viewer and a spawned viewer listen on "
        "(loopback by default; '0.0.0.0' exposes the twin to the network)",
    ),
    P(
        "serve_grpc_port",
        9876,
        "TCP port of the serve-mode gRPC server (viewers connect here)",
        1,
        65535,
    ),
    P(
        "serve_web_port",
        9090,
        "TCP port of the serve-mode web viewer (open it in a browser)",
        1,
        65535,
    ),
    P("spawn_port", 9876, "TCP port the spawned native viewer listens on", 1, 65535),
    P(
        "server_memory_limit",
        "1GiB",
        "memory the serve-mode gRPC server may use to buffer the recording for late viewers "
        "(Rerun size, e.g. '512MiB' or '25%'); the oldest data is dropped beyond it",
    ),
    P(
        "sim_node_name",
        "sim_node",
        "node whose parameters give the machine geometry and feed_mass_kg (relative to this "
        "node's namespace)",
    ),
)

#: What is read.
INPUT_PARAMS = (
    P(
        "fast_topics",
        False,
        "read the sim's 1000 Hz topics trough/displacement, eliminator/tau and feed/velocity; "
        "false takes trough x/z and tau from joint_states and the feed velocity from the motion "
        "of feed/particles (200 Hz), a third of the messages (each one costs this node CPU, "
        "whatever is done with it)",
    ),
    P(
        "queue_depth",
        100,
        "history depth of the best-effort (sensor-data) subscriptions; it must hold one burst of "
        "the sim, which publishes a chunk of samples at once",
        1,
        10000,
    ),
)

#: What is logged, and how often.
RATE_PARAMS = (
    P(
        "series_rate_hz",
        250.0,
        "rate (simulation time) of the fast time series: trough x/z, tau, feed velocity, vibrator "
        "speeds (at most the rate of their topic)",
        0.1,
        100000.0,
        dynamic=True,
    ),
    P(
        "schematic_rate_hz",
        50.0,
        "rate (simulation time) of the animated machine schematic",
        0.1,
        100000.0,
        dynamic=True,
    ),
    P(
        "held_rate_hz",
        10.0,
        "rate (simulation time) at which slowly changing values (drive frequencies, synchronous "
        "speed, feed mass, real-time factor) are repeated, so their plots show steps",
        0.1,
        10000.0,
        dynamic=True,
    ),
    P(
        "analysis_rate_hz",
        5.0,
        "highest rate (simulation time) of the spectrum and characteristic charts",
        0.1,
        10000.0,
        dynamic=True,
    ),
    P(
        "status_rate_hz",
        2.0,
        "rate (simulation time) of the status text",
        0.1,
        1000.0,
        dynamic=True,
    ),
    P(
        "flush_period_s",
        0.2,
        "wall-clock period at which buffered samples are sent to Rerun while a viewer watches "
        "(spawn, serve, connect)",
        0.01,
        10.0,
    ),
    P(
        "file_flush_period_s",
        2.0,
        "wall-clock period at which buffered samples are sent to Rerun when every output is a "
        "file (save=): each send is one chunk per entity, and a Rerun file sink holds memory for "
        "every chunk until the file is closed",
        0.01,
        60.0,
    ),
    P(
        "velocity_average_window_s",
        1.0,
        "window of the moving average of the instantaneous feed velocity (whole vibration periods "
        "fit in it)",
        0.001,
        1000.0,
        dynamic=True,
    ),
)

#: How it looks.
LOOK_PARAMS = (
    P(
        "displacement_magnification",
        20.0,
        "factor on the trough, eliminator and feed vibration displacements in the schematic "
        "(shown on screen)",
        1.0,
        10000.0,
        dynamic=True,
    ),
    P(
        "trough_length_m",
        0.0,
        "length of the drawn trough, over which the feed's horizontal position is wrapped (the "
        "model's trough is endless); 0 = five column spacings, which keeps the columns evenly "
        "spaced across the wrap",
        0.0,
        100.0,
    ),
    P(
        "fast_plot_window_s",
        0.5,
        "time window of the trough and tau plots in the default layout",
        0.001,
        1.0e6,
    ),
    P(
        "trend_plot_window_s",
        30.0,
        "time window of the trend plots (speeds, velocity, drive, feed) in the default layout",
        0.01,
        1.0e9,
    ),
)

VIZ_PARAMS = OUTPUT_PARAMS + INPUT_PARAMS + RATE_PARAMS + LOOK_PARAMS
