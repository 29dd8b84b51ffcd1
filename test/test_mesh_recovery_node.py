# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""mesh_recovery in-process on a generated bag: meshes out, at the image stamps, in world, near the truth."""

from __future__ import annotations

import numpy as np
import pytest
import rclpy
from geometry_msgs.msg import PoseStamped
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import CameraInfo, Image, PointCloud2

from rgbd_human_ssm.core.body_model import AnnyBody
from rgbd_human_ssm.nodes.mesh_recovery_node import MeshRecoveryNode
from rgbd_human_ssm.ros.conversions import points_from_cloud, stamp_to_ns
from rgbd_human_ssm.ros.params import ParameterError
from rgbd_human_ssm.ros.qos import LATCHED_QOS, ROBOT_STATE_QOS, SENSOR_QOS
from rgbd_human_ssm.simulation.synth import SynthConfig, generate, legacy_motion
from rgbd_human_ssm.tools.bag_io import read_bag, read_calibration

from conftest import spin_until

pytestmark = pytest.mark.node


@pytest.fixture(scope="module")
def body():
    return AnnyBody()


@pytest.fixture(scope="module")
def bag(tmp_path_factory, body):
    out = tmp_path_factory.mktemp("mr") / "bag"
    generate(
        SynthConfig(scenario="walk_past", duration=1.2, fps=5, seed=2, motion=legacy_motion("walk_past")),
        out,
        body=body,
    )
    return out


def _play_frames(ex, node, pubs, bag, count) -> None:
    """The bag's camera_info, then each colour + depth pair, waiting (bounded) after each depth image until
    ``count()`` (what the test counts: meshes received, frames handled) has grown."""
    msgs = list(read_bag(bag, list(pubs)))
    info = [m for m in msgs if m.topic.endswith("camera_info")][0]
    pubs[info.topic].publish(deserialize_message(info.data, CameraInfo))
    assert spin_until(ex, lambda: node.recovery is not None, 3.0)
    for m in msgs:
        before = count()
        pubs[m.topic].publish(m.data)
        ex.spin_once(timeout_sec=0.0)
        if m.topic.endswith("depth_to_color/image_raw"):
            spin_until(ex, lambda b=before: count() > b, 5.0)


def _camera_publishers(peer, node, context):
    """The peer's publishers of the camera contract (by bag topic) and an executor spinning both nodes."""
    pubs = {
        t: peer.create_publisher(c, t.lstrip("/"), SENSOR_QOS)
        for t, c in (
            ("/camera/color/image_raw", Image),
            ("/camera/aligned_depth_to_color/image_raw", Image),
            ("/camera/color/camera_info", CameraInfo),
        )
    }
    ex = SingleThreadedExecutor(context=context)
    ex.add_node(node)
    ex.add_node(peer)
    return pubs, ex


@pytest.mark.parametrize("pipeline", [False, True])
def test_meshes_at_image_stamps_in_world(rclpy_context, bag, body, pipeline):
    """Each frame's mesh in world at its image stamp; also with the network on its own thread (pipeline)."""
    calib = read_calibration(bag)
    node = MeshRecoveryNode(
        body=body,
        context=rclpy_context,
        parameter_overrides=[Parameter("camera_pose_topic", value=""), Parameter("pipeline", value=pipeline)]
        + [
            Parameter("camera_position", value=list(calib.camera_position)),
            Parameter("camera_orientation", value=list(calib.camera_orientation)),
        ],
    )
    peer = rclpy.create_node("mr_peer", context=rclpy_context)
    meshes: list[PointCloud2] = []
    peer.create_subscription(PointCloud2, "human/mesh", meshes.append, ROBOT_STATE_QOS)
    pubs, ex = _camera_publishers(peer, node, rclpy_context)
    try:
        assert spin_until(ex, lambda: all(p.get_subscription_count() > 0 for p in pubs.values()), 5.0)
        truth = {
            stamp_to_ns(m.decode().header.stamp): points_from_cloud(m.decode())
            for m in read_bag(bag, ["/ground_truth/human/mesh"])
        }
        _play_frames(ex, node, pubs, bag, lambda: len(meshes))
        assert len(meshes) >= 4, (node.processed, node.dropped, node.last_error)
        colour = [m.data for m in read_bag(bag, ["/camera/color/image_raw"])]
        assert (node.color_gaps.missed, node.color_gaps.taken) == (0, len(colour))  # each taken in turn
        assert sum(m.width > 0 for m in meshes) >= 3  # the person was found and placed
        for msg in meshes:
            assert msg.header.frame_id == "world"
            st = stamp_to_ns(msg.header.stamp)
            assert st in truth  # stamped with an image stamp
            V = points_from_cloud(msg)
            if len(V):
                assert V.shape == (body.n_vertices, 3)
                err = np.linalg.norm(V - truth[st], axis=1)
                assert np.median(err) < 0.35  # in world, on the person (accuracy is measured elsewhere)
        faces: list = []
        late = rclpy.create_node("faces_reader", context=rclpy_context)
        from shape_msgs.msg import Mesh

        late.create_subscription(Mesh, "human/faces", faces.append, LATCHED_QOS)
        ex.add_node(late)
        assert spin_until(ex, lambda: bool(faces), 3.0)
        assert len(faces[0].triangles) == len(body.faces)
        late.destroy_node()
        # the frames published while the node does not spin: its keep-last-1 queue keeps only the newest
        for data in colour:
            pubs["/camera/color/image_raw"].publish(data)
        assert spin_until(ex, lambda: node.color_gaps.taken > len(colour), 3.0)
        assert node.color_gaps.missed == len(colour) - 1
        assert node.color_gaps.diagnostics("frames", 1)["frames_missed"] == str(len(colour) - 1)
    finally:
        ex.shutdown()
        node.destroy_node()
        peer.destroy_node()


