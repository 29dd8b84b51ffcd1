# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""``robot_twin``: the robot's digital twin from its URDF and ``/joint_states``.

Topic names are relative (namespace and remapping apply), except ``/diagnostics``.

Subscribes:
    ``/joint_states`` (sensor_msgs/JointState): any order or subset of names.
Publishes:
    ``/robot_description`` (std_msgs/String, latched): the URDF as parsed (xacro expanded, prefix applied).
    ``/robot/collision_poses`` (geometry_msgs/PoseArray, frame ``world_frame``): one pose ``T_world_shape``
        per collision shape, in the order of ``RobotModel.collision_shapes`` (links in URDF order, their
        ``<collision>`` elements in order), stamped with the joint state's stamp; at most ``max_rate`` Hz
        (a joint state arriving at least a period after the last pose goes out at once; one within the period
        is merged into the next pose, sent within 1.5 periods of the last), so a 1 kHz controller does not cost 1 kHz of
        kinematics and messages downstream.
    ``/robot/markers`` (visualization_msgs/MarkerArray): the collision shapes for RViz (ns = link,
        id = shape index), at most ``marker_rate`` Hz and only while someone subscribes.
    ``/diagnostics`` (diagnostic_msgs/DiagnosticArray): input rate and age, accepted/rejected counts, the
        last rejection, per-message cost.
"""

from __future__ import annotations

import math
import sys
import time
from collections import deque
from pathlib import Path
from typing import Any

import numpy as np
import torch
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseArray
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile
from sensor_msgs.msg import JointState
from std_msgs.msg import Header, String
from visualization_msgs.msg import MarkerArray

from ..core.joint_state import JointStateRejected
from ..core.robot_model import URDFError, load_robot_model, resolve_package_path
from ..core.robot_twin import RobotTwin
from ..core.stamps import stamp_step
from ..core.transforms import QuaternionError, pose_to_matrix
from ..ros.conversions import ns_to_stamp, pose_array, shape_markers, stamp_to_ns, update_markers
from ..ros.node_main import run_node
from ..ros.params import (
    ParameterError,
    ParamSpec,
    declare_parameters,
    existing_path,
    existing_paths,
    finite,
    in_range,
    resolve_path,
)
from ..ros.qos import DIAGNOSTICS_QOS, JOINT_STATES_QOS, LATCHED_QOS, MARKERS_QOS, ROBOT_STATE_QOS
from ..ros.sequence import SequenceGaps
from ..ros.take import take_waiting
from ..ros.throttle import PerReasonThrottle, RateGate

NODE_NAME = "robot_twin"


def _non_empty(value: Any) -> str | None:
    return None if str(value).strip() else "must not be empty"


def _urdf_file(value: str) -> Path:
    """``urdf_path`` as read: ``package://`` through the ament index, other paths resolved."""
    return resolve_package_path(value) if value.startswith("package://") else resolve_path(value)


def _urdf_file_error(value: str) -> str | None:
    if not value:
        return None
    try:
        path = _urdf_file(value)
    except URDFError as exc:
        return str(exc)
    return existing_path("file", (".urdf", ".xacro", ".xml"))(str(path))


