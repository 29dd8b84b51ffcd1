# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""robot_twin in-process: joint states in, poses / markers / description / diagnostics out; bad input dropped."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseArray
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from visualization_msgs.msg import MarkerArray

from rgbd_human_ssm.core.robot_model import load_robot_model
from rgbd_human_ssm.nodes import robot_twin_node
from rgbd_human_ssm.nodes.robot_twin_node import RobotTwinNode
from rgbd_human_ssm.ros.params import ParameterError
from rgbd_human_ssm.ros.qos import JOINT_STATES_QOS, LATCHED_QOS, MARKERS_QOS, ROBOT_STATE_QOS

from conftest import URDF_DIR, spin_until

pytestmark = pytest.mark.node

UR5E = str(URDF_DIR / "ur5e.urdf")
NAMES = list(load_robot_model(UR5E).actuated_joint_names)


class Harness:
    """The twin plus a test node that publishes joint states and records every output."""

    def __init__(self, ctx, **params):
        overrides = [Parameter("urdf_path", value=UR5E)] + [Parameter(k, value=v) for k, v in params.items()]
        self.twin = RobotTwinNode(context=ctx, parameter_overrides=overrides)
        self.node = rclpy.create_node("twin_test_peer", context=ctx)
        self.poses: list[PoseArray] = []
        self.markers: list[MarkerArray] = []
        self.diag: list[DiagnosticArray] = []
        self.node.create_subscription(PoseArray, "robot/collision_poses", self.poses.append, ROBOT_STATE_QOS)
        self.node.create_subscription(MarkerArray, "robot/markers", self.markers.append, MARKERS_QOS)
        self.node.create_subscription(DiagnosticArray, "/diagnostics", self.diag.append, 10)
        self.pub = self.node.create_publisher(JointState, "joint_states", JOINT_STATES_QOS)
        self.ex = SingleThreadedExecutor(context=ctx)
        self.ex.add_node(self.twin)
        self.ex.add_node(self.node)
        assert spin_until(self.ex, lambda: self.pub.get_subscription_count() > 0)
        assert spin_until(self.ex, lambda: self.twin.pub_poses.get_subscription_count() > 0)

    def send(self, names, positions, sec, nanosec=0, wait=True):
        msg = JointState(name=list(names), position=[float(p) for p in positions])
        msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nanosec
        n_before = self.twin.accepted + self.twin.rejected
        self.pub.publish(msg)
        assert spin_until(self.ex, lambda: self.twin.accepted + self.twin.rejected > n_before)
        if wait and self.twin.accepted + self.twin.rejected > n_before:
            self.ex.spin_once(timeout_sec=0.05)

    def close(self):
        self.ex.shutdown()
        self.twin.destroy_node()
        self.node.destroy_node()

    def conserved(self) -> bool:
        """Every accepted joint state is the newest of one published pose, merged into a newer one's pose
        (coalesced), or waiting merged for the next pose (pending): the twin loses none it took."""
        t = self.twin
        return t.accepted == t.published + t.coalesced + t.pending


@pytest.fixture
def harness(rclpy_context):
    h = Harness(rclpy_context)
    yield h
    h.close()


def test_description_is_latched(harness, rclpy_context):
    late = rclpy.create_node("late_subscriber", context=rclpy_context)
    got: list[String] = []
    late.create_subscription(String, "robot_description", got.append, LATCHED_QOS)
    harness.ex.add_node(late)
    assert spin_until(harness.ex, lambda: len(got) == 1)
    model = load_robot_model(robot_description=got[0].data)
    assert len(model.collision_shapes) == len(harness.twin.model.collision_shapes)
    late.destroy_node()


