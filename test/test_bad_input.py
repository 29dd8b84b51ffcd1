# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Bad input, node by node and file by file (issue 7, "Bad input"): each case gives a clear log line (or one
clear error), the message is dropped, the node stays alive, and the safety outputs stay safe (nothing
published downstream for a bad frame or joint state; a protective stop with the reason in the monitor).

Checklist, item -> test (cases already covered elsewhere are named there, the rest are here):

Images, camera_ingest (``source: topics``)
    wrong encoding, step < row, truncated, zero size, colour/depth of different sizes, stamp far in the
    future, stamp out of order, all-zero K
        -> test_camera_ingest_node.py::test_topics_pass_through_and_every_validation_failure
    colour vs camera_info size, missing camera_info, depth all zeros (16UC1), depth all NaN (32FC1),
    oversized data, a huge step with one row (was a 4 GiB allocation), negative 32FC1 depth, a depth
    encoding on the colour topic -> test_camera_ingest_more_bad_images
Images, mesh_recovery
    every case above, plus a non-finite camera pose, and a clock reset -> test_mesh_recovery_bad_images
Joint states, robot_twin
    NaN, unknown names, duplicated names, fewer positions than names
        -> test_robot_twin_node.py::test_bad_messages_dropped_with_a_log_and_node_keeps_going
    +inf, -inf, more positions than names, an empty message -> test_robot_twin_more_bad_joint_states
    (the tracker alone: test_joint_state.py::test_rejections_leave_state_unchanged and the property there)
Meshes, separation_monitor (human/mesh)
    NaN vertices -> test_separation_monitor_node.py::test_fail_safe_timeouts_and_bad_mesh
    fewer points than the faces index, short data -> test_separation_monitor_node.py::test_more_fail_safe_conditions
    empty cloud (x, y, z fields, no points: nobody) -> test_fail_safe_timeouts_and_bad_mesh
    more points than the faces index, inf vertices, a bare empty message (no fields), point_step < 12,
    a big-endian cloud (decoded, not misread) -> test_monitor_bad_meshes
    robot/collision_poses: wrong count, NaN position, zero and non-unit quaternion -> test_monitor_bad_robot_poses
Parameters, at start
    robot_twin -> test_robot_twin_node.py::test_invalid_parameters_refused, + test_parameters_refused_at_start
    camera_ingest -> test_camera_ingest_node.py::test_bad_parameters_refused, + test_parameters_refused_at_start
    mesh_recovery -> test_mesh_recovery_node.py::test_bad_parameters, + test_parameters_refused_at_start
    separation_monitor -> test_separation_monitor_node.py::test_parameters_rejected, + test_parameters_refused_at_start
Parameters, on set_parameters
    robot_twin -> test_robot_twin_node.py::test_invalid_parameters_refused, + test_robot_twin_set_parameters_refused
    camera_ingest, mesh_recovery, separation_monitor (all read-only) -> test_set_parameters_refused_with_reason
Files
    broken URDF / xacro, missing mesh (parser) -> test_robot_model.py::test_broken_urdf_gives_one_clear_error,
        ::test_broken_xacro; (process) test_robot_twin_process.py::test_broken_urdf_process_exits_with_one_clear_error
    the same in the nodes -> test_robot_twin_refuses_broken_robot_files, test_monitor_broken_robot_description
    a bag with missing topics / topics of the wrong type -> test_read_bag_absent_topics_yield_nothing,
        test_evaluate_names_missing_topics
    corrupt mcap chunks -> test_read_bag_skips_a_corrupt_chunk, test_evaluate_reports_and_skips_a_corrupt_chunk
    calibration.yaml, non-unit quaternion -> test_bags.py::test_calibration_round_trip_and_errors (refused),
        test_calibration_quaternion_tolerance_and_bad_keys (normalised with a warning within 1e-3, else refused)
