"""The layer rules of docs/architecture.md, read from the imports of every module (ast)."""

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "conveyor_twin"

#: layer -> the package's layers it may import (itself always); outside the package only ROS
#: and the ROS-side layers are restricted (below)
ALLOWED = {
    "errors": set(),
    # process helpers of the OS, below every layer
    "lifetime": set(),
    "process_exit": set(),
    "output_files": {"errors"},
    "log_throttle": set(),
    "tcp_ports": set(),
    "params": {"errors"},
    "physics": {"errors", "params"},
    "drive": {"errors", "params", "log_throttle", "tcp_ports"},
    "analysis": {"errors", "params"},
    "sweep": {
        "errors",
        "params",
        "physics",
        "analysis",
        "lifetime",
        "process_exit",
        "output_files",
    },
    "runner": {"errors", "params", "physics", "drive", "analysis", "watchdog", "output_files"},
    "watchdog": {"errors", "params", "physics"},
    "recording": {"errors"},
}
#: the ROS-free core never imports these, not even inside a function
ROS = (
    "rclpy",
    "rosidl_runtime_py",
    "launch",
    "launch_ros",
    "rosgraph_msgs",
    "std_msgs",
    "std_srvs",
    "sensor_msgs",
    "geometry_msgs",
    "diagnostic_msgs",
)


def _layer(path: Path) -> str:
    rel = path.relative_to(PACKAGE)
    return rel.parts[0].removesuffix(".py")


def _imports(path: Path) -> list[tuple[int, str]]:
    """(line, module) of every import of ``path``, at any depth, relative ones resolved."""
    tree = ast.parse(path.read_text(), str(path))
    package = ["conveyor_twin", *path.relative_to(PACKAGE).parent.parts]
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = ".".join(package[: len(package) - node.level + 1])
                module = f"{base}.{node.module}" if node.module else base
            else:
                module = node.module
            out.append((node.lineno, module))
    return out


def _modules(layer: str) -> list[Path]:
    if (PACKAGE / f"{layer}.py").is_file():
        return [PACKAGE / f"{layer}.py"]
    return sorted((PACKAGE / layer).rglob("*.py"))


@pytest.mark.parametrize("layer", sorted(ALLOWED))
def test_a_core_layer_imports_only_the_layers_below_it_and_nothing_of_ros(layer):
    modules = _modules(layer)
    assert modules, layer
    bad = []
    for path in modules:
        for line, module in _imports(path):
            top = module.split(".")[0]
            if top in ROS:
                bad.append(f"{path.relative_to(PACKAGE)}:{line} imports {module} (ROS)")
            if top == "conveyor_twin":
                target = module.split(".")[1] if "." in module else ""
                if target != layer and target not in ALLOWED[layer]:
                    bad.append(f"{path.relative_to(PACKAGE)}:{line} imports {module}")
    assert not bad, "\n".join(bad)


def test_the_import_scan_sees_imports_inside_functions():
    imports = [m for _, m in _imports(PACKAGE / "sweep" / "figures.py")]
    assert "matplotlib" in imports  # imported inside a function there (backend choice)
