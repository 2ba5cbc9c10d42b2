"""The whole twin on a ROS 2 install: simulation, drive, analysis and visualisation nodes.

    ros2 launch conveyor_twin twin.launch.py [params_file:=FILE] [namespace:=NS]
        [use_viz:=true|false] [rerun_mode:=auto|spawn|serve|connect[=URL]|save=PATH|off]

sim_node publishes /clock; the other nodes run on that simulation time. With a namespace every
node runs in it and the clock is remapped to NS/clock for all of them, so that several twins on
one domain keep their own time (as `conveyor-twin up --namespace NS`). A params file is read by
rclpy's rules: a `sim_node:` section is the root sim_node only, `/**/sim_node:` any namespace.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue


def _clock_remap(context):
    """/clock -> NS/clock in a namespace; the root twin keeps /clock."""
    namespace = LaunchConfiguration("namespace").perform(context).strip("/")
    return [("/clock", f"/{namespace}/clock")] if namespace else []


def _nodes(context):
    params_file = LaunchConfiguration("params_file")
    remappings = _clock_remap(context)
    sim_time = {"use_sim_time": True}

    def node(executable, parameters, **extra):
        return Node(
            package="conveyor_twin",
            executable=executable,
            output="screen",
            namespace=LaunchConfiguration("namespace"),
            parameters=[params_file, *parameters],
            remappings=remappings,
            **extra,
        )

    # rerun_mode as a string as it is: YAML would read a bare 'off' as false
    rerun_mode = ParameterValue(LaunchConfiguration("rerun_mode"), value_type=str)
    return [
        node("sim_node", []),  # the clock source: not on simulation time
        node("drive_node", [sim_time]),
        node("analysis_node", [sim_time]),
        node(
            "viz_node",
            [sim_time, {"rerun_mode": rerun_mode}],
            condition=IfCondition(LaunchConfiguration("use_viz")),
        ),
    ]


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
