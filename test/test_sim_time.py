# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Every node honours ``use_sim_time``: with it set, the node's clock follows ``/clock`` (a replayed bag's
time), e.g. the stamp of its ``/diagnostics``."""

from __future__ import annotations

import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock

from rgbd_human_ssm.nodes.camera_ingest_node import CameraIngestNode
from rgbd_human_ssm.nodes.robot_twin_node import RobotTwinNode
from rgbd_human_ssm.nodes.separation_monitor_node import SeparationMonitorNode
from rgbd_human_ssm.ros.qos import DIAGNOSTICS_QOS

from conftest import URDF_DIR, spin_until

pytestmark = pytest.mark.node

CASES = {
    "robot_twin": (RobotTwinNode, {"urdf_path": str(URDF_DIR / "ur5e.urdf")}),
    "camera_ingest": (CameraIngestNode, {"source": "topics"}),
    "separation_monitor": (SeparationMonitorNode, {}),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_node_clock_follows_clock_topic(rclpy_context, name):
    cls, params = CASES[name]
    overrides = [Parameter("use_sim_time", value=True), Parameter("diagnostics_period", value=0.1)]
    overrides += [Parameter(k, value=v) for k, v in params.items()]
    try:
        node = cls(context=rclpy_context, parameter_overrides=overrides)
    except Exception:  # a node without diagnostics_period
        overrides = [o for o in overrides if o.name != "diagnostics_period"]
        node = cls(context=rclpy_context, parameter_overrides=overrides)
    peer = rclpy.create_node(f"clock_peer_{name}", context=rclpy_context)
    pub = peer.create_publisher(Clock, "/clock", 10)
    diags: list[DiagnosticArray] = []
    peer.create_subscription(DiagnosticArray, "/diagnostics", diags.append, DIAGNOSTICS_QOS)
    ex = SingleThreadedExecutor(context=rclpy_context)
    ex.add_node(node)
    ex.add_node(peer)
    try:
        assert node.get_clock().ros_time_is_active

        k = [0]

        def bag_now() -> float:
            return 12345 + k[0] * 0.05

        def tick() -> bool:  # a bag clock from 12345 s, 50 ms per call
            k[0] += 1
            c = Clock()
            c.clock.sec, c.clock.nanosec = divmod(12345 * 10**9 + k[0] * 50_000_000, 10**9)
            pub.publish(c)
            return 12345 <= node.get_clock().now().nanoseconds * 1e-9 <= bag_now() + 1e-9

        assert spin_until(ex, tick, 10.0), "the node's clock did not follow /clock"
        # its /diagnostics are stamped on the bag's clock
        ok = spin_until(ex, lambda: tick() and any(12345 <= d.header.stamp.sec <= bag_now() for d in diags), 10.0)
        assert ok, [(d.status[0].name, d.header.stamp.sec) for d in diags][:5]
    finally:
        ex.shutdown()
        node.destroy_node()
        peer.destroy_node()


def test_monitor_keeps_publishing_when_the_bag_clock_stops(rclpy_context):
    """With use_sim_time and no /clock at all (a paused or ended bag), the monitor still publishes at its rate
    (steady-clock timers), and it is a stop (no inputs)."""
    from std_msgs.msg import Bool

    from rgbd_human_ssm.ros.qos import ROBOT_STATE_QOS

    node = SeparationMonitorNode(
        context=rclpy_context,
        parameter_overrides=[Parameter("use_sim_time", value=True), Parameter("rate", value=100.0)],
    )
    peer = rclpy.create_node("paused_clock_peer", context=rclpy_context)
    got: list[bool] = []
    peer.create_subscription(Bool, "ssm/protective_stop", lambda m: got.append(m.data), ROBOT_STATE_QOS)
    ex = SingleThreadedExecutor(context=rclpy_context)
    ex.add_node(node)
    ex.add_node(peer)
    try:
        assert spin_until(ex, lambda: len(got) >= 50, 5.0), f"only {len(got)} messages"
        assert all(got)
    finally:
        ex.shutdown()
        node.destroy_node()
        peer.destroy_node()
