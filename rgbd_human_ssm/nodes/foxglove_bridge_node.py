# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""``foxglove_bridge``: the graph's scene on a local WebSocket for the Foxglove app (a 3D view without RViz).

Optional: it needs ``pip install foxglove-sdk`` (:data:`PIP_INSTALL`); ``rgbd-ssm run --foxglove`` starts it
beside the four nodes. The WebSocket server (the SDK's, subprotocol ``foxglove.sdk.v1``) binds ``host``:``port``
(127.0.0.1:8765: this machine only). Channels (Foxglove schema) and the ROS topics they come from, everything
in ``world_frame`` except the image:

    ``/camera/color/image_raw`` (foxglove.RawImage) <- ``camera/color/image_raw``, at most ``image_rate`` Hz;
    ``/camera/color/camera_calibration`` (foxglove.CameraCalibration) <- ``camera/color/camera_info``, 1 Hz;
    ``/tf`` (foxglove.FrameTransforms) <- ``camera/pose`` (latched): world -> the image's frame, re-sent 1 Hz;
    ``/human/mesh`` (foxglove.SceneUpdate, entity ``human``: one triangle list of every person, coloured by
        ``support``)
        <- ``human/mesh`` + ``human/faces`` (latched), at most ``mesh_rate`` Hz;
    ``/human/points``, ``/scene/unknown_points``, ``/human/joints`` (the valid ones) (foxglove.PointCloud, x y z)
        <- the same topics, at most ``points_rate`` Hz;
    ``/robot/collision_shapes`` (foxglove.SceneUpdate, entity ``robot``: cubes, cylinders, spheres, and
        ``robot_meshes`` for mesh shapes) <- ``robot_description`` (latched) + ``robot/collision_poses``, at most
        ``robot_rate`` Hz;
    ``/ssm/closest_points`` (foxglove.SceneUpdate, entity ``closest_points``: the line and its length)
        <- ``ssm/closest_points``, at most ``status_rate`` Hz;
    ``/ssm/state`` (JSON, schema ``core.foxglove_scene.STATE_SCHEMA``: state, state_level, protective_stop,
        speed_scale, min_distance_m, S_p_m and its terms, ...) <- ``ssm/status``, at most ``status_rate`` Hz.

Cost (a 2-core machine whose safety nodes must not starve): with ``subscribe_on_demand`` a topic is subscribed
only while a Foxglove client subscribes to its channel (checked every 0.5 s), so with no viewer the bridge
takes nothing from the graph (the separation monitor builds ``ssm/closest_points`` only while someone
subscribes). The rates are kept by a closed callback group with a keep-last-1 queue: the messages in between
replace each other in the middleware and are never deserialized here. The body mesh is encoded with numpy
(``core/foxglove_scene.py``). Its own process runs at ``niceness`` 10: on saturated cores the viewer yields.
A mesh, point cloud, robot or line not renewed for ``stale_after`` s is removed from the view (a stale picture
must not look live). Subscriptions: images best effort keep last 1, the reliable outputs reliable keep last 1
(compatible with their publishers; only the newest matters), the latched ones transient local.
"""

from __future__ import annotations

import importlib.util
import ipaddress
import math
import os
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseArray, PoseStamped
from rclpy.node import Node
from rclpy.qos import QoSProfile
from rclpy.subscription import Subscription
from sensor_msgs.msg import CameraInfo, Image, PointCloud2
from shape_msgs.msg import Mesh
from std_msgs.msg import Header, String
from visualization_msgs.msg import Marker

from ..core import foxglove_scene as sx
from ..core.contracts import JOINTS_FIELDS, SUPPORT_FIELD, XYZ
from ..ros.conversions import cloud_fields, stamp_to_ns
from ..ros.node_main import run_node
from ..ros.params import ParameterError, ParamSpec, declare_parameters, finite, in_range, one_of
from ..ros.qos import LATCHED_QOS, LATEST_FRAME_QOS, MARKERS_QOS
from ..ros.throttle import PerReasonThrottle, RateGate

NODE_NAME = "foxglove_bridge"
#: what to run when the SDK is missing (the version the bridge is tested with)
PIP_INSTALL = "pip install foxglove-sdk==0.30.3"
#: s between checks of which channels a client subscribes to (and of stale pictures)
DEMAND_CHECK_S = 0.5
#: Hz of the camera calibration and of re-sending the camera transform (for clients that connect later)
STATIC_RATE = 1.0
#: the image's frame until a camera message names one (camera_ingest's frame_id)
DEFAULT_CAMERA_FRAME = "camera_color_optical_frame"


def _host(value: str) -> str | None:
    if not value or any(c.isspace() for c in value):
        return "must be an address or host name without spaces (127.0.0.1: this machine only)"
    return None


def _color_check(value: list[float]) -> str | None:
    return finite(4)(value) or in_range(0.0, 1.0)(value)


PARAMS = (
    ParamSpec(
        "host",
        "127.0.0.1",
        "Address the WebSocket server binds to: 127.0.0.1 = this machine only; 0.0.0.0 = every interface "
        "(anyone who reaches the machine can watch the cell: the server has no authentication).",
        check=_host,
    ),
    ParamSpec("port", 8765, "WebSocket port (0: any free port, logged at start).", minimum=0, maximum=65535),
    ParamSpec("world_frame", "world", "Frame of the scene (the graph's world_frame)."),
    ParamSpec(
        "image_rate", 10.0, "Most camera images forwarded a second, Hz (0: no image).", minimum=0.0, maximum=60.0
    ),
    ParamSpec("mesh_rate", 10.0, "Most body meshes forwarded a second, Hz (0: no mesh).", minimum=0.0, maximum=60.0),
    ParamSpec(
        "points_rate",
        5.0,
        "Most clouds a second of human/points, scene/unknown_points and human/joints, each, Hz (0: none).",
        minimum=0.0,
        maximum=60.0,
    ),
    ParamSpec("robot_rate", 20.0, "Most robot poses forwarded a second, Hz (0: no robot).", minimum=0.0, maximum=200.0),
    ParamSpec(
        "status_rate",
        20.0,
        "Most SSM states and closest-point lines forwarded a second, Hz (0: none).",
        minimum=0.0,
        maximum=200.0,
    ),
    ParamSpec(
        "mesh_color_mode",
        "support",
        "support (measured blue, hidden grey, seen through magenta: human/mesh's support field) or flat (mesh_color).",
        check=one_of(("support", "flat")),
    ),
    ParamSpec("mesh_color", [0.2, 0.6, 0.9, 0.8], "RGBA in [0, 1] of the flat mesh.", check=_color_check),
    ParamSpec("robot_color", [0.9, 0.5, 0.1, 0.6], "RGBA in [0, 1] of the robot's shapes.", check=_color_check),
    ParamSpec(
        "stale_after",
        1.0,
        "A mesh, point cloud, robot or closest-point line not renewed for this long is removed from the view, s.",
        minimum=0.1,
        maximum=60.0,
    ),
    ParamSpec(
        "niceness",
        10,
        "Nice value the bridge's process adds to its own (0: none): on saturated cores the viewer yields to the "
        "safety nodes (its queues keep the newest message only, so a slow bridge shows fewer frames, nothing "
        "older). Applied to its own process only (its console script), not to a process that hosts it.",
        minimum=0,
        maximum=19,
    ),
    ParamSpec(
        "subscribe_on_demand",
        True,
        "Subscribe to a topic only while a Foxglove client subscribes to its channel (no viewer: no load on "
        "the graph); false: every topic from the start.",
    ),
)


def foxglove_available() -> bool:
    """True when the Foxglove SDK (``foxglove-sdk``) is installed."""
    return importlib.util.find_spec("foxglove") is not None


@dataclass
class _Stream:
    """One rate-limited ROS subscription and the Foxglove channels it feeds."""

    topic: str
    msg_type: type
    qos: QoSProfile
    callback: Callable[[Any], None]
    rate: float  # Hz
    channels: tuple[Any, ...]
    gate: RateGate = field(default_factory=RateGate)
    sub: Subscription | None = None


def _ts(fxm: Any, stamp_ns: int) -> Any:
    sec, nsec = divmod(int(stamp_ns), 1_000_000_000)
    return fxm.Timestamp(sec, nsec)


class FoxgloveBridge(Node):
    """Thin ROS wrapper: subscriptions, rates, and the Foxglove server; the scene is ``core/foxglove_scene.py``."""

    #: the node is its process's only work (its console script): ``niceness`` applies
    own_process = False

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(NODE_NAME, **kwargs)
        p = declare_parameters(self, PARAMS)
        self.p = p
        if p["niceness"] > 0 and self.own_process and hasattr(os, "nice"):
            os.nice(p["niceness"])
        try:
            import foxglove
            import foxglove.channels as fxc
            import foxglove.messages as fxm
        except ImportError as exc:
            raise ParameterError(f"the Foxglove SDK is not installed ({exc}): {PIP_INSTALL}") from exc
        self._fxm = fxm
        self.world: str = p["world_frame"]
        self.camera_frame = DEFAULT_CAMERA_FRAME
        self.camera_stamp_ns: int | None = None  # of the newest image or camera_info: the camera's clock
        self.mesh_color: sx.RGBA = tuple(p["mesh_color"])  # type: ignore[assignment]
        self.robot_color = fxm.Color(**dict(zip("rgba", p["robot_color"], strict=True)))
        self.robot_rgba: sx.RGBA = tuple(p["robot_color"])  # type: ignore[assignment]
        self.ctx = foxglove.Context()  # its own context: channels of another bridge in the process stay apart
        try:
            self.server = foxglove.start_server(name="rgbd_human_ssm", host=p["host"], port=p["port"], context=self.ctx)
        except RuntimeError as exc:  # FoxgloveError: the port is taken, an unknown host
            raise ParameterError(f"cannot serve on {p['host']}:{p['port']}: {exc}") from exc
        self.url = f"ws://{p['host']}:{self.server.port}"
        try:
            loopback = ipaddress.ip_address(p["host"]).is_loopback
        except ValueError:
            loopback = p["host"] == "localhost"
        if not loopback:
            self.get_logger().warning(
                f"serving on {p['host']}: everyone who reaches this machine can watch the cell (no authentication)"
            )
        scene = fxm.SceneUpdate.get_schema()

        def ch(cls: Any, topic: str) -> Any:
            return cls(topic, context=self.ctx)

        def raw_scene(topic: str) -> Any:  # SceneUpdate channels that take encoded bytes (core/foxglove_scene.py)
            return foxglove.Channel(topic, schema=scene, message_encoding="protobuf", context=self.ctx)

        self.ch_image = ch(fxc.RawImageChannel, "/camera/color/image_raw")
        self.ch_calib = ch(fxc.CameraCalibrationChannel, "/camera/color/camera_calibration")
        self.ch_tf = ch(fxc.FrameTransformsChannel, "/tf")
        self.ch_mesh = raw_scene("/human/mesh")
        self.ch_robot = raw_scene("/robot/collision_shapes")
        self.ch_line = ch(fxc.SceneUpdateChannel, "/ssm/closest_points")
        self.ch_state = foxglove.Channel("/ssm/state", schema=sx.STATE_SCHEMA, context=self.ctx)
        self.ch_points = {
            t: ch(fxc.PointCloudChannel, t) for t in ("/human/points", "/scene/unknown_points", "/human/joints")
        }
        self._cloud_fields = [
            fxm.PackedElementField(name=n, offset=4 * i, type=fxm.PackedElementFieldNumericType.Float32)
            for i, n in enumerate("xyz")
        ]
        self._identity = fxm.Pose(position=fxm.Vector3(), orientation=fxm.Quaternion(w=1.0))

        # latched state, always subscribed (cheap, and a late subscription would still get it)
        self.shapes: list[Any] | None = None  # core.robot_model.CollisionShape, from robot_description
        self._robot_meshes: dict[int, tuple[bytes, bytes]] = {}  # shape index -> encoded points, indices
        self.faces_idx: bytes | None = None  # the body mesh's encoded indices (human/faces)
        self.n_vertices = 0
        self._faces = np.zeros((0, 3), np.int64)
        self._faces_tiled: dict[int, bytes] = {}
        self.camera_pose: PoseStamped | None = None
        self.create_subscription(String, "robot_description", self._on_description, LATCHED_QOS)
        self.create_subscription(Mesh, "human/faces", self._on_faces, LATCHED_QOS)
        self.create_subscription(PoseStamped, "camera/pose", self._on_camera_pose, LATCHED_QOS)

        self.streams: list[_Stream] = []

        def stream(topic: str, msg_type: type, qos: QoSProfile, cb: Callable[[Any], None], rate: float, *chs: Any):
            if rate > 0:
                self.streams.append(_Stream(topic, msg_type, qos, cb, rate, chs))

        stream("camera/color/image_raw", Image, LATEST_FRAME_QOS, self._on_image, p["image_rate"], self.ch_image)
        calib_rate = STATIC_RATE if p["image_rate"] > 0 else 0.0  # (the image's calibration: none without images)
        stream("camera/color/camera_info", CameraInfo, LATEST_FRAME_QOS, self._on_info, calib_rate, self.ch_calib)
        stream("human/mesh", PointCloud2, MARKERS_QOS, self._on_mesh, p["mesh_rate"], self.ch_mesh)
        for topic, chan in self.ch_points.items():
            stream(topic[1:], PointCloud2, MARKERS_QOS, lambda m, t=topic: self._on_cloud(m, t), p["points_rate"], chan)
        stream("robot/collision_poses", PoseArray, MARKERS_QOS, self._on_poses, p["robot_rate"], self.ch_robot)
        stream("ssm/status", DiagnosticArray, MARKERS_QOS, self._on_status, p["status_rate"], self.ch_state)
        stream("ssm/closest_points", Marker, MARKERS_QOS, self._on_line, p["status_rate"], self.ch_line)
        # one tick at the highest rate wakes the executor to rebuild its wait set with the gates that opened since
        # (a timer per stream woke it once for each: 2-3x the wake-ups, each a Python pass over every entity of
        # the node); it runs only while something is subscribed
        self._tick = self.create_timer(1.0 / max([s.rate for s in self.streams] or [1.0]), lambda: None)
        self._tick.cancel()
        # what the view shows (an entity id or a cloud's topic) and when it was last renewed (monotonic s)
        self.shown: dict[str, float] = {}
        self.forwarded: dict[str, int] = {}  # per channel topic: messages sent (for tests and the log)
        self._warn_throttle = PerReasonThrottle(5.0)  # one warning per topic and 5 s
        self.create_timer(DEMAND_CHECK_S, self._housekeeping)
        self.create_timer(1.0 / STATIC_RATE, self._send_camera_transform)
        self._housekeeping()
        self.get_logger().info(
            f"Foxglove WebSocket on {self.url} (the Foxglove app: Open connection > Foxglove WebSocket; "
            "layout config/foxglove_layout.json)"
        )

    # ------------------------------------------------------------------ subscriptions and rates
    def _housekeeping(self) -> None:
        """Subscribe to what a client watches (and only that, with subscribe_on_demand); remove stale pictures."""
        for s in self.streams:
            want = not self.p["subscribe_on_demand"] or any(c.has_sinks() for c in s.channels)
            if want and s.sub is None:
                s.gate.open_at = -math.inf
                s.sub = self.create_subscription(s.msg_type, s.topic, self._gated(s), s.qos, callback_group=s.gate)
            elif not want and s.sub is not None:
                self.destroy_subscription(s.sub)
                s.sub = None
        active = any(s.sub is not None for s in self.streams)
        if active and self._tick.is_canceled():
            self._tick.reset()
        elif not active and not self._tick.is_canceled():
            self._tick.cancel()
        now = time.monotonic()
        for key, t in list(self.shown.items()):
            if now - t > self.p["stale_after"]:
                self._clear(key)

    def _gated(self, s: _Stream) -> Callable[[Any], None]:
        def callback(msg: Any) -> None:
            # closed for a period (a little less: the tick's jitter must not halve the rate)
            s.gate.open_at = time.monotonic() + 0.9 / s.rate
            if not any(c.has_sinks() for c in s.channels):
                return  # (subscribe_on_demand false, or the client just left): no work for nobody
            try:
                s.callback(msg)
            except Exception as exc:  # a viewer's bad message must not stop the bridge
                self._warn(s.topic, f"{s.topic}: dropped ({type(exc).__name__}: {exc})")

        return callback

    def _warn(self, key: str, text: str) -> None:
        if self._warn_throttle.ready(key):
            self.get_logger().warning(text)

    def _log(self, channel: Any, msg: Any, key: str | None = None) -> None:
        channel.log(msg)
        topic = channel.topic()
        self.forwarded[topic] = self.forwarded.get(topic, 0) + 1
        if key is not None:
            self.shown[key] = time.monotonic()

    def _clear(self, key: str) -> None:
        """Remove a stale picture: the entity's deletion, or an empty cloud."""
        del self.shown[key]
        now = self.get_clock().now().nanoseconds
        if key == "human":
            self._log(self.ch_mesh, sx.encode_scene_update(deletions=[(now, "human")]))
        elif key == "robot":
            self._log(self.ch_robot, sx.encode_scene_update(deletions=[(now, "robot"), (now, "robot_meshes")]))
        elif key == "closest_points":
            self._log(self.ch_line, self._fxm.SceneUpdate(deletions=[self._deletion(now, "closest_points")]))
        else:  # a point-cloud channel, by its topic
            self._log(self.ch_points[key], self._cloud(Header(frame_id=self.world), np.zeros((0, 3), np.float32)))

    def _deletion(self, stamp_ns: int, eid: str) -> Any:
        return self._fxm.SceneEntityDeletion(timestamp=_ts(self._fxm, stamp_ns), id=eid)

    # ------------------------------------------------------------------ latched inputs
    def _on_description(self, msg: String) -> None:
        from ..core.robot_model import URDFError, load_robot_model

        try:
            shapes = load_robot_model(robot_description=msg.data).collision_shapes
        except (URDFError, ValueError) as exc:
            self.get_logger().error(f"robot_description: {exc}: the robot is not shown")
            return
        self.shapes = list(shapes)
        self._robot_meshes = {
            s.index: (sx.encode_points(s.vertices), sx.encode_indices(s.faces)) for s in shapes if s.kind == "mesh"
        }

    def _on_faces(self, msg: Mesh) -> None:
        F = np.array([t.vertex_indices for t in msg.triangles], dtype=np.int64).reshape(-1, 3)
        if len(F) == 0 or F.min() < 0:
            self.get_logger().error("human/faces: empty or negative indices: the mesh is not shown")
            return
        self.faces_idx = sx.encode_indices(F)
        self.n_vertices = int(F.max()) + 1
        self._faces = F
        self._faces_tiled: dict[int, bytes] = {1: self.faces_idx}  # people -> the indices of that many blocks

    def _on_camera_pose(self, msg: PoseStamped) -> None:
        self.camera_pose = msg
        self._send_camera_transform()

    def _send_camera_transform(self) -> None:
        if self.camera_pose is None:
            return
        fxm, pose = self._fxm, self.camera_pose.pose
        # stamped on the camera's clock (the images' and the scene's stamps), so that a lookup at an image's
        # stamp finds it also when the images are a bag's time and this node's clock is not
        stamp = self.camera_stamp_ns if self.camera_stamp_ns is not None else self.get_clock().now().nanoseconds
        tf = fxm.FrameTransform(
            timestamp=_ts(self._fxm, stamp),
            parent_frame_id=self.camera_pose.header.frame_id or self.world,
            child_frame_id=self.camera_frame,
            translation=fxm.Vector3(x=pose.position.x, y=pose.position.y, z=pose.position.z),
            rotation=fxm.Quaternion(
                x=pose.orientation.x, y=pose.orientation.y, z=pose.orientation.z, w=pose.orientation.w
            ),
        )
        self._log(self.ch_tf, fxm.FrameTransforms(transforms=[tf]))

    # ------------------------------------------------------------------ streams
    def _on_image(self, msg: Image) -> None:
        if msg.header.frame_id:
            self.camera_frame = msg.header.frame_id
        self.camera_stamp_ns = stamp_to_ns(msg.header.stamp)
        data = bytes(msg.data)
        if msg.height * msg.step > len(data) or msg.step == 0:
            raise ValueError(f"{len(data)} bytes for {msg.height} rows of step {msg.step}")
        self._log(
            self.ch_image,
            self._fxm.RawImage(
                timestamp=_ts(self._fxm, stamp_to_ns(msg.header.stamp)),
                frame_id=self.camera_frame,
                width=msg.width,
                height=msg.height,
                encoding=msg.encoding,
                step=msg.step,
                data=data,
            ),
        )

    def _on_info(self, msg: CameraInfo) -> None:
        if msg.header.frame_id:
            self.camera_frame = msg.header.frame_id
        self.camera_stamp_ns = stamp_to_ns(msg.header.stamp)
        self._log(
            self.ch_calib,
            self._fxm.CameraCalibration(
                timestamp=_ts(self._fxm, stamp_to_ns(msg.header.stamp)),
                frame_id=self.camera_frame,
                width=msg.width,
                height=msg.height,
                distortion_model=msg.distortion_model,
                D=[float(v) for v in msg.d],
                K=[float(v) for v in msg.k],
                R=[float(v) for v in msg.r],
                P=[float(v) for v in msg.p],
            ),
        )

    def _on_mesh(self, msg: PointCloud2) -> None:
        stamp = stamp_to_ns(msg.header.stamp)
        frame = msg.header.frame_id or self.world
        names = {f.name for f in msg.fields}
        if msg.width * msg.height == 0:  # nobody in view
            if "human" in self.shown:
                del self.shown["human"]
                self._log(self.ch_mesh, sx.encode_scene_update(deletions=[(stamp, "human")]))
            return
        if self.faces_idx is None:
            self._warn("faces", "human/mesh before human/faces: the mesh is shown once the faces arrive")
            return
        support = SUPPORT_FIELD in names and self.p["mesh_color_mode"] == "support"
        cols = cloud_fields(msg, (*XYZ, SUPPORT_FIELD) if support else XYZ)
        # every person's vertices are one block that human/faces index (human/mesh's person field): one
        # triangle list for all of them, the faces repeated per block
        people, rest = divmod(len(cols), self.n_vertices)
        if rest or not people:
            raise ValueError(f"{len(cols)} vertices, not a multiple of the {self.n_vertices} human/faces index")
        if not np.isfinite(cols[:, :3]).all():
            raise ValueError("NaN/inf vertices")
        if people not in self._faces_tiled:
            self._faces_tiled[people] = sx.encode_indices(
                np.concatenate([self._faces + k * self.n_vertices for k in range(people)])
            )
        colors = sx.mesh_vertex_colors(len(cols), cols[:, 3] if support else None, self.p["mesh_color_mode"])
        faces = self._faces_tiled[people]
        data = sx.encode_triangle_update(stamp, frame, "human", cols[:, :3], faces, self.mesh_color, colors)
        self._log(self.ch_mesh, data, "human")

    def _cloud(self, header: Header, pts: np.ndarray) -> Any:
        return self._fxm.PointCloud(
            timestamp=_ts(self._fxm, stamp_to_ns(header.stamp)),
            frame_id=header.frame_id or self.world,
            pose=self._identity,
            point_stride=12,
            fields=self._cloud_fields,
            data=np.ascontiguousarray(pts, dtype="<f4").tobytes(),
        )

    def _on_cloud(self, msg: PointCloud2, topic: str) -> None:
        """A cloud's x, y, z (the finite points; of human/joints the valid ones: its ``valid`` field)."""
        joints = topic == "/human/joints"
        cols = cloud_fields(msg, JOINTS_FIELDS if joints else XYZ)
        keep = np.isfinite(cols[:, :3]).all(axis=1)
        if joints:
            keep &= cols[:, 3] > 0.5
        self._log(self.ch_points[topic], self._cloud(msg.header, cols[keep, :3]), topic)

    def _on_poses(self, msg: PoseArray) -> None:
        if self.shapes is None:
            self._warn("description", "robot/collision_poses before robot_description: no robot shown yet")
            return
        P = np.array([[q.position.x, q.position.y, q.position.z] for q in msg.poses], dtype=np.float64)
        Q = np.array(
            [[q.orientation.x, q.orientation.y, q.orientation.z, q.orientation.w] for q in msg.poses],
            dtype=np.float64,
        )
        prims = sx.robot_primitives(self.shapes, P, Q)  # (ValueError: not one pose per shape)
        fxm, stamp = self._fxm, stamp_to_ns(msg.header.stamp)
        frame = msg.header.frame_id or self.world

        def pose(pr: sx.Primitive) -> Any:
            (x, y, z), (qx, qy, qz, qw) = pr.position.tolist(), pr.orientation.tolist()
            return fxm.Pose(position=fxm.Vector3(x=x, y=y, z=z), orientation=fxm.Quaternion(x=qx, y=qy, z=qz, w=qw))

        def size(pr: sx.Primitive) -> Any:
            return fxm.Vector3(x=float(pr.size[0]), y=float(pr.size[1]), z=float(pr.size[2]))

        color = self.robot_color
        entity = fxm.SceneEntity(
            timestamp=_ts(self._fxm, stamp),
            frame_id=frame,
            id="robot",
            cubes=[fxm.CubePrimitive(pose=pose(r), size=size(r), color=color) for r in prims if r.kind == "cube"],
            cylinders=[
                fxm.CylinderPrimitive(pose=pose(r), size=size(r), bottom_scale=1.0, top_scale=1.0, color=color)
                for r in prims
                if r.kind == "cylinder"
            ],
            spheres=[fxm.SpherePrimitive(pose=pose(r), size=size(r), color=color) for r in prims if r.kind == "sphere"],
        )
        data = fxm.SceneUpdate(entities=[entity]).encode()
        meshes = [r for r in prims if r.kind == "triangles"]
        if meshes:
            # a second entity of the same SceneUpdate, encoded by core/foxglove_scene.py (the shapes' points and
            # indices are encoded once): a protobuf message's repeated field may come in several pieces, so
            # the two encodings concatenated are one SceneUpdate with both entities
            tris = [
                sx.encode_triangle_list(
                    *self._robot_meshes[r.shape_index], self.robot_rgba, b"", r.position, r.orientation
                )
                for r in meshes
            ]
            data += sx.encode_scene_update([(stamp, frame, "robot_meshes", tris)])
        self._log(self.ch_robot, data, "robot")

    def _on_status(self, msg: DiagnosticArray) -> None:
        if not msg.status:
            return
        state = sx.state_message({kv.key: kv.value for kv in msg.status[0].values})
        state["stamp_ns"] = stamp_to_ns(msg.header.stamp)
        self._log(self.ch_state, state)

    def _on_line(self, msg: Marker) -> None:
        fxm, stamp = self._fxm, stamp_to_ns(msg.header.stamp)
        if msg.action != Marker.ADD or len(msg.points) < 2:  # DELETE: no closest points (no person, a fault)
            if "closest_points" in self.shown:
                del self.shown["closest_points"]
                self._log(self.ch_line, fxm.SceneUpdate(deletions=[self._deletion(stamp, "closest_points")]))
            return
        a, b = ([q.x, q.y, q.z] for q in msg.points[:2])
        _, middle, label = sx.closest_label(a, b)
        c = msg.color
        color = fxm.Color(r=c.r, g=c.g, b=c.b, a=c.a or 1.0)
        mx, my, mz = middle.tolist()
        entity = fxm.SceneEntity(
            timestamp=_ts(self._fxm, stamp),
            frame_id=msg.header.frame_id or self.world,
            id="closest_points",
            lines=[
                fxm.LinePrimitive(
                    type=fxm.LinePrimitiveLineType.LineList,
                    pose=self._identity,
                    thickness=max(msg.scale.x, 0.005),
                    points=[fxm.Point3(x=v[0], y=v[1], z=v[2]) for v in (a, b)],
                    color=color,
                )
            ],
            texts=[
                fxm.TextPrimitive(
                    pose=fxm.Pose(position=fxm.Vector3(x=mx, y=my, z=mz), orientation=fxm.Quaternion(w=1.0)),
                    billboard=True,
                    font_size=14.0,
                    scale_invariant=True,
                    color=color,
                    text=label,
                )
            ],
        )
        self._log(self.ch_line, fxm.SceneUpdate(entities=[entity]), "closest_points")

    def destroy_node(self) -> None:
        server = getattr(self, "server", None)
        if server is not None:
            sent = ", ".join(f"{t} {n}" for t, n in sorted(self.forwarded.items())) or "nothing"
            # (printed: after Ctrl-C the context is already shut down, and the logger's /rosout with it)
            print(f"[{NODE_NAME}] messages sent: {sent}", flush=True)
            server.stop()
        super().destroy_node()


def main(args: list[str] | None = None) -> int:
    """Console entry point: ``foxglove_bridge --ros-args -p port:=8765`` (exit 1, one line, without the SDK)."""
    if not foxglove_available():
        print(f"[{NODE_NAME}] error: the Foxglove SDK is not installed: {PIP_INSTALL}", file=sys.stderr)
        return 1
    FoxgloveBridge.own_process = True
    return run_node(FoxgloveBridge, NODE_NAME, args)


if __name__ == "__main__":
    sys.exit(main())