def test_bad_parameters(rclpy_context, body):
    with pytest.raises(ParameterError, match="must be mesh or skeleton"):
        MeshRecoveryNode(body=body, context=rclpy_context, parameter_overrides=[Parameter("mode", value="x")])
    with pytest.raises(ParameterError, match="not of unit norm"):
        MeshRecoveryNode(
            body=body,
            context=rclpy_context,
            parameter_overrides=[Parameter("camera_orientation", value=[0.0, 0.0, 0.0, 3.0])],
        )


def test_camera_pose_topic_is_used(rclpy_context, body):
    node = MeshRecoveryNode(body=body, context=rclpy_context)
    peer = rclpy.create_node("pose_pub", context=rclpy_context)
    pub = peer.create_publisher(PoseStamped, "camera/pose", LATCHED_QOS)
    msg = PoseStamped()
    msg.pose.position.x, msg.pose.orientation.w = 2.0, 1.0
    pub.publish(msg)
    ex = SingleThreadedExecutor(context=rclpy_context)
    ex.add_node(node)
    ex.add_node(peer)
    try:
        assert spin_until(ex, lambda: node.T_world_camera[0, 3] == 2.0, 5.0)
    finally:
        ex.shutdown()
        node.destroy_node()
        peer.destroy_node()


def test_skeleton_mode_never_says_nobody_while_a_person_is_seen(rclpy_context, bag):
    """A skeleton has no volume: with a person in view, skeleton mode publishes joints but no human/mesh (an
    empty one would tell the monitor that nobody is there), so the monitor's human data goes stale."""
    calib = read_calibration(bag)
    node = MeshRecoveryNode(
        context=rclpy_context,
        parameter_overrides=[
            Parameter("mode", value="skeleton"),
            Parameter("camera_pose_topic", value=""),
            Parameter("camera_position", value=list(calib.camera_position)),
            Parameter("camera_orientation", value=list(calib.camera_orientation)),
        ],
    )
    peer = rclpy.create_node("mr_skel_peer", context=rclpy_context)
    meshes: list[PointCloud2] = []
    joints: list[PointCloud2] = []
    peer.create_subscription(PointCloud2, "human/mesh", meshes.append, ROBOT_STATE_QOS)
    peer.create_subscription(PointCloud2, "human/joints", joints.append, ROBOT_STATE_QOS)
    topics = ("/camera/color/image_raw", "/camera/aligned_depth_to_color/image_raw", "/camera/color/camera_info")
    pubs = {t: peer.create_publisher(CameraInfo if "info" in t else Image, t.lstrip("/"), SENSOR_QOS) for t in topics}
    ex = SingleThreadedExecutor(context=rclpy_context)
    ex.add_node(node)
    ex.add_node(peer)
    try:
        assert spin_until(ex, lambda: all(p.get_subscription_count() > 0 for p in pubs.values()), 5.0)
        _play_frames(ex, node, pubs, bag, lambda: node.processed + node.dropped)
        spin_until(ex, lambda: False, 0.2)  # bounded: let anything published arrive
        assert len(joints) >= 3, (node.processed, node.last_error)  # the person was seen
        assert node.withheld >= len(joints) and "skeleton" in node.withheld_reason
        assert all(m.width == 0 for m in meshes)  # only "nobody" frames, never a mesh
        assert len(meshes) == node.processed - node.withheld
    finally:
        ex.shutdown()
        node.destroy_node()
        peer.destroy_node()


