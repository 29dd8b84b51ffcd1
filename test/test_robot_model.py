# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""URDF / xacro loading: every geometry kind, mimic and fixed joints, prefixes, and clear errors."""

from __future__ import annotations

import math
import textwrap

import numpy as np
import pytest
import pytorch_kinematics as pk
import torch
import trimesh
from lxml import etree

from rgbd_human_ssm.core.kinematics import RobotKinematics, build_chain
from rgbd_human_ssm.core.robot_model import URDFError, load_robot_model
from rgbd_human_ssm.core.transforms import transform_points

from conftest import URDF_DIR

pytestmark = pytest.mark.unit


def two_link_urdf(collision_a: str, collision_b: str = "", extra: str = "") -> str:
    """A 2-DoF arm: base -> j1 (revolute z) -> link_a -> j2 (revolute y, 0.5 m up) -> link_b."""
    return textwrap.dedent(
        f"""\
        <robot name="test_arm">
          <link name="base"/>
          <joint name="j1" type="revolute">
            <parent link="base"/><child link="link_a"/>
            <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 0 1"/>
            <limit lower="-3" upper="3" velocity="2" effort="1"/>
          </joint>
          <link name="link_a">{collision_a}</link>
          <joint name="j2" type="revolute">
            <parent link="link_a"/><child link="link_b"/>
            <origin xyz="0 0 0.5" rpy="0 0 0"/><axis xyz="0 1 0"/>
            <limit lower="-2" upper="2" velocity="2" effort="1"/>
          </joint>
          <link name="link_b">{collision_b}</link>
          {extra}
        </robot>
        """
    )


def test_shipped_robots_load():
    ur = load_robot_model(URDF_DIR / "ur5e.urdf")
    assert ur.actuated_joint_names == (
        "shoulder_pan_joint",
        "shoulder_lift_joint",
        "elbow_joint",
        "wrist_1_joint",
        "wrist_2_joint",
        "wrist_3_joint",
    )
    assert ur.root_link == "base_link"
    assert {"base_link", "base", "tool0"} <= set(ur.links)
    assert ur.joint("elbow_joint").upper == pytest.approx(math.pi)
    assert ur.velocity_limits() == pytest.approx([math.pi] * 6)
    indy = load_robot_model(URDF_DIR / "indy_rp2.urdf")
    assert len(indy.actuated_joint_names) == 7 and indy.root_link == "link0"


def test_primitives_and_several_collisions_per_link():
    coll = """
      <collision name="c_box"><origin xyz="0 0 0.25"/><geometry><box size="0.1 0.2 0.5"/></geometry></collision>
      <collision><origin xyz="0 0 0.5"/><geometry><sphere radius="0.08"/></geometry></collision>
      <collision><geometry><cylinder radius="0.05" length="0.3"/></geometry></collision>"""
    capsule = '<collision name="cap"><geometry><capsule radius="0.04" length="0.2"/></geometry></collision>'
    m = load_robot_model(robot_description=two_link_urdf(coll, capsule))
    kinds = [(s.link, s.name, s.kind) for s in m.collision_shapes]
    assert kinds == [
        ("link_a", "c_box", "box"),
        ("link_a", "link_a/1", "sphere"),
        ("link_a", "link_a/2", "cylinder"),
        ("link_b", "cap", "capsule"),
    ]
    assert [s.index for s in m.collision_shapes] == [0, 1, 2, 3]
    assert m.collision_shapes[0].size == pytest.approx([0.1, 0.2, 0.5])
    assert m.collision_shapes[3].radius == 0.04 and m.collision_shapes[3].length == 0.2
    # poses: at q = (pi/2, 0) the box centre is at (0, 0, 0.1 + 0.25) rotated about z (stays on the axis)
    kin = RobotKinematics(m)
    T = kin.shape_transforms([math.pi / 2, 0.0])
    assert T[0][:3, 3] == pytest.approx([0, 0, 0.35], abs=1e-7)
    assert T[0][:3, 0] == pytest.approx([0, 1, 0], abs=1e-7)  # x axis turned to y
    # capsule at link_b's origin: (0, 0, 0.6)
    assert T[3][:3, 3] == pytest.approx([0, 0, 0.6], abs=1e-7)


