"""Screenshot of the Rerun web viewer showing a live twin: viz_node in serve mode + headless
Chromium.

By default the twin is benchmarks/viz_synthetic_twin.py (known signals); ``--sim`` runs the real
sim_node (presynchronised), drive_node and analysis_node instead, the drive set and started with
the ``conveyor-twin`` clients. Everything binds to loopback and runs in a random ROS domain
limited to localhost.

    python benchmarks/viz_screenshot.py --out docs/rerun_screenshot.png --overwrite

Needs Debian's ``chromium`` (apt-get install chromium). Chromium is driven over the DevTools
protocol on a pipe (``--remote-debugging-pipe``), so no extra Python package and no debugging port.
Slow (about a minute); not part of the test suite.
"""

from __future__ import annotations

import argparse
import base64
import json
import os
import re
import shutil
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO / "test"))
from private_domain import private_domain_id  # noqa: E402
from processes import stop_process  # noqa: E402  (SIGINT, then SIGKILL: as the tests stop nodes)

from conveyor_twin import lifetime  # noqa: E402  (children end with this script)
from conveyor_twin.cli.common import (  # noqa: E402
    non_negative_float,
    positive_float,
    positive_int,
)
from conveyor_twin.errors import ConfigError  # noqa: E402
from conveyor_twin.output_files import check_replaceable  # noqa: E402

