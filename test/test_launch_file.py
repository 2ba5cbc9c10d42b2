"""launch/twin.launch.py, checked statically (`launch` is not installed outside a ROS install).

It must compile, start every node executable that setup.py installs and nothing else, name only
files that exist in the repository, and run the consumers of /clock on simulation time.
"""
import ast
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
LAUNCH_FILE = REPO / "launch" / "twin.launch.py"
PACKAGE = "conveyor_twin"
# The executable that publishes /clock and so must not wait for it.
CLOCK_SOURCE = "sim_node"
FILE_SUFFIXES = (".yaml", ".yml", ".py", ".xml", ".urdf", ".rviz")
SHARE_DIR_CALLS = {"get_package_share_directory", "FindPackageShare"}


def _name(func: ast.expr) -> str:
    return func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", "")


def _calls(tree: ast.AST, names: set[str]) -> list[ast.Call]:
    return [n for n in ast.walk(tree) if isinstance(n, ast.Call) and _name(n.func) in names]


def _keyword(call: ast.Call, name: str):
    return next((k.value for k in call.keywords if k.arg == name), None)


@pytest.fixture(scope="module")
def launch_tree() -> ast.Module:
    return ast.parse(LAUNCH_FILE.read_text(), filename=str(LAUNCH_FILE))


@pytest.fixture(scope="module")
def node_calls(launch_tree) -> dict[str, ast.Call]:
    calls = _calls(launch_tree, {"Node"})
    by_executable = {ast.literal_eval(_keyword(c, "executable")): c for c in calls}
    assert len(by_executable) == len(calls), "an executable is launched twice"
    return by_executable


@pytest.fixture(scope="module")
def entry_points() -> set[str]:
    setup_tree = ast.parse((REPO / "setup.py").read_text())
    (setup_call,) = _calls(setup_tree, {"setup"})
    scripts = ast.literal_eval(_keyword(setup_call, "entry_points"))["console_scripts"]
    return {spec.split("=")[0].strip() for spec in scripts}


def test_launch_file_compiles():
    compile(LAUNCH_FILE.read_text(), str(LAUNCH_FILE), "exec")


def test_launch_file_defines_generate_launch_description(launch_tree):
    names = {n.name for n in launch_tree.body if isinstance(n, ast.FunctionDef)}
    assert "generate_launch_description" in names


def test_every_launched_executable_is_an_entry_point_of_this_package(node_calls, entry_points):
    for executable, call in node_calls.items():
        assert ast.literal_eval(_keyword(call, "package")) == PACKAGE, executable
        assert executable in entry_points, f"{executable} is not a console script in setup.py"


def test_every_node_executable_is_launched(node_calls, entry_points):
    assert set(node_calls) == {e for e in entry_points if e.endswith("_node")}


def test_clock_consumers_use_sim_time_and_the_clock_source_does_not(node_calls):
    for executable, call in node_calls.items():
        params = _keyword(call, "parameters")
        overrides = {}
        for element in params.elts if params is not None else []:
            if isinstance(element, ast.Dict):
                overrides.update(ast.literal_eval(element))
        assert overrides.get("use_sim_time", False) is (executable != CLOCK_SOURCE), executable


def _share_relative_paths(tree: ast.AST) -> list[str]:
    """Paths joined onto this package's share directory, e.g. 'config/conveyor_twin.yaml'."""
    paths = []
    for call in _calls(tree, {"join", "PathJoinSubstitution"}):
        parts = call.args[0].elts if call.args and isinstance(call.args[0], ast.List) else call.args
        if not parts or not isinstance(parts[0], ast.Call) or _name(parts[0].func) not in SHARE_DIR_CALLS:
            continue
        assert [ast.literal_eval(a) for a in parts[0].args] == [PACKAGE]
        paths.append("/".join(ast.literal_eval(p) for p in parts[1:]))
    return paths


def test_every_file_the_launch_file_names_exists_in_the_repo(launch_tree):
    paths = _share_relative_paths(launch_tree)
    assert paths, "the launch file names no file of the package (the shipped parameters are expected)"
    for rel in paths:
        assert (REPO / rel).is_file(), f"{rel} (share/{PACKAGE}/{rel} once installed) is not in the repo"
    # A file named any other way would escape the check above.
    named = {n.value for n in ast.walk(launch_tree)
             if isinstance(n, ast.Constant) and isinstance(n.value, str) and n.value.endswith(FILE_SUFFIXES)}
    assert named <= {Path(p).name for p in paths}, f"file names not joined onto the share directory: {named}"