@pytest.mark.parametrize("ext", ["stl", "obj", "dae"])
def test_mesh_collision_loads_and_poses(tmp_path, ext):
    mesh = trimesh.creation.box(extents=[0.1, 0.2, 0.3])
    mesh.apply_translation([0.0, 0.0, 0.15])
    (tmp_path / "meshes").mkdir()
    mesh.export(tmp_path / "meshes" / f"part.{ext}")
    coll_b = f"""<collision><origin xyz="0.2 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/part.{ext}" scale="2 2 2"/></geometry></collision>"""
    path = tmp_path / "arm.urdf"
    path.write_text(two_link_urdf("", coll_b))
    m = load_robot_model(path)
    (shape,) = m.collision_shapes
    assert shape.kind == "mesh" and shape.faces.shape[0] == 12
    lo, hi = shape.vertices.min(0), shape.vertices.max(0)
    assert lo == pytest.approx([-0.1, -0.2, 0.0], abs=1e-6) and hi == pytest.approx([0.1, 0.2, 0.6], abs=1e-6)
    # pose with j2 = 90 deg about y: the mesh's local +z maps to world +x, its offset (0.2, 0, 0) to -z
    T = RobotKinematics(m).shape_transforms([0.0, math.pi / 2])[0]
    world = transform_points(T, shape.vertices)
    expected_origin = np.array([0.0, 0.0, 0.6]) + np.array([0.0, 0.0, -0.2])
    assert T[:3, 3] == pytest.approx(expected_origin, abs=1e-6)
    assert world[:, 0].max() == pytest.approx(0.6, abs=1e-6)  # the mesh's top (z=0.6) now along +x


def test_package_uri_meshes_resolve_through_search_paths(tmp_path):
    pkg = tmp_path / "my_robot_description" / "meshes"
    pkg.mkdir(parents=True)
    trimesh.creation.icosphere(radius=0.1).export(pkg / "ball.stl")
    urdf = two_link_urdf(
        '<collision><geometry><mesh filename="package://my_robot_description/meshes/ball.stl"/></geometry></collision>'
    )
    m = load_robot_model(robot_description=urdf, mesh_search_paths=[str(tmp_path)])
    assert m.collision_shapes[0].kind == "mesh"
    with pytest.raises(URDFError, match=r"mesh 'package://my_robot_description/meshes/ball.stl' not found"):
        load_robot_model(robot_description=urdf)


def test_fixed_and_mimic_joints():
    extra = """
      <joint name="finger_joint" type="prismatic">
        <parent link="link_b"/><child link="finger"/><origin xyz="0 0 0.2"/><axis xyz="1 0 0"/>
        <limit lower="0" upper="0.04" velocity="0.1" effort="1"/>
      </joint>
      <link name="finger"><collision><geometry><box size="0.01 0.01 0.05"/></geometry></collision></link>
      <joint name="finger_mimic" type="prismatic">
        <parent link="link_b"/><child link="finger2"/><origin xyz="0 0 0.2"/><axis xyz="1 0 0"/>
        <limit lower="-0.04" upper="0" velocity="0.1" effort="1"/>
        <mimic joint="finger_joint" multiplier="-1" offset="0"/>
      </joint>
      <link name="finger2"><collision><geometry><box size="0.01 0.01 0.05"/></geometry></collision></link>
      <joint name="tool_fixed" type="fixed">
        <parent link="link_b"/><child link="tool"/><origin xyz="0 0 0.3" rpy="0 0 1.5707963267948966"/>
      </joint>
      <link name="tool"/>"""
    m = load_robot_model(robot_description=two_link_urdf("", "", extra))
    assert m.actuated_joint_names == ("j1", "j2", "finger_joint")  # the mimic joint is derived
    T = RobotKinematics(m).link_transforms([0.0, 0.0, 0.03])
    li = {n: i for i, n in enumerate(m.links)}
    assert T[li["finger"]][:3, 3] == pytest.approx([0.03, 0, 0.8], abs=1e-7)
    assert T[li["finger2"]][:3, 3] == pytest.approx([-0.03, 0, 0.8], abs=1e-7)
    assert T[li["tool"]][:3, 3] == pytest.approx([0, 0, 0.9], abs=1e-7)


def test_chained_mimic_joints():
    """A mimic of a mimic: c = 2 * b + 0.1 and b = -a + 0.2, so c = -2 a + 0.5."""
    extra = """
      <joint name="jm1" type="prismatic"><parent link="link_b"/><child link="m1"/><axis xyz="1 0 0"/>
        <limit lower="-5" upper="5" velocity="1" effort="1"/><mimic joint="j2" multiplier="-1" offset="0.2"/>
      </joint>
      <link name="m1"/>
      <joint name="jm2" type="prismatic"><parent link="m1"/><child link="m2"/><axis xyz="1 0 0"/>
        <limit lower="-5" upper="5" velocity="1" effort="1"/><mimic joint="jm1" multiplier="2" offset="0.1"/>
      </joint>
      <link name="m2"/>"""
    m = load_robot_model(robot_description=two_link_urdf("", "", extra))
    assert m.actuated_joint_names == ("j1", "j2")
    a = 0.3
    T = RobotKinematics(m).link_transforms([0.0, a])
    li = {n: i for i, n in enumerate(m.links)}
    # j2 turns about y by a: the prismatic x axes of m1/m2 are link_b's x axis
    x_axis = T[li["link_b"]][:3, 0]
    rel1 = T[li["m1"]][:3, 3] - T[li["link_b"]][:3, 3]
    rel2 = T[li["m2"]][:3, 3] - T[li["m1"]][:3, 3]
    assert rel1 == pytest.approx((-a + 0.2) * x_axis, abs=1e-7)
    assert rel2 == pytest.approx((-2 * a + 0.5) * x_axis, abs=1e-7)