"""

from __future__ import annotations

import logging
import math

import numpy as np
import pytest
import rclpy
from geometry_msgs.msg import PoseArray, PoseStamped
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rosbags.rosbag2.storage_mcap import McapReader
from sensor_msgs.msg import CameraInfo, Image, JointState, PointCloud2
from shape_msgs.msg import Mesh, MeshTriangle
from std_msgs.msg import Header, String
from test_bags import make_bag
from test_camera_ingest_node import CAM, Peer, _inputs, _send
from test_rgbd_sources import H, W
from test_robot_twin_node import NAMES, UR5E, Harness, harness  # noqa: F401  (harness: a fixture)
from test_separation_monitor_node import URDF, _person, _robot_poses, _status, graph  # noqa: F401  (graph: fixture)

from rgbd_human_ssm.cli import main
from rgbd_human_ssm.core.camera import CameraIntrinsics
from rgbd_human_ssm.nodes.camera_ingest_node import CameraIngestNode
from rgbd_human_ssm.nodes.mesh_recovery_node import MeshRecoveryNode
from rgbd_human_ssm.nodes.robot_twin_node import RobotTwinNode
from rgbd_human_ssm.nodes.separation_monitor_node import SeparationMonitorNode
from rgbd_human_ssm.ros.conversions import (
    camera_info_msg,
    color_msg,
    depth_msg,
    image_msg,
    ns_to_stamp,
    point_cloud,
)
from rgbd_human_ssm.ros.params import ParameterError
from rgbd_human_ssm.ros.qos import LATCHED_QOS, ROBOT_STATE_QOS, SENSOR_QOS
from rgbd_human_ssm.tools.bag_io import BagError, BagWriter, Calibration, read_bag, read_calibration
from rgbd_human_ssm.tools.evaluate import run_bag

from conftest import spin_until

# ------------------------------------------------------------------------------------- images: camera_ingest


@pytest.mark.node
def test_camera_ingest_more_bad_images(rclpy_context, capfd):
    p = Peer(rclpy_context, source="topics", max_future=1.0)
    drv, pubs = _inputs(rclpy_context)
    p.ex.add_node(drv)
    try:
        assert spin_until(p.ex, lambda: pubs["color"].get_subscription_count() > 0, 5.0)
        t = p.node.get_clock().now().nanoseconds
        _send(p, pubs, t, info=None)  # no camera_info ever received
        assert p.node.drops["no_camera_info"] == 1 and p.node.published == 0, p.node.drops
        pubs["info"].publish(camera_info_msg(CAM, Header(stamp=ns_to_stamp(t))))
        assert spin_until(p.ex, lambda: p.node.color_info is not None, 3.0)
        t += 10**8
        _send(p, pubs, t)
        assert spin_until(p.ex, lambda: p.node.published == 1, 3.0), p.node.drops
        assert spin_until(p.ex, lambda: len(p.color) == 1, 3.0)

        def hdr() -> Header:
            return Header(stamp=ns_to_stamp(t))

        def big_color() -> Image:  # the camera_info says W x H
            return color_msg(np.zeros((H + 2, W + 4, 3), np.uint8), hdr())

        def huge_step() -> Image:  # one row, step 4 GiB: must not allocate it
            return image_msg(np.zeros((1, W, 3), np.uint8), "rgb8", hdr(), bytes(W * 3), 2**32 - 1)

        def oversized() -> Image:
            m = color_msg(np.zeros((H, W, 3), np.uint8), hdr())
            m.data = bytes(m.data) + bytes(W * 3 * 2)  # two rows more than step * height
            return m

        def negative() -> Image:
            return depth_msg(np.full((H, W), -1.0, np.float32), hdr(), "32FC1")

        def depth_as_colour() -> Image:
            return depth_msg(np.full((H, W), 2.0, np.float32), hdr())  # 16UC1 on the colour topic

        cases = [
            (lambda: {"color": big_color(), "depth": depth_msg(np.full((H + 2, W + 4), 2.0, np.float32), hdr())},
             "size_mismatch", "camera_info says"),
            (lambda: {"depth": depth_msg(np.zeros((H, W), np.float32), hdr(), "16UC1")}, "no_depth", "no valid pixel"),
            (lambda: {"depth": depth_msg(np.full((H, W), np.nan, np.float32), hdr(), "32FC1")}, "no_depth", ""),
            (lambda: {"color": oversized()}, "bad_image", "expected step*height"),
            (lambda: {"color": huge_step()}, "size_mismatch", f"colour is {W}x1"),  # decoded, without 4 GiB
            (lambda: {"depth": negative()}, "bad_image", "negative"),
            (lambda: {"color": depth_as_colour()}, "bad_image", "not supported"),
        ]  # fmt: skip
        for make, reason, text in cases:
            t += 10**8
            n_out, n_drop = len(p.color), p.node.drops[reason]
            _send(p, pubs, t, **make())
            assert p.node.drops[reason] == n_drop + 1, (reason, p.node.drops, p.node.last_error)
            assert text in p.node.last_error, p.node.last_error
            spin_until(p.ex, lambda: False, 0.1)
            assert len(p.color) == n_out, f"a {reason} frame was published"
        published = p.node.published
        t += 10**8
        _send(p, pubs, t)  # alive, and a good pair still goes through
        assert spin_until(p.ex, lambda: p.node.published == published + 1, 3.0), p.node.drops
        err = capfd.readouterr().err
        for reason in ("no_camera_info", "size_mismatch", "no_depth", "bad_image"):
            assert f"dropped a frame: {reason}" in err, err[-2000:]
    finally:
        drv.destroy_node()
        p.close()


# ------------------------------------------------------------------------------------- images: mesh_recovery

MW, MH = 64, 48
MCAM = CameraIntrinsics(MW, MH, 60.0, 60.0, 31.5, 23.5)


@pytest.mark.node
def test_mesh_recovery_bad_images(rclpy_context, capfd):
    """The bad-input path is the same in both modes; skeleton mode spares loading the body model here."""
    node = MeshRecoveryNode(context=rclpy_context, parameter_overrides=[Parameter("mode", value="skeleton")])
    peer = rclpy.create_node("mr_bad_peer", context=rclpy_context)
    meshes: list[PointCloud2] = []
    peer.create_subscription(PointCloud2, "human/mesh", meshes.append, ROBOT_STATE_QOS)
    pub_c = peer.create_publisher(Image, "camera/color/image_raw", SENSOR_QOS)
    pub_d = peer.create_publisher(Image, "camera/aligned_depth_to_color/image_raw", SENSOR_QOS)
    pub_i = peer.create_publisher(CameraInfo, "camera/color/camera_info", SENSOR_QOS)
    pub_pose = peer.create_publisher(PoseStamped, "camera/pose", LATCHED_QOS)
    ex = SingleThreadedExecutor(context=rclpy_context)
    ex.add_node(node)
    ex.add_node(peer)

    def good(t: int, w: int = MW, h: int = MH) -> tuple[Image, Image]:
        header = Header(stamp=ns_to_stamp(t))
        return color_msg(np.full((h, w, 3), 90, np.uint8), header), depth_msg(np.full((h, w), 2.0, np.float32), header)

    def send(pair: tuple[Image, Image]) -> None:
        n = node.processed + node.dropped
        pub_c.publish(pair[0])
        pub_d.publish(pair[1])
        spin_until(ex, lambda: node.processed + node.dropped > n, 3.0)
        spin_until(ex, lambda: False, 0.1)  # bounded: let a (wrongly) published mesh arrive

    try:
        assert spin_until(ex, lambda: pub_d.get_subscription_count() > 0 and pub_i.get_subscription_count() > 0)
        t = node.get_clock().now().nanoseconds
        send(good(t))
        assert node.drops["no_camera_info"] == 1 and meshes == []
        zero_k = camera_info_msg(MCAM, Header())
        zero_k.k = [0.0] * 9
        pub_i.publish(zero_k)
        assert spin_until(ex, lambda: node.drops["bad_camera_info"] == 1, 3.0)
        assert node.recovery is None
        pub_i.publish(camera_info_msg(MCAM, Header()))
        assert spin_until(ex, lambda: node.recovery is not None, 3.0)
        t += 10**8
        send(good(t))
        assert node.processed == 1 and spin_until(ex, lambda: len(meshes) == 1, 3.0), node.last_error
        last_good = t

        def bad_colour(**kw) -> tuple[Image, Image]:
            c, d = good(t)
            for k, v in kw.items():
                setattr(c, k, v)
            return c, d

        def bad_depth(depth: np.ndarray, encoding: str = "16UC1") -> tuple[Image, Image]:
            c, _ = good(t)
            return c, depth_msg(depth, Header(stamp=ns_to_stamp(t)), encoding)

        cases = [
            (lambda: bad_colour(encoding="yuv422"), "bad_image", "not supported"),
            (lambda: bad_colour(step=10), "bad_image", "step 10"),
            (lambda: bad_colour(data=bytes(100)), "bad_image", "truncated"),
            (lambda: bad_colour(height=0, width=0, step=0, data=b""), "bad_image", "zero size"),
            (lambda: bad_depth(np.zeros((MH, MW), np.float32)), "no_depth", "no valid pixel"),
            (lambda: bad_depth(np.full((MH, MW), np.nan, np.float32), "32FC1"), "no_depth", "no valid pixel"),
            (lambda: bad_depth(np.full((MH // 2, MW // 2), 2.0, np.float32)), "size_mismatch", "differs"),
            (lambda: good(t, MW + 16, MH + 12), "size_mismatch", "camera_info"),
            (lambda: good(t + 10 * 10**9), "future_stamp", "ahead of the clock"),
            (lambda: good(last_good - 5 * 10**8), "stamp_order", "not after"),
            (lambda: good(last_good), "stamp_order", "not after"),  # a repeated stamp
        ]
        for make, reason, text in cases:
            t += 10**8
            n_mesh, n_drop = len(meshes), node.drops[reason]
            send(make())
            assert node.drops[reason] == n_drop + 1, (reason, dict(node.drops), node.last_error)
            assert text in node.last_error, node.last_error
            assert len(meshes) == n_mesh, f"a mesh was published for a {reason} frame"
        # a non-finite or non-unit camera pose is dropped, the pose in use stays
        pose = PoseStamped()
        pose.pose.position.x, pose.pose.orientation.w = 2.0, 1.0
        pub_pose.publish(pose)
        assert spin_until(ex, lambda: node.T_world_camera[0, 3] == 2.0, 3.0)
        for x, w in ((math.nan, 1.0), (0.0, 3.0)):
            n = node.drops["bad_camera_pose"]
            pose.pose.position.x, pose.pose.orientation.w = x, w
            pub_pose.publish(pose)
            assert spin_until(ex, lambda n=n: node.drops["bad_camera_pose"] == n + 1, 3.0)
        assert node.T_world_camera[0, 3] == 2.0 and np.isfinite(node.T_world_camera).all()
        # alive: a good pair still gives a mesh; a clock reset (5 s back) restarts tracking and is processed
        t += 10**8
        send(good(t))
        assert spin_until(ex, lambda: len(meshes) == 2, 3.0), node.last_error
        send(good(t - 5 * 10**9))
        assert spin_until(ex, lambda: len(meshes) == 3, 3.0), node.last_error
        err = capfd.readouterr().err
        for reason in ("no_camera_info", "bad_camera_info", "bad_image", "no_depth", "size_mismatch", "future_stamp",
                       "stamp_order", "bad_camera_pose"):  # fmt: skip
            assert f"dropped a frame: {reason}" in err, (reason, err[-2000:])
        assert "clock reset" in err
    finally:
        ex.shutdown()
        node.destroy_node()
        peer.destroy_node()


# ------------------------------------------------------------------------------------- joint states


@pytest.mark.node
def test_robot_twin_more_bad_joint_states(harness, capfd):  # noqa: F811
    harness.send(NAMES, [0.0] * 6, 10)
    assert spin_until(harness.ex, lambda: len(harness.poses) == 1)
    bad = [
        (NAMES, [0, 0, math.inf, 0, 0, 0], 11, "non_finite"),
        (NAMES, [0, 0, 0, 0, -math.inf, 0], 12, "non_finite"),
        (NAMES[:2], [0.0, 0.1, 0.2], 13, "length_mismatch"),
        ([], [], 14, "unknown_names"),
        (NAMES + ["elbow_joint"], [0.0] * 7, 15, "duplicate_names"),
    ]
    for names, pos, sec, _ in bad:
        harness.send(names, pos, sec)
    harness.ex.spin_once(timeout_sec=0.1)
    assert len(harness.poses) == 1, "a rejected joint state was published"
    assert harness.twin.rejected == len(bad)
    assert harness.twin.twin.tracker.positions == pytest.approx([0.0] * 6)  # nothing half-applied
    harness.send(NAMES, [0.1] * 6, 20)  # alive
    assert spin_until(harness.ex, lambda: len(harness.poses) == 2)
    err = capfd.readouterr().err
    for *_, reason in bad:
        assert f"dropped a joint_states message: {reason}" in err, err
    assert "the message names no joints" in err


@pytest.mark.node
def test_robot_twin_set_parameters_refused(rclpy_context):
    node = RobotTwinNode(context=rclpy_context, parameter_overrides=[Parameter("urdf_path", value=UR5E)])
    try:
        before = (node.stamp_reset_ns, node.marker_period_ns, node.joint_state_timeout_ns)
        for name, value, text in [
            # a range is the descriptor's: rclpy refuses the request before the node's callback, in its words
            ("stamp_reset_threshold", -1.0, "stamp_reset_threshold out of range Min: 0.0"),
            ("marker_rate", 2000.0, "marker_rate out of range Min: 0.0, Max: 1000.0"),
            ("joint_state_timeout", 0.0, "joint_state_timeout out of range Min: 0.001"),
            ("limit_tolerance", math.nan, "value: nan"),
            ("max_coalesce", 5, "read-only"),
        ]:
            res = node.set_parameters([Parameter(name, value=value)])[0]
            assert not res.successful and text in res.reason, (name, res.reason)
        assert (node.stamp_reset_ns, node.marker_period_ns, node.joint_state_timeout_ns) == before
    finally:
        node.destroy_node()


# ------------------------------------------------------------------------------------- separation monitor


def _faces_msg(F: np.ndarray) -> Mesh:
    return Mesh(triangles=[MeshTriangle(vertex_indices=[int(a) for a in f]) for f in F])


def _ready_monitor(graph):  # noqa: F811
    mon, peer, ex, got, pubs = graph(camera_expected=True, human_timeout=5.0, robot_timeout=5.0)
    pubs["desc"].publish(String(data=URDF))
    V, F = _person(3.0)
    pubs["faces"].publish(_faces_msg(F))
    assert spin_until(ex, lambda: mon.geometry is not None and mon.faces is not None)
    return mon, ex, got, pubs, V


class _MonitorFeed:
    """Robot poses and the person's mesh into the monitor, one pair per call, 10 ms apart from ``t``; a test
    passes a broken message in place of either."""

    def __init__(self, ex, got, pubs, V, t: int = 5_000_000_000) -> None:
        self.ex, self.got, self.pubs, self.V, self.t, self.i = ex, got, pubs, V, t, 0

    def next_stamp(self) -> int:
        return self.t + (self.i + 1) * 10_000_000

    def __call__(self, poses: PoseArray | None = None, mesh: PointCloud2 | None = None) -> None:
        st = self.next_stamp()
        self.i += 1
        self.pubs["poses"].publish(poses or _robot_poses(st))
        self.pubs["mesh"].publish(mesh or point_cloud(self.V, Header(stamp=ns_to_stamp(st), frame_id="world")))
        self.ex.spin_once(timeout_sec=0.02)

    def reason(self) -> str:
        return _status(self.got["status"][-1])["reason"] if self.got["status"] else ""

    def clear(self, moving: bool = False) -> None:
        """Ten valid pairs, then wait for the stop to clear (``moving``: and the speed scale above 0)."""
        got = self.got
        for _ in range(10):
            self()
        assert spin_until(
            self.ex, lambda: got["stop"] and got["stop"][-1] is False and (not moving or got["scale"][-1] > 0)
        ), self.reason()


@pytest.mark.node
def test_monitor_bad_meshes(graph):  # noqa: F811
    mon, ex, got, pubs, V = _ready_monitor(graph)
    feed = _MonitorFeed(ex, got, pubs, V)
    t, reason = feed.t, feed.reason
    feed.clear(moving=True)
    hdr = Header(stamp=ns_to_stamp(t + 10**9), frame_id="world")
    extra = point_cloud(np.vstack([V, [[3.0, 0.0, 1.0]]]), hdr)
    inf = V.copy()
    inf[7, 2] = np.inf
    narrow = point_cloud(V, hdr)
    narrow.point_step = 8
    cases = [
        (extra, "faces index"),
        (point_cloud(inf, hdr), "NaN/inf vertices"),
        (PointCloud2(header=hdr), "no float32 field"),  # bare: no fields, no points -- not "nobody"
        (narrow, "human/mesh"),
        # a part field with a value that is no BodyPart (14 parts: 0..13; a fraction): the mesh is not trusted
        (point_cloud(V, hdr, {"part": np.full(len(V), 14.0)}), "part: "),
        (point_cloud(V, hdr, {"part": np.full(len(V), 2.5)}), "part: "),
    ]
    for msg, text in cases:
        n = len(got["status"])
        feed(mesh=msg)
        assert spin_until(ex, lambda n=n, text=text: len(got["status"]) > n and text in reason()), (text, reason())
        assert got["stop"][-1] is True and got["scale"][-1] == 0.0
        feed.clear(moving=True)  # and the node is alive: valid input clears it (restart_clear_time 0)
    # a big-endian cloud is decoded, not misread
    be = point_cloud(V, Header(stamp=ns_to_stamp(t + 2 * 10**9), frame_id="world"))
    be.is_bigendian = True
    be.data = np.frombuffer(bytes(be.data), "<f4").astype(">f4").tobytes()
    pubs["mesh"].publish(be)
    assert spin_until(ex, lambda: mon.mesh is not None and mon.mesh.stamp_ns == t + 2 * 10**9)
    assert mon.mesh.vertices == pytest.approx(V.astype(np.float32), abs=1e-6)


@pytest.mark.node
def test_monitor_bad_robot_poses(graph):  # noqa: F811
    mon, ex, got, pubs, V = _ready_monitor(graph)
    feed = _MonitorFeed(ex, got, pubs, V)
    reason = feed.reason

    def broken(edit) -> PoseArray:
        pa = _robot_poses(feed.next_stamp())
        edit(pa)
        return pa

    def nan_position(pa):
        pa.poses[2].position.x = math.nan

    def zero_quaternion(pa):
        o = pa.poses[1].orientation
        o.x = o.y = o.z = o.w = 0.0

    def long_quaternion(pa):
        o = pa.poses[3].orientation
        o.x, o.y, o.z, o.w = 2 * o.x, 2 * o.y, 2 * o.z, 2 * o.w

    def one_less(pa):
        pa.poses = pa.poses[:-1]

    feed.clear()
    for edit, text in [
        (one_less, "poses, the robot has"),
        (nan_position, "pose 2 has a non-finite position"),
        (zero_quaternion, "pose 1: quaternion has zero norm"),
        (long_quaternion, "pose 3: quaternion is not of unit norm"),
    ]:
        n = len(got["status"])
        feed(poses=broken(edit))
        assert spin_until(ex, lambda n=n, text=text: len(got["status"]) > n and text in reason()), (text, reason())
        assert got["stop"][-1] is True and got["scale"][-1] == 0.0
        feed.clear()


@pytest.mark.node
def test_monitor_broken_robot_description(graph, capfd):  # noqa: F811
    mon, ex, got, pubs, V = _ready_monitor(graph)
    feed = _MonitorFeed(ex, got, pubs, V)
    reason = feed.reason
    for text, xml in [
        ("not valid XML", "<robot name='x'><link name='a'>"),
        (
            "mesh 'nowhere.stl' not found",
            "<robot name='x'><link name='a'><collision><geometry><mesh filename='nowhere.stl'/></geometry>"
            "</collision></link></robot>",
        ),
    ]:
        feed.clear()
        pubs["desc"].publish(String(data=xml))
        assert spin_until(ex, lambda text=text: "robot_description" in reason() and text in reason()), reason()
        assert got["stop"][-1] is True
        pubs["desc"].publish(String(data=URDF))  # a valid one again: the fault clears with the next state
        assert spin_until(ex, lambda: "description" not in mon.input_faults)
    assert "dropped input: robot_description" in capfd.readouterr().err


# ------------------------------------------------------------------------------------- parameters


@pytest.mark.graph
@pytest.mark.parametrize(
    ("node", "params", "message"),
    [
        ("camera_ingest", {"source": "topics", "rate": -1.0}, "rate must be >= 0.0"),
        ("camera_ingest", {"source": "topics", "pairing_tolerance": 2.0}, "pairing_tolerance must be <= 1.0"),
        ("camera_ingest", {"source": "topics", "depth_encoding": "8UC1"}, "must be one of 16UC1, 32FC1"),
        ("camera_ingest", {"source": "topics", "temporal_window": 0}, "temporal_window must be >= 1"),
        ("camera_ingest", {"source": "topics", "camera_position": [0.0, 0.0]}, "expected 3 numbers"),
        ("camera_ingest", {"source": "topics", "depth_to_color_orientation": [0.0, 0.0, 1.0, 1.0]}, "unit norm"),
        ("mesh_recovery", {"mode": "skeleton", "depth_min": 5.0, "depth_max": 1.0}, "must be above depth_min"),
        ("mesh_recovery", {"mode": "skeleton", "depth_window": 4}, "must be odd"),
        ("mesh_recovery", {"mode": "skeleton", "pairing_tolerance": 5.0}, "pairing_tolerance must be <= 1.0"),
        ("mesh_recovery", {"mode": "skeleton", "camera_position": [math.nan, 0.0, 0.0]}, "finite"),
        ("separation_monitor", {"rate": 5.0}, "rate must be >= 10.0"),
        ("separation_monitor", {"hysteresis": 1.0}, "hysteresis must be <= 0.99"),
        ("separation_monitor", {"restart_mode": "sometimes"}, "must be auto or manual"),
        ("separation_monitor", {"link_padding": ["shoulder_link=-1"]}, "expected '<link>=<metres >= 0>'"),
        ("robot_twin", {"urdf_path": UR5E, "marker_rate": -1.0}, "marker_rate must be >= 0.0"),
        ("robot_twin", {"urdf_path": UR5E, "initial_positions": [0.0] * 5}, "initial_positions must be 6"),
        ("robot_twin", {"urdf_path": UR5E, "robot_description": "<robot/>"}, "got both"),
    ],
)
def test_parameters_refused_at_start(rclpy_context, node, params, message):
    cls = {
        "camera_ingest": CameraIngestNode,
        "mesh_recovery": MeshRecoveryNode,
        "separation_monitor": SeparationMonitorNode,
        "robot_twin": RobotTwinNode,
    }[node]
    with pytest.raises(ParameterError) as info:
        cls(context=rclpy_context, parameter_overrides=[Parameter(k, value=v) for k, v in params.items()])
    assert message in str(info.value), str(info.value)


@pytest.mark.node
@pytest.mark.parametrize(
    ("node", "params", "change"),
    [
        ("camera_ingest", {"source": "topics"}, {"depth_max": 0.01}),  # below depth_min: inconsistent
        ("camera_ingest", {"source": "topics"}, {"pairing_tolerance": 5.0}),  # out of range
        ("mesh_recovery", {"mode": "skeleton", "camera_pose_topic": ""}, {"depth_window": 4}),
        ("mesh_recovery", {"mode": "skeleton", "camera_pose_topic": ""}, {"max_gap": 0.2}),  # even a valid value
        ("separation_monitor", {}, {"v_max": -1.0}),
        ("separation_monitor", {}, {"Z_d": 0.5}),
    ],
)
def test_set_parameters_refused_with_reason(rclpy_context, node, params, change):
    """These nodes read every parameter at start only: set_parameters is refused with the reason, the value
    in use stays, and the node keeps running."""
    cls = {"camera_ingest": CameraIngestNode, "mesh_recovery": MeshRecoveryNode}.get(node, SeparationMonitorNode)
    n = cls(context=rclpy_context, parameter_overrides=[Parameter(k, value=v) for k, v in params.items()])
    try:
        [(name, value)] = change.items()
        before = n.get_parameter(name).value
        res = n.set_parameters([Parameter(name, value=value)])[0]
        assert not res.successful and res.reason, res
        assert "read-only" in res.reason or name in res.reason, res.reason
        assert n.get_parameter(name).value == before
        assert n.p[name] == before
    finally:
        n.destroy_node()


# ------------------------------------------------------------------------------------- files: robot


@pytest.mark.node
def test_robot_twin_refuses_broken_robot_files(rclpy_context, tmp_path):
    def make(**params):
        return RobotTwinNode(
            context=rclpy_context, parameter_overrides=[Parameter(k, value=v) for k, v in params.items()]
        )

    xacro = tmp_path / "bad.urdf.xacro"
    xacro.write_text('<robot xmlns:xacro="http://www.ros.org/wiki/xacro" name="x"><xacro:undefined_macro/></robot>')
    no_mesh = tmp_path / "no_mesh.urdf"
    no_mesh.write_text(
        "<robot name='x'><link name='a'><collision><geometry><mesh filename='meshes/nowhere.stl'/></geometry>"
        "</collision></link></robot>"
    )
    for params, message in [
        ({"robot_description": "<robot name='x'><link name='a'>"}, "not valid XML"),
        (
            {"robot_description": "<robot name='x'><link name='b'/><joint name='j' type='fixed'><parent link='a'/>"
             "<child link='b'/></joint></robot>"},
            "joint 'j' names parent link 'a', which does not exist",
        ),
        ({"urdf_path": str(xacro)}, "xacro expansion failed"),
        ({"urdf_path": str(no_mesh)}, "mesh 'meshes/nowhere.stl' not found"),
    ]:  # fmt: skip
        with pytest.raises(ParameterError) as info:
            make(**params)
        assert message in str(info.value), str(info.value)


# ------------------------------------------------------------------------------------- files: bags


def _chunks(bag):
    f = next(bag.glob("*.mcap"))
    r = McapReader(f)
    r.open()
    chunks = sorted(r.chunks, key=lambda c: c.message_start_time)
    r.close()
    return f, chunks


def _corrupt(f, chunk) -> None:
    """Overwrite the first bytes of a chunk's records (as a bad disk block would): the chunk cannot be parsed."""
    b = bytearray(f.read_bytes())
    at = chunk.chunk_start_offset + 9 + 40 + len(chunk.compression)
    b[at : at + 64] = bytes(range(200, 256)) + bytes(8)
    f.write_bytes(bytes(b))


