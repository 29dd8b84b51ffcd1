# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""ament_python package: ``colcon build`` on a ROS install, ``pip install -e .`` elsewhere."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "rgbd_human_ssm"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(include=[PACKAGE, f"{PACKAGE}.*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/launch", glob("launch/*.launch.py")),
        (f"share/{PACKAGE}/config", glob("config/*.yaml") + glob("config/*.rviz") + glob("config/*.xml")),
        (f"share/{PACKAGE}/config/sros2", glob("config/sros2/*.xml")),
        (f"share/{PACKAGE}/urdf", glob("urdf/*.urdf") + glob("urdf/*.xacro")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="rgbd_human_ssm maintainers",
    maintainer_email="maintainers@rgbd-human-ssm.invalid",
    description="RGB-D human mesh recovery and ISO/TS 15066 speed-and-separation monitoring for ROS 2.",
    license="Apache-2.0",
    python_requires=">=3.10",
    entry_points={
        "console_scripts": [
            f"robot_twin = {PACKAGE}.nodes.robot_twin_node:main",
            f"camera_ingest = {PACKAGE}.nodes.camera_ingest_node:main",
            f"mesh_recovery = {PACKAGE}.nodes.mesh_recovery_node:main",
            f"separation_monitor = {PACKAGE}.nodes.separation_monitor_node:main",
            f"rgbd-ssm = {PACKAGE}.cli:main",
        ],
    },
)
