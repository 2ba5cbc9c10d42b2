"""Parameters of the /diagnostics status that several nodes share, declared once for all."""

from conveyor_twin.params.spec import ParamSpec

#: sim_node, drive_node and analysis_node
DIAGNOSTICS_PERIOD = ParamSpec(
    "diagnostics_period_s", 1.0, "wall-clock period of /diagnostics", 0.05, 60.0
)

#: drive_node and analysis_node, which run on the sim's clock
CLOCK_TIMEOUT = ParamSpec(
    "clock_timeout_s",
    2.0,
    "wall-clock time after which simulation time that has not advanced is reported "
    "STALE in /diagnostics (checked at diagnostics_period_s)",
    0.1,
    3600.0,
)