@pytest.mark.unit
def test_read_bag_absent_topics_yield_nothing(tmp_path):
    bag = make_bag(tmp_path / "b")
    assert list(read_bag(bag, ["/not_in_the_bag"])) == []  # (rosbags reads every topic for an empty list)
    assert {m.topic for m in read_bag(bag, ["/joint_states", "/nope"])} == {"/joint_states"}


@pytest.mark.unit
def test_read_bag_skips_a_corrupt_chunk(tmp_path, caplog):
    bag = tmp_path / "b"
    with BagWriter(bag) as w:  # ~300 kB images: a few 1 MB chunks
        for i in range(12):
            t = 10**9 + i * 10**8
            w.write("/img", t, color_msg(np.full((240, 424, 3), i, np.uint8), Header(stamp=ns_to_stamp(t))))
            js = JointState(name=["a"], position=[float(i)])
            js.header.stamp = ns_to_stamp(t)
            w.write("/js", t, js)
    f, chunks = _chunks(bag)
    assert len(chunks) >= 3
    mid = chunks[1]
    lost = sum(mid.channel_count.values())
    before = [(m.topic, m.t_ns, m.data) for m in read_bag(bag)]
    _corrupt(f, mid)
    skips = []
    msgs = list(read_bag(bag, on_skip=skips.append))
    assert len(skips) == 1 and len(msgs) == len(before) - lost
    after = [(m.topic, m.t_ns, m.data) for m in msgs]
    assert set(after) <= set(before)  # the other chunks' messages, intact
    assert [m.t_ns for m in msgs] == sorted(m.t_ns for m in msgs)  # still in time order
    text = str(skips[0])
    assert f"chunk 2/{len(chunks)}" in text and "/img" in text and "/js" in text, text
    with caplog.at_level(logging.WARNING, logger="rgbd_human_ssm.bag"):  # the default: a warning
        assert 0 < len(list(read_bag(bag, ["/js"]))) < 12
    assert f"skipped chunk 2/{len(chunks)}" in caplog.text
    for ch in chunks:
        _corrupt(f, ch)
    with pytest.raises(BagError, match="no message could be read"):
        list(read_bag(bag, on_skip=lambda s: None))


