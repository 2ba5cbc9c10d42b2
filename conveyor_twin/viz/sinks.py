"""Where the recording goes: open the Rerun sinks ``rerun_mode`` names (viz/rerun_mode.py).

Rerun's own serve helpers bind every interface (``rr.serve_web_viewer`` takes no address and
``GrpcServerSink`` defaults to 0.0.0.0), so serve mode here binds explicitly: the gRPC server is a
``GrpcServerSink`` on ``bind_host``, and the web viewer is the Rerun CLI started with ``--bind``.
A spawned native viewer is started the same way, so it too listens on ``bind_host`` only.

Rerun analytics are off: the viewers this node starts read their analytics setting from the shipped
``config/rerun_analytics_off/rerun/analytics.json`` (``XDG_CONFIG_HOME`` points there), so they
neither send usage data nor write their first-run file under the user's home. The Rerun SDK in
this process itself writes and sends nothing. ``CONVEYOR_TWIN_RERUN_ANALYTICS=on`` leaves the
viewers to Rerun's own setting.
"""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from urllib.parse import quote

import rerun as rr

from conveyor_twin import lifetime
from conveyor_twin.errors import ConfigError
from conveyor_twin.output_files import claim_new
from conveyor_twin.tcp_ports import bind_refusal
from conveyor_twin.viz.rerun_mode import Outputs

_PORT_WAIT_S = 10.0
ANALYTICS_OPT_IN = "CONVEYOR_TWIN_RERUN_ANALYTICS"
_ANALYTICS_OFF_DIR = "rerun_analytics_off"


def rerun_executable() -> str:
    """The Rerun CLI/viewer binary shipped with rerun-sdk (as ``python -m rerun_cli`` finds it)."""
    if os.environ.get("RERUN_CLI_PATH"):
        return os.environ["RERUN_CLI_PATH"]
    try:
        import rerun_cli
    except ImportError:
        rerun_cli = None
    if rerun_cli is not None:
        path = Path(rerun_cli.__file__).parent / (
            "rerun.exe" if sys.platform.startswith("win") else "rerun"
        )
        if path.is_file():
            return str(path)
    from shutil import which

    found = which("rerun")
    if found is None:
        raise ConfigError(
            "the Rerun viewer executable was not found (install rerun-sdk, or set RERUN_CLI_PATH)"
        )
    return found


def viewer_environment() -> dict[str, str]:
    """The environment of a viewer this node starts: Rerun analytics off unless opted in."""
    from conveyor_twin.params.spec import default_params_path

    env = dict(os.environ)
    if env.get(ANALYTICS_OPT_IN, "").lower() in ("1", "on", "true", "yes"):
        return env
    config_home = default_params_path().parent / _ANALYTICS_OFF_DIR
    if not (config_home / "rerun" / "analytics.json").is_file():
        raise ConfigError(
            f"the shipped Rerun analytics setting {config_home}/rerun/analytics.json is missing; "
            f"reinstall, or set {ANALYTICS_OPT_IN}=on to use Rerun's own setting"
        )
    env["XDG_CONFIG_HOME"] = str(config_home)
    return env


def _client_host(host: str) -> str:
    """An address a local client can reach a server on that is bound to ``host``."""
    return "127.0.0.1" if host in ("0.0.0.0", "") else ("::1" if host == "::" else host)


def _url_host(host: str) -> str:
    return f"[{host}]" if ":" in host else host


def _accepting(host: str, port: int) -> bool:
    try:
        with socket.create_connection((host, port), timeout=0.2):
            return True
    except OSError:
        return False


def _check_free(host: str, port: int, what: str) -> None:
    exc = bind_refusal(host, port)
    if exc is not None:
        raise ConfigError(f"{what} {host}:{port} cannot be used: {exc.strerror or exc}")


def _wait_listening(proc: subprocess.Popen, host: str, port: int, what: str) -> None:
    deadline = time.monotonic() + _PORT_WAIT_S
    while time.monotonic() < deadline:
        if _accepting(host, port):
            return
        if proc.poll() is not None:
            raise ConfigError(
                f"{what} exited with status {proc.returncode} before listening on {host}:{port}"
            )
        time.sleep(0.05)
    raise ConfigError(f"{what} did not listen on {host}:{port} within {_PORT_WAIT_S:g} s")


