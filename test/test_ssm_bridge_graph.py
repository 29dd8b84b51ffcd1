# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""The monitor's outputs reach the controllers over DDS, between real processes, and a robot that ignores them
is caught: robot_twin, separation_monitor and ssm_bridge (adapters jtc and ur_slider) run as processes beside
two stand-in controller processes (ssm_testkit.controllers): a joint_trajectory_controller that takes
SpeedScalingFactor and moves the robot by it (its joint_states feed the twin and the bridge's verified
slowdown), and a UR driver that serves set_speed_slider.

A scripted person walks up to the robot and away, in lock step with the monitor (as test_ssm_graph_process):
the controller's factor follows the monitor's scale down to 0 at the stop and back up after, the slider is
called only past its hysteresis and rate limit, and the compliant robot is never flagged. Then the
controller stops obeying (its ``comply`` parameter, set on the running process): at the next stop the bridge
flags it no earlier than T_s + margin after its command, commands 0, and the monitor's own ssm/status names
the bridge's fault and holds the stop until the robot obeys again. How soon (issue 17's T_s + 100 ms) is
benchmarks/bench_bridge.py's figure, not a wall-clock assert here."""

from __future__ import annotations

import os
import time

import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.msg import Parameter as ParameterMsg
from rcl_interfaces.msg import ParameterType, ParameterValue
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter_client import AsyncParameterClient
from std_msgs.msg import Float64

from rgbd_human_ssm.ros.qos import ROBOT_STATE_QOS
from rgbd_human_ssm.tools.graph_run import Graph, NodeSpec
from ssm_testkit.controllers import commands
from ssm_testkit.scripted_person import ScriptedPerson, status_values

from conftest import REPO, spin_until

pytestmark = [pytest.mark.graph, pytest.mark.slow]

SPEED = 0.6  # m/s, the person's
T_S, MARGIN = 0.3, 0.05  # the bridge's stopping_time and verify_margin
HYSTERESIS, MIN_INTERVAL = 0.05, 0.2