def _small_bag(path, with_image=False, joint_state=None):
    """calibration.yaml, /joint_states (or ``joint_state`` messages of another type), optionally colour only."""
    with BagWriter(path) as w:
        for i in range(3):
            t = 10**9 + i * 10**7
            w.write("/joint_states", t, joint_state or JointState(name=NAMES, position=[0.0] * 6))
            if with_image:
                w.write("/camera/color/image_raw", t, color_msg(np.zeros((H, W, 3), np.uint8), Header()))
    (path / "calibration.yaml").write_text(
        "camera: {position: [0, 0, 1], orientation: [0, 0, 0, 1]}\nrobot: {urdf: " + UR5E + "}\n"
    )
    return path


@pytest.mark.unit
def test_evaluate_names_missing_topics(tmp_path, capsys):
    bag = _small_bag(tmp_path / "joints_only")
    with pytest.raises(BagError) as info:
        run_bag(bag)
    msg = str(info.value)
    for t in ("/camera/color/image_raw", "/camera/aligned_depth_to_color/image_raw", "/camera/color/camera_info"):
        assert t in msg, msg
    assert "/joint_states" not in msg.split("(the bag has")[0]
    wrong = _small_bag(tmp_path / "wrong_type", with_image=True, joint_state=String(data="not a joint state"))
    assert main(["evaluate", str(wrong), "-o", str(tmp_path / "out")]) == 1
    err = capsys.readouterr().err
    assert "/joint_states is std_msgs/msg/String, expected sensor_msgs/msg/JointState" in err, err
    assert "Traceback" not in err