@pytest.fixture(scope="module")
def two_people_bag(tmp_path_factory, body):
    out = tmp_path_factory.mktemp("mr2") / "bag"
    # 5 s into two_people: both people in view, one standing, one walking up to the robot
    generate(SynthConfig(scenario="two_people", start=5.0, duration=1.6, fps=5, seed=0), out, body=body)
    return out


def test_every_person_in_one_message_with_their_ids(rclpy_context, two_people_bag, body):
    """Two people in view: human/mesh holds both, each a contiguous block of the body's vertices with its
    track id in ``person``, each near one true person; human/joints 23 keypoints a person with the same ids;
    human/velocities names only ids of the mesh."""
    from diagnostic_msgs.msg import DiagnosticStatus

    from rgbd_human_ssm.core.contracts import PERSON_FIELD
    from rgbd_human_ssm.ros.conversions import cloud_fields

    bag = two_people_bag
    calib = read_calibration(bag)
    node = MeshRecoveryNode(
        body=body,
        context=rclpy_context,
        parameter_overrides=[
            Parameter("camera_pose_topic", value=""),
            Parameter("camera_position", value=list(calib.camera_position)),
            Parameter("camera_orientation", value=list(calib.camera_orientation)),
        ],
    )
    peer = rclpy.create_node("mr2_peer", context=rclpy_context)
    got: dict[str, list[PointCloud2]] = {"human/mesh": [], "human/joints": [], "human/velocities": []}
    for topic, box in got.items():
        peer.create_subscription(PointCloud2, topic, box.append, ROBOT_STATE_QOS)
    pubs, ex = _camera_publishers(peer, node, rclpy_context)
    try:
        assert spin_until(ex, lambda: all(p.get_subscription_count() > 0 for p in pubs.values()), 5.0)
        truth: dict[int, list[np.ndarray]] = {}
        for topic in ("/ground_truth/human/mesh", "/ground_truth/person1/mesh"):
            for m in read_bag(bag, [topic]):
                msg = m.decode()
                truth.setdefault(stamp_to_ns(msg.header.stamp), []).append(points_from_cloud(msg))
        _play_frames(ex, node, pubs, bag, lambda: len(got["human/mesh"]))
        n = body.n_vertices
        both = [m for m in got["human/mesh"] if m.width == 2 * n]
        assert len(both) >= 4, [m.width for m in got["human/mesh"]]
        for msg in both:
            who = cloud_fields(msg, (PERSON_FIELD,))[:, 0]
            ids = [int(who[0]), int(who[n])]
            assert ids[0] != ids[1] and (who[:n] == ids[0]).all() and (who[n:] == ids[1]).all()
            V = points_from_cloud(msg)
            true = truth[stamp_to_ns(msg.header.stamp)]
            for block in (V[:n], V[n:]):  # each block on one of the true bodies
                assert min(np.median(np.linalg.norm(block - t, axis=1)) for t in true) < 0.35
        ids_seen = {int(v) for m in both for v in cloud_fields(m, (PERSON_FIELD,))[:, 0]}
        assert len(ids_seen) == 2  # the same two tracks all along
        joints = [m for m in got["human/joints"] if m.width == 46]
        assert joints and {int(v) for v in cloud_fields(joints[-1], (PERSON_FIELD,))[:, 0]} == ids_seen
        vel_ids = {int(v) for m in got["human/velocities"] for v in cloud_fields(m, (PERSON_FIELD,))[:, 0]}
        assert vel_ids <= ids_seen
        # /diagnostics: the people, and the floor check (no background here; 1.6 s of feet is too few)
        assert node.last is not None and {i for i, _ in node.last.people} <= ids_seen
        floor = node._floor_status()
        assert floor.name == "mesh_recovery: floor" and floor.level == DiagnosticStatus.OK
        assert "no floor" in floor.message
    finally:
        ex.shutdown()
        node.destroy_node()
        peer.destroy_node()
