# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""``camera_ingest``: RGB-D frames from disk, a RealSense or another driver, published on the camera contract.

Publishes (names of the RealSense ROS driver, relative so a namespace applies):
    ``camera/color/image_raw`` (sensor_msgs/Image, rgb8 or bgr8)
    ``camera/color/camera_info`` (sensor_msgs/CameraInfo)
    ``camera/aligned_depth_to_color/image_raw`` (sensor_msgs/Image, 16UC1 mm or 32FC1 m, registered to colour)
    ``camera/pose`` (geometry_msgs/PoseStamped, latched): the camera optical frame's pose in ``world_frame``
    ``/diagnostics``
All three images of a pair carry one stamp and ``frame_id`` (``camera_color_optical_frame``).

Sources (``source``): ``folder`` and ``tum`` image sequences, ``realsense`` (pyrealsense2), ``topics``
(pass-through of another driver's colour, depth and camera_info topics: paired by stamp, validated,
registered when depth comes from another camera, re-published).
"""

from __future__ import annotations

import sys
import threading
import time
from collections import Counter
from typing import Any

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped
from rclpy.node import Node
from sensor_msgs.msg import CameraInfo, Image
from std_msgs.msg import Header

from ..core.camera import CameraIntrinsics, DepthFilter, ImageError, StampPairer, register_depth
from ..core.rgbd_sources import FolderSequence, RealSenseSource, RGBDFrame, SourceError, TumSequence
from ..core.stamps import stamp_step
from ..core.transforms import QuaternionError, matrix_to_quat_xyzw, pose_to_matrix
from ..ros.conversions import (
    camera_from_info,
    camera_info_msg,
    color_msg,
    decode_color_msg,
    decode_depth_msg,
    depth_msg,
    ns_to_stamp,
    stamp_to_ns,
)
from ..ros.node_main import run_node
from ..ros.params import ParameterError, ParamSpec, declare_parameters, existing_path, finite, odd, one_of, resolve_path
from ..ros.qos import DIAGNOSTICS_QOS, LATCHED_QOS, SENSOR_QOS
from ..ros.throttle import PerReasonThrottle

NODE_NAME = "camera_ingest"
SOURCES = ("folder", "tum", "realsense", "topics")


PARAMS = (
    ParamSpec("source", "folder", "Frame source: folder, tum, realsense or topics.", check=one_of(SOURCES)),
    ParamSpec("path", "", "Sequence folder (source folder or tum).", check=existing_path("dir")),
    ParamSpec(
        "intrinsics_file",
        "",
        "Intrinsics YAML/JSON (folder: default <path>/intrinsics.yaml; tum: "
        "default the published freiburg1/2/3 calibration).",
        check=existing_path("file", (".yaml", ".yml", ".json")),
    ),
    ParamSpec(
        "rate", 0.0, "Publishing rate of file sources, Hz; 0: the sequence's own timing.", minimum=0.0, maximum=1000.0
    ),
    ParamSpec("loop", False, "Restart a file sequence at its end."),
    ParamSpec("use_source_stamps", False, "Stamp file frames with the dataset's times instead of now."),
    ParamSpec("pairing_tolerance", 0.02, "Largest colour/depth stamp difference paired, s.", minimum=0.0, maximum=1.0),
    ParamSpec("frame_id", "camera_color_optical_frame", "frame_id of the published images."),
    ParamSpec("world_frame", "world", "frame_id of camera/pose."),
    ParamSpec("camera_position", [0.0, 0.0, 0.0], "Camera optical frame position in world_frame, m.", check=finite(3)),
    ParamSpec(
        "camera_orientation",
        [0.0, 0.0, 0.0, 1.0],
        "Camera optical frame orientation in world_frame, quaternion x, y, z, w (unit norm).",
        check=finite(4),
    ),
    ParamSpec("color_encoding", "rgb8", "Output colour encoding: rgb8 or bgr8.", check=one_of(("rgb8", "bgr8"))),
    ParamSpec(
        "depth_encoding", "16UC1", "Output depth encoding: 16UC1 (mm) or 32FC1 (m).", check=one_of(("16UC1", "32FC1"))
    ),
    ParamSpec("depth_min", 0.1, "Depth below this is marked invalid, m.", minimum=0.0, maximum=100.0),
    ParamSpec("depth_max", 10.0, "Depth beyond this is marked invalid, m.", minimum=0.0, maximum=100.0),
    ParamSpec("temporal_window", 1, "Depth frames averaged (1: off).", minimum=1, maximum=30),
    ParamSpec(
        "spatial_filter",
        "none",
        "Depth filter: none, median or gaussian.",
        check=one_of(("none", "median", "gaussian")),
    ),
    ParamSpec(
        "filter_kernel",
        5,
        "Spatial filter kernel, px (odd).",
        minimum=3,
        maximum=15,
        check=odd,
    ),
    ParamSpec(
        "max_future",
        1.0,
        "Input stamps further ahead of the node clock are dropped, s (topics).",
        minimum=0.0,
        maximum=3600.0,
    ),
    ParamSpec(
        "stamp_reset_threshold",
        1.0,
        "A pair stamped earlier than the last published one by more than this is a clock reset (bag loop, "
        "restarted driver): logged, and the stamp order starts over; smaller steps back are dropped as "
        "out of order. 0: never reset, s (topics).",
        minimum=0.0,
        maximum=3600.0,
    ),
    ParamSpec(
        "repeated_frame_limit",
        1,
        "A pair whose colour and depth equal the previous pair's byte for byte is a repeat; after this many "
        "repeats in a row the next are dropped as frozen until the image changes (sources topics and realsense: "
        "a frozen driver re-sending one frame with new stamps; a real sensor's depth noise never repeats). "
        "-1: off (a noise-free simulator showing a static scene).",
        minimum=-1,
        maximum=1000,
    ),
    ParamSpec("input_color_topic", "/input/color/image_raw", "Colour input (source topics)."),
    ParamSpec("input_color_info_topic", "/input/color/camera_info", "Colour camera_info input (source topics)."),
    ParamSpec("input_depth_topic", "/input/depth/image_raw", "Depth input (source topics)."),
    ParamSpec(
        "input_depth_info_topic",
        "",
        "Depth camera_info input when depth is not registered to colour (source topics); empty: depth is registered.",
    ),
    ParamSpec(
        "depth_to_color_position",
        [0.0, 0.0, 0.0],
        "Depth optical frame position in the colour optical frame, m (topics with depth info).",
        check=finite(3),
    ),
    ParamSpec(
        "depth_to_color_orientation",
        [0.0, 0.0, 0.0, 1.0],
        "Depth optical frame orientation in the colour optical frame, x, y, z, w.",
        check=finite(4),
    ),
    ParamSpec("realsense_width", 640, "RealSense stream width, px.", minimum=1, maximum=4096),
    ParamSpec("realsense_height", 480, "RealSense stream height, px.", minimum=1, maximum=4096),
    ParamSpec("realsense_fps", 30, "RealSense stream rate, Hz.", minimum=1, maximum=300),
    ParamSpec("realsense_serial", "", "Serial number of the RealSense to open (empty: the first)."),
    ParamSpec("diagnostics_period", 1.0, "Period of /diagnostics, s.", minimum=0.01, maximum=60.0),
)


class CameraIngestNode(Node):
    """Thin ROS wrapper around the sources, pairing, registration and filters of ``core``."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(NODE_NAME, **kwargs)
        p = declare_parameters(self, PARAMS)
        if p["depth_max"] <= p["depth_min"]:
            raise ParameterError(f"depth_max ({p['depth_max']}) must be above depth_min ({p['depth_min']})")
        try:
            self.T_world_camera = pose_to_matrix(p["camera_position"], p["camera_orientation"], strict=True)
            self.T_color_depth = pose_to_matrix(
                p["depth_to_color_position"], p["depth_to_color_orientation"], strict=True
            )
        except (QuaternionError, ValueError) as exc:
            raise ParameterError(str(exc)) from exc
        self.p = p
        self.depth_filter = DepthFilter(p["temporal_window"], p["spatial_filter"], p["filter_kernel"])
        self.pub_color = self.create_publisher(Image, "camera/color/image_raw", SENSOR_QOS)
        self.pub_info = self.create_publisher(CameraInfo, "camera/color/camera_info", SENSOR_QOS)
        self.pub_depth = self.create_publisher(Image, "camera/aligned_depth_to_color/image_raw", SENSOR_QOS)
        self.pub_pose = self.create_publisher(PoseStamped, "camera/pose", LATCHED_QOS)
        self.pub_diag = self.create_publisher(DiagnosticArray, "/diagnostics", DIAGNOSTICS_QOS)
        self._publish_camera_pose()

        self.published = 0
        self.drops: Counter[str] = Counter()
        self.last_error = ""
        self._log_throttle = PerReasonThrottle(1.0)
        self._last_out_ns: int | None = None
        self._prev_frame: tuple[np.ndarray, np.ndarray] | None = None  # the last pair's colour and depth
        self._repeats = 0  # pairs in a row equal to their predecessor (a frozen driver)
        self.passed_through = 0  # pairs re-published as they came (the driver published the contract)
        self.finished = False
        self._closing = threading.Event()
        self._thread: threading.Thread | None = None
        self.source = p["source"]
        try:
            if self.source in ("folder", "tum"):
                self._start_sequence()
            elif self.source == "realsense":
                self._start_realsense()
            else:
                self._start_topics()
        except SourceError as exc:
            raise ParameterError(str(exc)) from exc
        self.create_timer(p["diagnostics_period"], self._publish_diagnostics)

    # ------------------------------------------------------------------ sources
    def _start_sequence(self) -> None:
        p = self.p
        if not p["path"]:
            raise SourceError(f"source {self.source!r} needs the path parameter")
        path = resolve_path(p["path"])
        intrinsics = resolve_path(p["intrinsics_file"]) if p["intrinsics_file"] else None
        if self.source == "folder":
            self.seq: FolderSequence | TumSequence = FolderSequence(path, intrinsics)
        else:
            self.seq = TumSequence(path, intrinsics, int(p["pairing_tolerance"] * 1e9))
        self._index = 0
        self._t0_wall: float | None = None
        self._t0_src = self._source_stamp(0)
        period = 1.0 / p["rate"] if p["rate"] > 0 else 0.005
        self.get_logger().info(f"{self.source} sequence {p['path']}: {len(self.seq)} frames")
        self.create_timer(period, self._on_sequence_timer)

    def _source_stamp(self, i: int) -> int:
        if isinstance(self.seq, FolderSequence):
            return self.seq.stamps_ns[i]
        return self.seq.pairs[i][0]

    def _on_sequence_timer(self) -> None:
        if self.finished:
            return
        if self.p["rate"] <= 0:  # follow the sequence's own timing
            now = time.monotonic()
            if self._t0_wall is None:
                self._t0_wall = now
            due = (self._source_stamp(self._index) - self._t0_src) * 1e-9
            if now - self._t0_wall < due:
                return
        try:
            frame = self.seq.read(self._index)
        except SourceError as exc:
            self._drop("read_error", str(exc))
            frame = None
        if frame is not None:
            stamp_ns = frame.stamp_ns if self.p["use_source_stamps"] else self.get_clock().now().nanoseconds
            self._process(frame, stamp_ns)
        self._index += 1
        if self._index >= len(self.seq):
            if self.p["loop"]:
                self._index = 0
                self._t0_wall = None
                self.depth_filter.reset()
            else:
                self.finished = True
                self.get_logger().info(f"sequence finished after {len(self.seq)} frames")

    def _start_realsense(self) -> None:
        p = self.p
        self.rs = RealSenseSource(
            p["realsense_width"], p["realsense_height"], p["realsense_fps"], p["realsense_serial"]
        )

        def loop() -> None:
            while not self._closing.is_set() and rclpy.ok(context=self.context):
                try:
                    frame = self.rs.read(timeout_ms=1000)
                except (RuntimeError, SourceError) as exc:
                    self._drop("read_error", f"realsense: {exc}")
                    continue
                self._process(frame, self.get_clock().now().nanoseconds)

        self._thread = threading.Thread(target=loop, name="realsense", daemon=True)
        self._thread.start()

    def _start_topics(self) -> None:
        p = self.p
        self.color_info: CameraIntrinsics | None = None
        self.depth_info: CameraIntrinsics | None = None
        self.need_depth_info = bool(p["input_depth_info_topic"])
        self.pairer: StampPairer[Image] = StampPairer(int(p["pairing_tolerance"] * 1e9), max_buffer=10)
        self.create_subscription(Image, p["input_color_topic"], self._on_color, SENSOR_QOS)
        self.create_subscription(Image, p["input_depth_topic"], self._on_depth, SENSOR_QOS)
        self.create_subscription(CameraInfo, p["input_color_info_topic"], self._on_color_info, SENSOR_QOS)
        if self.need_depth_info:
            self.create_subscription(CameraInfo, p["input_depth_info_topic"], self._on_depth_info, SENSOR_QOS)
        self._last_in_stamp: int | None = None
        self.clock_resets = 0

    def _on_color_info(self, msg: CameraInfo) -> None:
        try:
            self.color_info = camera_from_info(msg)
        except ImageError as exc:
            self._drop("bad_camera_info", f"colour camera_info: {exc}")

    def _on_depth_info(self, msg: CameraInfo) -> None:
        try:
            self.depth_info = camera_from_info(msg)
        except ImageError as exc:
            self._drop("bad_camera_info", f"depth camera_info: {exc}")

    def _check_stamp(self, msg: Image, what: str) -> int | None:
        stamp = stamp_to_ns(msg.header.stamp)
        now = self.get_clock().now().nanoseconds
        if stamp - now > self.p["max_future"] * 1e9:
            self._drop("future_stamp", f"{what} stamp {stamp * 1e-9:.3f} s is {(stamp - now) * 1e-9:.3f} s ahead")
            return None
        return stamp

    def _on_color(self, msg: Image) -> None:
        stamp = self._check_stamp(msg, "colour")
        if stamp is not None:
            self._handle_pairs(self.pairer.add_color(stamp, msg))

    def _on_depth(self, msg: Image) -> None:
        stamp = self._check_stamp(msg, "depth")
        if stamp is not None:
            self._handle_pairs(self.pairer.add_depth(stamp, msg))

    def _handle_pairs(self, pairs: list[tuple[int, Image, int, Image]]) -> None:
        for cs, cmsg, _, dmsg in pairs:
            step = stamp_step(self._last_in_stamp, cs, int(self.p["stamp_reset_threshold"] * 1e9))
            if step == "reset":
                self.get_logger().warning(
                    f"camera stamps jumped back by {(self._last_in_stamp - cs) * 1e-9:.3f} s: clock reset "
                    "(bag loop?), the stamp order starts over"
                )
                self.clock_resets += 1
                self._last_in_stamp = None
            elif step == "old":
                self._drop("stamp_order", f"colour stamp {cs * 1e-9:.6f} s is not after the last pair's")
                continue
            if self.color_info is None:
                self._drop("no_camera_info", "no valid colour camera_info received yet")
                continue
            if self.need_depth_info and self.depth_info is None:
                self._drop("no_camera_info", "no valid depth camera_info received yet")
                continue
            if self._passthrough(cs, cmsg, dmsg):
                self._last_in_stamp = cs
                continue
            try:
                color = decode_color_msg(cmsg)
                depth = decode_depth_msg(dmsg)
            except ImageError as exc:
                self._drop("bad_image", str(exc))
                continue
            depth_cam = self.depth_info if self.need_depth_info else self.color_info
            assert depth_cam is not None
            T = self.T_color_depth if self.need_depth_info else np.eye(4)
            frame = RGBDFrame(cs, color, depth, self.color_info, depth_cam, T)
            if self._process(frame, cs):
                self._last_in_stamp = cs

    def _passthrough(self, stamp_ns: int, cmsg: Image, dmsg: Image) -> bool:
        """A driver that already publishes the contract (colour in the output encoding, registered 16UC1
        depth, no filter): its two messages go out as they are with this node's header, after the same
        checks as the general path (layout, a blind or frozen sensor, the size, the depth range), without
        decoding and re-encoding the images (measured: 2.6 of camera_ingest's 5 ms a 640x480 pair). False:
        the general path handles the pair (also to drop it with its reason)."""
        p = self.p
        cam = self.color_info
        if (
            self.need_depth_info
            or self.depth_filter.enabled
            or cam is None
            or cmsg.encoding != p["color_encoding"]
            or dmsg.encoding != "16UC1"
            or p["depth_encoding"] != "16UC1"
            or cmsg.is_bigendian
            or dmsg.is_bigendian
            or (cmsg.height, cmsg.width) != (cam.height, cam.width)
            or (dmsg.height, dmsg.width) != (cam.height, cam.width)
            or cmsg.step != 3 * cam.width
            or dmsg.step != 2 * cam.width
            or len(cmsg.data) != cmsg.step * cmsg.height
            or len(dmsg.data) != dmsg.step * dmsg.height
        ):
            return False
        color = np.frombuffer(cmsg.data, np.uint8)
        mm = np.frombuffer(dmsg.data, "<u2")
        lo, hi = int(np.ceil(p["depth_min"] * 1000.0)), int(np.floor(p["depth_max"] * 1000.0))
        valid = mm > 0
        if not valid.any() or (valid & ((mm < lo) | (mm > hi))).any():
            return False  # blind (dropped there with its reason) or out of range (clipped there)
        limit = p["repeated_frame_limit"]
        if limit >= 0:
            prev, self._prev_frame = self._prev_frame, (color, mm)
            same = (
                prev is not None
                and prev[0].shape == color.shape
                and prev[1].shape == mm.shape
                and np.array_equal(prev[0], color)
                and np.array_equal(prev[1], mm)
            )
            self._repeats = self._repeats + 1 if same else 0
            if self._repeats > limit:
                self._drop("frozen", f"the same colour and depth {self._repeats + 1} pairs in a row (a frozen driver)")
                return True
        header = Header(stamp=ns_to_stamp(stamp_ns), frame_id=p["frame_id"])
        cmsg.header = header
        dmsg.header = header
        self.pub_color.publish(cmsg)
        self.pub_depth.publish(dmsg)
        self.pub_info.publish(camera_info_msg(cam, header))
        self.published += 1
        self.passed_through += 1
        self._last_out_ns = time.monotonic_ns()
        return True

    # ------------------------------------------------------------------ processing
    def _drop(self, reason: str, detail: str) -> None:
        self.drops[reason] += 1
        self.last_error = f"{reason}: {detail}"
        if self._log_throttle.ready(reason):
            self.get_logger().warning(f"dropped a frame: {reason}: {detail}")

    def _process(self, frame: RGBDFrame, stamp_ns: int) -> bool:
        """Validate, register, filter and publish one pair. False (with a logged reason) if dropped."""
        cam = frame.color_camera
        if not np.isfinite(frame.depth_m).any():  # a blind depth sensor: no frame rather than "nobody here"
            h, w = frame.depth_m.shape[:2]
            self._drop("no_depth", f"the {w}x{h} depth image has no valid pixel (all 0 or NaN)")
            return False
        limit = self.p["repeated_frame_limit"]
        if limit >= 0 and self.source in ("topics", "realsense"):
            prev, self._prev_frame = self._prev_frame, (frame.color, frame.depth_m)
            same = (
                prev is not None
                and np.array_equal(prev[0], frame.color)
                and np.array_equal(prev[1], frame.depth_m, equal_nan=True)
            )
            self._repeats = self._repeats + 1 if same else 0
            if self._repeats > limit:  # a frozen camera shows a past scene: no frame rather than a stale one
                self._drop("frozen", f"the same colour and depth {self._repeats + 1} pairs in a row (a frozen driver)")
                return False
        if frame.color.shape[:2] != (cam.height, cam.width):
            self._drop(
                "size_mismatch",
                f"colour is {frame.color.shape[1]}x{frame.color.shape[0]}, camera_info says {cam.width}x{cam.height}",
            )
            return False
        depth = frame.depth_m
        if not frame.registered:
            try:
                depth = register_depth(depth, frame.depth_camera, cam, frame.T_color_depth)
            except ImageError as exc:
                self._drop("size_mismatch", str(exc))
                return False
        elif depth.shape != frame.color.shape[:2]:
            self._drop(
                "size_mismatch",
                f"depth is {depth.shape[1]}x{depth.shape[0]} but colour is "
                f"{cam.width}x{cam.height} and no depth camera_info is given to register it",
            )
            return False
        with np.errstate(invalid="ignore"):
            out_of_range = (depth < self.p["depth_min"]) | (depth > self.p["depth_max"])
        if out_of_range.any():
            depth = depth.copy()
            depth[out_of_range] = np.nan
        if self.depth_filter.enabled:
            depth = self.depth_filter(depth)
        header = Header(stamp=ns_to_stamp(stamp_ns), frame_id=self.p["frame_id"])
        self.pub_color.publish(color_msg(frame.color, header, self.p["color_encoding"]))
        self.pub_depth.publish(depth_msg(depth, header, self.p["depth_encoding"]))
        self.pub_info.publish(camera_info_msg(cam, header))
        self.published += 1
        self._last_out_ns = time.monotonic_ns()
        return True

    def _publish_camera_pose(self) -> None:
        msg = PoseStamped()
        msg.header.frame_id = self.p["world_frame"]
        msg.header.stamp = self.get_clock().now().to_msg()
        t = self.T_world_camera[:3, 3]
        q = matrix_to_quat_xyzw(self.T_world_camera)
        msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = (float(v) for v in t)
        o = msg.pose.orientation
        o.x, o.y, o.z, o.w = (float(v) for v in q)
        self.pub_pose.publish(msg)

    def _publish_diagnostics(self) -> None:
        age = (time.monotonic_ns() - self._last_out_ns) * 1e-9 if self._last_out_ns is not None else float("inf")
        if self.finished:
            level, text = DiagnosticStatus.OK, "sequence finished"
        elif self._last_out_ns is None or age > 1.0:
            level, text = DiagnosticStatus.WARN, "no frames published in the last second"
        else:
            level, text = DiagnosticStatus.OK, "streaming"
        values = {
            "source": self.source,
            "published": str(self.published),
            "passed_through": str(self.passed_through),  # of them, re-published as they came (no re-encoding)
            "clock_resets": str(self.clock_resets),
            "last_output_age_s": f"{age:.3f}",
            "last_error": self.last_error,
        } | {f"dropped_{k}": str(v) for k, v in sorted(self.drops.items())}
        status = DiagnosticStatus(
            level=level,
            name=f"{self.get_name()}: frames",
            message=text,
            hardware_id=self.p["frame_id"],
            values=[KeyValue(key=k, value=v) for k, v in values.items()],
        )
        msg = DiagnosticArray(status=[status])
        msg.header.stamp = self.get_clock().now().to_msg()
        self.pub_diag.publish(msg)

    def destroy_node(self) -> None:
        self._closing.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
            self.rs.close()
        super().destroy_node()


def main(args: list[str] | None = None) -> int:
    """Console entry point: ``camera_ingest --ros-args -p source:=folder -p path:=...``."""
    return run_node(CameraIngestNode, NODE_NAME, args)


if __name__ == "__main__":
    sys.exit(main())
