from glob import glob

from setuptools import find_packages, setup

package_name = "conveyor_twin"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    data_files=[
        # The marker that makes `ros2 run` / `ros2 launch` find the package in an install prefix.
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config", glob("config/*.yaml") + glob("config/*.xml")),
        ("share/" + package_name + "/config/scenarios", glob("config/scenarios/*.yaml")),
        (
            "share/" + package_name + "/config/rerun_analytics_off/rerun",
            ["config/rerun_analytics_off/rerun/analytics.json"],
        ),
        ("share/" + package_name + "/launch", glob("launch/*.launch.py")),
    ],
    python_requires=">=3.10",
    # Only what every install path already has. The ROS Python packages come from the ROS install
    # (package.xml) or, outside ROS, from the 'pypi' extra: listed here, the PyPI-only wheels
    # would make the console scripts fail their requirement check on a real ROS install.
    install_requires=["setuptools"],
    extras_require={
        "pypi": [
            "ros-jazzy-rclpy[fastrtps]",
            "ros-jazzy-common-interfaces",
            "numpy",
            "numba",
            "rerun-sdk",
            "pyyaml",
            # calibration: bounded least squares and root bracketing
            "scipy",
            # `conveyor-twin sweep`: figures and parallel steady-state runs
            "matplotlib",
            "dask[distributed]",
            # drive_node's Modbus TCP server (conveyor_twin.drive.modbus_server)
            "pymodbus",
            # `conveyor-twin record`: rosbag2 bags with MCAP storage
            "rosbags",
        ],
        "test": [
            "pytest",
            # run-tests runs the suite on two workers
            "pytest-xdist",
            "sympy",
            "psutil",
            # test_packaging builds the package the way a ROS user does
            "colcon-common-extensions",
            # the Modbus tests talk to the drive with a client library independent of the server's
            "pyModbusTCP",
            # reads back the bags `record` writes, with a reader other than the writer's
            "mcap",
            "mcap-ros2-support",
            # test_lint: pycodestyle and pyflakes rules at ament's line length (ruff.toml)
            "ruff",
        ],
    },
    zip_safe=True,
    maintainer="conveyor_twin maintainers",
    maintainer_email="conveyor_twin@example.com",
    description="Digital twin of a self-attuned vibratory conveyor (ROS 2 Jazzy).",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "sim_node = conveyor_twin.nodes.sim_node:main",
            "drive_node = conveyor_twin.nodes.drive_node:main",
            "analysis_node = conveyor_twin.nodes.analysis_node:main",
            "viz_node = conveyor_twin.nodes.viz_node:main",
            "conveyor-twin = conveyor_twin.cli.main:main",
        ],
    },
)
