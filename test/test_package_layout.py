# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""The ament_python layout a colcon build and `ros2 run` rely on, and config files that match the nodes."""

from __future__ import annotations

import configparser
import re
from importlib.metadata import entry_points

import pytest
import yaml
from lxml import etree

from rgbd_human_ssm.nodes import camera_ingest_node, mesh_recovery_node, robot_twin_node, separation_monitor_node

from conftest import REPO

NODES = {
    "robot_twin": robot_twin_node,
    "camera_ingest": camera_ingest_node,
    "mesh_recovery": mesh_recovery_node,
    "separation_monitor": separation_monitor_node,
}


def test_package_xml_format3_with_dependencies():
    root = etree.parse(str(REPO / "package.xml")).getroot()
    assert root.tag == "package" and root.get("format") == "3"
    assert root.findtext("name") == "rgbd_human_ssm"
    assert root.find("export/build_type").text == "ament_python"
    exec_deps = {e.text for e in root.findall("exec_depend")}
    for dep in (
        "rclpy",
        "sensor_msgs",
        "geometry_msgs",
        "visualization_msgs",
        "diagnostic_msgs",
        "std_msgs",
        "xacro",
        "python3-numpy",
        "python3-scipy",
        "python3-lxml",
    ):
        assert dep in exec_deps, dep
    assert {e.text for e in root.findall("test_depend")} >= {"python3-pytest"}


def test_every_ros_import_is_an_exec_depend():
    exec_deps = {e.text for e in etree.parse(str(REPO / "package.xml")).getroot().findall("exec_depend")}
    pattern = re.compile(
        r"^(?:from|import) (\w+_msgs|rclpy|ament_index_python|builtin_interfaces|rcl_interfaces)", re.M
    )
    used = set()
    for path in (REPO / "rgbd_human_ssm").rglob("*.py"):
        used |= set(pattern.findall(path.read_text()))
    assert used - exec_deps == set(), f"imported but not in package.xml: {used - exec_deps}"


def test_setup_cfg_script_dirs():
    cfg = configparser.ConfigParser()
    cfg.read(REPO / "setup.cfg")
    assert cfg["develop"]["script_dir"] == "$base/lib/rgbd_human_ssm"
    assert cfg["install"]["install_scripts"] == "$base/lib/rgbd_human_ssm"
    assert (REPO / "resource" / "rgbd_human_ssm").is_file()


def test_setup_installs_share_files_and_console_scripts():
    text = (REPO / "setup.py").read_text()
    for item in ("resource_index/packages", '"package.xml"', "launch/*.launch.py", "config/*.yaml", "urdf/*.urdf"):
        assert item in text, item
    # the installed distribution's console scripts: one per node, named after it, plus rgbd-ssm
    scripts = {ep.name: ep.value for ep in entry_points(group="console_scripts") if ep.value.startswith("rgbd_")}
    for node in NODES:
        assert scripts.get(node) == f"rgbd_human_ssm.nodes.{node}_node:main", scripts
    assert scripts.get("rgbd-ssm") == "rgbd_human_ssm.cli:main"
    for folder in ("config", "urdf", "launch", "test", "bags"):
        assert (REPO / folder).is_dir(), folder


@pytest.mark.parametrize("node_name", sorted(NODES))
def test_config_yaml_matches_declared_parameters(node_name):
    """Every key of config/<node>.yaml is a declared parameter, with the default's type, and has a comment."""
    path = REPO / "config" / f"{node_name}.yaml"
    data = yaml.safe_load(path.read_text())
    assert list(data) == [node_name] and list(data[node_name]) == ["ros__parameters"]
    params = data[node_name]["ros__parameters"]
    specs = {s.name: s for s in NODES[node_name].PARAMS}
    for key, value in params.items():
        assert key in specs, f"{path.name}: {key} is not a parameter of {node_name}"
        default = specs[key].default
        assert type(value) is type(default), f"{key}: YAML {type(value).__name__}, default {type(default).__name__}"
    lines = path.read_text().splitlines()
    for i, line in enumerate(lines):
        m = re.match(r"\s{4}(\w+):", line)
        if m and m.group(1) in specs:
            j = i - 1
            while j > 0 and re.match(r"\s{4}\w+:", lines[j]):  # keys sharing one comment
                j -= 1
            assert lines[j].strip().startswith("#"), f"{path.name}: {m.group(1)} has no comment (unit, meaning)"
    # the YAML's values pass the node's own checks
    for key, value in params.items():
        assert specs[key].validate(value) is None, specs[key].validate(value)


def test_rviz_config_shows_the_graphs_topics():
    """config/ssm.rviz is valid YAML, in world, and shows topics the nodes publish."""
    import yaml

    cfg = yaml.safe_load((REPO / "config" / "ssm.rviz").read_text())
    vm = cfg["Visualization Manager"]
    assert vm["Global Options"]["Fixed Frame"] == "world"
    topics = {d["Topic"]["Value"] for d in vm["Displays"] if "Topic" in d}
    assert {"/camera/color/image_raw", "/human/markers", "/robot/markers", "/ssm/closest_points"} <= topics
    launch = (REPO / "launch" / "ssm.launch.py").read_text()
    for node in NODES:
        assert f'"{node}"' in launch
    assert "use_sim_time" in launch and "namespace" in launch and "config_dir" in launch
