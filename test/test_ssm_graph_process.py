# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""robot_twin + separation_monitor as processes over DDS: a scripted person walks up to the robot and away.
The speed scale falls as it approaches, the protective stop comes no later than the true separation falls
below S_p, and it clears after the person leaves; both processes exit cleanly.

The walk is in lock step with the monitor: each step publishes the person where it is now (0.6 m/s in real
time) and waits for the status that names that step's stamp, so a loaded machine takes fewer, longer steps
but every row is the monitor's answer to that row's input."""

from __future__ import annotations

import numpy as np
import pytest
import rclpy
import trimesh
from rclpy.executors import SingleThreadedExecutor
from sensor_msgs.msg import JointState
from test_distance import _surface_samples

from rgbd_human_ssm.core.robot_model import load_robot_model
from rgbd_human_ssm.core.robot_twin import RobotTwin
from rgbd_human_ssm.ros.conversions import ns_to_stamp
from rgbd_human_ssm.ros.qos import JOINT_STATES_QOS
from rgbd_human_ssm.tools.graph_run import Graph, NodeSpec
from ssm_testkit.scripted_person import ScriptedPerson

from conftest import REPO, spin_until

pytestmark = [pytest.mark.graph, pytest.mark.slow]

Q = [0.0, -1.57, 1.57, 0.0, 0.0, 0.0]  # the robot stands still here
SPEED = 0.6  # m/s, the person's


def test_person_approaches_and_leaves(rclpy_context, tmp_path):
    # the processes' output is read line by line by the graph's reader threads (a chatty node cannot fill a
    # pipe and block); no parameter files (an empty config folder): the nodes' defaults and these
    graph = Graph(
        [
            NodeSpec("robot_twin", {"urdf_path": "package://rgbd_human_ssm/urdf/ur5e.urdf", "marker_rate": 0.0}),
            NodeSpec(
                "separation_monitor",
                {"restart_clear_time": 0.5, "human_timeout": 1.0, "robot_timeout": 0.5, "rate": 50.0},
            ),
        ],
        config_dir=tmp_path,
        log=lambda line: None,
    )
    node = rclpy.create_node("ssm_graph_peer", context=rclpy_context)
    ex = SingleThreadedExecutor(context=rclpy_context)
    ex.add_node(node)
    pub_js = node.create_publisher(JointState, "joint_states", JOINT_STATES_QOS)
    model = load_robot_model(REPO / "urdf" / "ur5e.urdf")
    names = list(model.actuated_joint_names)

    def robot_still(ns: int) -> None:  # the robot's joint states with the person's stamp
        js = JointState(name=names, position=Q)
        js.header.stamp = ns_to_stamp(ns)
        pub_js.publish(js)

    person = ScriptedPerson(node, ex, graph.dead, before=robot_still)
    V0, F = person.V0, person.F
    rows: list[tuple[float, dict[str, str]]] = []  # (x of the person, the monitor's status for it), approaching
    codes: dict[str, int] = {}
    graph.start()
    try:
        assert spin_until(
            ex,
            lambda: (
                (pub_js.get_subscription_count() > 0 and person.pub_mesh.get_subscription_count() > 0) or graph.dead()
            ),
            60.0,
        ), "the nodes never subscribed"
        assert not graph.dead(), graph.lines
        # far away first: the monitor restarts (0.5 s clear) and ramps up to full speed (0.5/s)
        cleared = lambda s: s["protective_stop"] == "False" and float(s["speed_scale"]) > 0.99  # noqa: E731
        person.hold(3.5, cleared, 30.0, "not cleared")
        x = person.walk(3.5, 0.6, SPEED, rows)  # approach at SPEED, in real time
        person.hold(x, lambda s: s["protective_stop"] == "True", 5.0, "no stop with the person 0.6 m from the base")
        person.walk(x, 3.5, SPEED)  # leave
        person.hold(
            3.5,
            lambda s: s["protective_stop"] == "False" and float(s["speed_scale"]) > 0.5,
            30.0,
            "did not clear after the person left",
        )
    finally:
        codes = graph.stop()
        ex.shutdown()
        node.destroy_node()
    assert codes == {"robot_twin": 0, "separation_monitor": 0}, (codes, graph.lines)
    scales = [float(s["speed_scale"]) for _, s in rows]
    assert all(s["closest_person"] == "3" for _, s in rows if "S_p_m" in s), rows[:3]
    assert scales[0] > 0.95 and min(scales) == 0.0, scales[:20]
    # the stop came no later than the true separation fell below the monitor's S_p. The truth is an oracle
    # that shares no code with the monitor: the exact point-to-mesh distance (trimesh) of dense samples of the
    # posed collision shapes (test_distance's brute force), an attained distance, so never below the truth
    st = RobotTwin(model).update(names, Q, 1)
    assert st is not None
    person_at_0 = trimesh.Trimesh(V0, F, process=False)
    pts = np.vstack(
        [
            _surface_samples(s, 0.01) @ trimesh.transformations.quaternion_matrix(np.roll(q, 1))[:3, :3].T + p
            for s, p, q in zip(model.collision_shapes, st.positions, st.quaternions, strict=True)
        ]
    )

    def oracle(x: float) -> float:
        return float(trimesh.proximity.closest_point(person_at_0, pts - [x, 0.0, 0.0])[1].min())

    def unsafe(i: int) -> bool:
        return oracle(rows[i][0]) < float(rows[i][1]["S_p_m"]) - 1e-3

    # the first unsafe row by bisection (x falls along the rows, the separation with it: the person walks
    # straight at the robot)
    lo, hi = 0, len(rows) - 1
    assert unsafe(hi) and not unsafe(lo)
    while hi - lo > 1:
        mid = (lo + hi) // 2
        lo, hi = (lo, mid) if unsafe(mid) else (mid, hi)
    first_unsafe = hi
    first_stop = next(i for i, (_, s) in enumerate(rows) if s["protective_stop"] == "True")
    # each row is the monitor's answer to that row's person: no allowance for the round trip
    assert first_stop <= first_unsafe, (first_stop, first_unsafe, rows[first_stop][0], rows[first_unsafe][0])