@dataclass
class OpenOutputs:
    """Sinks attached to a recording, the processes started for them, and what to tell the user."""

    messages: list[str] = field(default_factory=list)
    grpc_url: str | None = None
    web_url: str | None = None
    _owned: list[subprocess.Popen] = field(default_factory=list)

    def close(self) -> None:
        """Stop the processes this node owns (the web viewer); a spawned viewer stays open for the
        user."""
        for proc in self._owned:
            if proc.poll() is None:
                proc.terminate()
                try:
                    proc.wait(timeout=5.0)
                except subprocess.TimeoutExpired:
                    proc.kill()
                    proc.wait()
        self._owned.clear()


def open_outputs(
    rec: rr.RecordingStream,
    outputs: Outputs,
    *,
    bind_host: str,
    serve_grpc_port: int,
    serve_web_port: int,
    spawn_port: int,
    server_memory_limit: str,
    blueprint=None,
) -> OpenOutputs:
    """Attach every sink ``outputs`` names to ``rec`` (replacing its sinks); raise
    :class:`ConfigError`."""
    if outputs.off:
        raise ConfigError("rerun_mode is 'off': there is nothing to open")
    opened = OpenOutputs()
    sinks: list = []
    client_host = _client_host(bind_host)
    try:
        if outputs.serve:
            _check_free(bind_host, serve_grpc_port, "serve_grpc_port")
            _check_free(bind_host, serve_web_port, "serve_web_port")
            server = rr.GrpcServerSink(
                bind_ip=bind_host, port=serve_grpc_port, server_memory_limit=server_memory_limit
            )
            sinks.append(server)
            opened.grpc_url = f"rerun+http://{_url_host(client_host)}:{serve_grpc_port}/proxy"
        if outputs.spawn:
            if not _accepting(client_host, spawn_port):
                # Detached like rr.spawn(): the viewer outlives the node, for the user to close.
                proc = subprocess.Popen(
                    [
                        rerun_executable(),
                        "--bind",
                        bind_host,
                        "--port",
                        str(spawn_port),
                        "--expect-data-soon",
                    ],
                    stdin=subprocess.DEVNULL,
                    start_new_session=True,
                    env=viewer_environment(),
                )
                _wait_listening(proc, client_host, spawn_port, "the spawned Rerun viewer")
            url = f"rerun+http://{_url_host(client_host)}:{spawn_port}/proxy"
            sinks.append(rr.GrpcSink(url))
            opened.messages.append(f"streaming to the native Rerun viewer at {url}")
        for url in outputs.connect:
            sinks.append(rr.GrpcSink(url))
            opened.messages.append(f"streaming to the Rerun viewer at {url}")
        for path in outputs.save:
            claim_new(
                path, outputs.overwrite, "add ',overwrite' to rerun_mode (save=PATH,overwrite)"
            )
            sinks.append(rr.FileSink(path))
            opened.messages.append(f"saving the recording to {path}")
        rec.set_sinks(*sinks, default_blueprint=blueprint)
        if outputs.serve:
            # ends with this node, also on kill -9 (it would keep the port)
            proc = subprocess.Popen(
                lifetime.command(
                    [
                        rerun_executable(),
                        "--serve-web",
                        "--bind",
                        bind_host,
                        "--web-viewer-port",
                        str(serve_web_port),
                        opened.grpc_url,
                    ]
                ),
                stdin=subprocess.DEVNULL,
                stdout=subprocess.DEVNULL,
                env=viewer_environment(),
            )
            opened._owned.append(proc)
            _wait_listening(proc, client_host, serve_web_port, "the Rerun web viewer")
            opened.web_url = (
                f"http://{_url_host(client_host)}:{serve_web_port}/"
                f"?url={quote(opened.grpc_url, safe='')}"
            )
            opened.messages.append(
                f"open {opened.web_url} in a browser (web viewer), or run "
                f"'rerun {opened.grpc_url}' (native viewer)"
            )
    except RuntimeError as exc:  # Rerun reports bad URLs and unwritable files this way
        opened.close()
        raise ConfigError(f"cannot open the Rerun output: {exc}") from None
    except BaseException:  # a ConfigError, or Ctrl-C while starting: stop what was started
        opened.close()
        raise
    return opened
