# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""robot_twin + separation_monitor as processes over DDS: a scripted person walks up to the robot and away.
The speed scale falls as it approaches, the protective stop comes no later than the true separation falls
below S_p, and it clears after the person leaves; both processes exit cleanly."""

from __future__ import annotations

import os
import signal
import subprocess
import time

import numpy as np
import pytest
import rclpy
import trimesh
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import TwistStamped
from rclpy.executors import SingleThreadedExecutor
from sensor_msgs.msg import JointState, PointCloud2
from shape_msgs.msg import Mesh, MeshTriangle
from std_msgs.msg import Bool, Float64, Header
from test_robot_twin_process import _console_script

from rgbd_human_ssm.core.robot_model import load_robot_model
from rgbd_human_ssm.core.ssm import SSMParams, protective_separation
from rgbd_human_ssm.ros.conversions import ns_to_stamp, point_cloud
from rgbd_human_ssm.ros.qos import JOINT_STATES_QOS, LATCHED_QOS, ROBOT_STATE_QOS

from conftest import REPO, spin_until

pytestmark = pytest.mark.graph


def _start(name: str, *params: str) -> subprocess.Popen:
    args = [*_console_script(name), "--ros-args"]
    for p in params:
        args += ["-p", p]
    return subprocess.Popen(
        args, cwd=REPO, env=dict(os.environ), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )


def _stop(proc: subprocess.Popen) -> tuple[int, str]:
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
    try:
        _, err = proc.communicate(timeout=15)
    except subprocess.TimeoutExpired:
        proc.kill()
        _, err = proc.communicate()
        pytest.fail(f"a node did not exit within 15 s of SIGINT:\n{err}")
    return proc.returncode, err


def test_person_approaches_and_leaves(rclpy_context):
    twin = _start("robot_twin", "urdf_path:=package://rgbd_human_ssm/urdf/ur5e.urdf", "marker_rate:=0.0")
    mon = _start(
        "separation_monitor", "restart_clear_time:=0.5", "human_timeout:=1.0", "robot_timeout:=0.5", "rate:=50.0"
    )
    node = rclpy.create_node("ssm_graph_peer", context=rclpy_context)
    ex = SingleThreadedExecutor(context=rclpy_context)
    ex.add_node(node)
    got: dict[str, list] = {"stop": [], "scale": [], "status": []}
    node.create_subscription(Bool, "ssm/protective_stop", lambda m: got["stop"].append(m.data), ROBOT_STATE_QOS)
    node.create_subscription(Float64, "ssm/speed_scale", lambda m: got["scale"].append(m.data), ROBOT_STATE_QOS)
    node.create_subscription(DiagnosticArray, "ssm/status", lambda m: got["status"].append(m), ROBOT_STATE_QOS)
    pub_js = node.create_publisher(JointState, "joint_states", JOINT_STATES_QOS)
    pub_mesh = node.create_publisher(PointCloud2, "human/mesh", ROBOT_STATE_QOS)
    pub_faces = node.create_publisher(Mesh, "human/faces", LATCHED_QOS)
    pub_vel = node.create_publisher(TwistStamped, "human/velocity", ROBOT_STATE_QOS)
    names = list(load_robot_model(REPO / "urdf" / "ur5e.urdf").actuated_joint_names)
    person = trimesh.creation.capsule(height=1.4, radius=0.2, count=[16, 16])
    V0, F = np.asarray(person.vertices) + [0.0, 0.0, 0.9], np.asarray(person.faces)
    pub_faces.publish(Mesh(triangles=[MeshTriangle(vertex_indices=[int(a) for a in f]) for f in F]))
    p = SSMParams(**{**SSMParams().__dict__, "restart_clear_time": 0.5})
    speed = 0.6  # m/s
    rows = []  # (x of the person, stop asserted, scale, status reason) as seen at each step
    try:
        assert spin_until(
            ex,
            lambda: (
                (pub_js.get_subscription_count() > 0 and pub_mesh.get_subscription_count() > 0)
                or twin.poll() is not None
                or mon.poll() is not None
            ),
            60.0,
        ), "the nodes never subscribed"
        assert twin.poll() is None and mon.poll() is None

        def step(x: float, vx: float) -> None:
            st = ns_to_stamp(time.time_ns())
            js = JointState(name=names, position=[0.0, -1.57, 1.57, 0.0, 0.0, 0.0])
            js.header.stamp = st
            pub_js.publish(js)
            h = Header(stamp=st, frame_id="world")
            pub_mesh.publish(point_cloud(V0 + [x, 0.0, 0.0], h))
            tw = TwistStamped(header=h)
            tw.twist.linear.x = vx
            pub_vel.publish(tw)
            spin_until(ex, lambda: False, 0.03)

        for _ in range(400):  # far away first: the monitor restarts and ramps up to full speed (0.5/s)
            step(3.5, 0.0)
            if len(got["scale"]) > 100 and got["scale"][-1] > 0.99:
                break  # (a loaded machine steps slower than 30 ms: wait for the ramp, not for a count)
        assert got["stop"] and got["stop"][-1] is False, "not cleared with the person far away"
        x = 3.5
        while x > 0.6:  # approach at 0.6 m/s
            x -= speed * 0.03
            step(x, -speed)
            rows.append((x, got["stop"][-1], got["scale"][-1]))
        for _ in range(30):
            step(x, 0.0)
        assert got["stop"][-1] is True, "no stop with the person 0.6 m from the robot's base"
        while x < 3.5:  # leave
            x += speed * 0.03
            step(x, speed)
        for _ in range(60):
            step(3.5, 0.0)
        assert got["stop"][-1] is False and got["scale"][-1] > 0.5, "did not clear after the person left"
    finally:
        codes = [_stop(twin), _stop(mon)]
        ex.shutdown()
        node.destroy_node()
    for code, err in codes:
        assert code == 0, err
    # the scale fell during the approach, and the stop came no later than the true separation fell below S_p
    from rgbd_human_ssm.core.distance import RobotGeometry
    from rgbd_human_ssm.core.kinematics import RobotKinematics

    model = load_robot_model(REPO / "urdf" / "ur5e.urdf")
    T = np.asarray(RobotKinematics(model).shape_transforms(np.array([0.0, -1.57, 1.57, 0.0, 0.0, 0.0])))
    T = T.reshape(-1, 4, 4)
    geo = RobotGeometry(model.collision_shapes)
    sp_still = protective_separation(speed, 0.0, p).S_p
    scales = [r[2] for r in rows]
    assert scales[0] > 0.95 and min(scales) == 0.0, scales[:20]
    first_unsafe = next(i for i, r in enumerate(rows) if geo.distance(V0 + [r[0], 0, 0], F, T).distance < sp_still)
    first_stop = next(i for i, r in enumerate(rows) if r[1])
    # the peer sees the monitor's answer one DDS round trip late: allow three 30 ms steps (2 cm of walking)
    assert first_stop <= first_unsafe + 3, (first_stop, first_unsafe)
