# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""The torch-free contracts (core/contracts.py): the body parts' wire values, the field layouts (the person
field of the multi-person clouds), the SSM states as text, the decoders' validation, the evaluator's immutable
inputs; and that the monitor's process never imports torch, pytorch_kinematics or mediapipe."""

from __future__ import annotations

import json
import subprocess
import sys
from dataclasses import fields
from pathlib import Path

import numpy as np
import pytest

from rgbd_human_ssm.core import contracts as c
from rgbd_human_ssm.core.separation import HumanMesh, MeshFaces, PointLayer

REPO = Path(__file__).resolve().parents[1]

#: The wire order of ``human/mesh``'s ``part`` values as published before the enum existed (mesh_recovery's
#: docstring and the README's status keys): an oracle typed out, not derived from the code under test.
WIRE_PARTS = (
    "head", "torso", "upper_arm_left", "upper_arm_right", "forearm_left", "forearm_right", "hand_left",
    "hand_right", "thigh_left", "thigh_right", "shin_left", "shin_right", "foot_left", "foot_right",
)  # fmt: skip


@pytest.mark.unit
def test_body_parts_keep_their_wire_values_and_labels():
    assert [(int(p), p.label) for p in c.BodyPart] == list(enumerate(WIRE_PARTS))
    assert c.BODY_PARTS == WIRE_PARTS
    assert c.BodyPart.from_label("hand_left") is c.BodyPart.HAND_LEFT and c.BodyPart(7).label == "hand_right"
    for bad in ("tail", "HAND_LEFT", ""):
        with pytest.raises(ValueError, match="unknown body part"):
            c.BodyPart.from_label(bad)


@pytest.mark.unit
def test_the_part_field_is_decoded_once_and_validated():
    got = c.decode_body_parts(np.array([0.0, 6.0, 13.0], np.float32))
    assert got.dtype == np.int8 and got.tolist() == [0, 6, 13]
    assert [c.BodyPart(int(v)).label for v in got] == ["head", "hand_left", "foot_right"]
    for bad in (14.0, -1.0, 2.5, np.nan, np.inf):
        with pytest.raises(ValueError, match="part: 1 of 3 values"):
            c.decode_body_parts(np.array([0.0, bad, 1.0]))
    assert c.decode_body_parts(np.zeros(0)).shape == (0,)
    assert c.decode_support([0.0, 1.0, 2.0]).tolist() == [c.Support.HIDDEN, c.Support.SEEN, c.Support.FREE]
    with pytest.raises(ValueError, match="support"):
        c.decode_support([3.0])


@pytest.mark.unit
def test_ssm_states_are_their_status_text():
    assert [s.value for s in c.SsmState] == ["CLEAR", "WARNING", "REDUCED", "STOP"]
    assert [s.level for s in c.SsmState] == [0, 1, 2, 3]
    s = c.SsmState.REDUCED
    assert s == "REDUCED" and str(s) == "REDUCED" and f"{s}" == "REDUCED" and json.dumps(s) == '"REDUCED"'
    assert c.SsmState.parse("WARNING") is c.SsmState.WARNING and c.SsmState.parse(" CLEAR\n") is c.SsmState.CLEAR
    for unknown in ("", "clear", "RUNNING", None):  # read fail-safe
        assert c.SsmState.parse(unknown) is c.SsmState.STOP


@pytest.mark.unit
@pytest.mark.slow  # (it imports torch with the body model)
def test_the_shape_parameters_are_the_phenotype_fields_in_order():
    from rgbd_human_ssm.core.body_model import Phenotype

    assert tuple(f.name for f in fields(Phenotype)) == c.SHAPE_PARAMETERS


