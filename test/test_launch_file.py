"""launch/twin.launch.py, run against stand-ins of `launch`, `launch_ros` and the ament index.

ROS's launch packages are not installed outside a ROS install, so the launch file is executed
with small stand-ins that record what it asks for (arguments, nodes, their parameters,
namespaces and remaps, conditions). Checked: it starts every node executable of setup.py and
nothing else, with the parameters file (an existing file of the package) for every node; the
consumers of /clock on simulation time and the clock source not; the declared arguments
`params_file`, `namespace`, `use_viz`, `rerun_mode`, each reaching what it names; in a namespace
every node follows NS/clock, at the root /clock.
"""

import ast
import sys
import types
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
LAUNCH_FILE = REPO / "launch" / "twin.launch.py"
PACKAGE = "conveyor_twin"

ARGUMENTS = {"params_file", "namespace", "use_viz", "rerun_mode"}


class LaunchConfiguration:
    def __init__(self, name):
        self.name = name

    def perform(self, context):
        return context[self.name]

    def __eq__(self, other):
        return isinstance(other, LaunchConfiguration) and other.name == self.name


class Recorded:
    """Any launch action or helper: keeps its arguments."""

    def __init__(self, *args, **kwargs):
        self.args, self.kwargs = args, kwargs


@pytest.fixture(scope="module")
def launch_module(monkeypatch_module):
    stand_ins = {
        "launch": {"LaunchDescription": Recorded},
        "launch.actions": {"DeclareLaunchArgument": Recorded, "OpaqueFunction": Recorded},
        "launch.conditions": {"IfCondition": Recorded},
        "launch.substitutions": {"LaunchConfiguration": LaunchConfiguration},
        "launch_ros": {},
        "launch_ros.actions": {"Node": Recorded},
        "launch_ros.parameter_descriptions": {"ParameterValue": Recorded},
        "ament_index_python": {},
        "ament_index_python.packages": {"get_package_share_directory": lambda package: str(REPO)},
    }
    for name, attributes in stand_ins.items():
        module = types.ModuleType(name)
        module.__dict__.update(attributes)
        monkeypatch_module.setitem(sys.modules, name, module)
    namespace = {}
    exec(compile(LAUNCH_FILE.read_text(), str(LAUNCH_FILE), "exec"), namespace)
    return namespace


@pytest.fixture(scope="module")
def monkeypatch_module():
    with pytest.MonkeyPatch.context() as mp:
        yield mp


@pytest.fixture(scope="module")
def description(launch_module):
    (entities,) = launch_module["generate_launch_description"]().args
    return entities


def arguments(description):
    return {
        e.args[0]: e.kwargs["default_value"] for e in description if "default_value" in e.kwargs
    }


def nodes(description, **context):
    values = {**arguments(description), **context}
    (opaque,) = [e for e in description if "function" in e.kwargs]
    return {n.kwargs["executable"]: n.kwargs for n in opaque.kwargs["function"](values)}


@pytest.fixture(scope="module")
def entry_points() -> set[str]:
    setup_tree = ast.parse((REPO / "setup.py").read_text())
    (setup_call,) = [
        n
        for n in ast.walk(setup_tree)
        if isinstance(n, ast.Call) and getattr(n.func, "id", "") == "setup"
    ]
    scripts = ast.literal_eval(
        next(k.value for k in setup_call.keywords if k.arg == "entry_points")
    )
    return {spec.split("=")[0].strip() for spec in scripts["console_scripts"]}


def test_the_launch_file_declares_its_four_arguments_with_defaults(description):
    declared = arguments(description)
    assert set(declared) == ARGUMENTS
    assert Path(declared["params_file"]) == REPO / "config" / "conveyor_twin.yaml"
    assert Path(declared["params_file"]).is_file()  # share/conveyor_twin/config/... once installed
    assert (declared["namespace"], declared["use_viz"], declared["rerun_mode"]) == (
        "",
        "true",
        "auto",
    )


def test_every_node_executable_of_the_package_is_launched_and_nothing_else(
    description, entry_points
):
    launched = nodes(description)
    assert set(launched) == {e for e in entry_points if e.endswith("_node")}
    assert all(kw["package"] == PACKAGE for kw in launched.values())


def test_every_node_gets_the_params_file_and_only_the_drive_follows_the_clock(description):
    # analysis and viz take simulation time from their samples: no /clock wake-ups
    for executable, kw in nodes(description).items():
        params = kw["parameters"]
        assert params[0] == LaunchConfiguration("params_file"), executable
        overrides = {k: v for p in params[1:] for k, v in p.items()}
        assert overrides.get("use_sim_time", False) is (executable == "drive_node"), executable


@pytest.mark.parametrize(
    "namespace, clock",
    [("", []), ("line2", [("/clock", "/line2/clock")]), ("/a/b", [("/clock", "/a/b/clock")])],
)
def test_in_a_namespace_every_node_runs_there_on_its_own_clock(description, namespace, clock):
    for executable, kw in nodes(description, namespace=namespace).items():
        assert kw["namespace"] == LaunchConfiguration("namespace"), executable
        assert kw["remappings"] == clock, executable


def test_use_viz_and_rerun_mode_reach_the_viz_node_only(description):
    launched = nodes(description)
    for executable, kw in launched.items():
        assert ("condition" in kw) is (executable == "viz_node"), executable
    viz = launched["viz_node"]
    assert viz["condition"].args == (LaunchConfiguration("use_viz"),)
    (mode,) = [p["rerun_mode"] for p in viz["parameters"][1:] if "rerun_mode" in p]
    assert mode.args == (LaunchConfiguration("rerun_mode"),) and mode.kwargs == {"value_type": str}


#: top-level import -> the package.xml dependency that provides it
PROVIDERS = {
    "numpy": "python3-numpy",
    "yaml": "python3-yaml",
    "numba": "python3-numba",
    "matplotlib": "python3-matplotlib",
    "distributed": "python3-distributed",
    "dask": "python3-distributed",
    "rerun": "python3-rerun-sdk-pip",
    "rerun_cli": "python3-rerun-sdk-pip",
    "rosbags": "python3-rosbags-pip",
    "scipy": "python3-scipy",
    "pymodbus": "python3-pymodbus-pip",
}


def test_package_xml_declares_what_the_package_imports():
    import re

    stdlib = set(sys.stdlib_module_names)
    imported = set()
    for path in [*REPO.glob("conveyor_twin/**/*.py"), LAUNCH_FILE]:
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                imported.update(a.name.split(".")[0] for a in node.names)
            elif isinstance(node, ast.ImportFrom) and node.level == 0:
                imported.add(node.module.split(".")[0])
    third_party = imported - stdlib - {PACKAGE, "__future__"}
    depends = set(
        re.findall(r"<exec_depend>([^<]+)</exec_depend>", (REPO / "package.xml").read_text())
    )
    missing = {name for name in third_party if PROVIDERS.get(name, name) not in depends}
    assert missing == set()