def test_poses_stamped_in_world_in_shape_order(harness):
    harness.send(NAMES, [0.0] * 6, 12, 345)
    assert spin_until(harness.ex, lambda: len(harness.poses) == 1)
    msg = harness.poses[0]
    assert msg.header.frame_id == "world"
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (12, 345)
    assert len(msg.poses) == len(harness.twin.model.collision_shapes)
    base = msg.poses[0]  # shape 0 is base_link's cylinder at (0, 0, 0.045)
    assert [base.position.x, base.position.y, base.position.z] == pytest.approx([0, 0, 0.045], abs=1e-9)
    # the wrist_3 flange (last shape) at q = 0: tool0 at (0.8172, 0.2329, 0.0628) minus 0.07205 along tool z,
    # which at q = 0 points along -y of base_link
    flange = msg.poses[-1].position
    assert [flange.x, flange.y, flange.z] == pytest.approx([0.8172, 0.2329 - 0.07205, 0.0628], abs=1e-6)


def test_subset_messages_update_and_keep_the_rest(harness):
    harness.send(NAMES, [0.0] * 6, 1)
    harness.send(["shoulder_pan_joint"], [math.pi / 2], 2)
    assert spin_until(harness.ex, lambda: len(harness.poses) == 2)
    p = harness.poses[-1].poses[-1].position  # flange rotated by 90 deg about z
    assert [p.x, p.y, p.z] == pytest.approx([-(0.2329 - 0.07205), 0.8172, 0.0628], abs=1e-6)


def test_nothing_published_until_every_joint_known(harness):
    harness.send(NAMES[:3], [0.0] * 3, 1)
    # the twin publishes in the callback that accepted the message: its own count says "nothing" at once
    assert harness.twin.accepted == 1 and harness.twin.published == 0 and harness.twin.pending == 1
    harness.send(NAMES[3:], [0.0] * 3, 2)
    assert spin_until(harness.ex, lambda: len(harness.poses) == 1)
    # the first message is in that pose (merged into it), the second is its newest
    assert harness.twin.published == 1 and harness.twin.coalesced == 1 and harness.conserved()
    assert harness.poses[0].header.stamp.sec == 2


def test_bad_messages_dropped_with_a_log_and_node_keeps_going(harness, capfd):
    harness.send(NAMES, [0.0] * 6, 10)
    bad = [
        (NAMES, [0, math.nan, 0, 0, 0, 0], 11, "non_finite"),
        (["not_a_joint"], [0.0], 12, "unknown_names"),
        (["elbow_joint"], [4.0], 13, "out_of_limits"),
        (NAMES, [0.0] * 6, 9, "stamp_backwards"),
        (NAMES[:2], [0.0], 14, "length_mismatch"),
        (["elbow_joint", "elbow_joint"], [0.0, 0.1], 15, "duplicate_names"),
    ]
    for names, pos, sec, _ in bad:
        harness.send(names, pos, sec)
    harness.send(NAMES, [0.1] * 6, 20)
    assert spin_until(harness.ex, lambda: len(harness.poses) == 2)
    # the node's own counts (no wait for a message that should not come): the two good ones, nothing else
    assert harness.twin.accepted == 2 and harness.twin.published == 2, "a rejected message was published"
    assert harness.twin.rejected == len(bad) and harness.conserved()
    assert harness.poses[-1].header.stamp.sec == 20
    err = capfd.readouterr().err
    for *_, reason in bad:
        assert f"dropped a joint_states message: {reason}" in err, err