@pytest.mark.unit
def test_the_field_layouts_round_trip_through_a_cloud():
    """What mesh_recovery publishes (point_cloud with the contract's names) is what the monitor reads."""
    from std_msgs.msg import Header

    from rgbd_human_ssm.ros.conversions import cloud_fields, point_cloud

    V = np.arange(12.0).reshape(4, 3)
    person = np.array([3.0, 3.0, 16777215.0, 16777215.0])  # two people, the largest id float32 holds exactly
    values = (np.array([0.0, 6.0, 7.0, 13.0]), np.array([0.0, 1.0, 2.0, 1.0]), person)
    extra = dict(zip(c.MESH_OPTIONAL_FIELDS, values, strict=True))
    msg = point_cloud(V, Header(), extra)
    assert tuple(f.name for f in msg.fields) == c.MESH_FIELDS == ("x", "y", "z", "part", "support", "person")
    cols = cloud_fields(msg, c.MESH_FIELDS)
    assert np.array_equal(cols[:, :3], V)
    assert c.decode_body_parts(cols[:, 3]).tolist() == [0, 6, 7, 13]
    assert c.decode_person(cols[:, 5]).tolist() == [3, 3, 2**24 - 1, 2**24 - 1]
    rays = point_cloud(V, Header(), dict(zip(c.RAY_FIELDS[3:], V.T, strict=True)))
    assert tuple(f.name for f in rays.fields) == c.RAY_FIELDS
    assert c.JOINTS_FIELDS == ("x", "y", "z", "valid") and len(c.COCO_KEYPOINTS) == 23
    assert c.JOINTS_OPTIONAL_FIELDS == ("person",)
    pts = point_cloud(V, Header(), {**dict(zip(c.RAY_FIELDS[3:], V.T, strict=True)), "person": [0, -1, 2, 2]})
    assert tuple(f.name for f in pts.fields) == c.PERSON_POINTS_FIELDS == (*c.RAY_FIELDS, "person")
    got = c.decode_person(cloud_fields(pts, c.PERSON_POINTS_FIELDS)[:, 6], allow_unattributed=True)
    assert got.tolist() == [0, c.UNATTRIBUTED, 2, 2]
    vel = point_cloud(V[:2], Header(), {"person": [4.0, 9.0]})
    assert tuple(f.name for f in vel.fields) == c.VELOCITY_FIELDS == ("x", "y", "z", "person")


@pytest.mark.unit
def test_the_person_field_is_decoded_once_and_validated():
    """Track ids: integers in [0, 2**24) (exact in float32), -1 only where a point may be unattributed."""
    got = c.decode_person(np.array([0.0, 7.0, 2**24 - 1], np.float32))
    assert got.dtype == np.int32 and got.tolist() == [0, 7, 2**24 - 1]
    assert c.decode_person(np.zeros(0)).shape == (0,) and c.MAX_PERSON_ID == 2**24
    for bad in (-1.0, 0.5, 2.0**24, -2.0, np.nan, np.inf, -np.inf):
        with pytest.raises(ValueError, match="person: 1 of 3 values"):
            c.decode_person(np.array([0.0, bad, 1.0]))
    assert c.decode_person([-1.0, 3.0], allow_unattributed=True).tolist() == [-1, 3]
    for bad in (-2.0, 1.5, np.nan, 2.0**24):
        with pytest.raises(ValueError, match="-1 or an integer"):
            c.decode_person([-1.0, bad], allow_unattributed=True)


@pytest.mark.unit
def test_the_evaluator_inputs_are_immutable_values_with_their_own_versions():
    V = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [0.0, 1.0, 1.0]])
    m = HumanMesh(5, V, np.array([0, 6, 7]), np.array([1, 1, 0]))
    V[0, 0] = 9.0  # the caller's array changes: the mesh holds its own copy
    assert m.vertices[0, 0] == 0.0 and m.parts.dtype == np.int8 and m.support.dtype == np.int8
    for a in (m.vertices, m.parts, m.support):
        with pytest.raises(ValueError, match="read-only"):
            a[0] = 1
    m2 = HumanMesh(5, V)
    assert m2.version > m.version and m2.parts is None  # the same stamp, another message: another version
    with pytest.raises(ValueError, match="parts"):
        HumanMesh(5, V, np.array([0, 14, 1]))
    with pytest.raises(ValueError, match="vertices"):
        HumanMesh(5, np.zeros((3, 2)))
    assert len(HumanMesh.nobody(7).vertices) == 0
    F = MeshFaces(np.array([[0, 1, 2], [2, 1, 3]]))
    assert F.n_vertices == 4 and not F.faces.flags.writeable
    for bad in (np.zeros((0, 3), int), np.array([[0, -1, 2]])):
        with pytest.raises(ValueError, match="faces"):
            MeshFaces(bad)
    layer = PointLayer(5, np.zeros((2, 3)), np.tile([0.0, 0.0, 1.0], (2, 1)))
    assert layer.version > m2.version and not layer.rays.flags.writeable and layer.person is None
    with pytest.raises(ValueError, match="rays"):
        PointLayer(5, np.zeros((2, 3)), np.zeros((3, 3)))
    # the person field: validated, read-only; unattributed points (-1) in the measured layer only
    who = PointLayer(5, np.zeros((2, 3)), np.tile([0.0, 0.0, 1.0], (2, 1)), np.array([-1.0, 4.0]))
    assert who.person.dtype == np.int32 and who.person.tolist() == [-1, 4] and not who.person.flags.writeable
    with pytest.raises(ValueError, match="person"):
        PointLayer(5, np.zeros((2, 3)), np.zeros((2, 3)), np.array([0.0, 0.5]))
    with pytest.raises(ValueError, match="person"):
        PointLayer(5, np.zeros((2, 3)), np.zeros((2, 3)), np.array([0.0, 1.0, 2.0]))
    V6 = np.zeros((6, 3))
    two = HumanMesh(5, V6, person=np.array([7, 7, 7, 2, 2, 2], np.float32))
    assert two.person.dtype == np.int32 and not two.person.flags.writeable and two.people == (7, 2)
    assert two.blocks(3) == ((7, slice(0, 3)), (2, slice(3, 6)))
    assert HumanMesh(5, V6).people == (0,) and HumanMesh(5, V6).blocks(6) == ((0, slice(0, 6)),)
    assert HumanMesh.nobody(5).people == () and HumanMesh.nobody(5).blocks(3) == ()
    with pytest.raises(ValueError, match="person 2 has 2 vertices, the faces index 3"):
        HumanMesh(5, np.zeros((5, 3)), person=np.array([7, 7, 7, 2, 2])).blocks(3)
    with pytest.raises(ValueError, match="the faces index 7 vertices, the mesh has 6"):
        HumanMesh(5, V6).blocks(7)
    with pytest.raises(ValueError, match="person 7 are not one contiguous block"):
        HumanMesh(5, V6, person=np.array([7, 7, 2, 2, 7, 7]))
    for bad in ([0, 0, 0, -1, -1, -1], [0, 0, 0, 1, 1, 1.5], [0] * 5):
        with pytest.raises(ValueError, match="person"):
            HumanMesh(5, V6, person=np.array(bad, float))


