<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>conveyor_twin</name>
  <version>0.1.0</version>
  <description>Digital twin of a self-attuned two-mass vibratory conveyor driven by two unbalanced vibrators: 46-DOF physics, VFD drive, vibration analysis and Rerun visualisation.</description>
  <maintainer email="conveyor_twin@example.com">conveyor_twin maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-distributed</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <!-- pip-only (no Debian package): rosdep keys of the rosdistro pip convention -->
  <exec_depend>python3-rerun-sdk-pip</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>
  <!-- Debian's python3-pymodbus predates the 3.x server API the drive uses -->
  <exec_depend>python3-pymodbus-pip</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-psutil</test_depend>
  <test_depend>python3-sympy</test_depend>
  <test_depend>python3-mcap-ros2-support-pip</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