def test_prefix_renames_links_and_joints():
    m = load_robot_model(URDF_DIR / "ur5e.urdf", prefix="left_")
    assert m.actuated_joint_names[0] == "left_shoulder_pan_joint"
    assert m.root_link == "left_base_link"
    assert all(s.link.startswith("left_") for s in m.collision_shapes)
    assert 'name="left_tool0"' in m.urdf_xml


def test_urdf_with_prefixed_names_and_description_string():
    text = (URDF_DIR / "ur5e.urdf").read_text()
    m = load_robot_model(robot_description=text)
    assert m.source == "<robot_description>" and len(m.collision_shapes) == 9
    # re-parsing the published description gives the same shape order (the order contract)
    again = load_robot_model(robot_description=m.urdf_xml)
    assert [(s.link, s.name) for s in again.collision_shapes] == [(s.link, s.name) for s in m.collision_shapes]


def test_xacro_is_expanded_with_arguments(tmp_path):
    xacro_text = textwrap.dedent(
        """\
        <?xml version="1.0"?>
        <robot name="xarm" xmlns:xacro="http://www.ros.org/wiki/xacro">
          <xacro:arg name="prefix" default=""/>
          <xacro:property name="r" value="0.05"/>
          <xacro:macro name="seg" params="name parent">
            <joint name="$(arg prefix)${name}_joint" type="continuous">
              <parent link="$(arg prefix)${parent}"/><child link="$(arg prefix)${name}"/>
              <origin xyz="0 0 0.3"/><axis xyz="0 0 1"/>
            </joint>
            <link name="$(arg prefix)${name}">
              <collision><geometry><cylinder radius="${r}" length="0.3"/></geometry></collision>
            </link>
          </xacro:macro>
          <link name="$(arg prefix)root"/>
          <xacro:seg name="a" parent="root"/>
          <xacro:seg name="b" parent="a"/>
        </robot>
        """
    )
    path = tmp_path / "xarm.urdf.xacro"
    path.write_text(xacro_text)
    m = load_robot_model(path, xacro_args=["prefix:=r1_"])
    assert m.actuated_joint_names == ("r1_a_joint", "r1_b_joint")
    assert m.joint("r1_a_joint").type == "continuous" and m.joint("r1_a_joint").upper == math.inf
    assert m.collision_shapes[0].radius == 0.05


def _broken_cases():
    ok_joint = """<joint name="j" type="revolute"><parent link="a"/><child link="b"/>
        <limit lower="-1" upper="1" velocity="1" effort="1"/></joint>"""
    yield "not xml", "<robot name='x'><link name='a'>", "not valid XML"
    yield "root", "<model name='x'/>", "expected <robot>"
    yield "no links", "<robot name='x'/>", "has no links"
    yield "dup link", "<robot name='x'><link name='a'/><link name='a'/></robot>", "link 'a' is defined twice"
    yield (
        "missing parent",
        "<robot name='x'><link name='b'/>" + ok_joint + "</robot>",
        "joint 'j' names parent link 'a', which does not exist",
    )
    yield (
        "two roots",
        "<robot name='x'><link name='a'/><link name='b'/><link name='c'/>" + ok_joint + "</robot>",
        "2 root links",
    )
    yield (
        "cycle",
        "<robot name='x'><link name='a'/><link name='b'/>"
        + ok_joint
        + "<joint name='k' type='fixed'><parent link='b'/><child link='a'/></joint></robot>",
        "cycle",
    )
    yield (
        "no limit",
        "<robot name='x'><link name='a'/><link name='b'/><joint name='j' type='revolute'>"
        "<parent link='a'/><child link='b'/></joint></robot>",
        "joint 'j': a revolute joint needs a <limit>",
    )
    yield (
        "floating",
        "<robot name='x'><link name='a'/><link name='b'/><joint name='j' type='floating'>"
        "<parent link='a'/><child link='b'/></joint></robot>",
        "joint type 'floating' is not supported",
    )
    yield (
        "bad origin",
        "<robot name='x'><link name='a'><collision><origin xyz='0 0'/><geometry><sphere radius='1'/></geometry>"
        "</collision></link></robot>",
        "expected 3 numbers",
    )
    yield (
        "negative radius",
        "<robot name='x'><link name='a'><collision><geometry><sphere radius='-1'/></geometry></collision>"
        "</link></robot>",
        "radius must be positive",
    )
    yield (
        "no geometry",
        "<robot name='x'><link name='a'><collision/></link></robot>",
        "missing <geometry>",
    )
    yield (
        "missing mesh",
        "<robot name='x'><link name='a'><collision><geometry><mesh filename='nowhere.stl'/></geometry></collision>"
        "</link></robot>",
        "mesh 'nowhere.stl' not found",
    )
    yield (
        "limits inverted",
        "<robot name='x'><link name='a'/><link name='b'/><joint name='j' type='revolute'><parent link='a'/>"
        "<child link='b'/><limit lower='1' upper='-1' velocity='1' effort='1'/></joint></robot>",
        "lower 1.0 is above upper -1.0",
    )
    yield (
        "mimic unknown",
        "<robot name='x'><link name='a'/><link name='b'/><joint name='j' type='continuous'><parent link='a'/>"
        "<child link='b'/><mimic joint='ghost'/></joint></robot>",
        "mimics 'ghost'",
    )


