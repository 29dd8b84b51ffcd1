# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Bags: write/read round trip, calibration.yaml, and play -> record over DDS with timing."""

from __future__ import annotations

import threading

import numpy as np
import pytest
import rclpy
import yaml
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Header, String

from rgbd_human_ssm.ros.conversions import color_msg, ns_to_stamp
from rgbd_human_ssm.tools.bag_io import (
    BagError,
    BagWriter,
    Calibration,
    bag_info,
    read_bag,
    read_calibration,
    write_calibration,
)
from rgbd_human_ssm.tools.bag_play import play_bag
from rgbd_human_ssm.tools.bag_record import BagRecorder

from conftest import spin_until


def make_bag(path, storage="mcap", n=20, period_ns=20_000_000):
    with BagWriter(path, storage) as w:
        latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
        w.write("/robot_description", 1_000_000_000, String(data="<robot name='r'/>"), latched)
        for i in range(n):
            t = 1_000_000_000 + i * period_ns
            js = JointState(name=["a", "b"], position=[0.1 * i, -0.1 * i])
            js.header.stamp = ns_to_stamp(t)
            w.write("/joint_states", t, js)
            if i % 4 == 0:
                img = color_msg(np.full((4, 6, 3), i, np.uint8), Header(stamp=ns_to_stamp(t), frame_id="cam"))
                w.write(
                    "/camera/color/image_raw", t, img, QoSProfile(depth=5, reliability=ReliabilityPolicy.BEST_EFFORT)
                )
    return path


@pytest.mark.unit
@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_round_trip_is_identical(tmp_path, storage):
    bag = make_bag(tmp_path / "bag", storage)
    assert (bag / "metadata.yaml").is_file()
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())
    assert meta["rosbag2_bagfile_information"]["version"] == 9
    info = bag_info(bag)
    assert info.counts == {"/robot_description": 1, "/joint_states": 20, "/camera/color/image_raw": 5}
    assert info.qos["/camera/color/image_raw"].reliability.name == "BEST_EFFORT"
    assert info.qos["/robot_description"].durability.name == "TRANSIENT_LOCAL"
    msgs = list(read_bag(bag, ["/joint_states"]))
    assert [m.t_ns for m in msgs] == [1_000_000_000 + i * 20_000_000 for i in range(20)]
    js = msgs[7].decode()
    assert list(js.position) == pytest.approx([0.7, -0.7]) and js.header.stamp.nanosec == 140_000_000
    img = next(m for m in read_bag(bag, ["/camera/color/image_raw"])).decode()
    assert img.encoding == "rgb8" and bytes(img.data) == bytes(6 * 4 * 3)


@pytest.mark.unit
def test_bad_bags(tmp_path):
    with pytest.raises(BagError, match="cannot open"):
        bag_info(tmp_path / "nothing")
    make_bag(tmp_path / "b")
    with pytest.raises(BagError, match="exists already"):
        BagWriter(tmp_path / "b")
    with pytest.raises(BagError, match="storage must be"):
        BagWriter(tmp_path / "c", storage="rosbag1")


@pytest.mark.unit
def test_calibration_round_trip_and_errors(tmp_path):
    assert read_calibration(tmp_path) is None
    cal = Calibration(
        camera_position=(1.0, 2.0, 1.5),
        camera_orientation=(0.0, 0.0, 0.0, 1.0),
        robot_urdf="package://rgbd_human_ssm/urdf/ur5e.urdf",
    )
    write_calibration(tmp_path, cal)
    back = read_calibration(tmp_path)
    assert back == cal and back.T_world_camera[:3, 3] == pytest.approx([1, 2, 1.5])
    (tmp_path / "calibration.yaml").write_text("camera: {position: [0, 0, 0], orientation: [0, 0, 0, 2]}\n")
    with pytest.raises(BagError, match="not of unit norm"):
        read_calibration(tmp_path)
    (tmp_path / "calibration.yaml").write_text("camera: {position: [0, 0]}\n")
    with pytest.raises(BagError, match="position must be 3 finite numbers"):
        read_calibration(tmp_path)


