"""Parameter specs, the shipped file and the one validator."""

import math

import pytest

from conveyor_twin.errors import ConfigError
from conveyor_twin.params.sim import SIM_PARAMS
from conveyor_twin.params.spec import (
    default_params_path,
    load_node_params,
    load_params_file,
    validate,
)


def test_shipped_file_holds_every_table_1_value_and_validates():
    values = load_params_file(default_params_path(), "sim_node")
    assert {s.name for s in SIM_PARAMS} <= set(values)  # every sim parameter is in the file
    table1 = {
        "trough_mass_kg": 28.0,
        "eliminator_mass_kg": 26.0,
        "eliminator_stiffness_n_m": 320002.0,
        "suspension_stiffness_x_n_m": 71040.0,
        "suspension_stiffness_y_n_m": 71040.0,
        "trough_inertia_kg_m2": 2.56,
        "eliminator_inertia_kg_m2": 0.9,
        "contact_stiffness_n_m": 1.0e8,
        "restitution_coefficient": 0.13,
        "friction_coefficient": 0.4,
        "breakdown_torque_n_m": 5.0,
        "bearing_damping_1_n_m_s": 0.0009,
        "unbalance_mass_40n_kg": 0.0415,
        "unbalance_mass_80n_kg": 0.083,
        "suspension_damping_x_speed_product_n_per_m": 1582.0,
        "eliminator_damping_speed_product_n_per_m": 298.0,
    }
    for name, value in table1.items():
        assert values[name] == value, name
    load_node_params(SIM_PARAMS, "sim_node")


@pytest.mark.parametrize(
    "name, value, fragment",
    [
        ("feed_mass_kg", -1.0, "below the minimum"),
        ("feed_mass_kg", math.nan, "not finite"),
        ("feed_mass_kg", 2, "must be a double (write 2.0, not 2)"),
        ("excitation_n", 60, "allowed: one of 40, 80"),
        ("integrator", "euler", "allowed: one of 'multirate', 'monolithic'"),
        ("eliminator_stop_enabled", 1, "must be true or false"),
        ("no_such_parameter", 1.0, "unknown parameter 'no_such_parameter'"),
    ],
)
def test_bad_values_are_refused_naming_parameter_value_and_what_is_allowed(name, value, fragment):
    with pytest.raises(ConfigError) as exc:
        validate(SIM_PARAMS, {name: value})
    message = str(exc.value)
    assert fragment in message and "\n" not in message


def test_a_section_without_ros__parameters_is_refused(tmp_path):
    f = tmp_path / "p.yaml"
    f.write_text("sim_node:\n  feed_mass_kg: 1.0\n")
    with pytest.raises(ConfigError, match="ros__parameters"):
        load_params_file(f, "sim_node")


RCL_RULES_FILE = """\
/**:
  ros__parameters:
    feed_mass_kg: 2.0
    accel_time_s: 3.0
/**/sim_node:
  ros__parameters:
    excitation_n: 80
sim_node:
  ros__parameters:
    real_time_factor: 0.5
/line2/sim_node:
  ros__parameters:
    feed_mass_kg: 3.0
/*/sim_node:
  ros__parameters:
    chunk_duration_s: 0.02
line3:
  sim_node:
    ros__parameters:
      feed_mass_kg: 4.0
"""


@pytest.mark.parametrize("namespace", ["", "/line2", "/line3", "/a/b"])
def test_a_file_gives_each_node_what_rclpy_gives_it(tmp_path, namespace):
    import rclpy
    from rclpy.node import Node

    path = tmp_path / "p.yaml"
    path.write_text(RCL_RULES_FILE)
    ours = load_params_file(path, "sim_node", namespace)
    context = rclpy.Context()
    rclpy.init(args=["p", "--ros-args", "--params-file", str(path)], context=context)
    try:
        node = Node("sim_node", namespace=namespace or "/", context=context)
        theirs = {k: p.value for k, p in node._parameter_overrides.items() if k != "accel_time_s"}
        node.destroy_node()
    finally:
        rclpy.shutdown(context=context)
    assert ours == theirs  # accel_time_s (/**) is drive_node's: not sim_node's business
    assert ours["feed_mass_kg"] == {"": 2.0, "/line2": 3.0, "/line3": 4.0, "/a/b": 2.0}[namespace]


@pytest.mark.parametrize(
    "text, message",
    [
        (
            "drive_nod:\n  ros__parameters:\n    max_frequency_hz: 10.0\n",
            "p.yaml: unknown node section 'drive_nod'; known nodes: analysis_node, drive_node, "
            "sim_node, viz_node",
        ),
        (
            "/**/drive_node:\n  ros__parameters:\n    max_frequency: 10.0\n",
            # the one close name, not the node's whole list
            "p.yaml: unknown parameter 'max_frequency' in section '/**/drive_node'; did you mean "
            "'max_frequency_hz'?",
        ),
        (
            "/**:\n  ros__parameters:\n    no_such_parameter_kg: 1.0\n",
            "p.yaml: unknown parameter 'no_such_parameter_kg' in section '/**'; known: ",
        ),
    ],
)
def test_an_unknown_section_or_parameter_in_a_file_is_one_line_naming_it(tmp_path, text, message):
    path = tmp_path / "p.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError) as exc:
        load_params_file(path, "sim_node")
    assert str(exc.value).startswith(message) and "\n" not in str(exc.value)


def test_a_file_for_one_twin_must_reach_a_node_of_that_twin(tmp_path):
    from conveyor_twin.params.twin import check_twin_file

    path = tmp_path / "p.yaml"
    path.write_text("drive_node:\n  ros__parameters:\n    max_frequency_hz: 10.0\n")
    check_twin_file(path, "", ["sim_node", "drive_node"])
    with pytest.raises(
        ConfigError,
        match=r"section 'drive_node' applies to no node of this twin "
        r"\(/line2/sim_node, /line2/drive_node\)",
    ):
        check_twin_file(path, "/line2", ["sim_node", "drive_node"])
    path.write_text("/**/drive_node:\n  ros__parameters:\n    max_frequency_hz: 2000.0\n")
    with pytest.raises(
        ConfigError, match=r"p.yaml: drive_node: parameter 'max_frequency_hz' = 2000.0 is above"
    ):
        check_twin_file(path, "/line2", ["sim_node", "drive_node"])