@pytest.mark.parametrize(("case", "xml", "message"), list(_broken_cases()), ids=[c[0] for c in _broken_cases()])
def test_broken_urdf_gives_one_clear_error(case, xml, message):
    with pytest.raises(URDFError) as info:
        load_robot_model(robot_description=xml)
    assert message in str(info.value), str(info.value)


def test_bad_sources():
    with pytest.raises(URDFError, match="no such URDF file"):
        load_robot_model("/nonexistent/robot.urdf")
    with pytest.raises(URDFError, match="exactly one of urdf_path and robot_description"):
        load_robot_model()
    with pytest.raises(URDFError, match="got both"):
        load_robot_model(URDF_DIR / "ur5e.urdf", "<robot/>")


def test_broken_xacro(tmp_path):
    path = tmp_path / "bad.xacro"
    path.write_text('<robot xmlns:xacro="http://www.ros.org/wiki/xacro" name="x"><xacro:undefined_macro/></robot>')
    with pytest.raises(URDFError, match="xacro expansion failed"):
        load_robot_model(path)
    with pytest.raises(URDFError, match="not of the form name:=value"):
        load_robot_model(path, xacro_args=["prefix=oops"])


def test_package_uri_for_this_package():
    m = load_robot_model("package://rgbd_human_ssm/urdf/indy_rp2.urdf")
    assert m.name == "indy_rp2"


@pytest.mark.parametrize("urdf", ["ur5e.urdf", "indy_rp2.urdf"])
def test_the_chain_from_the_model_agrees_with_pytorch_kinematics_reading_the_text(urdf):
    """The kinematics build their chain from the parsed model (the URDF is read once); pytorch-kinematics'
    own URDF reader, given the same text without geometry, gives the same frames, joints and poses (to its
    float32 origins: ~1e-7 m)."""
    text = (URDF_DIR / urdf).read_text()
    model = load_robot_model(robot_description=text)
    root = etree.fromstring(text.encode())
    for link in root.findall("link"):
        for el in link.findall("visual") + link.findall("collision"):
            link.remove(el)
    theirs = pk.build_chain_from_urdf(etree.tostring(root, encoding="unicode")).to(dtype=torch.float64)
    ours = build_chain(model)
    assert ours.get_joint_parameter_names() == theirs.get_joint_parameter_names() == list(model.actuated_joint_names)
    assert ours.get_frame_names(exclude_fixed=False) == theirs.get_frame_names(exclude_fixed=False)
    lo, hi = model.limits()
    q = torch.as_tensor(np.random.default_rng(5).uniform(lo, hi, size=(50, len(lo))))
    a, b = ours.forward_kinematics_tensor(q), theirs.forward_kinematics_tensor(q)
    assert a.dtype == torch.float64 and float((a - b).abs().max()) < 1e-6


def test_a_robot_of_one_link_has_kinematics():
    """No joints (a fixed fixture as the robot): no joint positions, the shapes where the URDF puts them."""
    m = load_robot_model(
        robot_description='<robot name="post"><link name="base"><collision><origin xyz="0 0 0.5"/>'
        '<geometry><cylinder radius="0.1" length="1"/></geometry></collision></link></robot>'
    )
    kin = RobotKinematics(m)
    assert kin.n_joints == 0 and m.actuated_joint_names == ()
    T = kin.shape_transforms(np.zeros(0))
    assert T.shape == (1, 4, 4) and T[0] == pytest.approx(m.collision_shapes[0].origin)