@pytest.mark.slow
@pytest.mark.unit
def test_evaluate_reports_and_skips_a_corrupt_chunk(tmp_path, capsys):
    """``rgbd-ssm evaluate`` on an mcap bag with a corrupt chunk in the middle: the chunk is reported (which
    one, its time span and lost messages per topic), the run goes on with the rest, exit 0; with every chunk
    corrupt: one clear error, exit 1, no traceback."""
    from rgbd_human_ssm.simulation.synth import D455_424x240, SynthConfig, generate, legacy_motion

    bag = tmp_path / "walk"
    generate(
        SynthConfig(
            scenario="walk_past",
            duration=1.2,
            fps=5,
            camera=D455_424x240,
            seed=2,
            compress=False,
            motion=legacy_motion("walk_past"),
        ),
        bag,
    )
    f, chunks = _chunks(bag)
    assert len(chunks) >= 3
    mid = chunks[len(chunks) // 2]
    _corrupt(f, mid)
    out = tmp_path / "report"
    assert main(["evaluate", str(bag), "-o", str(out)]) == 0
    captured = capsys.readouterr()
    assert f"skipped chunk {len(chunks) // 2 + 1}/{len(chunks)}" in captured.err, captured.err[-3000:]
    assert "/camera/color/image_raw" in captured.err and "Traceback" not in captured.err
    import json

    frames = json.loads((out / "metrics.json").read_text())["frames"]
    assert 0 < frames < 6  # 6 frames stored, the corrupt chunk's are lost
    for ch in chunks:
        _corrupt(f, ch)
    assert main(["evaluate", str(bag), "-o", str(tmp_path / "none")]) == 1
    err = capsys.readouterr().err
    assert "error:" in err and "no message could be read" in err and "Traceback" not in err, err[-3000:]


# ------------------------------------------------------------------------------------- files: calibration


@pytest.mark.unit
def test_calibration_quaternion_tolerance_and_bad_keys(tmp_path, caplog):
    cal = tmp_path / "calibration.yaml"
    cal.write_text("camera: {position: [0, 0, 1], orientation: [0, 0, 0, 1.0005]}\n")
    with caplog.at_level(logging.WARNING, logger="rgbd_human_ssm.bag"):
        c = read_calibration(tmp_path)
    assert isinstance(c, Calibration) and np.linalg.norm(c.camera_orientation) == pytest.approx(1.0, abs=1e-12)
    assert "orientation" in caplog.text and "normalised" in caplog.text
    caplog.clear()
    cal.write_text("camera: {orientation: [0, 0, 0, 1.0000000001]}\n")  # rounding: silent
    with caplog.at_level(logging.WARNING, logger="rgbd_human_ssm.bag"):
        read_calibration(tmp_path)
    assert caplog.text == ""
    for text, message in [
        ("camera: {orientation: [0, 0, 0, 1.01]}", "camera: orientation [0.0, 0.0, 0.0, 1.01] is not of unit norm"),
        ("robot: {base_orientation: [0, 0, 0, 0]}", "robot: base_orientation"),
        ("camera: [1, 2]", "camera must be a mapping"),
        ("camera: {position: '1 2 3'}", "position must be a list of 3 numbers"),
        ("camera: {position: [1e400, 0, 0]}", "position must be 3 finite numbers"),
        ("world_frame: ''", "world_frame must be a non-empty string"),
        ("robot: {urdf: [1]}", "urdf must be a string"),
        ("- just\n- a list", "expected a mapping"),
        ("camera: {position: [0, 0", "not valid YAML"),
    ]:
        cal.write_text(text + "\n")
        with pytest.raises(BagError) as info:
            read_calibration(tmp_path)
        assert message in str(info.value), str(info.value)
