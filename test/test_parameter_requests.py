"""A set-parameters request a node of the twin refuses is one line naming the parameter, whatever
the value's type (`ros2 param set` can send a string array for a list of doubles)."""

from array import array
from types import SimpleNamespace

import pytest

from conveyor_twin.nodes.ros_params import refusal
from conveyor_twin.params.drive import DRIVE_PARAMS

SPECS = {s.name: s for s in DRIVE_PARAMS}


@pytest.mark.parametrize(
    "value, reason",
    [
        # float('a') raised inside the node's parameter service
        (["a"], "parameter 'skip_bands_hz' = ['a'] must be a list of doubles"),
        (array("q", [40, 42]), "parameter 'skip_bands_hz' = [40, 42] must be a list of doubles"),
        (3.0, "parameter 'skip_bands_hz' = 3.0 must be a list of doubles"),
    ],
)
def test_a_list_parameter_set_to_another_type_is_refused_by_name(value, reason):
    request = [SimpleNamespace(name="skip_bands_hz", value=value)]
    assert refusal("/drive_node", SPECS, request) == reason


def test_a_list_of_doubles_as_rclpy_hands_it_over_is_taken():
    request = [SimpleNamespace(name="skip_bands_hz", value=array("d", [40.0, 42.0]))]
    assert refusal("/drive_node", SPECS, request) is None