@pytest.mark.parametrize("max_coalesce", [100, 3])
def test_states_within_the_period_are_merged_into_one_pose(rclpy_context, max_coalesce):
    """Joint states that come within 0.9/max_rate of the last pose wait in the queue (the subscription is
    gated) and are then taken together and merged: the newest goes out, none is lost (each accepted one is
    the newest of a pose or coalesced into one), and no two poses are closer than 0.9 periods, however slowly
    this machine handles them. At most ``max_coalesce`` waiting ones are taken with the one handled."""
    rate = 2.0  # a 0.45 s gate: the burst below is queued well within it, even on a loaded machine
    h = Harness(rclpy_context, max_rate=rate, max_coalesce=max_coalesce)
    try:
        t_first = time.monotonic()  # before the first pose: the bound below may only be looser
        h.send(NAMES, [0.0] * 6, 1)
        assert spin_until(h.ex, lambda: len(h.poses) == 1)
        for i in range(8):  # published at once: they wait in the queue while the gate is closed
            msg = JointState(name=["elbow_joint"], position=[0.1 * i])
            msg.header.stamp.sec = 10 + i
            h.pub.publish(msg)
        assert spin_until(h.ex, lambda: h.twin.accepted == 9 and h.twin.pending == 0)
        t_last = time.monotonic()  # after the last pose
        assert spin_until(h.ex, lambda: h.poses[-1].header.stamp.sec == 17)
        assert h.twin.twin.tracker.positions[2] == pytest.approx(0.7)
        assert h.conserved() and h.twin.coalesced == 9 - h.twin.published and h.twin.gaps.missed == 0
        # a pose merges at most max_coalesce + 1 states, and no two poses are within 0.9 periods (on an idle
        # machine both bounds are equal: 2 poses for max_coalesce 100, 3 for 3)
        fewest = 1 + -(-8 // (max_coalesce + 1))
        most = 1 + int((t_last - t_first) / (0.9 / rate))
        assert fewest <= h.twin.published <= most
        assert h.twin.coalesced <= max_coalesce * h.twin.published
        assert len(h.poses) == h.twin.published
    finally:
        h.close()


def test_markers_follow_the_shapes(harness):
    harness.send(NAMES, [0.0] * 6, 1)
    assert spin_until(harness.ex, lambda: len(harness.markers) == 1)
    ma = harness.markers[0]
    assert [m.ns for m in ma.markers] == [s.link for s in harness.twin.model.collision_shapes]
    assert [m.id for m in ma.markers] == list(range(len(ma.markers)))
    assert all(m.header.frame_id == "world" and m.header.stamp.sec == 1 for m in ma.markers)


def test_diagnostics_report_counts(harness):
    harness.send(["bogus"], [0.0], 1)
    assert spin_until(harness.ex, lambda: any(d.status for d in harness.diag), timeout=3.0)
    values = {kv.key: kv.value for kv in harness.diag[-1].status[0].values}
    assert values["rejected"] == "1" and "unknown_names" in values["last_rejection"]


def test_clock_reset_restarts_stamp_history(harness):
    harness.send(NAMES, [0.0] * 6, 100)
    harness.send(NAMES, [0.0] * 6, 99, 500_000_000)  # 0.5 s back: out of order, dropped
    harness.send(NAMES, [0.2] * 6, 5)  # 95 s back: a bag loop, accepted after a reset
    assert spin_until(harness.ex, lambda: len(harness.poses) == 2)
    assert harness.twin.rejected == 1 and harness.poses[-1].header.stamp.sec == 5


def test_base_pose_places_robot_in_world(rclpy_context):
    h = Harness(rclpy_context, base_position=[1.0, 2.0, 0.5], base_orientation=[0.0, 0.0, 1.0, 0.0])
    try:
        h.send(NAMES, [0.0] * 6, 1)
        assert spin_until(h.ex, lambda: len(h.poses) == 1)
        p = h.poses[0].poses[-1].position  # flange, rotated by pi about z, then shifted
        assert [p.x, p.y, p.z] == pytest.approx([1 - 0.8172, 2 - (0.2329 - 0.07205), 0.5 + 0.0628], abs=1e-6)
    finally:
        h.close()


def test_invalid_parameters_refused(rclpy_context):
    def make(**params):
        overrides = [Parameter("urdf_path", value=UR5E)] + [Parameter(k, value=v) for k, v in params.items()]
        return RobotTwinNode(context=rclpy_context, parameter_overrides=overrides)

    with pytest.raises(ParameterError, match="not of unit norm"):
        make(base_orientation=[0.0, 0.0, 0.0, 2.0])
    with pytest.raises(ParameterError, match="limit_tolerance must be >= 0.0"):
        make(limit_tolerance=-0.1)
    with pytest.raises(ParameterError, match="is not an existing regular file"):
        make(urdf_path="/nonexistent.urdf")
    with pytest.raises(ParameterError, match="must end in one of .urdf"):
        make(urdf_path="/etc/hostname")  # a file, but not a robot description
    with pytest.raises(ParameterError, match="mesh_search_paths: .* is not an existing folder"):
        make(mesh_search_paths=["/nonexistent_meshes"])
    with pytest.raises(ParameterError, match="marker_color"):
        make(marker_color=[1.0, 1.0, 2.0, 1.0])
    node = make()
    try:
        res = node.set_parameters([Parameter("limit_tolerance", value=-1.0)])[0]  # rclpy's own range check
        assert not res.successful and "limit_tolerance out of range" in res.reason and "value: -1.0" in res.reason
        res = node.set_parameters([Parameter("limit_tolerance", value=0.1)])[0]
        assert res.successful and node.twin.tracker.limit_tolerance == 0.1
        res = node.set_parameters([Parameter("urdf_path", value="other.urdf")])[0]
        assert not res.successful and "read-only" in res.reason
        res = node.set_parameters([Parameter("marker_rate", value="fast")])[0]
        assert not res.successful
    finally:
        node.destroy_node()


def test_ranges_are_descriptors_that_a_parameter_set_request_cannot_pass(rclpy_context):
    """Through the node's real services, as ``ros2 param describe`` / ``ros2 param set`` use them: the range is
    a FloatingPointRange / IntegerRange, and a request out of it is refused by rclpy, the value kept."""
    from rcl_interfaces.msg import Parameter as ParameterMsg
    from rcl_interfaces.msg import ParameterType, ParameterValue
    from rcl_interfaces.srv import DescribeParameters, SetParameters

    node = RobotTwinNode(context=rclpy_context, parameter_overrides=[Parameter("urdf_path", value=UR5E)])
    peer = rclpy.create_node("param_client", context=rclpy_context)
    ex = SingleThreadedExecutor(context=rclpy_context)
    ex.add_node(node)
    ex.add_node(peer)
    try:
        describe = peer.create_client(DescribeParameters, "/robot_twin/describe_parameters")
        setp = peer.create_client(SetParameters, "/robot_twin/set_parameters")
        assert spin_until(ex, lambda: describe.service_is_ready() and setp.service_is_ready(), 10.0)

        def call(client, request):
            future = client.call_async(request)
            assert spin_until(ex, future.done, 10.0)
            return future.result()

        d = call(describe, DescribeParameters.Request(names=["limit_tolerance", "marker_rate", "max_coalesce"]))
        tol, rate, coalesce = d.descriptors
        assert (tol.floating_point_range[0].from_value, tol.floating_point_range[0].to_value) == (0.0, 1.0)
        assert rate.floating_point_range[0].to_value == 1000.0
        assert coalesce.integer_range and coalesce.read_only
        before = node.get_parameter("marker_rate").value

        def rate(v: float) -> SetParameters.Request:
            value = ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=v)
            return SetParameters.Request(parameters=[ParameterMsg(name="marker_rate", value=value)])

        (res,) = call(setp, rate(2000.0)).results
        assert not res.successful and "out of range" in res.reason and "Max: 1000.0" in res.reason
        assert node.get_parameter("marker_rate").value == before
        (res,) = call(setp, rate(5.0)).results
        assert res.successful and node.get_parameter("marker_rate").value == 5.0
    finally:
        ex.shutdown()
        peer.destroy_node()
        node.destroy_node()


