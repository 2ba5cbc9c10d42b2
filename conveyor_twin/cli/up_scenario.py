"""The scenario part of ``conveyor-twin up``: the nodes' start parameters and the live player.

The scenario's start and parameter overrides become one extra ROS parameters file for the nodes
(``initial_synchronous_speed_rad_s`` and ``initial_frequency_hz`` for a pre-synchronised start);
its events are played from a thread of its own, with its own rclpy context, once the nodes run.
The player prints what it does and each phase's result as one ``phase {json}`` line.
"""

from __future__ import annotations

import os
import shutil
import sys
import tempfile
import threading
from pathlib import Path

#: the scenario `up` plays without --scenario or --idle (under config/scenarios/)
DEMO = "demo.yaml"
#: how long the player waits for the twin's services and topics (the first start compiles)
PLAYER_TIMEOUT_S = 60.0
#: an `up`'s staging directory is <tmp>/STAGING_PREFIX<its pid>_<random>
STAGING_PREFIX = "conveyor_twin_up_"


def remove_stale_staging(tmp: str | None = None) -> list[Path]:
    """Remove the staging directories of `up`s that have ended (an `up` killed outright cannot
    remove its own); those of running ones, other users' and unnamed ones are left. Returns the
    removed."""
    removed = []
    for d in Path(tmp or tempfile.gettempdir()).glob(f"{STAGING_PREFIX}*_*"):
        pid = d.name[len(STAGING_PREFIX) :].split("_", 1)[0]
        if not pid.isdigit() or _alive(int(pid)):
            continue
        try:
            if d.is_dir() and d.stat().st_uid == os.getuid():
                shutil.rmtree(d)
                removed.append(d)
        except OSError:  # another `up` removed it first, or it is not ours to remove
            continue
    return removed


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's process
        return True
    return True


def demo_path() -> Path:
    from conveyor_twin.params.spec import default_params_path

    return default_params_path().parent / "scenarios" / DEMO


class StagedScenario:
    def __init__(self, scenario, values: dict, overlay: str, directory: str, namespace: str = ""):
        self.scenario = scenario
        self.namespace = namespace
        self.values = values
        self.overlay = overlay
        self._directory = directory
        self._stopping = threading.Event()
        self._thread: threading.Thread | None = None

    def play(self) -> None:
        print(
            f"conveyor-twin up: playing scenario '{self.scenario.name}' ({self.scenario.path}); "
            "the twin stays up and drivable after it",
            flush=True,
        )
        self._thread = threading.Thread(target=self._play, name="scenario_player", daemon=True)
        self._thread.start()

    def _play(self) -> None:
        import rclpy
        from conveyor_twin.nodes.executor import InlineExecutor
        from rclpy.signals import SignalHandlerOptions

        from conveyor_twin.nodes.client import TwinClient, TwinUnreachable
        from conveyor_twin.nodes.scenario_player import ScenarioPlayer

        def report(text: str) -> None:
            print(f"conveyor-twin up: {text}", flush=True)

        context = rclpy.Context()
        rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
        node = rclpy.create_node(
            "scenario_player", namespace=self.namespace or "/", context=context
        )
        executor = InlineExecutor(context=context)
        executor.add_node(node)
        try:
            # a stop ends the player's waits at once: `up` joins it before it stops the nodes
            client = TwinClient(
                node, executor, timeout_s=PLAYER_TIMEOUT_S, stopping=self._stopping.is_set
            )
            player = ScenarioPlayer(
                self.scenario,
                self.values["sim_node"],
                self.values["drive_node"]["pole_pairs"],
                client,
                report,
            )
            player.play(lambda: executor.spin_once(timeout_sec=0.05), self._stopping)
        except TwinUnreachable as exc:
            if not self._stopping.is_set():
                print(f"conveyor-twin up: scenario stopped: {exc}", file=sys.stderr, flush=True)
        except Exception:  # noqa: BLE001 - the shutdown of the twin can end a call midway
            if not self._stopping.is_set():
                raise
        finally:
            executor.remove_node(node)
            node.destroy_node()
            rclpy.try_shutdown(context=context)

    def stop(self) -> None:
        self._stopping.set()
        if self._thread is not None:
            self._thread.join(timeout=10.0)
            self._thread = None
        shutil.rmtree(self._directory, ignore_errors=True)


def prepare_scenario(path: str | None, params: str | None, namespace: str = "") -> StagedScenario:
    """Load and check the scenario (the demo without ``path``); write the nodes' overlay file."""
    import yaml

    from conveyor_twin.nodes.scenario_player import check_playable
    from conveyor_twin.runner.start import node_parameters
    from conveyor_twin.runner.scenario import load_scenario

    scenario = load_scenario(path if path is not None else demo_path())
    check_playable(scenario)
    values = node_parameters(scenario, params)
    sections = {
        name: dict(scenario.parameters.get(name, {}))
        for name in ("sim_node", "drive_node", "analysis_node")
    }
    sim = sections["sim_node"]
    for key in ("initial_synchronous_speed_rad_s", "feed_mass_kg", "excitation_n"):
        sim[key] = values["sim_node"][key]
    sections["drive_node"]["initial_frequency_hz"] = values["drive_node"]["initial_frequency_hz"]
    # the player resumes it once it hears the twin: a phase from t = 0 then has all its samples
    sim["start_paused"] = True
    remove_stale_staging()
    directory = tempfile.mkdtemp(prefix=f"{STAGING_PREFIX}{os.getpid()}_")
    overlay = Path(directory) / "scenario_params.yaml"
    # '/**/node' reaches the node in any namespace (a plain 'node' section only the root one)
    doc = {
        f"/**/{name}": {"ros__parameters": section}
        for name, section in sections.items()
        if section
    }
    overlay.write_text(yaml.safe_dump(doc))
    return StagedScenario(scenario, values, str(overlay), directory, namespace)
