# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""robot_twin as a separate process over DDS (the console script, as a user runs it)."""

from __future__ import annotations

import os
import signal
import subprocess
import time

import pytest
import rclpy
from geometry_msgs.msg import PoseArray
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from rgbd_human_ssm.core.robot_model import load_robot_model
from rgbd_human_ssm.ros.qos import JOINT_STATES_QOS, LATCHED_QOS, ROBOT_STATE_QOS
from rgbd_human_ssm.tools.graph_run import console_script

from conftest import REPO, spin_until

pytestmark = pytest.mark.graph


def _console_script(name: str) -> list[str]:
    try:
        return console_script(name)
    except FileNotFoundError as exc:
        pytest.fail(str(exc))


def _start(*ros_args: str) -> subprocess.Popen:
    env = dict(os.environ)  # carries ROS_DOMAIN_ID and ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST from conftest
    return subprocess.Popen(
        [*_console_script("robot_twin"), "--ros-args", *ros_args],
        cwd=REPO,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _stop(proc: subprocess.Popen, timeout: float = 10.0) -> tuple[int, str]:
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
    try:
        _, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        _, err = proc.communicate()
        pytest.fail(f"robot_twin did not exit within {timeout} s of SIGINT:\n{err}")
    return proc.returncode, err


def test_twin_process_over_dds(rclpy_context):
    proc = _start("-p", "urdf_path:=package://rgbd_human_ssm/urdf/ur5e.urdf", "-p", "marker_rate:=0.0")
    node = rclpy.create_node("twin_process_peer", context=rclpy_context)
    ex = SingleThreadedExecutor(context=rclpy_context)
    ex.add_node(node)
    poses: list[PoseArray] = []
    desc: list[String] = []
    deep = QoSProfile(depth=1000, reliability=ROBOT_STATE_QOS.reliability)  # the test counts every message
    node.create_subscription(PoseArray, "robot/collision_poses", poses.append, deep)
    node.create_subscription(String, "robot_description", desc.append, LATCHED_QOS)
    pub = node.create_publisher(JointState, "joint_states", JOINT_STATES_QOS)
    try:
        assert spin_until(ex, lambda: pub.get_subscription_count() > 0 or proc.poll() is not None, 30.0), (
            "robot_twin never subscribed to joint_states"
        )
        assert proc.poll() is None, proc.communicate()[1]
        assert spin_until(ex, lambda: len(desc) == 1, 10.0), "no latched robot_description"
        names = list(load_robot_model(REPO / "urdf" / "ur5e.urdf").actuated_joint_names)
        # a first message proves both directions are matched
        probe = JointState(name=names, position=[0.0] * 6)
        probe.header.stamp.sec = 1
        deadline = time.monotonic() + 10.0
        while not poses and time.monotonic() < deadline:
            pub.publish(probe)
            spin_until(ex, lambda: bool(poses), 0.2)
        assert poses, "no collision poses came back"
        poses.clear()
        sent = 200
        for i in range(1, sent + 1):  # 200 Hz, paced by the test's own spinning
            msg = JointState(name=names, position=[0.001 * i] * 6)
            msg.header.stamp.sec, msg.header.stamp.nanosec = 1, i * 1_000_000
            pub.publish(msg)
            spin_until(ex, lambda: False, 0.005)
        assert spin_until(ex, lambda: poses and poses[-1].header.stamp.nanosec == sent * 1_000_000, 10.0)
        # keep-last queues may drop under a CPU stall, but a healthy link loses (almost) nothing
        assert len(poses) >= 0.95 * sent, f"received {len(poses)} of {sent}"
        stamps = [p.header.stamp.nanosec for p in poses]
        assert stamps == sorted(stamps)
        last = poses[-1]
        assert last.header.frame_id == "world" and len(last.poses) == 9
        # a bad message does not kill it
        pub.publish(JointState(name=names, position=[float("nan")] * 6))
        msg = JointState(name=names, position=[0.5] * 6)
        msg.header.stamp.sec = 2
        pub.publish(msg)
        assert spin_until(ex, lambda: poses[-1].header.stamp.sec == 2, 10.0)
    finally:
        code, err = _stop(proc)
        ex.shutdown()
        node.destroy_node()
    assert code == 0, err
    assert "dropped a joint_states message: non_finite" in err


def test_broken_urdf_process_exits_with_one_clear_error(tmp_path):
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'/><link name='a'/></robot>")
    proc = _start("-p", f"urdf_path:={bad}")
    try:
        _, err = proc.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        proc.kill()
        pytest.fail("robot_twin kept running with a broken URDF")
    assert proc.returncode == 1
    assert "link 'a' is defined twice" in err, err
    assert "Traceback" not in err
