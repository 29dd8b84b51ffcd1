# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""``mesh_recovery``: every person's body mesh in ``world`` from the camera contract.

Subscribes (sensor-data QoS): ``camera/color/image_raw``, ``camera/aligned_depth_to_color/image_raw``,
``camera/color/camera_info``, and (latched) ``camera/pose`` unless ``camera_pose_topic`` is empty.
Every person in view is tracked (``core/multi_recovery.py``: detections assigned to tracks by the Hungarian
algorithm, one set of filters per track; ``core/tracking.py`` states a track's birth, death and
re-identification rules) and every person of a frame goes out in ONE message per topic, each point naming its
person's track id in a float32 field ``person`` (one message, not one per person: the monitor evaluates a
frame's people together, and a frame's message either holds everyone or is withheld). Publishes, stamped with
the image stamp, in ``world_frame``:
    ``human/mesh`` (sensor_msgs/PointCloud2): per person, the 13,718 body vertices (x, y, z float32) in Anny's
        vertex order, the people one after the other in id order, with ``part`` (float32, the vertex's
        ``core.contracts.BodyPart`` value: head, torso, ..., hand_left, ...), with the depth scene also
        ``support`` (float32, what the frame's depth says of the vertex: 0 hidden or unmeasured, 1 measured
        there, 2 seen through; ``core.contracts.Support``), and ``person``. The field layouts of all the clouds
        are ``core.contracts``' (MESH_FIELDS, JOINTS_FIELDS, RAY_FIELDS, PERSON_POINTS_FIELDS, VELOCITY_FIELDS).
    ``human/faces`` (shape_msgs/Mesh, latched): the triangles over one person's vertices (published once; they
        index each person's block).
    ``human/joints`` (sensor_msgs/PointCloud2): per person the 23 keypoints in COCO(+feet) order (README) with
        fields x, y, z, ``valid`` (1.0 / 0.0) and ``person``.
    ``human/velocities`` (sensor_msgs/PointCloud2): one point per person whose velocity is trusted (its
        standard deviation at most ``velocity_trust_std``), x, y, z = the velocity in world, m/s, and
        ``person``; published just before the mesh (mesh mode). A person absent from it has none yet: the
        monitor uses the unknown speed for them.
    ``human/markers`` (visualization_msgs/MarkerArray): the mesh (triangle list) and joints, at most
        ``marker_rate`` Hz and only while subscribed.
    ``human/points`` (the measured person points) also carries ``person``: the track whose mesh explains the
        point, or -1.
    ``/diagnostics``: people, track ids, detection state, depth-valid joints, fit residual, latency, and the
        floor check (the floor measured from the background's depth and the people's feet against the camera
        pose: a calibration whose height or tilt disagree is a WARN naming the error).
No person in view publishes an empty ``human/mesh`` (which the monitor takes as safe), so it is published
only when the camera can account for every person: a person detected but not placed (status ``lost``: no
usable depth on the body) or a tracked person who vanished inside the image (hidden behind something, or
missed by the network, for longer than ``max_gap``; last placed clear of the image border, so not seen
leaving; until re-identified) withholds the whole frame: the monitor's human data goes stale and it stops
(``human_timeout``).
In ``mode: skeleton`` (the baseline, which has no volume to measure a distance to) a person in view never
gives a ``human/mesh`` either: only nobody in view does, so a monitor on a skeleton graph stops whenever a
person is seen.

