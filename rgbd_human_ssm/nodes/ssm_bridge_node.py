# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""ssm_bridge: the monitor's speed scale and protective stop into what robot controllers take, verified.

Subscribes:
    ssm/speed_scale (std_msgs/Float64), ssm/protective_stop (std_msgs/Bool): the separation monitor's outputs
        (reliable, as it publishes them).
    joint_states (sensor_msgs/JointState): the robot's measured motion, for the verified slowdown.
    robot_description (std_msgs/String, transient local): the joints' velocity limits.
    ``reported_scaling_topic`` (std_msgs/Float64, optional): the UR driver's applied speed scaling.

Adapters (``adapters``, any of):
    ``jtc``: control_msgs/msg/SpeedScalingFactor on ``jtc_topic`` (the stock joint_trajectory_controller's
        ``~/speed_scaling_input``). QoS reliable, transient local, keep last 1: the controller's subscription
        is transient local (ros2_controllers' speed scaling docs), which a volatile publisher does not match;
        a controller that (re)starts gets the current command at once, a 0 included.
    ``ur_slider``: ur_msgs/srv/SetSpeedSliderFraction on ``ur_slider_service`` (the UR driver's
        ``/io_and_status_controller/set_speed_slider``), rate-limited with hysteresis (core/bridge.py's
        SliderLimiter); every response is checked, and a failed or timed-out call is a fault.
    ``percent``: std_msgs/Int16 0..100 on ``percent_topic`` (the peers' override percentage; rounded down),
        same QoS as ``jtc``.

Fail-safe: every adapter commands 0 when the stop is asserted, when the monitor's outputs are missing or
older than ``input_timeout``, when a value is not a number in [0, 1], and while the bridge is in fault: a
failed slider call, or a robot that did not slow down (core/bridge.py's SlowdownVerifier: not within the
commanded fraction of its velocity limits ``stopping_time`` + ``verify_margin`` after a command; or a reported
scaling above the command). A fault holds for ``fault_hold`` s after its cause is gone.

Publishes:
    ssm/bridge_status (diagnostic_msgs/DiagnosticArray, reliable): the command, why it is 0, the fault.
    /diagnostics: the same, at most 1 Hz and on every change of level.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, Float64, Int16, String

from ..core.bridge import SliderLimiter, SlowdownVerifier, VerifierConfig, commanded_scale, percent
from ..core.robot_model import URDFError, load_robot_model
from ..ros.node_main import run_node
from ..ros.params import ParameterError, ParamSpec, declare_parameters, one_of
from ..ros.qos import DIAGNOSTICS_QOS, JOINT_STATES_QOS, LATCHED_QOS, ROBOT_STATE_QOS

NODE_NAME = "ssm_bridge"
ADAPTERS = ("jtc", "ur_slider", "percent")
#: the driver's reported scaling is checked while younger than this many ``input_timeout``s (it is published
#: slower than the monitor's outputs, and a missing report is no fault: the joint speed is still checked)
REPORTED_AGE_FACTOR = 4.0


def _adapters(value: Any) -> str | None:
    bad = [a for a in value if a not in ADAPTERS]
    if bad:
        return f"unknown adapters {bad} (use {', '.join(ADAPTERS)})"
    return None if value else "name at least one adapter"


PARAMS = (
    ParamSpec("adapters", ["jtc"], f"Controllers to command, any of {', '.join(ADAPTERS)}.", check=_adapters),
    ParamSpec("jtc_topic", "/joint_trajectory_controller/speed_scaling_input", "jtc: the controller's input topic."),
    ParamSpec("ur_slider_service", "/io_and_status_controller/set_speed_slider", "ur_slider: the driver's service."),
    ParamSpec("percent_topic", "/speed_ovr", "percent: the Int16 0..100 override topic."),
    ParamSpec(
        "reported_scaling_topic", "", "The driver's applied scaling (Float64), checked against the command; '' none."
    ),
    ParamSpec(
        "reported_scaling_percent",
        True,
        "The reported scaling is in percent (0..100), as the UR driver's speed_scaling_state_broadcaster publishes "
        "it (its factor x 100); false: a fraction (0..1).",
    ),
    ParamSpec("input_timeout", 0.25, "Monitor outputs older than this command 0, s.", minimum=0.01, maximum=10.0),
    ParamSpec("rate", 50.0, "Checks (staleness, slider, verification) per second, Hz.", minimum=1.0, maximum=1000.0),
    ParamSpec("slider_hysteresis", 0.05, "ur_slider: least change sent, fraction.", minimum=0.0, maximum=0.5),
    ParamSpec(
        "slider_min_interval", 0.2, "ur_slider: s between calls that raise the speed.", minimum=0.0, maximum=10.0
    ),
    ParamSpec("slider_timeout", 0.5, "ur_slider: s to wait for a response (then a fault).", minimum=0.01, maximum=10.0),
    ParamSpec("verify_slowdown", True, "Check the robot's measured speed against the command."),
    ParamSpec(
        "stopping_time", 0.3, "T_s: the robot's stopping time, s (the monitor's T_s).", minimum=0.0, maximum=10.0
    ),
    ParamSpec("verify_margin", 0.05, "Extra time the robot has to slow down, s.", minimum=0.0, maximum=10.0),
    ParamSpec(
        "nominal_speed", 1.0, "Programmed speed as a fraction of the velocity limits.", minimum=0.01, maximum=1.0
    ),
    ParamSpec(
        "speed_tolerance", 0.03, "Speed allowed above the command, fraction of the limits.", minimum=0.0, maximum=0.5
    ),
    ParamSpec(
        "fault_hold", 1.0, "A fault commands 0 for this long after its cause is gone, s.", minimum=0.0, maximum=60.0
    ),
    ParamSpec(
        "status_on",
        "change",
        "When ssm/bridge_status goes out: change or every check.",
        check=one_of(("change", "every")),
    ),
)


class SsmBridgeNode(Node):
    """The bridge (module docstring)."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(NODE_NAME, **kwargs)
        p = declare_parameters(self, PARAMS)
        self.p = p
        self.adapters = tuple(dict.fromkeys(p["adapters"]))
        self.scale: tuple[float, float] | None = None  # (value, arrival monotonic s)
        self.stop: tuple[bool, float] | None = None
        self.reported: tuple[float, float] | None = None
        self.command = 0.0
        self.reason = "no monitor output yet"
        self.fault = ""  # the bridge's own fault ("" none)
        self.fault_until = 0.0
        self.faults = 0
        self.bad_inputs = 0
        self.verifier: SlowdownVerifier | None = None
        self.joint_names: list[str] = []
        self._last_sent: float | None = None
        self._last_diag = (0.0, -1)
        self._started = time.monotonic()
        self.pub_jtc = self.pub_percent = self.slider = None
        if "jtc" in self.adapters:
            try:
                from control_msgs.msg import SpeedScalingFactor
            except ImportError as exc:
                raise ParameterError(
                    "the jtc adapter needs control_msgs (a ROS install, or `python interfaces/build.py`)"
                ) from exc
            self._SpeedScalingFactor = SpeedScalingFactor
            self.pub_jtc = self.create_publisher(SpeedScalingFactor, p["jtc_topic"], LATCHED_QOS)
        if "percent" in self.adapters:
            self.pub_percent = self.create_publisher(Int16, p["percent_topic"], LATCHED_QOS)
        if "ur_slider" in self.adapters:
            try:
                from ur_msgs.srv import SetSpeedSliderFraction
            except ImportError as exc:
                raise ParameterError(
                    "the ur_slider adapter needs ur_msgs (a ROS install, or `python interfaces/build.py`)"
                ) from exc
            self._Slider = SetSpeedSliderFraction
            self.slider = self.create_client(SetSpeedSliderFraction, p["ur_slider_service"])
            self.limiter = SliderLimiter(p["slider_hysteresis"], p["slider_min_interval"], p["slider_timeout"])
            self._future: Any = None
        self.pub_status = self.create_publisher(DiagnosticArray, "ssm/bridge_status", ROBOT_STATE_QOS)
        self.pub_diag = self.create_publisher(DiagnosticArray, "/diagnostics", DIAGNOSTICS_QOS)
        self.create_subscription(Float64, "ssm/speed_scale", self._on_scale, ROBOT_STATE_QOS)
        self.create_subscription(Bool, "ssm/protective_stop", self._on_stop, ROBOT_STATE_QOS)
        if p["verify_slowdown"]:
            self.create_subscription(String, "robot_description", self._on_description, LATCHED_QOS)
            self.create_subscription(JointState, "joint_states", self._on_joint_state, JOINT_STATES_QOS)
        if p["reported_scaling_topic"]:
            self.create_subscription(Float64, p["reported_scaling_topic"], self._on_reported, ROBOT_STATE_QOS)
        self.create_timer(1.0 / p["rate"], self._tick)
        self._apply(time.monotonic())  # 0 until the monitor speaks
        self.get_logger().info(f"ssm_bridge: adapters {', '.join(self.adapters)}")

    # ------------------------------------------------------------------------------------------ inputs
    def _bad(self, what: str) -> None:
        self.bad_inputs += 1
        self.get_logger().warning(f"{what}: dropped", throttle_duration_sec=1.0)

    def _on_scale(self, msg: Float64) -> None:
        self.scale = (float(msg.data), time.monotonic())  # a bad value is judged (0) by commanded_scale
        self._apply(self.scale[1])

    def _on_stop(self, msg: Bool) -> None:
        self.stop = (bool(msg.data), time.monotonic())
        self._apply(self.stop[1])

    def _on_reported(self, msg: Float64) -> None:
        v = float(msg.data) / (100.0 if self.p["reported_scaling_percent"] else 1.0)
        if not math.isfinite(v):
            self._bad(f"reported scaling {msg.data!r}")
            return
        self.reported = (v, time.monotonic())

    def _on_description(self, msg: String) -> None:
        try:
            model = load_robot_model(robot_description=msg.data)
        except (URDFError, ValueError) as exc:
            self._bad(f"robot_description: {exc}")
            return
        self.joint_names = [j.name for j in model.actuated_joints]
        cfg = VerifierConfig(
            self.p["stopping_time"], self.p["verify_margin"], self.p["nominal_speed"], self.p["speed_tolerance"]
        )
        self.verifier = SlowdownVerifier(model.velocity_limits(), cfg)
        self.verifier.command(time.monotonic(), self.command)

    def _on_joint_state(self, msg: JointState) -> None:
        v = self.verifier
        if v is None:
            return
        index = {n: i for i, n in enumerate(msg.name)}
        if len(msg.position) != len(msg.name) or any(n not in index for n in self.joint_names):
            self._bad("joint_states without every joint of robot_description")
            return
        sel = [index[n] for n in self.joint_names]
        q = np.asarray(msg.position, dtype=np.float64)[sel]
        qd = np.asarray(msg.velocity, dtype=np.float64)[sel] if len(msg.velocity) == len(msg.name) else None
        if not np.isfinite(q).all():
            self._bad("joint_states with a non-finite position")
            return
        now = time.monotonic()
        reported = None
        if self.reported is not None and now - self.reported[1] <= self.p["input_timeout"] * REPORTED_AGE_FACTOR:
            reported = self.reported[0]
        why = v.check(now, q, qd, reported)
        if why:
            self._set_fault(now, why)

    # ------------------------------------------------------------------------------------------ output
    def _set_fault(self, now: float, why: str) -> None:
        if not self.fault:
            self.faults += 1
            self.get_logger().error(f"{why}: commanding 0")
        self.fault = why
        self.fault_until = now + self.p["fault_hold"]
        self._apply(now, slider=False)  # (the slider is driven on the next check: 0 now)

    def _apply(self, now: float, slider: bool = True) -> None:
        """Compute the command and send it to the topic adapters when it changed (or was never sent), and drive
        the slider (``slider``)."""
        if self.fault and now >= self.fault_until:
            self.get_logger().info(f"fault cleared ({self.fault})")
            self.fault = ""
        ages = [None if x is None else now - x[1] for x in (self.scale, self.stop)]
        cmd, why = commanded_scale(
            None if self.scale is None else self.scale[0], ages[0],
            None if self.stop is None else self.stop[0], ages[1], self.p["input_timeout"], bool(self.fault),
        )  # fmt: skip
        if why == "bridge fault":
            why = f"bridge fault: {self.fault}"
        changed = cmd != self.command or why != self.reason
        self.command, self.reason = cmd, why
        if self.verifier is not None:
            self.verifier.command(now, cmd)
        if cmd != self._last_sent:
            if self.pub_jtc is not None:
                self.pub_jtc.publish(self._SpeedScalingFactor(factor=cmd))
            if self.pub_percent is not None:
                self.pub_percent.publish(Int16(data=percent(cmd)))
            self._last_sent = cmd
        if slider and self.slider is not None:
            self._drive_slider(now)
        if changed or self.p["status_on"] == "every":
            self._publish_status(now)

    def _drive_slider(self, now: float) -> None:
        lim = self.limiter
        if lim.expired(now):
            self._future = None
            self._set_fault(now, f"set_speed_slider: no response within {lim.timeout:.3g} s")
            return
        if not lim.due(now, self.command):
            return
        if not self.slider.service_is_ready():
            if now - self._started < lim.timeout:
                return  # discovery: the driver's service may not be known yet; tried again on the next check
            lim.unavailable()
            self._set_fault(now, f"set_speed_slider: service {self.p['ur_slider_service']} not available")
            return
        value = lim.decide(now, self.command)
        self._future = self.slider.call_async(self._Slider.Request(speed_slider_fraction=float(value)))
        self._future.add_done_callback(self._on_slider_done)

    def _on_slider_done(self, future: Any) -> None:
        if future is not self._future:
            return  # a call that timed out already
        self._future = None
        try:
            ok = bool(future.result().success)
        except Exception as exc:  # any failure of the call is a fault
            ok = False
            self.get_logger().error(f"set_speed_slider failed: {exc}")
        self.limiter.done(ok)
        if not ok:
            self._set_fault(time.monotonic(), "set_speed_slider: the driver answered success=false")

    def _tick(self) -> None:
        now = time.monotonic()
        self._apply(now)
        if now - self._last_diag[0] >= 1.0:
            self._publish_status(now)

    def _publish_status(self, now: float) -> None:
        level = DiagnosticStatus.OK
        if self.fault:
            level = DiagnosticStatus.ERROR
        elif self.command == 0.0 and self.reason not in ("protective stop",):
            level = DiagnosticStatus.WARN
        text = f"commanding {self.command:.3f}" + (f" ({self.reason})" if self.reason else "")
        values = {
            "command": f"{self.command:.4f}",
            "reason": self.reason,
            "fault": self.fault,
            "faults": str(self.faults),
            "adapters": ",".join(self.adapters),
            "bad_inputs": str(self.bad_inputs),
        }
        if self.verifier is not None:
            values["robot_speed_fraction"] = f"{self.verifier.speed:.4f}"
            values["allowed_speed_fraction"] = f"{min(self.verifier.allowed, 9.99):.4f}"
        else:
            values["robot_speed_fraction"] = (
                "unverified (no robot_description yet)" if self.p["verify_slowdown"] else "off"
            )
        if self.slider is not None:
            lim = self.limiter
            values.update(
                slider_applied=str(lim.applied), slider_calls=str(lim.calls), slider_failures=str(lim.failures)
            )
        st = DiagnosticStatus(level=level, name=f"{self.get_name()}: command", message=text, hardware_id=NODE_NAME)
        st.values = [KeyValue(key=k, value=v) for k, v in values.items()]
        arr = DiagnosticArray(status=[st])
        arr.header.stamp = self.get_clock().now().to_msg()
        self.pub_status.publish(arr)
        last_t, last_level = self._last_diag
        if level != last_level or now - last_t >= 1.0:
            self.pub_diag.publish(arr)
            self._last_diag = (now, level)


def main(args: list[str] | None = None) -> int:
    """Console script: ``ros2 run rgbd_human_ssm ssm_bridge``."""
    return run_node(SsmBridgeNode, NODE_NAME, args)