def test_robot_description_string_and_prefix(rclpy_context):
    text = (URDF_DIR / "indy_rp2.urdf").read_text()
    node = RobotTwinNode(
        context=rclpy_context,
        parameter_overrides=[Parameter("robot_description", value=text), Parameter("prefix", value="r1_")],
    )
    try:
        assert node.model.actuated_joint_names[0] == "r1_joint0"
        assert np.all([s.link.startswith("r1_") for s in node.model.collision_shapes])
    finally:
        node.destroy_node()


def test_joint_states_lost_in_the_queue_are_counted(harness, rclpy_context):
    # 130 messages published while the twin does not spin: its keep-last queue (JOINT_STATES_DEPTH, 100) keeps
    # the newest 100 (the publisher's own keep-last-10 history is not what limits it: each is delivered at once)
    harness.send(NAMES, [0.0] * 6, 1)
    depth = robot_twin_node.JOINT_STATES_DEPTH
    n = depth + 30
    # a witness with a deeper queue, spun on its own: once it has all of them, DDS has delivered them to the
    # twin's queue too (the same writer, the same process), and the twin starts taking only then
    witness = rclpy.create_node("twin_test_witness", context=rclpy_context)
    seen: list[JointState] = []
    witness.create_subscription(JointState, "joint_states", seen.append, QoSProfile(depth=2 * n))
    wex = SingleThreadedExecutor(context=rclpy_context)
    wex.add_node(witness)
    try:
        assert spin_until(wex, lambda: harness.pub.get_subscription_count() == 2)
        for k in range(n):
            msg = JointState(name=list(NAMES), position=[0.001 * k] * 6)
            msg.header.stamp.sec = 2 + k
            harness.pub.publish(msg)
        assert spin_until(wex, lambda: len(seen) == n)
    finally:
        wex.shutdown()
        witness.destroy_node()
    # every message sent is either taken or counted lost (sequence gaps), and the newest one is taken
    assert spin_until(harness.ex, lambda: harness.twin.accepted + harness.twin.gaps.missed == n + 1)
    assert spin_until(harness.ex, lambda: harness.twin.twin.tracker.last_stamp_ns == (2 + n - 1) * 10**9)
    missed = harness.twin.gaps.missed
    assert 1 <= missed <= 30 and harness.twin.accepted == n + 1 - missed  # 30 when it had them all first
    assert spin_until(
        harness.ex, lambda: any(kv.key == "joint_states_missed" and kv.value == str(missed) for d in harness.diag
                                for kv in d.status[0].values), timeout=5.0,
    )  # fmt: skip


