# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""ament_python package: ``colcon build`` on a ROS install, ``pip install .`` elsewhere.

``install_requires`` holds every runtime dependency the code imports, as a range: from the tested release
(requirements.txt pins it exactly) up to the next major release (the next minor one for 0.x releases), so that
``pip install .`` gives a package whose nodes run (test/test_install.py checks it in a fresh venv). colcon's
ament_python build does not install them: on a ROS install they come from rosdep (package.xml) and pip.

Not here: mediapipe 0.10.14 (mesh_recovery's pose network) goes in with ``pip install --no-deps
mediapipe==0.10.14`` after ``pip install .`` (requirements-nodeps.txt says why: pip cannot install it, nor an
extra holding it, without its declared jax, jaxlib and opencv-contrib-python); its real runtime dependencies
are below. torch: install ``torch==2.13.0`` (the CPU wheel) first; an unpinned torch pulls a CUDA build of GBs.
"""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "rgbd_human_ssm"

INSTALL_REQUIRES = [
    # ROS 2 Jazzy from PyPI (no ROS install needed); fastrtps: the RMW implementation rclpy runs on
    "ros-jazzy-rclpy[fastrtps]>=7.1,<8",
    "ros-jazzy-common-interfaces>=5.3,<6",
    "torch>=2.13,<3",
    "numpy>=2.4,<3",
    "scipy>=1.17,<2",
    "lxml>=6.2,<7",
    "PyYAML>=6.0,<7",
    "trimesh>=5.2,<6",
    "embreex>=4.4,<5",  # trimesh.ray.ray_pyembree (render, the robot's depth pixels)
    "pytorch-kinematics>=0.10,<0.11",
    "python-fcl>=0.7.0.11,<0.8",
    "numba>=0.68,<0.69",  # the separation monitor's broad phase
    "rosbags>=0.11,<0.12",
    'backports.zstd>=1.9,<2; python_version < "3.14"',  # bag_io (compression.zstd from Python 3.14)
    "xacro>=2.1,<3",
    "opencv-python-headless>=5.1,<6",
    "anny>=0.6.2,<0.7",  # the body model (Apache-2.0, its data in the wheel)
    # the TFLite runtime that runs BlazePose's detector and landmark models (shipped in mediapipe) per person
    "ai-edge-litert>=2.3,<3",
    # mediapipe 0.10.14's runtime dependencies, as it declares them (mediapipe itself: see above)
    "absl-py",
    "attrs>=19.1.0",
    "flatbuffers>=2.0",
    "protobuf>=4.25.3,<5",
    "matplotlib>=3.11,<4",  # the reports' figures (and mediapipe's drawing utilities)
    "plotly>=7.2,<8",  # the report's interactive 3D view
    "tqdm>=4.70,<5",
    "psutil>=7.1,<8",
]

# Optional runtime features, ``pip install '.[NAME]'`` (pinned in requirements-optional.txt).
EXTRAS_REQUIRE = {
    "smpl": ["smplx>=0.1.28,<0.2"],  # SMPL as the body model, with model files the user supplies
    "foxglove": ["foxglove-sdk>=0.30.3,<0.31"],  # the Foxglove bridge node (a 3D view without RViz)
}

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(include=[PACKAGE, f"{PACKAGE}.*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/launch", glob("launch/*.launch.py")),
        (
            f"share/{PACKAGE}/config",
            glob("config/*.yaml") + glob("config/*.rviz") + glob("config/*.xml") + glob("config/*.json"),
        ),
        (f"share/{PACKAGE}/config/sros2", glob("config/sros2/*.xml")),
        (f"share/{PACKAGE}/urdf", glob("urdf/*.urdf") + glob("urdf/*.xacro")),
    ],
    install_requires=INSTALL_REQUIRES,
    extras_require=EXTRAS_REQUIRE,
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
            f"foxglove_bridge = {PACKAGE}.nodes.foxglove_bridge_node:main",
            f"ssm_bridge = {PACKAGE}.nodes.ssm_bridge_node:main",
            f"rgbd-ssm = {PACKAGE}.cli:main",
        ],
    },
)
