# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Stand-in robot controllers, each its own process, that take ``ssm_bridge``'s commands as the real ones do.

The support of ``test/test_ssm_bridge_graph.py`` and ``benchmarks/bench_bridge.py``. Neither the stock
joint_trajectory_controller (ros2_control) nor the UR driver is on PyPI; these speak exactly their interfaces:

``jtc``
    Subscribes ``control_msgs/msg/SpeedScalingFactor`` on ``speed_scaling_topic`` (the stock controller's
    ``~/speed_scaling_input``; reliable, transient local, keep last 1, as the controller subscribes) and
    executes a motion scaled by the factor: ``joint`` sweeps its range (a triangle wave, so the speed is
    constant between the turns) at ``speed`` x factor of its velocity limit, from the robot in ``urdf_path``.
    Publishes ``joint_states`` (positions and velocities of every actuated joint, the others held at
    ``posture``) at ``rate`` Hz. ``comply: false`` ignores the factor (a robot that does not slow down); it is
    read at every step, so it can be set on the running process (``ros2 param set``, rclpy's parameter client).
    Optionally also subscribes the monitor's ``ssm/speed_scale`` directly (``direct_topic``), the one-hop
    baseline of the bridge benchmark.
``ur``
    Serves ``ur_msgs/srv/SetSpeedSliderFraction`` on ``service`` (the driver's
    ``/io_and_status_controller/set_speed_slider``), answering ``success: answer`` (a fraction outside [0, 1]
    is refused, as the driver does).

Each command received is one line on stdout, ``CMD <kind> <value> <receive time ns>`` (kind ``jtc``,
``direct``, ``ur``; ``time.time_ns()``, the clock every process on the machine shares), read from the
process's output by :class:`rgbd_human_ssm.tools.graph_run.Graph`; :func:`commands` parses them.

    python -m ssm_testkit.controllers jtc --ros-args -p urdf_path:=urdf/ur5e.urdf [-p comply:=false]
    python -m ssm_testkit.controllers ur --ros-args [-p answer:=false]
"""

from __future__ import annotations

import sys
import time
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

from rgbd_human_ssm.core.robot_model import load_robot_model, resolve_package_path
from rgbd_human_ssm.ros.node_main import run_node
from rgbd_human_ssm.ros.qos import JOINT_STATES_QOS, ROBOT_STATE_QOS

#: the stock joint_trajectory_controller's speed-scaling subscription (ros2_controllers): transient local
JTC_SCALING_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)


def _say(kind: str, value: float) -> None:
    print(f"CMD {kind} {value!r} {time.time_ns()}", flush=True)


@dataclass(frozen=True)
class Command:
    """A command as a stand-in received it: ``kind`` (jtc, direct, ur), ``value``, ``t_ns`` (time.time_ns())."""

    kind: str
    value: float
    t_ns: int


def commands(lines: Iterable[str], kind: str | None = None) -> list[Command]:
    """The ``CMD`` lines of a stand-in's output (of ``kind``, or all), in order."""
    out = []
    for line in lines:
        parts = line.split()
        if len(parts) == 4 and parts[0] == "CMD" and (kind is None or parts[1] == kind):
            out.append(Command(parts[1], float(parts[2]), int(parts[3])))
    return out


class JtcStandIn(Node):
    """The joint_trajectory_controller stand-in (module docstring)."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("jtc_controller", **kwargs)
        from control_msgs.msg import SpeedScalingFactor

        decl = self.declare_parameter
        urdf = str(decl("urdf_path", "package://rgbd_human_ssm/urdf/ur5e.urdf").value)
        self.joint = str(decl("joint", "wrist_3_joint").value)
        posture = list(decl("posture", [0.0, -1.57, 1.57, 0.0, 0.0, 0.0]).value)
        self.speed = float(decl("speed", 0.5).value)
        decl("comply", True)  # read at every step: a test may set it on the running process
        rate = float(decl("rate", 100.0).value)
        topic = str(decl("speed_scaling_topic", "/joint_trajectory_controller/speed_scaling_input").value)
        direct = str(decl("direct_topic", "").value)
        model = load_robot_model(resolve_package_path(urdf))
        self.names = [j.name for j in model.actuated_joints]
        if self.joint not in self.names or len(posture) != len(self.names):
            raise ValueError(f"joint {self.joint!r} / posture {posture} do not fit the joints {self.names}")
        self.k = self.names.index(self.joint)
        self.q = np.asarray(posture, dtype=np.float64)
        j = model.actuated_joints[self.k]
        self.lo, self.hi = max(j.lower, -np.pi), min(j.upper, np.pi)  # (a continuous joint: one turn)
        self.vmax = float(model.velocity_limits()[self.k])
        self.factor = 1.0  # the stock controller starts at 1 (its default factor) until told otherwise
        self.direction = 1.0
        self.t = time.monotonic()
        self.pub = self.create_publisher(JointState, "joint_states", JOINT_STATES_QOS)
        self.create_subscription(SpeedScalingFactor, topic, self._on_factor, JTC_SCALING_QOS)
        if direct:
            self.create_subscription(Float64, direct, lambda m: _say("direct", float(m.data)), ROBOT_STATE_QOS)
        self.create_timer(1.0 / rate, self._step)

    def _on_factor(self, msg: Any) -> None:
        _say("jtc", float(msg.factor))
        if msg.factor >= 0.0:  # (the controller refuses a negative factor)
            self.factor = float(msg.factor)

    def _step(self) -> None:
        now = time.monotonic()
        dt, self.t = now - self.t, now
        comply = bool(self.get_parameter("comply").value)
        v = self.speed * self.vmax * (self.factor if comply else 1.0)
        x = self.q[self.k] + self.direction * v * dt
        if not self.lo <= x <= self.hi:  # turn at the limit
            self.direction = -self.direction
            x = min(max(x, self.lo), self.hi)
        self.q[self.k] = x
        qd = np.zeros_like(self.q)
        qd[self.k] = self.direction * v
        msg = JointState(name=self.names, position=self.q.tolist(), velocity=qd.tolist())
        msg.header.stamp = self.get_clock().now().to_msg()
        self.pub.publish(msg)


class UrStandIn(Node):
    """The UR driver's speed-slider service stand-in (module docstring)."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("ur_driver", **kwargs)
        from ur_msgs.srv import SetSpeedSliderFraction

        self.answer = bool(self.declare_parameter("answer", True).value)
        service = str(self.declare_parameter("service", "/io_and_status_controller/set_speed_slider").value)
        self.create_service(SetSpeedSliderFraction, service, self._on_call)

    def _on_call(self, request: Any, response: Any) -> Any:
        value = float(request.speed_slider_fraction)
        _say("ur", value)
        response.success = self.answer and 0.0 <= value <= 1.0
        return response


def main(argv: list[str] | None = None) -> int:
    """``python -m ssm_testkit.controllers {jtc,ur} [--ros-args ...]``."""
    argv = list(sys.argv if argv is None else argv)
    kinds = {"jtc": (JtcStandIn, "jtc_controller"), "ur": (UrStandIn, "ur_driver")}
    if len(argv) < 2 or argv[1] not in kinds:
        print(f"usage: python -m ssm_testkit.controllers {{{','.join(kinds)}}} [--ros-args ...]", file=sys.stderr)
        return 2
    factory, name = kinds[argv[1]]
    return run_node(factory, name, [argv[0], *argv[2:]])


if __name__ == "__main__":
    sys.exit(main())