def _burst(h: Harness, n: int, sec0: int) -> None:
    """``n`` joint states stamped 1 ms apart, sent about every millisecond (a 1 kHz controller) while the
    executor spins in between."""
    for i in range(n):
        msg = JointState(name=list(NAMES), position=[0.001 * i] * 6)
        msg.header.stamp.sec, msg.header.stamp.nanosec = sec0, i * 1_000_000
        h.pub.publish(msg)
        h.ex.spin_once(timeout_sec=0.001)


def test_max_rate_merges_a_fast_controller_into_fewer_poses_and_the_newest_goes_out(rclpy_context):
    """At most max_rate poses a second: a 1 kHz burst gives fewer poses than messages (the states that came
    while the gate was closed are taken together and merged), every state is accepted (none lost in the
    queue), and the newest goes out with its stamp and positions."""
    rate = 20.0
    h = Harness(rclpy_context, max_rate=rate)  # 45 ms period: many states per period even on a loaded machine
    try:
        t0 = time.monotonic()
        _burst(h, 60, 1)
        last = 59 * 1_000_000
        assert spin_until(h.ex, lambda: h.poses and h.poses[-1].header.stamp.nanosec == last)
        elapsed = time.monotonic() - t0
        assert h.twin.accepted == 60 and h.twin.gaps.missed == 0  # the 100-deep queue holds all 60
        # every state accepted is in a pose: the newest of one, or merged into a newer one's
        assert h.twin.pending == 0 and h.conserved() and len(h.poses) == h.twin.published
        # merged (60 states came within a few periods), and at most one pose per 0.9 period however slowly
        # this machine took them
        assert h.twin.coalesced > 0
        assert h.twin.published <= 1 + elapsed / (0.9 / rate)
        assert h.twin.twin.tracker.positions == pytest.approx([0.059] * 6)
    finally:
        h.close()


def test_max_rate_zero_poses_every_message(rclpy_context):
    h = Harness(rclpy_context, max_rate=0.0, max_coalesce=0)
    try:
        for i in range(30):
            k = h.twin.accepted
            msg = JointState(name=list(NAMES), position=[0.001 * i] * 6)
            msg.header.stamp.sec, msg.header.stamp.nanosec = 1, i * 1_000_000
            h.pub.publish(msg)
            assert spin_until(h.ex, lambda k=k: h.twin.accepted > k)
        assert spin_until(h.ex, lambda: len(h.poses) == 30)
        assert h.twin.held == 0 and h.twin.coalesced == 0 and h.twin.published == 30
        assert [p.header.stamp.nanosec for p in h.poses] == [i * 1_000_000 for i in range(30)]
    finally:
        h.close()
