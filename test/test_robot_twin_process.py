# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""robot_twin as a separate process over DDS (the console script, as a user runs it), and the twin demo's
driver (``ssm_testkit/twin_demo.py``) on a short run."""

from __future__ import annotations

import json
import os
import subprocess

import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseArray
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from rgbd_human_ssm.core.robot_model import load_robot_model
from rgbd_human_ssm.ros.qos import JOINT_STATES_QOS, LATCHED_QOS, ROBOT_STATE_QOS
from rgbd_human_ssm.tools.graph_run import Graph, NodeSpec, console_script

from conftest import REPO, spin_until

pytestmark = pytest.mark.graph

NAME = "robot_twin"


def _console_script(name: str) -> list[str]:
    try:
        return console_script(name)
    except FileNotFoundError as exc:
        pytest.fail(str(exc))


def _start(*ros_args: str) -> subprocess.Popen:
    """The console script with its output piped: for a process that exits by itself, read whole by
    ``communicate`` (which reads both pipes as they fill)."""
    env = dict(os.environ)  # carries ROS_DOMAIN_ID and ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST from conftest
    return subprocess.Popen(
        [*_console_script("robot_twin"), "--ros-args", *ros_args],
        cwd=REPO,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def test_twin_process_over_dds(rclpy_context, tmp_path):
    # the graph runner's reader thread takes the process' output line by line (a chatty node cannot fill a pipe
    # and block); an empty config folder: the node's defaults and these
    graph = Graph(
        [NodeSpec("robot_twin", {"urdf_path": "package://rgbd_human_ssm/urdf/ur5e.urdf", "marker_rate": 0.0})],
        config_dir=tmp_path,
        log=lambda line: None,
    )
    node = rclpy.create_node("twin_process_peer", context=rclpy_context)
    ex = SingleThreadedExecutor(context=rclpy_context)
    ex.add_node(node)
    poses: list[PoseArray] = []
    desc: list[String] = []
    diag: list[dict[str, str]] = []
    deep = QoSProfile(depth=1000, reliability=ROBOT_STATE_QOS.reliability)  # the test counts every message
    sub = node.create_subscription(PoseArray, "robot/collision_poses", poses.append, deep)
    node.create_subscription(String, "robot_description", desc.append, LATCHED_QOS)
    node.create_subscription(
        DiagnosticArray,
        "/diagnostics",
        lambda m: diag.extend({kv.key: kv.value for kv in s.values} for s in m.status if s.name.startswith(NAME)),
        10,
    )
    pub = node.create_publisher(JointState, "joint_states", JOINT_STATES_QOS)
    graph.start()
    try:
        # both directions matched (reliable: what is published from now on arrives)
        assert spin_until(
            ex, lambda: (pub.get_subscription_count() > 0 and sub.get_publisher_count() > 0) or graph.dead(), 30.0
        ), "robot_twin never matched joint_states and robot/collision_poses"
        assert not graph.dead(), graph.lines
        assert spin_until(ex, lambda: len(desc) == 1, 10.0), "no latched robot_description"
        names = list(load_robot_model(REPO / "urdf" / "ur5e.urdf").actuated_joint_names)
        sent = 0
        # 200 joint states in bursts of 40 (within the twin's keep-last-100 queue): the next burst goes once the
        # pose of the last one is back, so a slow machine paces the test, and none can be lost in a queue
        for burst in range(5):
            for _ in range(40):
                sent += 1
                msg = JointState(name=names, position=[0.001 * sent] * 6)
                msg.header.stamp.sec, msg.header.stamp.nanosec = 1, sent * 1_000_000
                pub.publish(msg)
            newest = sent * 1_000_000
            assert spin_until(ex, lambda n=newest: poses and poses[-1].header.stamp.nanosec == n, 10.0), burst
        stamps = [p.header.stamp.nanosec for p in poses]
        assert stamps == sorted(stamps) and len(set(stamps)) == len(stamps)
        last = poses[-1]
        assert last.header.frame_id == "world" and len(last.poses) == 9
        # the twin's own counts: every joint state taken (none lost in its queue), each the newest of a pose
        # that came back here or merged into a newer one's (max_rate)
        assert spin_until(ex, lambda: bool(diag) and diag[-1]["accepted"] == str(sent), 10.0), diag[-1:]
        d = diag[-1]
        assert d["joint_states_missed"] == "0" and d["pending"] == "0"
        assert int(d["published"]) == len(poses) and len(poses) + int(d["coalesced"]) == sent
        # a bad message does not kill it
        pub.publish(JointState(name=names, position=[float("nan")] * 6))
        msg = JointState(name=names, position=[0.5] * 6)
        msg.header.stamp.sec = 2
        pub.publish(msg)
        assert spin_until(ex, lambda: poses[-1].header.stamp.sec == 2, 10.0)
    finally:
        codes = graph.stop(timeout=10.0)
        ex.shutdown()
        node.destroy_node()
    assert codes == {NAME: 0}, graph.lines
    assert any("dropped a joint_states message: non_finite" in line for line in graph.lines[NAME]), graph.lines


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


@pytest.mark.slow
def test_twin_demo_short_run(tmp_path, capsys):
    """The twin demo's driver (``benchmarks/twin_demo.py``; ``bench_robot_twin.py``'s DDS part) on 2 s at 200 Hz:
    every joint state sent is accepted, the poses come back, and the summary is printed and written."""
    from ssm_testkit.twin_demo import print_twin_demo, run_twin_demo

    out = tmp_path / "summary.json"
    domain = int(os.environ["ROS_DOMAIN_ID"])  # stay in this test process's domain
    res = run_twin_demo(duration=2.0, rate=200.0, domain_id=domain, progress=False)
    print_twin_demo(res, out)
    text = capsys.readouterr().out
    assert res.twin_exit_code == 0 and res.received > 0, res.twin_log_tail
    data = json.loads(out.read_text())
    # paced by the demo's own loop, which catches up when it falls behind: at most the run's 400 (a loaded
    # machine may send fewer); every one accepted by the twin (none lost in its queue)
    assert 0 < data["sent"] <= 401
    assert data["twin_accepted"] == data["sent"] + data["warmup_sent"]
    # each accepted one is posed (max_rate 0) or merged into a newer one's pose (coalesced); the poses of the
    # warm-up that came back before the count was reset are not in ``received`` (at least the first one), and
    # a pose still in flight when the demo stopped listening may be missing (the 5 %)
    assert 0.95 * data["sent"] <= data["received"] + data["twin_coalesced"] <= data["sent"] + data["warmup_sent"] - 1
    assert data["twin_exit_code"] == 0
    assert data["latency_ms"]["p50"] < 1000.0  # sanity: stamps and clocks agree (both ends read one clock)
    assert "latency joint_states -> poses" in text
