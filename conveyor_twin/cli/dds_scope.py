"""Where the twin's DDS traffic may go: this host unless the user says otherwise.

Fast DDS binds its sockets on every interface by default, and rmw_fastrtps' LOCALHOST discovery
range only narrows discovery: it adds a UDP transport of its own that binds 0.0.0.0 (and each
interface) for sending. So where the user has chosen neither a discovery range nor a Fast DDS
profile, the nodes get the shipped profile ``config/fastdds_loopback.xml`` (every socket on
127.0.0.1, plus shared memory) and the range SYSTEM_DEFAULT, which leaves discovery to that
profile. A user's own profile gets the LOCALHOST range; a user's own range is kept; ``network``
leaves the environment as it is (rmw's defaults: the subnet).
"""

from __future__ import annotations

from pathlib import Path
from typing import Mapping

RANGE = "ROS_AUTOMATIC_DISCOVERY_RANGE"
PROFILE_VARS = ("FASTRTPS_DEFAULT_PROFILES_FILE", "FASTDDS_DEFAULT_PROFILES_FILE")
PROFILE_NAME = "fastdds_loopback.xml"


def node_environment(
    environ: Mapping[str, str], network: bool, profile: Path | None
) -> tuple[dict[str, str], str]:
    """The nodes' environment and one line saying where DDS listens (``profile``: shipped)."""
    env = dict(environ)
    if network:
        return env, "DDS: as the environment says (--network)"
    if env.get(RANGE):
        return env, f"DDS: {RANGE}={env[RANGE]} (yours)"
    fast_dds = env.get("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp") == "rmw_fastrtps_cpp"
    if fast_dds and profile is not None and not any(env.get(v) for v in PROFILE_VARS):
        env.update({v: str(profile) for v in PROFILE_VARS})
        env[RANGE] = "SYSTEM_DEFAULT"
        return (
            env,
            f"DDS: this host only, every socket on 127.0.0.1 ({profile.name}); --network opens it",
        )
    env[RANGE] = "LOCALHOST"
    return env, f"DDS: {RANGE}=LOCALHOST (discovery on this host); --network opens it"


def shipped_profile() -> Path | None:
    """The shipped loopback profile beside the shipped parameters file (None if not installed)."""
    from conveyor_twin.errors import ConfigError
    from conveyor_twin.params.spec import default_params_path

    try:
        path = default_params_path().parent / PROFILE_NAME
    except ConfigError:
        return None
    return path if path.is_file() else None
