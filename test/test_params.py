"""Parameter specs, the shipped file and the one validator."""
import math

import pytest

from conveyor_twin.errors import ConfigError
from conveyor_twin.params.sim import SIM_PARAMS
from conveyor_twin.params.spec import default_params_path, load_node_params, load_params_file, validate


def test_shipped_file_holds_every_table_1_value_and_validates():
    values = load_params_file(default_params_path(), "sim_node")
    assert {s.name for s in SIM_PARAMS} <= set(values)  # every sim parameter is in the file
    table1 = {"trough_mass_kg": 28.0, "eliminator_mass_kg": 26.0, "eliminator_stiffness_n_m": 320002.0,
              "suspension_stiffness_x_n_m": 71040.0, "suspension_stiffness_y_n_m": 71040.0,
              "trough_inertia_kg_m2": 2.56, "eliminator_inertia_kg_m2": 0.9, "contact_stiffness_n_m": 1.0e8,
              "restitution_coefficient": 0.13, "friction_coefficient": 0.4, "breakdown_torque_n_m": 5.0,
              "bearing_damping_1_n_m_s": 0.0009, "unbalance_mass_40n_kg": 0.0415, "unbalance_mass_80n_kg": 0.083,
              "suspension_damping_x_speed_product_n_per_m": 1582.0,
              "eliminator_damping_speed_product_n_per_m": 298.0}
    for name, value in table1.items():
        assert values[name] == value, name
    load_node_params(SIM_PARAMS, "sim_node")


@pytest.mark.parametrize("name, value, fragment", [
    ("feed_mass_kg", -1.0, "below the minimum"),
    ("feed_mass_kg", math.nan, "not finite"),
    ("feed_mass_kg", 2, "must be a double (write 2.0, not 2)"),
    ("excitation_n", 60, "allowed: one of 40, 80"),
    ("integrator", "euler", "allowed: one of 'multirate', 'monolithic'"),
    ("eliminator_stop_enabled", 1, "must be true or false"),
    ("no_such_parameter", 1.0, "unknown parameter 'no_such_parameter'"),
])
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
