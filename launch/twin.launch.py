"""The whole twin on a ROS 2 install: simulation, drive, analysis and visualisation nodes.

    ros2 launch conveyor_twin twin.launch.py [params_file:=FILE] [namespace:=NS]
        [use_viz:=true|false] [rerun_mode:=auto|spawn|serve|connect[=URL]|save=PATH|off]

sim_node publishes /clock; the other nodes run on that simulation time. With a namespace every
node runs in it and the clock is remapped to NS/clock for all of them, so that several twins on
one domain keep their own time (as `conveyor-twin up --namespace NS`). A params file is read by
rclpy's rules: a `sim_node:` section is the root sim_node only, `/**/sim_node:` any namespace.
The nodes are those `conveyor-twin up` starts (conveyor_twin.cli.up_nodes.NODES).
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue

from conveyor_twin.cli.up_nodes import NODES


def _clock_remap(context):
    """/clock -> NS/clock in a namespace; the root twin keeps /clock."""
    namespace = LaunchConfiguration("namespace").perform(context).strip("/")
    return [("/clock", f"/{namespace}/clock")] if namespace else []


def _nodes(context):
    remappings = _clock_remap(context)

    def node(executable, on_sim_time):
        parameters = [LaunchConfiguration("params_file")]
        if on_sim_time:  # all but the clock source
            parameters.append({"use_sim_time": True})
        extra = {}
        if executable == "viz_node":
            # rerun_mode as a string as it is: YAML would read a bare 'off' as false
            mode = ParameterValue(LaunchConfiguration("rerun_mode"), value_type=str)
            parameters.append({"rerun_mode": mode})
            extra["condition"] = IfCondition(LaunchConfiguration("use_viz"))
        return Node(
            package="conveyor_twin",
            executable=executable,
            output="screen",
            namespace=LaunchConfiguration("namespace"),
            parameters=parameters,
            remappings=remappings,
            **extra,
        )

    return [node(executable, on_sim_time) for executable, on_sim_time in NODES]


def generate_launch_description():
    shipped_params = os.path.join(
        get_package_share_directory("conveyor_twin"), "config", "conveyor_twin.yaml"
    )
    return LaunchDescription(
        [
            DeclareLaunchArgument(
                "params_file",
                default_value=shipped_params,
                description="ROS 2 parameters file (rclpy rules: /**/sim_node for any namespace)",
            ),
            DeclareLaunchArgument(
                "namespace",
                default_value="",
                description="namespace of the twin; its clock is NS/clock (default: the root)",
            ),
            DeclareLaunchArgument(
                "use_viz", default_value="true", description="start viz_node (Rerun)"
            ),
            DeclareLaunchArgument(
                "rerun_mode",
                default_value="auto",
                description="viz_node's rerun_mode: auto, spawn, serve, connect[=URL], save=PATH, "
                "off",
            ),
            OpaqueFunction(function=_nodes),
        ]
    )