PARAMS = (
    ParamSpec(
        "urdf_path",
        "",
        "URDF or .xacro file of the robot (exclusive with robot_description).",
        check=lambda v: _urdf_file_error(v),
    ),
    ParamSpec("robot_description", "", "URDF XML text of the robot (exclusive with urdf_path)."),
    ParamSpec("xacro_args", [], "xacro arguments, each 'name:=value'.", array_type=Parameter.Type.STRING_ARRAY),
    ParamSpec("prefix", "", "Prepended to every link and joint name of the URDF (e.g. 'left_')."),
    ParamSpec(
        "mesh_search_paths",
        [],
        "Folders to look for collision meshes in.",
        array_type=Parameter.Type.STRING_ARRAY,
        check=existing_paths("dir"),
    ),
    ParamSpec("world_frame", "world", "frame_id of the published poses and markers.", check=_non_empty),
    ParamSpec("base_position", [0.0, 0.0, 0.0], "Robot root link position in world_frame, m.", check=finite(3)),
    ParamSpec(
        "base_orientation",
        [0.0, 0.0, 0.0, 1.0],
        "Robot root link orientation in world_frame, quaternion x, y, z, w (unit norm).",
        check=finite(4),
    ),
    ParamSpec(
        "limit_tolerance",
        0.02,
        "How far a joint position may lie outside its URDF limits and be clamped rather than rejected, rad or m.",
        read_only=False,
        minimum=0.0,
        maximum=1.0,
    ),
    ParamSpec(
        "initial_positions",
        [],
        "Start positions of the actuated joints (URDF order), rad or m; empty: publish nothing until "
        "every joint has been received.",
        array_type=Parameter.Type.DOUBLE_ARRAY,
        check=lambda v: finite()(v) if v else None,
    ),
    ParamSpec(
        "stamp_reset_threshold",
        1.0,
        "A joint-state stamp earlier than the last accepted one by more than this is taken as a clock "
        "reset (bag loop, restarted simulation): logged, and the stamp history restarts. Smaller steps "
        "back are rejected as out of order. 0 disables the reset, s.",
        read_only=False,
        minimum=0.0,
        maximum=3600.0,
    ),
    ParamSpec(
        "marker_rate",
        30.0,
        "Highest rate of /robot/markers, Hz (0: never).",
        read_only=False,
        minimum=0.0,
        maximum=1000.0,
    ),
    ParamSpec(
        "marker_color",
        [0.9, 0.5, 0.1, 0.6],
        "RGBA of the robot markers, each in [0, 1].",
        check=lambda v: finite(4)(v) or in_range(0.0, 1.0)(v),
    ),
    ParamSpec(
        "joint_state_timeout",
        0.5,
        "Joint states older than this are reported stale in /diagnostics, s.",
        read_only=False,
        minimum=0.001,
        maximum=3600.0,
    ),
    ParamSpec(
        "max_rate",
        100.0,
        "Highest rate of robot/collision_poses, Hz: a joint state that comes within 0.9/max_rate of the last "
        "published pose is merged and goes out with the next one, within 1.5 periods of the last; "
        "0: a pose for every accepted message.",
        minimum=0.0,
        maximum=10000.0,
    ),
    ParamSpec(
        "max_coalesce",
        100,
        "At most this many joint-state messages already waiting are taken with the one handled and merged "
        "into one kinematics pass (the newest stamp is published); 0 takes one message a callback.",
        minimum=0,
        maximum=10000,
    ),
    ParamSpec("diagnostics_period", 1.0, "Period of /diagnostics, s.", minimum=0.01, maximum=60.0),
)


#: keep-last depth of the joint-state subscription: 100 ms of a 1 kHz controller, what waits while the gate
#: (max_rate) is closed, with room for a stall of the node
JOINT_STATES_DEPTH = 100