@pytest.mark.node
def test_play_then_record_gives_the_same_messages_and_timing(tmp_path, rclpy_context):
    src = make_bag(tmp_path / "src", n=50, period_ns=20_000_000)  # 1 s of joint states at 50 Hz
    rec = BagRecorder(
        tmp_path / "rec",
        ["/joint_states", "/camera/color/image_raw", "/robot_description"],
        context=rclpy_context,
        discovery_period=0.05,
    )
    ex = SingleThreadedExecutor(context=rclpy_context)
    ex.add_node(rec.node)
    result = {}

    def player():
        result["stats"] = play_bag(src, context=rclpy_context, delay=1.0, clock_hz=0)

    th = threading.Thread(target=player)
    th.start()
    spin_until(ex, lambda: not th.is_alive(), 30.0)
    th.join(timeout=5)
    spin_until(ex, lambda: rec.received.get("/joint_states", 0) >= 50, 3.0)
    counts = rec.close()
    ex.shutdown()
    assert result["stats"].published["/joint_states"] == 50
    assert counts["/joint_states"] == 50 and counts["/camera/color/image_raw"] == 13
    assert counts["/robot_description"] == 1
    orig = list(read_bag(src, ["/joint_states"]))
    got = list(read_bag(tmp_path / "rec", ["/joint_states"]))
    assert [m.data for m in got] == [m.data for m in orig]  # byte-identical messages, same order
    gaps_orig = np.diff([m.t_ns for m in orig]) * 1e-9
    gaps_got = np.diff([m.t_ns for m in got]) * 1e-9
    assert np.median(np.abs(gaps_got - gaps_orig)) < 0.005  # timing within 5 ms (median)
    # the paced span (a CPU stall of the recorder at the start or the end would shift its first or last
    # receive time, so the inner 40 messages are compared)
    span = (got[-6].t_ns - got[5].t_ns) * 1e-9
    assert span == pytest.approx((orig[-6].t_ns - orig[5].t_ns) * 1e-9, abs=0.05)


@pytest.mark.node
def test_play_rate_offset_and_topic_selection(tmp_path, rclpy_context):
    src = make_bag(tmp_path / "src", n=50)
    stats = play_bag(
        src, context=rclpy_context, rate=4.0, start_offset=0.5, topics=["/joint_states"], delay=0.0, clock_hz=50
    )
    assert stats.published == {"/joint_states": 25}  # from 0.5 s on
    assert stats.wall_s == pytest.approx(0.48 / 4.0, abs=0.1)
    with pytest.raises(BagError, match="no topic"):
        play_bag(src, context=rclpy_context, topics=["/nope"])


@pytest.mark.node
def test_loop(tmp_path, rclpy_context):
    src = make_bag(tmp_path / "src", n=5)
    stats = play_bag(src, context=rclpy_context, loop=True, max_loops=3, rate=10.0, delay=0.0, clock_hz=0)
    assert stats.loops == 3 and stats.published["/joint_states"] == 15


@pytest.mark.node
def test_clock_is_published(tmp_path, rclpy_context):
    from rosgraph_msgs.msg import Clock

    src = make_bag(tmp_path / "src", n=25)
    node = rclpy.create_node("clock_listener", context=rclpy_context)
    clocks: list[Clock] = []
    node.create_subscription(Clock, "/clock", clocks.append, 10)
    ex = SingleThreadedExecutor(context=rclpy_context)
    ex.add_node(node)
    th = threading.Thread(target=lambda: play_bag(src, context=rclpy_context, delay=0.5, clock_hz=100))
    th.start()
    spin_until(ex, lambda: not th.is_alive(), 10.0)
    th.join()
    node.destroy_node()
    assert len(clocks) >= 20
    t = [c.clock.sec + c.clock.nanosec * 1e-9 for c in clocks]
    assert t == sorted(t) and t[0] >= 1.0 and t[-1] <= 1.0 + 24 * 0.02 + 1e-9


@pytest.mark.node
def test_record_loses_nothing_at_camera_and_joint_rates(tmp_path, rclpy_context):
    """Play 2 s of 640x480 colour + depth at 30 FPS and joint states at 500 Hz; the recorder writes every one."""
    from rgbd_human_ssm.ros.conversions import depth_msg

    src = tmp_path / "load"
    rng = np.random.default_rng(0)
    with BagWriter(src) as w:
        sensor = QoSProfile(depth=5, reliability=ReliabilityPolicy.BEST_EFFORT)
        t0 = 10**18
        for i in range(60):
            t = t0 + i * 33_333_333
            h = Header(stamp=ns_to_stamp(t), frame_id="cam")
            w.write("/camera/color/image_raw", t, color_msg(rng.integers(0, 255, (480, 640, 3), np.uint8), h), sensor)
            w.write(
                "/camera/aligned_depth_to_color/image_raw",
                t,
                depth_msg(rng.uniform(0.5, 4.0, (480, 640)).astype(np.float32), h),
                sensor,
            )
        for i in range(1000):
            t = t0 + i * 2_000_000
            js = JointState(name=["a"], position=[float(i)])
            js.header.stamp = ns_to_stamp(t)
            w.write("/joint_states", t, js)
    topics = ["/camera/color/image_raw", "/camera/aligned_depth_to_color/image_raw", "/joint_states"]
    rec = BagRecorder(tmp_path / "rec", topics, context=rclpy_context, discovery_period=0.05)
    ex = SingleThreadedExecutor(context=rclpy_context)
    ex.add_node(rec.node)
    th = threading.Thread(target=lambda: play_bag(src, context=rclpy_context, delay=1.0, clock_hz=0))
    th.start()
    spin_until(ex, lambda: not th.is_alive(), 60.0)
    th.join(timeout=5)
    spin_until(ex, lambda: sum(rec.received.values()) >= 1120, 5.0)
    counts = rec.close()
    ex.shutdown()
    # reliable joint states: all of them; best-effort images on loopback: all of them too (none dropped)
    assert counts == {topics[0]: 60, topics[1]: 60, topics[2]: 1000}, counts
