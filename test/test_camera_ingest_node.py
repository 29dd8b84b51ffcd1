# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""camera_ingest in-process: each source, pairing, registration, and every validation failure."""

from __future__ import annotations

import numpy as np
import pytest
import rclpy
from geometry_msgs.msg import PoseStamped
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from sensor_msgs.msg import CameraInfo, Image
from std_msgs.msg import Header
from test_rgbd_sources import H, W, write_folder, write_tum

from rgbd_human_ssm.core.camera import CameraIntrinsics
from rgbd_human_ssm.nodes.camera_ingest_node import CameraIngestNode
from rgbd_human_ssm.ros.conversions import (
    camera_info_msg,
    color_msg,
    decode_color_msg,
    decode_depth_msg,
    depth_msg,
    ns_to_stamp,
    stamp_to_ns,
)
from rgbd_human_ssm.ros.params import ParameterError
from rgbd_human_ssm.ros.qos import LATCHED_QOS, SENSOR_QOS

from conftest import spin_until

pytestmark = pytest.mark.node

CAM = CameraIntrinsics(W, H, 30.0, 30.0, 15.5, 11.5)


class Peer:
    def __init__(self, ctx, **params):
        self.node = CameraIngestNode(
            context=ctx, parameter_overrides=[Parameter(k, value=v) for k, v in params.items()]
        )
        self.peer = rclpy.create_node("ingest_peer", context=ctx)
        self.color: list[Image] = []
        self.depth: list[Image] = []
        self.info: list[CameraInfo] = []
        self.peer.create_subscription(Image, "camera/color/image_raw", self.color.append, SENSOR_QOS)
        self.peer.create_subscription(Image, "camera/aligned_depth_to_color/image_raw", self.depth.append, SENSOR_QOS)
        self.peer.create_subscription(CameraInfo, "camera/color/camera_info", self.info.append, SENSOR_QOS)
        self.ex = SingleThreadedExecutor(context=ctx)
        self.ex.add_node(self.node)
        self.ex.add_node(self.peer)

    def close(self):
        self.ex.shutdown()
        self.node.destroy_node()
        self.peer.destroy_node()


def test_folder_source_publishes_the_contract(rclpy_context, tmp_path):
    root = write_folder(tmp_path / "seq", n=5)
    p = Peer(
        rclpy_context,
        source="folder",
        path=str(root),
        rate=20.0,
        camera_position=[1.0, 2.0, 1.5],
        camera_orientation=[0.0, 0.0, 0.0, 1.0],
    )
    try:
        assert spin_until(p.ex, lambda: p.node.finished and len(p.info) >= 1, 10.0)
        assert spin_until(p.ex, lambda: len(p.color) >= 3 and len(p.depth) >= 3, 5.0)
        assert p.node.published == 5
        c = p.color[-1]
        assert c.encoding == "rgb8" and c.header.frame_id == "camera_color_optical_frame"
        depth_by_stamp = {stamp_to_ns(m.header.stamp): m for m in p.depth}
        matched = 0
        for cm in p.color:  # the colour and depth of one pair carry one stamp, and belong together
            dm = depth_by_stamp.get(stamp_to_ns(cm.header.stamp))
            if dm is None:
                continue
            matched += 1
            i = decode_color_msg(cm)[0, 0, 0] // 10  # the frame number written into the red channel
            assert decode_color_msg(cm)[0, 0].tolist() == [10 * i, 0, 200]
            depth = decode_depth_msg(dm)
            assert dm.encoding == "16UC1"
            assert np.isnan(depth[0, 0]) and depth[2, 2] == pytest.approx(1.5 + i / 1000, abs=1e-6)
        assert matched >= 2
        assert p.info[-1].k[0] == pytest.approx(30.0) and p.info[-1].width == W
        pose: list[PoseStamped] = []
        late = rclpy.create_node("pose_reader", context=rclpy_context)
        late.create_subscription(PoseStamped, "camera/pose", pose.append, LATCHED_QOS)
        p.ex.add_node(late)
        assert spin_until(p.ex, lambda: bool(pose), 5.0)
        assert (pose[0].pose.position.x, pose[0].header.frame_id) == (1.0, "world")
        late.destroy_node()
    finally:
        p.close()