CHROMIUM_FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-extensions",
    "--disable-sync",
    "--no-first-run",
    "--mute-audio",
    # WebGL on the CPU: the viewer renders with wgpu on WebGL2
    "--enable-unsafe-swiftshader",
    "--use-angle=swiftshader",
]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Chromium:
    """Headless Chromium driven over the DevTools protocol on fds 3/4
    (``--remote-debugging-pipe``)."""

    def __init__(self, width: int, height: int):
        exe = shutil.which("chromium") or shutil.which("chromium-browser")
        if exe is None:
            raise SystemExit(
                "viz_screenshot: error: chromium not found (apt-get install -y chromium)"
            )
        to_child_r, self._to_child_w = os.pipe()
        self._from_child_r, from_child_w = os.pipe()

        def fds_3_4():
            a, b = os.dup(to_child_r), os.dup(from_child_w)
            os.dup2(a, 3)
            os.dup2(b, 4)

        profile = Path(os.environ.get("TMPDIR", "/tmp")) / f"viz_screenshot_{os.getpid()}"
        # through lifetime, like the twin's processes: a killed script takes its browser along
        # (fds 3 and 4 survive the launcher's exec)
        self._proc = subprocess.Popen(
            lifetime.command(
                [
                    exe,
                    *CHROMIUM_FLAGS,
                    f"--window-size={width},{height}",
                    "--remote-debugging-pipe",
                    f"--user-data-dir={profile}",
                    "about:blank",
                ]
            ),
            close_fds=False,
            preexec_fn=fds_3_4,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        os.close(to_child_r)
        os.close(from_child_w)
        self._buffer = b""
        self._id = 0
        self._size = (width, height)

    def call(self, method: str, params: dict | None = None, session: str | None = None) -> dict:
        self._id += 1
        message = {"id": self._id, "method": method, "params": params or {}}
        if session:
            message["sessionId"] = session
        os.write(self._to_child_w, json.dumps(message).encode() + b"\0")
        while True:
            while b"\0" in self._buffer:
                raw, self._buffer = self._buffer.split(b"\0", 1)
                reply = json.loads(raw)
                if reply.get("id") == self._id:
                    if "error" in reply:
                        raise RuntimeError(f"{method}: {reply['error']}")
                    return reply.get("result", {})
            chunk = os.read(self._from_child_r, 1 << 20)
            if not chunk:
                raise RuntimeError("chromium closed the DevTools pipe")
            self._buffer += chunk

    def open(self, url: str) -> str:
        target = self.call("Target.createTarget", {"url": url})["targetId"]
        session = self.call("Target.attachToTarget", {"targetId": target, "flatten": True})[
            "sessionId"
        ]
        width, height = self._size
        self.call(
            "Emulation.setDeviceMetricsOverride",
            {"width": width, "height": height, "deviceScaleFactor": 1, "mobile": False},
            session,
        )
        return session

    def screenshot(self, session: str, path: Path) -> None:
        data = self.call("Page.captureScreenshot", {"format": "png"}, session)["data"]
        path.write_bytes(base64.b64decode(data))

    def close(self) -> None:
        try:
            self.call("Browser.close")
        except (RuntimeError, OSError):
            pass
        try:
            self._proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self._proc.kill()
            self._proc.wait()


def start_real_twin(env, omega_rad_s: float) -> list[subprocess.Popen]:
    """sim_node (presynchronised at omega), drive_node and analysis_node; the drive set to omega
    and started."""

    def node(name: str, *params: str) -> subprocess.Popen:
        args = [sys.executable, "-m", f"conveyor_twin.nodes.{name}", "--ros-args"]
        for p in params:
            args += ["-p", p]
        return subprocess.Popen(lifetime.command(args), cwd=REPO, env=env)

    # a short ramp, so that the drive does not first pull the presynchronised machine down to 0 Hz
    procs = [
        node("sim_node", f"initial_synchronous_speed_rad_s:={omega_rad_s}"),
        node("drive_node", "use_sim_time:=true", "accel_time_s:=1.0"),
        node("analysis_node", "use_sim_time:=true"),
    ]
    cli = [sys.executable, "-m", "conveyor_twin.cli.main"]
    for command in (
        ["set-frequency", "--unit", "rad_s", "--timeout", "60", str(omega_rad_s)],
        ["start", "--timeout", "60"],
    ):
        subprocess.run([*cli, *command], cwd=REPO, env=env, check=True)
    return procs


def _size(text: str) -> tuple[int, int]:
    """WIDTHxHEIGHT, whole numbers of pixels >= 1."""
    try:
        width, height = (positive_int(v) for v in text.split("x"))
    except (ValueError, argparse.ArgumentTypeError):
        raise argparse.ArgumentTypeError(
            f"{text!r} is not allowed; allowed: WIDTHxHEIGHT in pixels, e.g. 1600x1000"
        ) from None
    return width, height


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n", 1)[0])
    parser.add_argument("--out", type=Path, default=REPO / "docs" / "rerun_screenshot.png")
    parser.add_argument("--overwrite", action="store_true", help="replace an existing --out PNG")
    parser.add_argument(
        "--sim", action="store_true", help="the real sim_node, drive_node and analysis_node"
    )
    parser.add_argument(
        "--omega", type=positive_float, default=166.0, help="vibrator speed, rad/s"
    )
    parser.add_argument(
        "--duration",
        type=positive_float,
        default=10.0,
        help="synthetic twin: simulated seconds; --sim: wall seconds the twin runs",
    )
    parser.add_argument(
        "--rtf", type=positive_float, default=1.0, help="synthetic twin: real-time factor"
    )
    parser.add_argument(
        "--settle",
        type=non_negative_float,
        default=60.0,
        help="seconds between the end of the twin's data and the shot (the software-rendered "
        "viewer lags behind)",
    )
    parser.add_argument("--size", type=_size, default="1600x1000", help="viewport, WIDTHxHEIGHT")
    parser.add_argument("--save", type=Path, help="also save the recording to this .rrd")
    args = parser.parse_args(argv)
    width, height = args.size
    try:  # before a minute of twin and browser, not after
        check_replaceable(args.out, args.overwrite, "pass --overwrite")
    except ConfigError as exc:
        parser.error(str(exc))

    env = dict(
        os.environ,
        ROS_DOMAIN_ID=private_domain_id(),
        ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
        PYTHONPATH=os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")]),
    )
    grpc_port, web_port = free_port(), free_port()
    mode = "serve" + (f",save={args.save}" if args.save else "")
    viz = subprocess.Popen(
        lifetime.command(
            [
                sys.executable,
                "-m",
                "conveyor_twin.nodes.viz_node",
                "--ros-args",
                "-p",
                f"rerun_mode:={mode}",
                "-p",
                "bind_host:=127.0.0.1",
                "-p",
                f"serve_grpc_port:={grpc_port}",
                "-p",
                f"serve_web_port:={web_port}",
            ]
        ),
        cwd=REPO,
        env=env,
        stderr=subprocess.PIPE,
        text=True,
    )
    twin: list[subprocess.Popen] = []
    browser = None
    try:
        url = None
        deadline = time.monotonic() + 60.0
        while url is None and time.monotonic() < deadline:
            line = viz.stderr.readline()
            if not line:
                raise SystemExit(f"viz_screenshot: error: viz_node exited ({viz.poll()})")
            found = re.search(r"open (http://\S+) in a browser", line)
            url = found.group(1) if found else None
        if url is None:
            raise SystemExit("viz_screenshot: error: viz_node did not report the web viewer's URL")
        print(f"web viewer: {url}", file=sys.stderr)
        # keep draining the node's log, or a full pipe would stall it
        threading.Thread(
            target=shutil.copyfileobj, args=(viz.stderr, sys.stderr), daemon=True
        ).start()
        browser = Chromium(width, height)
        session = browser.open(url)
        if args.sim:
            twin = start_real_twin(env, args.omega)
            time.sleep(args.duration)
            for proc in twin:  # the sim first: no more data, so the viewer can catch up
                stop_process(proc, timeout_s=15.0)
        else:
            synthetic = subprocess.Popen(
                lifetime.command(
                    [
                        sys.executable,
                        str(REPO / "benchmarks" / "viz_synthetic_twin.py"),
                        "--duration",
                        str(args.duration),
                        "--rtf",
                        str(args.rtf),
                        "--omega",
                        str(args.omega),
                    ]
                ),
                cwd=REPO,
                env=env,
                stdout=subprocess.DEVNULL,
            )
            twin = [synthetic]
            synthetic.wait(timeout=args.duration / args.rtf + 120.0)
        time.sleep(args.settle)
        args.out.parent.mkdir(parents=True, exist_ok=True)
        browser.screenshot(session, args.out)
        print(f"screenshot: {args.out}", file=sys.stderr)
    finally:
        if browser is not None:
            browser.close()
        for proc in twin:
            stop_process(proc, timeout_s=15.0)
        stop_process(viz, timeout_s=15.0)
    return 0


if __name__ == "__main__":
    sys.exit(main())