#: In a fresh interpreter: import the monitor's module, build the node (rclpy, the repository's config), give
#: it a robot (identity poses: no kinematics in this process), faces and a mesh through its callbacks, and
#: report the heavy modules loaded and the status the evaluation gave.
_CHILD = r"""
import json, sys
HEAVY = ("torch", "pytorch_kinematics", "mediapipe")
import rgbd_human_ssm.nodes.separation_monitor_node as m
after_import = [x for x in HEAVY if x in sys.modules]
import numpy as np
import rclpy
from geometry_msgs.msg import Pose, PoseArray
from shape_msgs.msg import Mesh, MeshTriangle
from std_msgs.msg import Header, String
from rgbd_human_ssm.ros.conversions import ns_to_stamp, point_cloud

rclpy.init(args=["--ros-args", "--params-file", sys.argv[1], "-p", "camera_expected:=false"])
node = m.SeparationMonitorNode()
node._on_description(String(data=open(sys.argv[2]).read()))
n = len(node.geometry.shapes)
st = 1_000_000_000
hdr = Header(stamp=ns_to_stamp(st), frame_id="world")
poses = PoseArray(header=hdr, poses=[Pose() for _ in range(n)])
for p in poses.poses:
    p.orientation.w = 1.0
node._on_poses(poses)
V = np.array([[3.0, 0, 0], [3.1, 0, 0], [3.0, 0.1, 0], [3.0, 0, 0.1]])
F = [[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]]
node._on_faces(Mesh(triangles=[MeshTriangle(vertex_indices=f) for f in F]))
node._on_mesh(point_cloud(V, hdr, {"part": np.full(4, 6.0)}))
out = node.last_out
print("RESULT " + json.dumps({
    "after_import": after_import,
    "after_run": [x for x in HEAVY if x in sys.modules],
    "state": out.state.value, "distance": out.distance, "faults": node.input_faults,
}))
node.destroy_node()
rclpy.try_shutdown()
"""


@pytest.mark.graph
@pytest.mark.slow
def test_the_monitor_process_never_imports_torch():
    """The monitor's process (a fresh interpreter: nothing loaded by other tests) imports and runs its node
    and one evaluation without torch, pytorch_kinematics or mediapipe (~2 s and ~90 MB of start-up:
    benchmarks/bench_monitor_startup.py)."""
    p = subprocess.run(
        [
            sys.executable,
            "-c",
            _CHILD,
            str(REPO / "config" / "separation_monitor.yaml"),
            str(REPO / "urdf" / "ur5e.urdf"),
        ],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=REPO,
    )
    line = next((ln for ln in p.stdout.splitlines() if ln.startswith("RESULT ")), None)
    assert line is not None, p.stderr[-3000:]
    r = json.loads(line[len("RESULT ") :])
    assert r["after_import"] == [] and r["after_run"] == [], r
    assert r["faults"] == {} and r["state"] in ("STOP", "CLEAR", "WARNING", "REDUCED")
    assert 2.0 < r["distance"] < 4.0, r  # the evaluation ran: the mesh 3 m out along x from the base