def test_tum_source_with_source_stamps_and_loop(rclpy_context, tmp_path):
    root = write_tum(tmp_path / "rgbd_dataset_freiburg3_walk")
    p = Peer(
        rclpy_context,
        source="tum",
        path=str(root),
        rate=50.0,
        loop=True,
        use_source_stamps=True,
        depth_encoding="32FC1",
    )
    try:
        assert spin_until(p.ex, lambda: p.node.published >= 6, 10.0)
        assert not p.node.finished
        assert spin_until(p.ex, lambda: len(p.depth) >= 2, 5.0)
        assert p.depth[0].encoding == "32FC1"
        assert stamp_to_ns(p.color[0].header.stamp) // 10**9 == 1305031102
    finally:
        p.close()


def _inputs(ctx):
    pub = rclpy.create_node("driver", context=ctx)
    return pub, {
        "color": pub.create_publisher(Image, "/input/color/image_raw", SENSOR_QOS),
        "depth": pub.create_publisher(Image, "/input/depth/image_raw", SENSOR_QOS),
        "info": pub.create_publisher(CameraInfo, "/input/color/camera_info", SENSOR_QOS),
        "dinfo": pub.create_publisher(CameraInfo, "/input/depth/camera_info", SENSOR_QOS),
    }


def _send(p, pubs, stamp_ns, color=None, depth=None, info=CAM, expect_out=True):
    header = Header(stamp=ns_to_stamp(stamp_ns), frame_id="driver_frame")
    if info is not None:
        pubs["info"].publish(camera_info_msg(info, header) if isinstance(info, CameraIntrinsics) else info)
    rgb = np.full((H, W, 3), 77, np.uint8)
    pubs["color"].publish(color if color is not None else color_msg(rgb, header, "bgr8"))
    pubs["depth"].publish(depth if depth is not None else depth_msg(np.full((H, W), 2.0, np.float32), header))
    before = p.node.published + sum(p.node.drops.values())
    spin_until(p.ex, lambda: p.node.published + sum(p.node.drops.values()) > before, 2.0)
    spin_until(p.ex, lambda: False, 0.1)  # bounded: let the rest of this case's messages arrive