class RobotTwinNode(Node):
    """Thin ROS wrapper around :class:`rgbd_human_ssm.core.robot_twin.RobotTwin`."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(NODE_NAME, **kwargs)
        p = declare_parameters(self, PARAMS, on_change=self._on_parameters_changed)
        # one torch thread: the kinematics are tiny tensors (a second thread only waits for a core the other
        # nodes need; measured 0.37 against 0.42 ms a pose alone)
        torch.set_num_threads(1)
        try:
            model = load_robot_model(
                _urdf_file(p["urdf_path"]) if p["urdf_path"] else None,
                p["robot_description"] or None,
                prefix=p["prefix"],
                xacro_args=p["xacro_args"],
                mesh_search_paths=[resolve_path(d) for d in p["mesh_search_paths"]],
            )
            T_world_root = pose_to_matrix(p["base_position"], p["base_orientation"], strict=True)
            self.twin = RobotTwin(model, T_world_root, p["limit_tolerance"], p["initial_positions"] or None)
        except (URDFError, QuaternionError, ValueError) as exc:
            raise ParameterError(str(exc)) from exc
        self.model = model
        self.world_frame: str = p["world_frame"]
        self.stamp_reset_ns = int(p["stamp_reset_threshold"] * 1e9)
        self.marker_period_ns = int(1e9 / p["marker_rate"]) if p["marker_rate"] > 0 else -1
        self.joint_state_timeout_ns = int(p["joint_state_timeout"] * 1e9)
        self.max_coalesce: int = p["max_coalesce"]
        self.min_period_s = 1.0 / p["max_rate"] if p["max_rate"] > 0 else 0.0
        self._last_pose_s = -math.inf  # time.monotonic() of the last published pose
        self._held = False  # an accepted joint state not yet in a published pose
        self.pending = 0  # accepted joint states merged since the last published pose (not in a pose yet)

        self.pub_description = self.create_publisher(String, "robot_description", LATCHED_QOS)
        self.pub_poses = self.create_publisher(PoseArray, "robot/collision_poses", ROBOT_STATE_QOS)
        self.pub_markers = self.create_publisher(MarkerArray, "robot/markers", MARKERS_QOS)
        self.pub_diag = self.create_publisher(DiagnosticArray, "/diagnostics", DIAGNOSTICS_QOS)
        self.gaps = SequenceGaps()  # joint states never taken (see ros/sequence.py)
        # max_rate: the subscription is left out of the executor's wait set until a pose is due again (a gated
        # callback group), so a 1 kHz controller does not wake the node 1,000 times a second: the states that
        # came meanwhile wait in its queue (keep-last JOINT_STATES_DEPTH, 100 ms at 1 kHz) and are all taken
        # and merged at once when the gate opens (a timer wakes the executor then)
        self._gate = RateGate()
        qos = QoSProfile(
            history=JOINT_STATES_QOS.history, depth=max(JOINT_STATES_QOS.depth, JOINT_STATES_DEPTH),
            reliability=JOINT_STATES_QOS.reliability, durability=JOINT_STATES_QOS.durability,
        )  # fmt: skip
        self.sub = self.create_subscription(
            JointState, "joint_states", self._on_joint_state, qos, callback_group=self._gate
        )
        self.pub_description.publish(String(data=model.urdf_xml))

        self._markers = shape_markers(model, self.world_frame, tuple(p["marker_color"]))
        self._last_marker_ns = -(2**62)
        self.accepted = 0
        self.rejected = 0
        # each accepted joint state is the newest of one published pose, merged into a newer one's pose
        # (coalesced, derived: accepted - published - pending) or merged and waiting for the next pose (pending)
        self.published = 0
        self.last_rejection = ""
        self._log_throttle = PerReasonThrottle(1.0)
        self._last_input_ns: int | None = None  # node clock time of the last accepted message
        self._costs_us: deque[float] = deque(maxlen=1000)
        self._accepted_window: deque[int] = deque(maxlen=5000)
        self.create_timer(p["diagnostics_period"], self._publish_diagnostics)
        if self.min_period_s > 0:
            # the held state goes out within one period; a steady clock, so that a paused /clock (sim time)
            # does not hold the robot's last state back
            steady = Clock(clock_type=ClockType.STEADY_TIME)
            self.create_timer(self.min_period_s, self._on_rate_timer, clock=steady)
            # wakes the executor when the gate opens (armed after each pose, one shot)
            self._gate_timer = self.create_timer(0.9 * self.min_period_s, self._on_gate_open, clock=steady)
            self._gate_timer.cancel()
        self.held = 0  # accepted joint states merged into a later pose by max_rate
        self.get_logger().info(
            f"robot {model.name!r} from {model.source}: {len(model.actuated_joint_names)} actuated joints "
            f"{list(model.actuated_joint_names)}, {len(model.collision_shapes)} collision shapes, "
            f"frame {self.world_frame!r}"
        )

    # ------------------------------------------------------------------ callbacks
    def _on_parameters_changed(self, params: list[Parameter]) -> None:
        """Apply run-time changes (called only with values that passed their checks)."""
        for prm in params:
            if prm.name == "limit_tolerance":
                self.twin.tracker.limit_tolerance = float(prm.value)
            elif prm.name == "stamp_reset_threshold":
                self.stamp_reset_ns = int(prm.value * 1e9)
            elif prm.name == "marker_rate":
                self.marker_period_ns = int(1e9 / prm.value) if prm.value > 0 else -1
            elif prm.name == "joint_state_timeout":
                self.joint_state_timeout_ns = int(prm.value * 1e9)

    def _take_pending(self) -> list[JointState]:
        """Take the messages already waiting in the subscription's queue (at most ``max_coalesce``).

        rclpy hands a callback one message per wait of the node, and each wait costs more than the message's
        merge (ros/take.py has the figures: a callback per message at 1 kHz lost 26-41 k of 60 k joint states
        in the soak); taking the waiting ones here lets one wake-up and one kinematics pass serve them all.
        """
        out: list[JointState] = []
        for msg, info in take_waiting(self.sub, self.max_coalesce):
            out.append(msg)
            self.gaps.update(info)
        return out

    def _merge(self, msg: JointState, now_ns: int) -> bool:
        """Validate and merge one message; log and count a rejection. True if accepted."""
        stamp_ns = stamp_to_ns(msg.header.stamp)
        if stamp_ns == 0:  # unstamped publisher: use the receive time
            stamp_ns = now_ns
        last = self.twin.tracker.last_stamp_ns
        if stamp_step(last, stamp_ns, self.stamp_reset_ns) == "reset":
            self.get_logger().warning(
                f"joint-state stamps jumped back by {(last - stamp_ns) * 1e-9:.3f} s: clock reset, "
                "restarting the stamp history"
            )
            self.twin.tracker.reset()
        try:
            self.twin.merge(msg.name, msg.position, stamp_ns)
        except JointStateRejected as exc:
            self.rejected += 1
            self.last_rejection = str(exc)
            # One line per reason and second: a flood of bad messages must not flood the log, but each
            # kind of fault is named.
            if self._log_throttle.ready(exc.reason):
                self.get_logger().warning(f"dropped a joint_states message: {exc}")
            return False
        self.accepted += 1
        return True

    @property
    def coalesced(self) -> int:
        """Accepted joint states merged into a newer one's pose (not lost): accepted == published + coalesced +
        pending."""
        return self.accepted - self.published - self.pending

    def _on_joint_state(self, msg: JointState, info: dict[str, Any]) -> None:
        t0 = time.perf_counter()
        self.gaps.update(info)
        now_ns = self.get_clock().now().nanoseconds
        taken = [msg, *self._take_pending()]
        accepted = sum(self._merge(m, now_ns) for m in taken)
        if not accepted:
            return
        self.pending += accepted
        self._last_input_ns = now_ns
        self._accepted_window.extend([now_ns] * accepted)
        if self.min_period_s > 0 and time.monotonic() - self._last_pose_s < 0.9 * self.min_period_s:
            self._held = True  # within the period: it goes out with the next pose (here or on the timer)
            self.held += accepted
            return
        self._publish_pose(now_ns, t0)

    def _on_gate_open(self) -> None:
        """The gate is open again: the wait set this wake-up rebuilds holds the subscription (its waiting
        states are taken next); one shot until the next pose re-arms it."""
        self._gate_timer.cancel()

    def _on_rate_timer(self) -> None:
        if self._held and time.monotonic() - self._last_pose_s >= 0.5 * self.min_period_s:
            self._publish_pose(self.get_clock().now().nanoseconds, time.perf_counter())

    def _publish_pose(self, now_ns: int, t0: float) -> None:
        """Pose the newest merged state and publish it (and the markers when due)."""
        self._held = False
        state = self.twin.current()
        if state is None:
            self.get_logger().info(
                f"waiting for joints {self.twin.tracker.missing_joints()}", throttle_duration_sec=2.0
            )
            return
        stamp = ns_to_stamp(state.stamp_ns)
        self.pub_poses.publish(
            pose_array(state.positions, state.quaternions, Header(stamp=stamp, frame_id=self.world_frame))
        )
        self.published += 1
        self.pending = 0
        self._last_pose_s = time.monotonic()
        if self.min_period_s > 0:
            self._gate.open_at = self._last_pose_s + 0.9 * self.min_period_s
            self._gate_timer.reset()
        if (
            self.marker_period_ns > 0
            and now_ns - self._last_marker_ns >= self.marker_period_ns
            and self.pub_markers.get_subscription_count() > 0
        ):
            self._last_marker_ns = now_ns
            self.pub_markers.publish(update_markers(self._markers, state.positions, state.quaternions, stamp))
        self._costs_us.append((time.perf_counter() - t0) * 1e6)

    def _publish_diagnostics(self) -> None:
        now_ns = self.get_clock().now().nanoseconds
        age = math.inf if self._last_input_ns is None else (now_ns - self._last_input_ns) * 1e-9
        window = [t for t in self._accepted_window if now_ns - t <= 1_000_000_000]
        costs = np.asarray(self._costs_us) if self._costs_us else np.zeros(1)
        if not self.twin.tracker.ready:
            level, text = DiagnosticStatus.WARN, f"waiting for joints {self.twin.tracker.missing_joints()}"
        elif age * 1e9 > self.joint_state_timeout_ns:
            level, text = DiagnosticStatus.WARN, f"joint states stale ({age:.3f} s old)"
        else:
            level, text = DiagnosticStatus.OK, "tracking"
        values = {
            "robot": self.model.name,
            "joint_state_age_s": f"{age:.4f}",
            "joint_state_rate_hz": str(len(window)),
            "accepted": str(self.accepted),
            "rejected": str(self.rejected),
            "published": str(self.published),
            "coalesced": str(self.coalesced),
            "pending": str(self.pending),
            # joint-state arrivals that did not publish at once (max_rate): merged into a later pose
            "rate_limited": str(self.held),
            # joint states the subscription's queue lost before the twin took them (sequence gaps)
            **self.gaps.diagnostics("joint_states", self.count_publishers(self.sub.topic_name)),
            "last_rejection": self.last_rejection,
            "cost_median_us": f"{float(np.median(costs)):.1f}",
            "cost_p95_us": f"{float(np.percentile(costs, 95)):.1f}",
        }
        status = DiagnosticStatus(
            level=level,
            name=f"{self.get_name()}: joint states",
            message=text,
            hardware_id=self.model.name,
            values=[KeyValue(key=k, value=v) for k, v in values.items()],
        )
        msg = DiagnosticArray(status=[status])
        msg.header.stamp = self.get_clock().now().to_msg()
        self.pub_diag.publish(msg)


def main(args: list[str] | None = None) -> int:
    """Console entry point: ``robot_twin --ros-args -p urdf_path:=... ``."""
    return run_node(RobotTwinNode, NODE_NAME, args)


if __name__ == "__main__":
    sys.exit(main())
