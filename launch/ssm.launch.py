# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""The whole graph on a full ROS 2 install: camera_ingest, robot_twin, mesh_recovery, separation_monitor.

ros2 launch rgbd_human_ssm ssm.launch.py [config_dir:=...] [use_sim_time:=true] [namespace:=cell1]
    [urdf_path:=...] [camera_source:=realsense] [rviz:=true]

Each node reads ``<config_dir>/<node>.yaml`` (default: the installed config/). Remap inputs with the usual
``--ros-args -r`` on ``ros2 launch`` or by editing the Node remappings below (e.g. a driver's topics for
camera_ingest's ``topics`` source). Each node runs in its SROS2 enclave ``/rgbd_human_ssm/<node>``
(README "Security"; inert unless ROS_SECURITY_ENABLE=true). The pip-world equivalent is ``rgbd-ssm run``.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue

from launch import LaunchDescription

NODES = ("camera_ingest", "robot_twin", "mesh_recovery", "separation_monitor")


def generate_launch_description() -> LaunchDescription:
    share = get_package_share_directory("rgbd_human_ssm")
    config_dir = LaunchConfiguration("config_dir")
    sim = ParameterValue(LaunchConfiguration("use_sim_time"), value_type=bool)
    args = [
        DeclareLaunchArgument(
            "config_dir", default_value=os.path.join(share, "config"), description="<node>.yaml folder."
        ),
        DeclareLaunchArgument("use_sim_time", default_value="false", description="Run every node on /clock."),
        DeclareLaunchArgument("namespace", default_value="", description="Namespace of the graph."),
        DeclareLaunchArgument(
            "urdf_path", default_value=os.path.join(share, "urdf", "ur5e.urdf"), description="The robot."
        ),
        DeclareLaunchArgument("camera_source", default_value="realsense", description="camera_ingest source."),
        DeclareLaunchArgument("rviz", default_value="false", description="Start RViz with config/ssm.rviz."),
    ]
    overrides = {
        "robot_twin": {"urdf_path": LaunchConfiguration("urdf_path")},
        "camera_ingest": {"source": LaunchConfiguration("camera_source")},
    }
    nodes = [
        Node(
            package="rgbd_human_ssm",
            executable=name,
            name=name,
            namespace=LaunchConfiguration("namespace"),
            output="screen",
            # its SROS2 enclave (config/sros2/policy.xml); used only when ROS_SECURITY_ENABLE=true
            ros_arguments=["--enclave", f"/rgbd_human_ssm/{name}"],
            parameters=[
                PathJoinSubstitution([config_dir, f"{name}.yaml"]),
                {"use_sim_time": sim, **overrides.get(name, {})},
            ],
        )
        for name in NODES
    ]
    rviz = Node(
        package="rviz2",
        executable="rviz2",
        arguments=["-d", os.path.join(share, "config", "ssm.rviz")],
        parameters=[{"use_sim_time": sim}],
        condition=IfCondition(LaunchConfiguration("rviz")),
    )
    return LaunchDescription([*args, *nodes, rviz])