def test_controllers_follow_the_monitor_and_a_robot_that_ignores_it_is_caught(rclpy_context, tmp_path):
    urdf = str(REPO / "urdf" / "ur5e.urdf")
    graph = Graph(
        [
            NodeSpec("robot_twin", {"urdf_path": urdf, "marker_rate": 0.0}),
            NodeSpec(
                "separation_monitor",
                {"restart_clear_time": 0.5, "human_timeout": 1.0, "robot_timeout": 0.5, "rate": 50.0},
            ),
            NodeSpec(
                "ssm_bridge",
                {
                    "adapters": ["jtc", "ur_slider"],
                    "stopping_time": T_S,
                    "verify_margin": MARGIN,
                    "fault_hold": 0.5,
                    "slider_hysteresis": HYSTERESIS,
                    "slider_min_interval": MIN_INTERVAL,
                    # a loaded CI machine may take seconds to discover the service: not this test's fault
                    "slider_timeout": 5.0,
                },
            ),
            NodeSpec("jtc_controller", {"urdf_path": urdf, "speed": 0.5}, module="ssm_testkit.controllers jtc"),
            NodeSpec("ur_driver", {}, module="ssm_testkit.controllers ur"),
        ],
        config_dir=tmp_path,
        env={**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")])},
        log=lambda line: None,
    )
    node = rclpy.create_node("bridge_graph_peer", context=rclpy_context)
    ex = SingleThreadedExecutor(context=rclpy_context)
    ex.add_node(node)
    bridge: list[tuple[int, dict[str, str]]] = []  # (receive time ns, the bridge's status)
    scales: set[float] = set()  # every speed scale the monitor published
    node.create_subscription(
        DiagnosticArray,
        "ssm/bridge_status",
        lambda m: bridge.append((time.time_ns(), status_values(m))),
        ROBOT_STATE_QOS,
    )
    node.create_subscription(Float64, "ssm/speed_scale", lambda m: scales.add(float(m.data)), ROBOT_STATE_QOS)
    person = ScriptedPerson(node, ex, graph.dead)  # (the robot's joint states come from the jtc stand-in)
    params = AsyncParameterClient(node, "jtc_controller")
    marks: dict[str, int] = {}
    codes: dict[str, int] = {}
    graph.start()
    try:
        assert spin_until(ex, lambda: person.pub_mesh.get_subscription_count() > 0 or bool(graph.dead()), 60.0)
        assert not graph.dead(), graph.lines
        step, hold = person.step, person.hold

        def received(kind: str) -> list:
            return commands(graph.lines["jtc_controller" if kind == "jtc" else "ur_driver"], kind)

        def full_speed(s: dict[str, str]) -> bool:
            jtc, ur = received("jtc"), received("ur")
            return (
                s["protective_stop"] == "False" and float(s["speed_scale"]) > 0.99
                and bool(jtc) and jtc[-1].value > 0.99 and bool(ur) and ur[-1].value > 0.99
            )  # fmt: skip

        # far away: the monitor restarts and ramps up; both controllers are told (near) full speed
        hold(3.5, full_speed, 60.0, "the controllers never got full speed")
        marks["approach"] = time.time_ns()
        x = person.walk(3.5, 0.6, SPEED)
        hold(x, lambda s: s["protective_stop"] == "True", 5.0, "no stop with the person 0.6 m from the base")
        marks["stop"] = time.time_ns()
        assert spin_until(ex, lambda: received("jtc")[-1].value == 0.0 and received("ur")[-1].value == 0.0, 10.0)
        person.walk(x, 3.5, SPEED)
        hold(3.5, full_speed, 30.0, "the controllers did not get full speed after the person left")
        marks["compliant_end"] = time.time_ns()
        assert not any(b["fault"] for _, b in bridge), [b for _, b in bridge if b["fault"]][:3]

        # the controller stops obeying; the person comes close again
        fut = params.set_parameters(
            [ParameterMsg(name="comply", value=ParameterValue(type=ParameterType.PARAMETER_BOOL, bool_value=False))]
        )
        assert spin_until(ex, fut.done, 10.0) and fut.result().results[0].successful
        n_bridge = len(bridge)
        marks["ignoring"] = time.time_ns()
        hold(0.6, lambda s: s["protective_stop"] == "True", 5.0, "no stop with the person 0.6 m from the base")
        assert spin_until(ex, lambda: any(b["fault"] for _, b in bridge[n_bridge:]), 10.0), bridge[-1:]
        t_fault, fault = next((t, b) for t, b in bridge[n_bridge:] if b["fault"])
        assert "not slowing down" in fault["fault"] and fault["command"] == "0.0000", fault
        # the monitor's own status names it, and holds the stop while the person is far and the robot ignores 0
        hold(
            3.5,
            lambda s: "controller bridge in fault" in s["reason"] and "not slowing down" in s["bridge_fault"],
            10.0,
            "ssm/status did not name the bridge's fault",
        )
        t_end = time.monotonic() + 2.0
        while time.monotonic() < t_end:
            s = step(3.5, 0.0)
            assert s["protective_stop"] == "True" and s["bridge_fault"], s
        # the robot obeys again: the fault clears (fault_hold 0.5 s), the monitor restarts
        fut = params.set_parameters(
            [ParameterMsg(name="comply", value=ParameterValue(type=ParameterType.PARAMETER_BOOL, bool_value=True))]
        )
        assert spin_until(ex, fut.done, 10.0) and fut.result().results[0].successful
        hold(3.5, full_speed, 30.0, "no recovery after the robot obeyed again")
    finally:
        codes = graph.stop()
        ex.shutdown()
        node.destroy_node()
    assert codes == dict.fromkeys(
        ("robot_twin", "separation_monitor", "ssm_bridge", "jtc_controller", "ur_driver"), 0
    ), (
        codes,
        {k: v[-10:] for k, v in graph.lines.items()},
    )
    jtc, ur = received("jtc"), received("ur")
    approach = [c for c in jtc if marks["approach"] <= c.t_ns <= marks["compliant_end"]]
    # the factor is the monitor's scale, exactly, or the bridge's own 0 (the stop): nothing else
    assert all(c.value in scales or c.value == 0.0 for c in jtc), [c for c in jtc if c.value not in scales][:5]
    values = [c.value for c in approach]
    assert values[0] > 0.95 and 0.0 in values and 0.0 < min(v for v in values if v > 0) < 0.9, values[:30]
    assert values[-1] > 0.99
    # the slider: far fewer calls than factors, each past the hysteresis (or to 0 or 1), and never two raises
    # within the rate limit (receive times: a loaded machine spaces them further, not closer; 50 ms slack)
    u = [c for c in ur if marks["approach"] <= c.t_ns <= marks["compliant_end"]]
    assert 0.0 in [c.value for c in u] and len(u) < len(approach), (len(u), len(approach))
    for a, b in zip(u, u[1:], strict=False):
        assert abs(b.value - a.value) >= HYSTERESIS - 1e-9 or b.value in (0.0, 1.0), (a, b)
        if b.value > a.value:
            assert (b.t_ns - a.t_ns) * 1e-9 >= MIN_INTERVAL - 0.05, (a, b)
    # escalation: the fault came no earlier than T_s + margin after the controller was told 0 (its 0 arrived
    # after the bridge commanded it, so a little slack for that hop)
    zero = next(c for c in jtc if c.t_ns >= marks["ignoring"] and c.value == 0.0)
    assert (t_fault - zero.t_ns) * 1e-9 >= T_S + MARGIN - 0.02, (t_fault - zero.t_ns) * 1e-9
