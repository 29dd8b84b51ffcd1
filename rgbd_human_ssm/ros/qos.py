# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""The QoS profiles of the package, chosen on purpose (see each docstring)."""

from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    QoSProfile,
    ReliabilityPolicy,
    qos_profile_sensor_data,
)


def _reliable(depth: int, durability: DurabilityPolicy = DurabilityPolicy.VOLATILE) -> QoSProfile:
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=depth, reliability=ReliabilityPolicy.RELIABLE, durability=durability
    )


#: Joint states in: the ROS convention (robot_state_publisher, joint_state_broadcaster) is reliable with a
#: short keep-last history. Keep-last never blocks the publisher, and the depth bounds how stale a slow
#: reader can get: at 1 kHz a full queue of 10 is 10 ms old, and older messages are overwritten.
JOINT_STATES_QOS = _reliable(10)

#: Robot state for the separation monitor (a safety input): reliable so no pose is silently lost on a
#: healthy link, keep-last so a slow subscriber never back-pressures the twin.
ROBOT_STATE_QOS = _reliable(10)

#: Latched state (``/robot_description``): transient local with depth 1, as robot_state_publisher does,
#: so a subscriber that starts later still gets the one current message.
LATCHED_QOS = _reliable(1, DurabilityPolicy.TRANSIENT_LOCAL)

#: Visualisation for RViz: reliable (RViz's default), depth 1: only the newest picture matters.
MARKERS_QOS = _reliable(1)

#: Camera images: best effort, keep last 5 (rclpy's sensor-data profile): a late frame is worth nothing.
SENSOR_QOS = qos_profile_sensor_data

#: Camera images for a consumer slower than the camera (mesh recovery, ~50 ms a frame here): best effort, keep
#: last 1, so that it always works on the newest frame and no backlog builds up in the middleware (with keep
#: last 5 a 30 FPS camera gave 250 ms of queueing); the newest colour and depth still pair.
LATEST_FRAME_QOS = QoSProfile(
    depth=1,
    history=HistoryPolicy.KEEP_LAST,
    reliability=ReliabilityPolicy.BEST_EFFORT,
    durability=DurabilityPolicy.VOLATILE,
)

#: ``/diagnostics``: the aggregator's convention, reliable keep-last 10.
DIAGNOSTICS_QOS = QoSProfile(depth=10)
