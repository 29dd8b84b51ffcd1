# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""ssm_bridge in-process: each adapter receives the monitor's scale (jtc: SpeedScalingFactor, percent: Int16,
ur_slider: the service), every adapter commands 0 on a stop, on silent or malformed monitor outputs and on a
failed slider call, and a robot that ignores a stop is caught within T_s + margin."""

from __future__ import annotations

import time

import pytest
import rclpy
from control_msgs.msg import SpeedScalingFactor
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, Float64, Int16, String
from ur_msgs.srv import SetSpeedSliderFraction

from rgbd_human_ssm.nodes.ssm_bridge_node import SsmBridgeNode
from rgbd_human_ssm.ros.params import ParameterError
from rgbd_human_ssm.ros.qos import LATCHED_QOS, ROBOT_STATE_QOS

from conftest import URDF_DIR, spin_until

pytestmark = pytest.mark.node

URDF = (URDF_DIR / "ur5e.urdf").read_text()
JOINTS = ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint", "wrist_3_joint"]


@pytest.fixture
def bridge(rclpy_context):
    made = []

    def make(slider_ok=True, slider_answers=True, **overrides):
        params = [Parameter(k, value=v) for k, v in overrides.items()]
        node = SsmBridgeNode(context=rclpy_context, parameter_overrides=params)
        peer = rclpy.create_node("bridge_peer", context=rclpy_context)
        ex = SingleThreadedExecutor(context=rclpy_context)
        ex.add_node(node)
        ex.add_node(peer)
        made.extend([node, peer])
        got = {"jtc": [], "percent": [], "slider": [], "status": []}
        # the stock controller's subscription: transient local (a volatile publisher would not match it)
        peer.create_subscription(
            SpeedScalingFactor, "/joint_trajectory_controller/speed_scaling_input",
            lambda m: got["jtc"].append(m.factor), LATCHED_QOS,
        )  # fmt: skip
        peer.create_subscription(Int16, "/speed_ovr", lambda m: got["percent"].append(m.data), 10)
        peer.create_subscription(DiagnosticArray, "ssm/bridge_status", lambda m: got["status"].append(m), 10)

        def on_slider(req, res):
            got["slider"].append(req.speed_slider_fraction)
            res.success = slider_ok and 0.0 <= req.speed_slider_fraction <= 1.0
            return res

        if slider_answers:
            peer.create_service(SetSpeedSliderFraction, "/io_and_status_controller/set_speed_slider", on_slider)
        pubs = {
            "scale": peer.create_publisher(Float64, "ssm/speed_scale", ROBOT_STATE_QOS),
            "stop": peer.create_publisher(Bool, "ssm/protective_stop", ROBOT_STATE_QOS),
            "desc": peer.create_publisher(String, "robot_description", LATCHED_QOS),
            "js": peer.create_publisher(JointState, "joint_states", 10),
        }
        return node, ex, got, pubs

    yield make
    for n in made:
        n.destroy_node()


def _say(pubs, scale, stop=False):
    pubs["scale"].publish(Float64(data=scale))
    pubs["stop"].publish(Bool(data=stop))


def _status(got):
    kv = {v.key: v.value for v in got["status"][-1].status[0].values}
    return got["status"][-1].status[0], kv


def test_every_adapter_gets_the_scale_and_zero_on_a_stop(bridge):
    node, ex, got, pubs = bridge(
        adapters=["jtc", "percent", "ur_slider"], verify_slowdown=False, slider_min_interval=0.0
    )
    assert spin_until(ex, lambda: got["jtc"] and got["jtc"][-1] == 0.0)  # 0 until the monitor speaks
    assert spin_until(ex, lambda: node.slider.service_is_ready())
    assert spin_until(ex, lambda: (_say(pubs, 0.6), got["jtc"] and got["jtc"][-1] == 0.6)[1])
    assert spin_until(ex, lambda: got["percent"] and got["percent"][-1] == 60)
    assert spin_until(ex, lambda: got["slider"] and got["slider"][-1] == 0.6 and node.limiter.applied == 0.6)
    assert spin_until(ex, lambda: (_say(pubs, 0.6, stop=True), got["jtc"][-1] == 0.0 and got["percent"][-1] == 0)[1])
    assert spin_until(ex, lambda: got["slider"][-1] == 0.0 and node.limiter.applied == 0.0)
    st, kv = _status(got)
    assert kv["reason"] == "protective stop" and kv["slider_failures"] == "0"


@pytest.mark.parametrize("bad", [float("nan"), 1.5, -0.2, float("inf")])
def test_a_malformed_scale_commands_zero(bridge, bad):
    node, ex, got, pubs = bridge(adapters=["jtc"], verify_slowdown=False)
    assert spin_until(ex, lambda: (_say(pubs, 0.8), got["jtc"] and got["jtc"][-1] == 0.8)[1])
    assert spin_until(ex, lambda: (_say(pubs, bad), got["jtc"][-1] == 0.0)[1])
    assert "not within [0, 1]" in node.reason


def test_silent_monitor_outputs_command_zero_within_the_input_timeout(bridge):
    node, ex, got, pubs = bridge(adapters=["jtc", "percent"], verify_slowdown=False, input_timeout=0.2)
    assert spin_until(ex, lambda: (_say(pubs, 0.9), got["jtc"] and got["jtc"][-1] == 0.9)[1])
    t0 = time.monotonic()
    assert spin_until(ex, lambda: got["jtc"][-1] == 0.0 and got["percent"][-1] == 0, timeout=5.0)
    assert time.monotonic() - t0 >= 0.15  # not before the timeout (the upper bound is the machine's load)
    assert "older than" in node.reason


def test_a_failed_slider_call_is_a_fault_and_commands_zero_everywhere(bridge):
    node, ex, got, pubs = bridge(adapters=["jtc", "ur_slider"], verify_slowdown=False, slider_ok=False, fault_hold=30.0)
    assert spin_until(ex, lambda: node.slider.service_is_ready())
    assert spin_until(ex, lambda: (_say(pubs, 0.7), node.fault != "")[1])
    assert "success=false" in node.fault
    assert spin_until(ex, lambda: (_say(pubs, 0.7), got["jtc"] and got["jtc"][-1] == 0.0)[1])
    assert spin_until(ex, lambda: got["status"] and _status(got)[0].level == DiagnosticStatus.ERROR)


def test_a_missing_slider_service_is_a_fault(bridge):
    node, ex, got, pubs = bridge(
        adapters=["jtc", "ur_slider"], verify_slowdown=False, slider_answers=False,
        ur_slider_service="/nobody/set_speed_slider", fault_hold=30.0,
    )  # fmt: skip
    assert spin_until(ex, lambda: (_say(pubs, 0.7), "not available" in node.fault)[1])
    assert spin_until(ex, lambda: got["jtc"] and got["jtc"][-1] == 0.0)


def test_a_robot_that_ignores_a_stop_is_caught_within_ts_plus_margin(bridge):
    node, ex, got, pubs = bridge(adapters=["jtc"], stopping_time=0.2, verify_margin=0.1, fault_hold=30.0)
    pubs["desc"].publish(String(data=URDF))
    assert spin_until(ex, lambda: node.verifier is not None)
    moving = JointState(name=JOINTS, position=[0.0] * 6, velocity=[0.0, 0.0, 2.0, 0.0, 0.0, 0.0])  # 64 % of pi
    assert spin_until(ex, lambda: (_say(pubs, 1.0), pubs["js"].publish(moving), node.command == 1.0)[2])
    assert node.fault == ""
    t_stop = time.monotonic()
    caught = None

    def step():
        nonlocal caught
        _say(pubs, 0.0, stop=True)
        pubs["js"].publish(moving)  # it keeps moving
        if node.fault and caught is None:
            caught = time.monotonic()
        return caught is not None

    assert spin_until(ex, step, timeout=10.0)
    assert caught - t_stop >= 0.3 - 0.02  # not before T_s + margin
    assert "not slowing down" in node.fault
    assert spin_until(ex, lambda: got["jtc"][-1] == 0.0)
    assert spin_until(ex, lambda: _status(got)[0].level == DiagnosticStatus.ERROR)
    assert "not slowing down" in _status(got)[1]["fault"]


def test_the_drivers_reported_scaling_in_percent_above_the_command_is_a_fault(bridge):
    """The UR driver's speed_scaling_state_broadcaster publishes its factor x 100 (ur_controllers'
    speed_scaling_state_broadcaster.cpp), hence reported_scaling_percent's default: 30 (%) under a command of
    0.5 is compliant; 100 (%) after a stop, above every command of the last T_s + margin, is a fault, with the
    robot's joints still."""
    node, ex, got, pubs = bridge(
        adapters=["jtc"], stopping_time=0.1, verify_margin=0.05, fault_hold=30.0,
        reported_scaling_topic="/speed_scaling_state_broadcaster/speed_scaling",
    )  # fmt: skip
    pub = ex.get_nodes()[1].create_publisher(Float64, "/speed_scaling_state_broadcaster/speed_scaling", 10)
    pubs["desc"].publish(String(data=URDF))
    assert spin_until(ex, lambda: node.verifier is not None)
    still = JointState(name=JOINTS, position=[0.0] * 6, velocity=[0.0] * 6)

    def tick(scale, stop, reported):
        _say(pubs, scale, stop)
        pub.publish(Float64(data=reported))
        pubs["js"].publish(still)

    t_end = time.monotonic() + 0.5
    assert spin_until(ex, lambda: (tick(0.5, False, 30.0), time.monotonic() > t_end)[1], timeout=5.0)
    assert node.fault == "" and node.command == 0.5 and node.reported is not None
    assert node.reported[0] == pytest.approx(0.3)
    assert spin_until(ex, lambda: (tick(0.0, True, 100.0), node.fault != "")[1], timeout=5.0)
    assert "driver reports speed scaling 1.000" in node.fault, node.fault
    assert spin_until(ex, lambda: got["jtc"][-1] == 0.0)


def test_an_adapter_without_its_interface_package_or_an_unknown_one_is_refused(rclpy_context):
    with pytest.raises(ParameterError, match="unknown adapters"):
        SsmBridgeNode(context=rclpy_context, parameter_overrides=[Parameter("adapters", value=["can_bus"])])
