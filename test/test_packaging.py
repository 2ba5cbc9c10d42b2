"""The ROS-install path, without ros2cli.

The package is built and installed the way `colcon build` does it, the environment is the one
`source install/setup.bash` gives, and each executable is found the way `ros2 run` finds it
(the package's prefix from the ament index, then <prefix>/lib/<package>/<executable>) and run.
"""

import contextlib
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from conveyor_twin.cli.up_nodes import NODES
from processes import run_captured

REPO = Path(__file__).resolve().parents[1]
PACKAGE = "conveyor_twin"
# Each node's default name is its executable's name.
NODE_EXECUTABLES = tuple(name for name, _ in NODES)
UP_S = 3.0
# Bounds that only keep a broken node from hanging the suite; they are not timing assertions.
JOIN_GRAPH_LIMIT_S = 120.0
EXIT_LIMIT_S = 30.0


@pytest.fixture(scope="module")
def install_base(tmp_path_factory) -> Path:
    base = tmp_path_factory.mktemp("colcon")
    result = run_captured(
        [
            sys.executable,
            "-m",
            "colcon",
            "--log-base",
            str(base / "log"),
            "build",
            "--base-paths",
            str(REPO),
            "--build-base",
            str(base / "build"),
            "--install-base",
            str(base / "install"),
        ],
        None,
        600,
        cwd=base,
    )
    assert result.returncode == 0, f"colcon build failed:\n{result.stdout}\n{result.stderr}"
    return base / "install"


@pytest.fixture(scope="module")
def sourced(install_base) -> dict[str, str]:
    """The variables `source install/setup.bash` sets or changes, as a ROS user's shell has
    them."""
    result = subprocess.run(
        ["bash", "-c", 'source "$1" && env -0', "bash", str(install_base / "setup.bash")],
        capture_output=True,
        check=True,
        timeout=60,
    )
    after = dict(item.split("=", 1) for item in result.stdout.decode().split("\0") if "=" in item)
    return {
        k: v
        for k, v in after.items()
        if os.environ.get(k) != v and k not in {"_", "SHLVL", "PWD", "OLDPWD"}
    }


@pytest.fixture
def run_env(ros_env, sourced) -> dict[str, str]:
    return {**ros_env, **sourced}


@pytest.fixture
def package_prefix(sourced, monkeypatch) -> Path:
    """What `ros2 run` asks the ament index for: the prefix that holds the package's marker."""
    from ament_index_python.packages import get_package_prefix

    monkeypatch.setenv("AMENT_PREFIX_PATH", sourced["AMENT_PREFIX_PATH"])
    prefix = Path(get_package_prefix(PACKAGE))
    assert (prefix / "share" / "ament_index" / "resource_index" / "packages" / PACKAGE).is_file()
    return prefix


def ros2_run_path(prefix: Path, executable: str) -> Path:
    path = prefix / "lib" / PACKAGE / executable
    assert path.is_file() and os.access(path, os.X_OK), (
        f"`ros2 run {PACKAGE} {executable}` would not find {path}"
    )
    return path


def test_sourced_workspace_puts_the_installed_python_package_on_pythonpath(
    run_env, package_prefix, tmp_path
):
    result = run_captured(
        [sys.executable, "-c", "import conveyor_twin; print(conveyor_twin.__file__)"],
        run_env,
        60,
        cwd=tmp_path,
    )
    assert result.returncode == 0, result.stderr
    assert Path(result.stdout.strip()).is_relative_to(package_prefix), result.stdout


def test_share_directory_holds_package_xml_config_and_launch_files(package_prefix):
    share = package_prefix / "share" / PACKAGE
    assert (share / "package.xml").is_file()
    for pattern in ("config/*.yaml", "config/scenarios/*.yaml", "launch/*.launch.py"):
        shipped = {p.name for p in REPO.glob(pattern)}
        assert shipped, f"the repo has no {pattern}"
        assert shipped <= {p.name for p in share.glob(pattern)}, pattern


def test_installed_cli_help_exits_0(run_env, package_prefix, tmp_path):
    result = run_captured(
        [str(ros2_run_path(package_prefix, "conveyor-twin")), "--help"], run_env, 120, cwd=tmp_path
    )
    assert result.returncode == 0, result.stderr
    assert "usage" in result.stdout.lower()


@pytest.fixture
def graph_probe(run_env, monkeypatch):
    """A node of our own on the test's domain, to see when the node under test has joined."""
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    monkeypatch.setenv("ROS_DOMAIN_ID", run_env["ROS_DOMAIN_ID"])
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", run_env["ROS_AUTOMATIC_DISCOVERY_RANGE"])
    context = rclpy.Context()
    rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node("packaging_test_probe", context=context)
    yield node
    node.destroy_node()
    rclpy.try_shutdown(context=context)


@pytest.mark.parametrize("executable", NODE_EXECUTABLES)
def test_installed_node_stays_up_and_exits_0_on_sigint(
    executable, run_env, package_prefix, graph_probe, tmp_path
):
    # Files, not pipes: a chatty node must not block on a full pipe while nobody reads it.
    out_file, err_file = tmp_path / "stdout", tmp_path / "stderr"
    with out_file.open("w") as out, err_file.open("w") as err:
        proc = subprocess.Popen(
            [str(ros2_run_path(package_prefix, executable))],
            env=run_env,
            cwd=tmp_path,
            stdout=out,
            stderr=err,
            start_new_session=True,
        )
    try:
        # Interrupting a node before it is up would test Python's start-up, not the node.
        deadline = time.monotonic() + JOIN_GRAPH_LIMIT_S
        while executable not in graph_probe.get_node_names() and proc.poll() is None:
            assert time.monotonic() < deadline, f"{executable} did not join the ROS graph"
            time.sleep(0.1)
        up_since = time.monotonic()
        while proc.poll() is None and time.monotonic() - up_since < UP_S:
            time.sleep(0.1)
        if proc.poll() is not None:
            pytest.fail(
                f"{executable} exited by itself with status "
                f"{proc.returncode}:\n{err_file.read_text()}"
            )
        # Ctrl-C in the terminal of `ros2 run` signals the whole process group.
        os.killpg(proc.pid, signal.SIGINT)
        proc.wait(timeout=EXIT_LIMIT_S)
    finally:
        # Nothing the node started may outlive the test.
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    out, err = out_file.read_text(), err_file.read_text()
    assert proc.returncode == 0, f"{executable} exited with {proc.returncode} on SIGINT:\n{err}"
    assert "Traceback" not in err, err
    assert "[ERROR]" not in out + err, out + err