Bad input publishes nothing (so the monitor's human data goes stale and it stops, rather than read "nobody
here"): a pair whose image fails validation (encoding, step, size, truncated, empty), whose size differs
from camera_info, whose depth has no valid pixel, that comes before a valid camera_info, whose stamp is not
after the last processed one, or more than ``MAX_FUTURE_NS`` ahead of the node clock, is dropped with one
warning per reason per second and counted in ``/diagnostics``. A stamp more than ``STAMP_RESET_NS`` before
the last one is a clock reset (a bag loop): logged, and tracking starts over.
"""

from __future__ import annotations

import os
import time
import traceback
from collections import Counter, deque
from typing import Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point, PoseArray, PoseStamped
from rclpy.node import Node
from sensor_msgs.msg import CameraInfo, Image, PointCloud2
from shape_msgs.msg import Mesh, MeshTriangle
from std_msgs.msg import ColorRGBA, Header, String
from visualization_msgs.msg import Marker, MarkerArray

from ..core.body_model import AnnyBody
from ..core.camera import CameraIntrinsics, ImageError, StampPairer
from ..core.contracts import PART_FIELD, PERSON_FIELD, RAY_FIELDS, SUPPORT_FIELD, VALID_FIELD
from ..core.depth_scene import BackgroundModel, DepthScene, SceneConfig
from ..core.floor import FloorCheck, FloorMonitor
from ..core.mesh_recovery import MeshRecoveryConfig
from ..core.multi_recovery import FrameEstimate, MultiMeshRecovery
from ..core.pipeline import LatestFramePipeline
from ..core.pose_network import BlazePose, NetworkUnavailable, PoseDetection
from ..core.robot_model import CollisionShape, URDFError, load_robot_model
from ..core.stamps import stamp_step
from ..core.tracking import TrackerConfig
from ..core.transforms import QuaternionError, pose_to_matrix
from ..ros.conversions import (
    camera_from_info,
    decode_color_msg,
    decode_depth_msg,
    ns_to_stamp,
    point_cloud,
    stamp_to_ns,
    transforms_from_pose_array,
)
from ..ros.node_main import run_node
from ..ros.params import ParameterError, ParamSpec, declare_parameters, existing_path, finite, odd, resolve_path
from ..ros.qos import DIAGNOSTICS_QOS, LATCHED_QOS, LATEST_FRAME_QOS, MARKERS_QOS, ROBOT_STATE_QOS, SENSOR_QOS
from ..ros.sequence import SequenceGaps
from ..ros.throttle import PerReasonThrottle

NODE_NAME = "mesh_recovery"
#: a frame on its way through the pipeline: (stamp ns, rgb (H, W, 3) uint8, depth (H, W) float32 m, the
#: MultiMeshRecovery of its camera)
_Frame = tuple[int, np.ndarray, np.ndarray, MultiMeshRecovery]
#: Input stamps further ahead of the node clock are dropped, ns (camera_ingest's default max_future).
MAX_FUTURE_NS = 1_000_000_000
#: A pair more than this before the last processed one is a clock reset, not an out-of-order pair, ns.
STAMP_RESET_NS = 1_000_000_000

PARAMS = (
    ParamSpec(
        "mode",
        "mesh",
        "mesh (body model) or skeleton (depth-lifted keypoints, the baseline).",
        check=lambda v: None if v in ("mesh", "skeleton") else "must be mesh or skeleton",
    ),
    ParamSpec("world_frame", "world", "frame_id of the outputs."),
    ParamSpec("camera_pose_topic", "camera/pose", "Latched PoseStamped of the camera in world ('' = parameters)."),
    ParamSpec("camera_position", [0.0, 0.0, 0.0], "Camera optical frame position in world, m.", check=finite(3)),
    ParamSpec(
        "camera_orientation", [0.0, 0.0, 0.0, 1.0], "Camera optical frame orientation, x, y, z, w.", check=finite(4)
    ),
    ParamSpec("pairing_tolerance", 0.02, "Largest colour/depth stamp difference paired, s.", minimum=0.0, maximum=1.0),
    ParamSpec(
        "depth_window",
        5,
        "Depth window at each keypoint, px (odd).",
        minimum=1,
        maximum=31,
        check=odd,
    ),
    ParamSpec("depth_min", 0.3, "Depth below this is ignored, m.", minimum=0.0, maximum=100.0),
    ParamSpec("depth_max", 8.0, "Depth beyond this is ignored, m.", minimum=0.0, maximum=100.0),
    ParamSpec("min_visibility", 0.5, "Landmarks less visible than this get no depth.", minimum=0.0, maximum=1.0),
    ParamSpec(
        "max_gap",
        0.5,
        "Predict through missing frames up to this long, then drop the person, s.",
        minimum=0.0,
        maximum=10.0,
    ),
    ParamSpec(
        "background_path",
        "",
        "background.npz of the empty cell (rgbd-ssm background); '' = none: scene/unknown_points is not published.",
        check=existing_path("file", (".npz",)),
    ),
    ParamSpec("scene_decimation", 4, "Grid step of the depth scene (the background's), px.", minimum=1, maximum=16),
    ParamSpec(
        "robot_state_tolerance",
        0.25,
        "Largest stamp difference between an image and the robot state that explains its pixels, s.",
        minimum=0.0,
        maximum=1.0,
    ),
    ParamSpec(
        "robot_max_speed",
        2.0,
        "The robot's top speed anywhere on its surface, m/s: its pixels' tolerance grows by this times the "
        "stamp difference.",
        minimum=0.0,
        maximum=20.0,
    ),
    ParamSpec(
        "velocity_trust_std",
        0.3,
        "The person's velocity is published once its standard deviation is at most this (until then the "
        "monitor uses the unknown speed), m/s.",
        minimum=0.01,
        maximum=5.0,
    ),
    ParamSpec(
        "refute_min_keypoints",
        6,
        "A new detection whose visible keypoints have at least this many measured cells, all on the static "
        "background or the robot, and fewer foreground cells around them, is nobody (needs the depth scene; "
        "0: never).",
        minimum=0,
        maximum=33,
    ),
    ParamSpec(
        "snap_hands",
        True,
        "A seen wrist reaches its measured depth point (hands 9.6 -> 4.5 cm median, +3.8 ms a frame).",
    ),
    ParamSpec(
        "depth_fit",
        False,
        "Limbs refined against the measured surface (core/depth_fit.py; off: MPJPE and feet better, but one "
        "raw-scale unsafe evaluation on the reach from above, and ~20 ms a frame).",
    ),
    ParamSpec(
        "shape_estimation",
        False,
        "The body's girth (build, muscle) follows the measured torso surface over frames (core/shape_estimation.py; "
        "off: for a heavy person seen head on the mesh's overestimate p95 fell from 7.5 to 6.3 cm, but walking past "
        "it changed body back and forth).",
    ),
    ParamSpec(
        "pipeline",
        False,
        "The network of the next frame runs on its own thread while this frame is fitted (up to twice the "
        "meshes a second where the node has two cores of its own; on two shared cores it raised the latency by "
        "half); false: one frame at a time in the executor.",
    ),
    ParamSpec(
        "max_people",
        4,
        "People detected per frame (BlazePose's detector and landmark models run directly, ~15 ms a person; 1: "
        "mediapipe's single-person solution, one person only).",
        minimum=1,
        maximum=10,
    ),
    ParamSpec(
        "search_foreground",
        True,
        "With a learned background (background_path) and max_people >= 2: foreground that no person's mask "
        "explains and that reaches 0.5 m above the floor is looked at again by the landmark model (a person the "
        "detector missed or merged with a neighbour; up to two regions a frame, ~15 ms each).",
    ),
    ParamSpec(
        "search_tracks",
        True,
        "With max_people >= 2: a tracked person no detection matches is looked for where their track predicts "
        "them, by the landmark model in a tight upright box (a person the detector lost behind a neighbour; up to "
        "two tracks a frame, ~15 ms each); kept only when the measured position is that track's.",
    ),
    ParamSpec("floor_height", 0.0, "The floor's height in world, m (the floor check's).", minimum=-10.0, maximum=10.0),
    ParamSpec(
        "floor_height_tolerance",
        0.05,
        "The floor check flags a camera height (calibration vs the measured floor) off by more than this, m.",
        minimum=0.001,
        maximum=1.0,
    ),
    ParamSpec(
        "floor_tilt_tolerance",
        2.0,
        "The floor check flags a measured floor tilted from the calibration's by more than this, deg.",
        minimum=0.01,
        maximum=45.0,
    ),
    ParamSpec("marker_rate", 5.0, "Highest rate of human/markers, Hz (0: never).", minimum=0.0, maximum=100.0),
    ParamSpec(
        "niceness",
        0,
        "Added to this process's nice value at start (Linux; 0: leave it): where the cores are shared, the "
        "robot-state path (robot_twin -> separation_monitor) then gets the CPU before the body fit (10: "
        "measured below; it starves the fit when other work shares the cores).",
        minimum=0,
        maximum=19,
    ),
    ParamSpec("diagnostics_period", 1.0, "Period of /diagnostics, s.", minimum=0.01, maximum=60.0),
)


class MeshRecoveryNode(Node):
    """Thin ROS wrapper around :class:`rgbd_human_ssm.core.mesh_recovery.MeshRecovery`."""

    #: the node is its process's only work (its console script): ``niceness`` applies (not to a test process
    #: or another host that builds the node in-process)
    own_process = False

    def __init__(self, body: AnnyBody | None = None, **kwargs: Any) -> None:
        super().__init__(NODE_NAME, **kwargs)
        p = declare_parameters(self, PARAMS)
        if p["depth_max"] <= p["depth_min"]:
            raise ParameterError(f"depth_max ({p['depth_max']}) must be above depth_min ({p['depth_min']})")
        try:
            self.T_world_camera = pose_to_matrix(p["camera_position"], p["camera_orientation"], strict=True)
        except (QuaternionError, ValueError) as exc:
            raise ParameterError(str(exc)) from exc
        self.p = p
        if p["niceness"] > 0 and self.own_process and hasattr(os, "nice"):
            # the heaviest consumer yields to the safety path when the machine is saturated (measured with 10,
            # 500 Hz joint states, 60 s: joint state -> /ssm/status median 19 -> 11 ms, p99 115 -> 37 ms; camera
            # -> /ssm/status 149 -> 154 ms; meshes 10.8 -> 8.5 a second). Off by default: with other busy
            # processes on the cores (the fault tests in CI) the fit starved and a restarted node did not
            # produce a mesh for 90 s
            os.nice(p["niceness"])
        self.cfg = MeshRecoveryConfig(
            mode=p["mode"],
            window=p["depth_window"],
            depth_range=(p["depth_min"], p["depth_max"]),
            min_visibility=p["min_visibility"],
            max_gap=p["max_gap"],
            velocity_trust_std=p["velocity_trust_std"],
            refute_min_keypoints=p["refute_min_keypoints"],
            shape_estimation=p["shape_estimation"],
            snap_hands=p["snap_hands"],
            depth_fit=p["depth_fit"],
        )
        self.body = body if body is not None or p["mode"] == "skeleton" else AnnyBody(threads=1)
        try:
            if p["max_people"] == 1:
                self.network: Any = BlazePose(tracking=True)
            else:
                from ..core.multi_pose import BlazePoseMulti

                search = p["search_foreground"] or p["search_tracks"]  # (detect_in's model loaded before a frame)
                self.network = BlazePoseMulti(max_people=p["max_people"], tracking=True, search=search)
        except NetworkUnavailable as exc:  # one line and exit 1, as a bad parameter
            raise ParameterError(str(exc)) from exc
        self.recovery: MultiMeshRecovery | None = None
        self.camera: CameraIntrinsics | None = None
        self.pairer: StampPairer[Image] = StampPairer(int(p["pairing_tolerance"] * 1e9), max_buffer=5)
        self.pub_mesh = self.create_publisher(PointCloud2, "human/mesh", ROBOT_STATE_QOS)
        self.pub_faces = self.create_publisher(Mesh, "human/faces", LATCHED_QOS)
        self.pub_joints = self.create_publisher(PointCloud2, "human/joints", ROBOT_STATE_QOS)
        self.pub_vel = self.create_publisher(PointCloud2, "human/velocities", ROBOT_STATE_QOS)
        self.pub_markers = self.create_publisher(MarkerArray, "human/markers", MARKERS_QOS)
        # the measured layers (reliable, as the mesh: safety inputs of the monitor)
        self.pub_points = self.create_publisher(PointCloud2, "human/points", ROBOT_STATE_QOS)
        self.pub_unknown = self.create_publisher(PointCloud2, "scene/unknown_points", ROBOT_STATE_QOS)
        self.pub_diag = self.create_publisher(DiagnosticArray, "/diagnostics", DIAGNOSTICS_QOS)
        # the newest frame only: processing takes longer than a 30 FPS camera period on a 2-core machine; the
        # frames replaced in the queue while the node was busy are counted from sequence gaps (``frames_missed``)
        self.color_gaps = SequenceGaps()
        self.sub_color = self.create_subscription(Image, "camera/color/image_raw", self._on_color, LATEST_FRAME_QOS)
        self.create_subscription(Image, "camera/aligned_depth_to_color/image_raw", self._on_depth, LATEST_FRAME_QOS)
        self.create_subscription(CameraInfo, "camera/color/camera_info", self._on_info, SENSOR_QOS)
        if p["camera_pose_topic"]:
            self.create_subscription(PoseStamped, p["camera_pose_topic"], self._on_camera_pose, LATCHED_QOS)
        # the twin: where the robot is in the image (its pixels are explained, never a person)
        self.shapes: list[CollisionShape] | None = None
        # (stamp ns, the PoseArray): converted only when a frame takes it (one in ~3-10 is used)
        self.robot_states: deque[tuple[int, PoseArray]] = deque(maxlen=200)
        self.background: BackgroundModel | None = None
        if p["background_path"]:
            try:
                self.background = BackgroundModel.load(resolve_path(p["background_path"]))
            except ValueError as exc:
                raise ParameterError(f"background_path: {exc}") from exc
        else:
            self.get_logger().warning(
                "no background_path: the empty cell is unknown, so scene/unknown_points (a second person, an "
                "object, a missed detection) is not published; learn one with `rgbd-ssm background BAG`"
            )
        self.create_subscription(String, "robot_description", self._on_description, LATCHED_QOS)
        self.create_subscription(PoseArray, "robot/collision_poses", self._on_robot_poses, ROBOT_STATE_QOS)
        if self.body is not None:
            self.pub_faces.publish(
                Mesh(triangles=[MeshTriangle(vertex_indices=[int(a), int(b), int(c)]) for a, b, c in self.body.faces])
            )
        self._parts = self.body.part_of_vertex if self.body is not None else np.zeros(0, np.int8)
        self._unknown_ok = False  # a background fits the camera: unknown occupancy can be told from the cell
        # the floor measured (the background's depth, the people's feet) against the camera pose
        self.floor_check = FloorCheck(p["floor_height"], p["floor_height_tolerance"], p["floor_tilt_tolerance"])
        self.floor = FloorMonitor(self.T_world_camera, self.floor_check)
        self.processed = 0
        self.drops: Counter[str] = Counter()  # dropped input, by reason
        self.last_error = ""
        self._log_throttle = PerReasonThrottle(1.0)
        self._last_stamp_ns: int | None = None  # of the last processed pair
        self.last: FrameEstimate | None = None
        self.withheld = 0  # frames with no output: a person the camera cannot account for (see the docstring)
        self.withheld_reason = ""
        self.refuted = 0  # detections the depth refuted (MeshRecoveryConfig.refute_min_keypoints)
        self.found_in_foreground = 0  # people found in unexplained foreground (search_foreground), not by the detector
        self.found_at_tracks = 0  # people found at their track's predicted place (search_tracks)
        self._stage_ms: deque[tuple[float, float]] = deque(maxlen=300)  # (network, fit and publish) ms
        self._last_marker = 0.0
        # the network of frame n+1 on one thread while frame n is fitted on another (core/pipeline.py)
        self.pipeline: LatestFramePipeline[_Frame] | None = (
            LatestFramePipeline(self._detect, self._fit, self._stage_failed, name="mesh_recovery")
            if p["pipeline"]
            else None
        )
        self.create_timer(p["diagnostics_period"], self._publish_diagnostics)

    # ------------------------------------------------------------------ inputs
    def _on_camera_pose(self, msg: PoseStamped) -> None:
        q, t = msg.pose.orientation, msg.pose.position
        try:
            T = pose_to_matrix([t.x, t.y, t.z], [q.x, q.y, q.z, q.w], strict=True)
        except (QuaternionError, ValueError) as exc:
            self._drop("bad_camera_pose", f"camera pose: {exc}")
            return
        if self.recovery is not None and not np.allclose(T, self.T_world_camera):
            self.recovery.T_world_camera = T
            self.T_world_camera = T
            self._make_scene()
        elif not np.allclose(T, self.T_world_camera):
            self.T_world_camera = T
            self._make_floor()
        self.T_world_camera = T

    def _on_description(self, msg: String) -> None:
        try:
            self.shapes = list(load_robot_model(robot_description=msg.data).collision_shapes)
        except (URDFError, ValueError) as exc:
            self._drop("bad_robot_description", f"robot_description: {exc}")
            self.shapes = None
        self.robot_states.clear()
        self._make_scene()

    def _on_robot_poses(self, msg: PoseArray) -> None:
        if self.shapes is None or len(msg.poses) != len(self.shapes):
            return  # before the description, or another robot's: the scene takes no robot state
        self.robot_states.append((stamp_to_ns(msg.header.stamp), msg))

    def _robot_at(self, stamp_ns: int) -> tuple[np.ndarray | None, float]:
        """The robot state nearest the image stamp and the stamp difference (s), or None when none is within
        ``robot_state_tolerance`` (the robot's pixels are then foreground: conservative)."""
        states = list(self.robot_states)  # (a copy: the executor thread appends while the fit thread reads)
        for st, msg in sorted(states, key=lambda x: abs(x[0] - stamp_ns)):
            dt = abs(st - stamp_ns) * 1e-9
            if dt > self.p["robot_state_tolerance"]:
                break
            try:
                return transforms_from_pose_array(msg), dt
            except ValueError:  # a malformed pose (the monitor reports it): the next nearest
                continue
        return None, 0.0

    def _make_scene(self) -> None:
        """The depth scene for the current camera, pose and robot (none without a robot description)."""
        if self.recovery is None:
            return
        scene = None
        if self.shapes is not None:
            bg = self.background
            if bg is not None:
                try:
                    bg.check(self.recovery.camera, self.T_world_camera, self.p["scene_decimation"])
                except ValueError as exc:
                    self.get_logger().error(f"background_path does not fit this camera, not used: {exc}")
                    bg = None
            cfg = SceneConfig(
                decimation=self.p["scene_decimation"],
                depth_range=self.cfg.depth_range,
                robot_max_speed=self.p["robot_max_speed"],
            )
            scene = DepthScene(self.shapes, self.recovery.camera, self.T_world_camera, bg, cfg)
            self._unknown_ok = bg is not None
        self.recovery.scene = scene
        self._make_floor()

    def _make_floor(self) -> None:
        """The floor check for the current camera pose (and background, when it fits the camera)."""
        bg = self.background if self._unknown_ok else None
        self.floor = FloorMonitor(self.T_world_camera, self.floor_check, bg)
        for r in self.floor.flagged:
            self.get_logger().error(f"the camera pose disagrees with the floor ({r.source}): {'; '.join(r.reasons)}")

    def _on_info(self, msg: CameraInfo) -> None:
        try:
            cam = camera_from_info(msg)
        except ImageError as exc:
            self._drop("bad_camera_info", f"camera_info: {exc}")
            return
        if cam != self.camera:
            self.camera = cam
            tracker = TrackerConfig(
                search_foreground=self.p["search_foreground"], search_tracks=self.p["search_tracks"]
            )
            self.recovery = MultiMeshRecovery(
                cam, self.T_world_camera, self.network, self.body, self.cfg, None, tracker
            )
            self._make_scene()

    def _on_color(self, msg: Image, info: dict[str, Any]) -> None:
        self.color_gaps.update(info)
        self._handle(self.pairer.add_color(stamp_to_ns(msg.header.stamp), msg))

    def _on_depth(self, msg: Image) -> None:
        self._handle(self.pairer.add_depth(stamp_to_ns(msg.header.stamp), msg))

    @property
    def drop_counts(self) -> Counter[str]:
        """Frames dropped, by reason; ``superseded`` includes those a newer frame replaced in the pipeline
        while its stage was busy (newest frame only: nothing queues)."""
        out = Counter(self.drops)
        if self.pipeline is not None and sum(self.pipeline.replaced.values()):
            out["superseded"] += sum(self.pipeline.replaced.values())
        return out

    @property
    def dropped(self) -> int:
        """Frames dropped, all reasons."""
        return sum(self.drop_counts.values())

    def _drop(self, reason: str, detail: str) -> None:
        """Count and log a dropped input: one warning per reason per second (a flood of one fault must not
        hide another)."""
        self.drops[reason] += 1
        self.last_error = f"{reason}: {detail}"
        if self._log_throttle.ready(reason):
            self.get_logger().warning(f"dropped a frame: {reason}: {detail}")

    def _check_stamp(self, stamp: int) -> bool:
        """False (dropped, logged) for a pair not after the last processed one or far in the future."""
        now = self.get_clock().now().nanoseconds
        if stamp - now > MAX_FUTURE_NS:
            self._drop(
                "future_stamp",
                f"stamp {stamp * 1e-9:.3f} s is {(stamp - now) * 1e-9:.3f} s ahead of the clock "
                f"(limit {MAX_FUTURE_NS * 1e-9:g} s)",
            )
            return False
        last = self._last_stamp_ns
        step = stamp_step(last, stamp, STAMP_RESET_NS)
        if step == "old":
            self._drop("stamp_order", f"stamp {stamp * 1e-9:.6f} s is not after the last pair's {last * 1e-9:.6f} s")
            return False
        if step == "reset":
            self.get_logger().warning(
                f"image stamps jumped back by {(last - stamp) * 1e-9:.3f} s: clock reset, tracking starts over"
            )
        return True

    def _handle(self, pairs: list[tuple[int, Image, int, Image]]) -> None:
        if not pairs:
            return
        if len(pairs) > 1:  # behind: only the newest pair matters
            self.drops["superseded"] += len(pairs) - 1
        stamp, cmsg, _, dmsg = pairs[-1]
        if self.recovery is None:
            self._drop("no_camera_info", "no valid camera_info received yet")
            return
        if not self._check_stamp(stamp):
            return
        try:
            rgb = decode_color_msg(cmsg)
            depth = decode_depth_msg(dmsg)
        except ImageError as exc:
            self._drop("bad_image", str(exc))
            return
        cam = self.recovery.camera
        if rgb.shape[:2] != (cam.height, cam.width) or depth.shape != (cam.height, cam.width):
            self._drop(
                "size_mismatch",
                f"image size {rgb.shape[1]}x{rgb.shape[0]} / depth {depth.shape[1]}x{depth.shape[0]} "
                f"differs from camera_info {cam.width}x{cam.height}",
            )
            return
        if not np.isfinite(depth).any():  # a blind depth sensor must not read as "nobody here"
            self._drop(
                "no_depth", f"the {depth.shape[1]}x{depth.shape[0]} depth image has no valid pixel (all 0 or NaN)"
            )
            return
        self._last_stamp_ns = stamp  # (the order check is against the last pair taken, processed or not)
        frame = (stamp, rgb, depth, self.recovery)
        if self.pipeline is not None:
            self.pipeline.submit(frame)  # the network (and then the fit) on their own threads
            return
        try:
            det = self._detect(frame)
        except Exception as exc:
            self._stage_failed(1, frame, exc)
            return
        self._fit(frame, det)

    def _log_tracks(self, est: FrameEstimate) -> None:
        """One info line per track event (birth, re-identification, death: where, and whether it is unaccounted
        for, which withholds the frames until it is re-identified or accounted for)."""
        reg = self.recovery.registry if self.recovery is not None else None
        if reg is None or not (est.born or est.reidentified or est.died or est.accounted):
            return
        where = {t.id: t.position for t in reg.tracks}
        ghosts = {g.id: g for g in reg.ghosts}
        for kind, ids in (("born", est.born), ("re-identified", est.reidentified)):
            for i in ids:
                self.get_logger().info(f"person {i} {kind} at {_fmt_xyz(where.get(i))} (camera frame)")
        accounted = dict(est.accounted)
        for i in est.died:
            g = ghosts.get(i)
            if g is not None and g.unaccounted:
                how = "was lost inside the image (unaccounted for: no output until re-identified or accounted for)"
            elif i in accounted:
                how = f"was lost inside the image, accounted for: may be person {accounted.pop(i)}"
            else:
                how = "left the view"
            self.get_logger().info(f"person {i} {how}; last at {_fmt_xyz(None if g is None else g.position)}")
        for g_id, t in accounted.items():
            self.get_logger().info(f"person {g_id} (lost inside the image) accounted for: may be person {t}")

    def _detect(self, frame: _Frame) -> tuple[list[PoseDetection], float]:
        """Stage 1: the pose network on the frame's colour image; (every person's detection, its time in ms)."""
        t0 = time.perf_counter()
        dets = frame[3].detect(frame[1])
        return dets, (time.perf_counter() - t0) * 1e3

    def _stage_failed(self, stage: int, frame: _Frame, exc: BaseException) -> None:
        """Fail safe: nothing is published for this frame (the monitor sees stale data)."""
        self._drop("internal_error", f"{'network' if stage == 1 else 'fit'}: {type(exc).__name__}: {exc}")
        self.get_logger().error("".join(traceback.format_exception(exc)), throttle_duration_sec=5.0)

    def _fit(self, frame: _Frame, detected: tuple[list[PoseDetection], float]) -> None:
        """Stage 2: depth, fit and filters of the frame with its network result, then its outputs."""
        stamp, rgb, depth, recovery = frame
        det, t_net = detected
        t0 = time.perf_counter()
        try:
            poses, dt = self._robot_at(stamp)
            est = recovery.process(rgb, depth, stamp, detections=det, robot_poses=poses, robot_dt=dt)
        except Exception as exc:  # fail safe: nothing published for this frame (the monitor sees stale data)
            self._stage_failed(2, frame, exc)
            return
        est.timings_ms["network"] = t_net
        est.timings_ms["total"] = est.timings_ms.get("total", 0.0) + t_net
        self.processed += 1
        self.refuted += est.refuted
        self.found_in_foreground += est.found_in_foreground
        self.found_at_tracks += est.found_at_tracks
        self.last = est
        self._log_tracks(est)
        self.floor.add_people(
            stamp * 1e-9, {i: e.keypoints for i, e in est.placed if e.keypoints is not None and e.status == "tracked"}
        )
        if est.scene is not None:  # the measured layers go out before the mesh (the monitor acts on the mesh)
            header = Header(stamp=ns_to_stamp(stamp), frame_id=self.p["world_frame"])
            sc = est.scene
            who = sc.person_track if sc.person_track is not None else np.full(len(sc.person_points), -1)
            self.pub_points.publish(_ray_cloud(sc.person_points, sc.person_rays, header, who))
            if self._unknown_ok:
                self.pub_unknown.publish(_ray_cloud(sc.unknown_points, sc.unknown_rays, header))
        why = est.withheld  # the rule of the module docstring (core: MeshRecovery.process)
        if not why:
            self._publish(est)
        else:
            self.withheld += 1
            self.withheld_reason = why
            if self.body is None:  # skeleton mode: its joints still go out, only the (empty) mesh does not
                self._publish(est, mesh=False)
            self.get_logger().warning(f"no human/mesh for this frame: {why}", throttle_duration_sec=1.0)
        t_fit = (time.perf_counter() - t0) * 1e3
        self._stage_ms.append((t_net, t_fit))

    # ------------------------------------------------------------------ outputs
    def _publish(self, frame: FrameEstimate, mesh: bool = True) -> None:
        """Every placed person of the frame in one message per topic (the module docstring)."""
        header = Header(stamp=ns_to_stamp(frame.stamp_ns), frame_id=self.p["world_frame"])
        placed = frame.placed
        meshes = [(i, e) for i, e in placed if e.vertices is not None]
        if mesh and self.body is not None:  # velocities before the mesh: the monitor evaluates on the mesh's arrival
            moving = [(i, e.velocity) for i, e in meshes if e.velocity is not None]
            self.pub_vel.publish(
                point_cloud(
                    np.array([v for _, v in moving]).reshape(-1, 3),
                    header,
                    {PERSON_FIELD: np.array([i for i, _ in moving], dtype=np.float64)},
                )
            )
        if not mesh:
            pass
        elif (arrays := frame.mesh_arrays(self._parts)) is not None and self.body is not None:
            V, P, sup, who = arrays
            fields = {PART_FIELD: P.astype(np.float64)}
            if sup is not None:
                fields[SUPPORT_FIELD] = sup.astype(np.float64)
            fields[PERSON_FIELD] = who.astype(np.float64)
            self.pub_mesh.publish(point_cloud(V, header, fields))
        else:
            self.pub_mesh.publish(
                point_cloud(np.zeros((0, 3)), header, {PART_FIELD: np.zeros(0), PERSON_FIELD: np.zeros(0)})
            )
        joints = [(i, e) for i, e in placed if e.keypoints is not None and e.keypoint_valid is not None]
        kp = np.concatenate([e.keypoints for _, e in joints]) if joints else np.zeros((0, 3))  # type: ignore[misc]
        valid = np.concatenate([e.keypoint_valid for _, e in joints]) if joints else np.zeros(0)  # type: ignore[misc]
        who = np.concatenate([np.full(len(e.keypoints), i) for i, e in joints]) if joints else np.zeros(0)  # type: ignore[arg-type]
        self.pub_joints.publish(
            point_cloud(
                np.nan_to_num(kp, nan=0.0),
                header,
                {VALID_FIELD: np.asarray(valid, dtype=np.float64), PERSON_FIELD: np.asarray(who, dtype=np.float64)},
            )
        )
        now = time.monotonic()
        rate = self.p["marker_rate"]
        if (
            rate > 0
            and now - self._last_marker >= 1.0 / rate
            and self.pub_markers.get_subscription_count() > 0
            and meshes
            and self.body is not None
        ):
            self._last_marker = now
            markers = []
            for i, e in meshes:
                m = Marker(header=header, ns="human", id=int(i), type=Marker.TRIANGLE_LIST, action=Marker.ADD)
                m.scale.x = m.scale.y = m.scale.z = 1.0
                m.color = _person_color(i)
                m.points = [Point(x=x, y=y, z=z) for x, y, z in e.vertices[self.body.faces].reshape(-1, 3).tolist()]  # type: ignore[index]
                markers.append(m)
            # the people who left: their markers are deleted (DELETEALL first, then this frame's)
            self.pub_markers.publish(
                MarkerArray(markers=[Marker(header=header, ns="human", action=Marker.DELETEALL), *markers])
            )

    def _publish_diagnostics(self) -> None:
        frame = self.last
        stages = list(self._stage_ms)
        lat = np.asarray([a + b for a, b in stages])  # a frame's latency in the node: the two stages
        people = frame.people if frame is not None else []
        # the frame's state: no_frames, withheld (someone cannot be accounted for), else FrameEstimate.status (the
        # least settled person's, or no_person)
        state = "no_frames" if frame is None else "withheld" if frame.withheld else frame.status
        level = DiagnosticStatus.OK if state in ("tracked", "no_person") else DiagnosticStatus.WARN
        residuals = [e.fit_residual for _, e in people if np.isfinite(e.fit_residual)]
        rec0 = next((t.state for t in self.recovery.tracks), None) if self.recovery is not None else None
        values = {
            "state": state,
            "people": str(len(people)),
            "track_ids": " ".join(str(i) for i, _ in people),
            "track_states": " ".join(f"{i}:{e.status}" for i, e in people),
            "processed": str(self.processed),
            "dropped": str(self.dropped),
            "depth_valid_joints": str(sum(e.valid_depth_joints for _, e in people)),
            "fit_residual_m": f"{max(residuals):.4f}" if residuals else "nan",  # the worst person's
            "latency_median_ms": f"{np.median(lat):.1f}" if lat.size else "nan",  # none processed yet
            "latency_p95_ms": f"{np.percentile(lat, 95):.1f}" if lat.size else "nan",
            # the two stages (pipelined: a frame's latency is their sum, the throughput set by the longer)
            "network_median_ms": f"{np.median([a for a, _ in stages]):.1f}" if stages else "nan",
            "fit_median_ms": f"{np.median([b for _, b in stages]):.1f}" if stages else "nan",
            "last_error": self.last_error,
            "withheld_frames": str(self.withheld),
            "withheld_reason": self.withheld_reason,
            "refuted_detections": str(self.refuted),  # detections the depth refuted (refute_min_keypoints)
            "found_in_foreground": str(self.found_in_foreground),  # detections by search_foreground
            "found_at_tracks": str(self.found_at_tracks),  # detections by search_tracks
            "tracks_born": str(self.recovery.registry.next_id) if self.recovery is not None else "0",
            # the first track's body phenotype in use (with shape_estimation it follows the person's girth)
            "body_build": f"{rec0.phenotype.build:.2f}" if rec0 is not None else "",
            "body_muscle": f"{rec0.phenotype.muscle:.2f}" if rec0 is not None else "",
            # colour frames never taken: replaced in the keep-last-1 queue while the node was busy (or lost)
            **self.color_gaps.diagnostics("frames", self.count_publishers(self.sub_color.topic_name)),
        } | {f"dropped_{k}": str(v) for k, v in sorted(self.drop_counts.items())}
        st = DiagnosticStatus(
            level=level,
            name=f"{self.get_name()}: person",
            message=state,
            hardware_id="camera",
            values=[KeyValue(key=k, value=v) for k, v in values.items()],
        )
        msg = DiagnosticArray(status=[st, self._floor_status()])
        msg.header.stamp = self.get_clock().now().to_msg()
        self.pub_diag.publish(msg)

    def _floor_status(self) -> DiagnosticStatus:
        """The floor check: WARN when the floor measured in the background's depth or under the people's feet
        disagrees with the camera pose (height or tilt beyond the tolerances: every distance is shifted)."""
        rep = self.floor.report()
        flagged = self.floor.flagged
        found = [k for k in ("background", "feet") if rep[k].get("floor_found")]
        if flagged:
            level, message = DiagnosticStatus.WARN, "; ".join(f"{r.source}: {' '.join(r.reasons)}" for r in flagged)
        elif found:
            level, message = DiagnosticStatus.OK, f"the floor agrees with the camera pose ({', '.join(found)})"
        else:
            level, message = DiagnosticStatus.OK, "no floor measured yet (no background, too few still feet)"
        values = {"flagged": str(bool(flagged)).lower()}
        for src in ("background", "feet"):
            for k, v in rep[src].items():
                if k in ("floor_found", "height_error_m", "tilt_deg", "camera_height_measured_m", "error"):
                    values[f"{src}_{k}"] = str(v)
        return DiagnosticStatus(
            level=level,
            name=f"{self.get_name()}: floor",
            message=message,
            hardware_id="camera",
            values=[KeyValue(key=k, value=v) for k, v in values.items()],
        )

    def destroy_node(self) -> None:
        if self.pipeline is not None:
            self.pipeline.close()
        self.network.close()
        super().destroy_node()


def _fmt_xyz(p: Any) -> str:
    """A camera-frame position (3,) in m as ``(x, y, z) m``, or ``?``."""
    if p is None or not np.isfinite(np.asarray(p, float)).all():
        return "?"
    return "(" + ", ".join(f"{v:.2f}" for v in np.asarray(p, float)) + ") m"


def _ray_cloud(points: np.ndarray, rays: np.ndarray, header: Header, person: np.ndarray | None = None) -> PointCloud2:
    """A measured layer: x, y, z (world, m) and vx, vy, vz (the unit viewing direction camera -> point), and
    with ``person`` (N,) the track id that explains each point (-1: none)."""
    r = np.asarray(rays, dtype=np.float64).reshape(-1, 3)
    fields = dict(zip(RAY_FIELDS[3:], r.T, strict=True))
    if person is not None:
        fields[PERSON_FIELD] = np.asarray(person, dtype=np.float64)
    return point_cloud(points, header, fields)


def _person_color(track_id: int) -> ColorRGBA:
    """A marker colour per track id (the golden-angle hue walk: neighbouring ids look different)."""
    import colorsys

    r, g, b = colorsys.hsv_to_rgb((0.58 + 0.618 * track_id) % 1.0, 0.7, 0.9)
    return ColorRGBA(r=r, g=g, b=b, a=0.8)


def main(args: list[str] | None = None) -> int:
    """Console entry point: ``mesh_recovery --ros-args -p camera_pose_topic:=camera/pose``."""
    MeshRecoveryNode.own_process = True
    return run_node(MeshRecoveryNode, NODE_NAME, args)


if __name__ == "__main__":
    import sys

    sys.exit(main())
