"""The whole twin on a ROS 2 install: simulation, drive, analysis and visualisation nodes.

    ros2 launch conveyor_twin twin.launch.py [params_file:=/path/to/params.yaml]

sim_node publishes /clock; the other nodes run on that simulation time.
"""
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def generate_launch_description():
    shipped_params = os.path.join(get_package_share_directory('conveyor_twin'), 'config', 'conveyor_twin.yaml')
    params_file = LaunchConfiguration('params_file')
    return LaunchDescription([
        DeclareLaunchArgument('params_file', default_value=shipped_params,
                              description='ROS 2 parameters file with one section per node name'),
        Node(package='conveyor_twin', executable='sim_node', output='screen',
             parameters=[params_file]),
        Node(package='conveyor_twin', executable='drive_node', output='screen',
             parameters=[params_file, {'use_sim_time': True}]),
        Node(package='conveyor_twin', executable='analysis_node', output='screen',
             parameters=[params_file, {'use_sim_time': True}]),
        Node(package='conveyor_twin', executable='viz_node', output='screen',
             parameters=[params_file, {'use_sim_time': True}]),
    ])