def test_topics_pass_through_and_every_validation_failure(rclpy_context, capfd):
    p = Peer(rclpy_context, source="topics", max_future=1.0)
    drv, pubs = _inputs(rclpy_context)
    p.ex.add_node(drv)
    try:
        assert spin_until(p.ex, lambda: pubs["color"].get_subscription_count() > 0, 5.0)
        now = p.node.get_clock().now().nanoseconds
        pubs["info"].publish(camera_info_msg(CAM, Header(stamp=ns_to_stamp(now))))
        assert spin_until(p.ex, lambda: p.node.color_info is not None, 3.0)
        _send(p, pubs, now)
        assert spin_until(p.ex, lambda: p.node.published >= 1, 3.0), p.node.drops
        hdr = Header(stamp=ns_to_stamp(now + 10**8))
        wrong_enc = color_msg(np.zeros((H, W, 3), np.uint8), hdr)
        wrong_enc.encoding = "yuv422"
        bad_step = color_msg(np.zeros((H, W, 3), np.uint8), hdr)
        bad_step.step = 10
        truncated = depth_msg(np.ones((H, W), np.float32), hdr)
        truncated.data = truncated.data[:100]
        zero = Image(header=hdr, encoding="rgb8", height=0, width=0, step=0)
        small_depth = depth_msg(np.ones((H // 2, W // 2), np.float32), hdr)
        zero_k = camera_info_msg(CAM, hdr)
        zero_k.k = [0.0] * 9
        cases = [
            ({"color": wrong_enc}, "bad_image"),
            ({"color": bad_step}, "bad_image"),
            ({"depth": truncated}, "bad_image"),
            ({"color": zero}, "bad_image"),
            ({"depth": small_depth}, "size_mismatch"),
        ]
        t = now
        for kw, reason in cases:
            t += 10**8
            for m in kw.values():
                m.header.stamp = ns_to_stamp(t)
            _send(p, pubs, t, **kw)
            assert p.node.drops[reason] >= 1, (reason, p.node.drops, p.node.last_error)
        _send(p, pubs, now + 10 * 10**9)  # 10 s in the future
        assert p.node.drops["future_stamp"] >= 1
        _send(p, pubs, now - 3 * 10**8)  # before the last published pair (by less than stamp_reset_threshold)
        assert p.node.drops["stamp_order"] >= 1, p.node.drops
        t += 10**8
        _send(p, pubs, t, info=zero_k)
        assert p.node.drops["bad_camera_info"] >= 1
        published = p.node.published
        t += 10**8
        _send(p, pubs, t)  # the node is alive and a good pair still goes through
        assert spin_until(p.ex, lambda: p.node.published == published + 1, 3.0), p.node.drops
        published = p.node.published

        def fresh(st: int, level: int) -> Image:  # a new image (identical ones in a row read as a frozen camera)
            return color_msg(np.full((H, W, 3), level, np.uint8), Header(stamp=ns_to_stamp(st)), "bgr8")

        back = t - 5 * 10**9  # 5 s back: a clock reset (a bag loop), published, the order starts over
        _send(p, pubs, back, color=fresh(back, 10))
        assert spin_until(p.ex, lambda: p.node.published == published + 1, 3.0), p.node.drops
        assert p.node.clock_resets == 1
        _send(p, pubs, back + 10**8, color=fresh(back + 10**8, 20))
        assert spin_until(p.ex, lambda: p.node.published == published + 2, 3.0), p.node.drops
        err = capfd.readouterr().err
        for reason in ("bad_image", "size_mismatch", "future_stamp", "stamp_order", "bad_camera_info"):
            assert f"dropped a frame: {reason}" in err
        assert "clock reset (bag loop?)" in err
    finally:
        drv.destroy_node()
        p.close()


def test_topics_with_unregistered_depth_are_registered(rclpy_context):
    dcam = CameraIntrinsics(W // 2, H // 2, 15.0, 15.0, 7.5, 5.5)
    p = Peer(
        rclpy_context,
        source="topics",
        input_depth_info_topic="/input/depth/camera_info",
        depth_to_color_position=[0.0, 0.0, 0.0],
    )
    drv, pubs = _inputs(rclpy_context)
    p.ex.add_node(drv)
    try:
        assert spin_until(p.ex, lambda: pubs["dinfo"].get_subscription_count() > 0, 5.0)
        now = p.node.get_clock().now().nanoseconds
        header = Header(stamp=ns_to_stamp(now))
        pubs["dinfo"].publish(camera_info_msg(dcam, header))
        pubs["info"].publish(camera_info_msg(CAM, header))
        assert spin_until(p.ex, lambda: p.node.depth_info is not None and p.node.color_info is not None, 3.0)
        _send(p, pubs, now, depth=depth_msg(np.full((H // 2, W // 2), 3.0, np.float32), header))
        assert spin_until(p.ex, lambda: len(p.depth) >= 1, 3.0), p.node.drops
        d = decode_depth_msg(p.depth[-1])
        assert d.shape == (H, W) and np.nanmedian(d) == pytest.approx(3.0)
    finally:
        drv.destroy_node()
        p.close()


@pytest.mark.parametrize(
    ("params", "message"),
    [
        ({"source": "webcam"}, "must be one of"),
        ({"source": "folder"}, "needs the path parameter"),
        ({"source": "folder", "path": "/nonexistent"}, "is not an existing folder"),
        ({"source": "folder", "path": "/tmp", "intrinsics_file": "/dev/null"}, "not an existing regular file"),
        ({"source": "folder", "path": "/tmp", "intrinsics_file": "/etc/hostname"}, "must end in one of .yaml"),
        ({"depth_min": 5.0, "depth_max": 1.0}, "must be above depth_min"),
        ({"camera_orientation": [0.0, 0.0, 0.0, 5.0]}, "not of unit norm"),
        ({"filter_kernel": 4}, "must be odd"),
        ({"source": "realsense"}, "realsense"),
    ],
)
def test_bad_parameters_refused(rclpy_context, params, message):
    with pytest.raises(ParameterError, match=message):
        CameraIngestNode(context=rclpy_context, parameter_overrides=[Parameter(k, value=v) for k, v in params.items()])


def test_a_driver_that_publishes_the_contract_is_passed_through_unchanged(rclpy_context):
    """rgb8 colour and registered 16UC1 depth go out as they came (bytes identical, this node's frame_id),
    without re-encoding; the checks still apply: a depth outside depth_min/max takes the general path (the
    pixel cleared), a blind sensor and a frozen one are dropped."""
    p = Peer(rclpy_context, source="topics", repeated_frame_limit=1)
    drv, pubs = _inputs(rclpy_context)
    p.ex.add_node(drv)
    try:
        assert spin_until(p.ex, lambda: pubs["color"].get_subscription_count() > 0, 5.0)
        t = p.node.get_clock().now().nanoseconds
        pubs["info"].publish(camera_info_msg(CAM, Header(stamp=ns_to_stamp(t))))
        assert spin_until(p.ex, lambda: p.node.color_info is not None, 3.0)

        def pair(st: int, level: int, mm: np.ndarray) -> tuple[Image, Image]:
            hdr = Header(stamp=ns_to_stamp(st), frame_id="driver_frame")
            c = color_msg(np.full((H, W, 3), level, np.uint8), hdr, "rgb8")
            d = Image(header=hdr, height=H, width=W, encoding="16UC1", is_bigendian=0, step=2 * W)
            d.data = mm.astype("<u2").tobytes()
            return c, d

        mm = np.full((H, W), 2000, np.uint16)
        mm[3, 4] = 0  # no depth there: still the contract
        c, d = pair(t, 50, mm)
        _send(p, pubs, t, color=c, depth=d)
        assert spin_until(p.ex, lambda: len(p.depth) >= 1 and len(p.color) >= 1, 3.0), p.node.drops
        assert p.node.passed_through == 1
        assert p.color[-1].header.frame_id == p.depth[-1].header.frame_id == "camera_color_optical_frame"
        assert bytes(p.color[-1].data) == bytes(c.data) and bytes(p.depth[-1].data) == bytes(d.data)
        assert stamp_to_ns(p.depth[-1].header.stamp) == t
        # 5 cm is below depth_min (0.1 m): the general path clears it, the rest is the same
        near = mm.copy()
        near[5, 6] = 50
        c, d = pair(t + 10**8, 60, near)
        _send(p, pubs, t + 10**8, color=c, depth=d)
        assert spin_until(p.ex, lambda: len(p.depth) >= 2, 3.0), p.node.drops
        assert p.node.passed_through == 1
        out = np.frombuffer(bytes(p.depth[-1].data), "<u2").reshape(H, W)
        assert out[5, 6] == 0 and out[3, 4] == 0 and out[0, 0] == 2000
        # blind: every pixel 0
        c, d = pair(t + 2 * 10**8, 70, np.zeros((H, W), np.uint16))
        _send(p, pubs, t + 2 * 10**8, color=c, depth=d)
        assert p.node.drops["no_depth"] == 1
        # frozen: the same pair three times in a row (repeated_frame_limit 1)
        for k in range(3):
            c, d = pair(t + (3 + k) * 10**8, 80, mm)
            _send(p, pubs, t + (3 + k) * 10**8, color=c, depth=d)
        assert p.node.drops["frozen"] == 1 and p.node.passed_through == 3
    finally:
        drv.destroy_node()
        p.close()
