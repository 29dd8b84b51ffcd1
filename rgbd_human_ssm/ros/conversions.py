# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Conversions between ROS messages and the core's numpy arrays."""

from __future__ import annotations

import array

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point, Pose, PoseArray
from numpy.typing import NDArray
from sensor_msgs.msg import CameraInfo, Image, PointCloud2, PointField
from std_msgs.msg import ColorRGBA, Header
from visualization_msgs.msg import Marker, MarkerArray

from ..core.camera import CameraIntrinsics, ImageError, decode_color, decode_depth, encode_depth
from ..core.robot_model import CollisionShape, RobotModel
from ..core.transforms import QuaternionError, quat_xyzw_to_matrix

__all__ = [
    "camera_from_info",
    "camera_info_msg",
    "color_msg",
    "decode_color_msg",
    "decode_depth_msg",
    "depth_msg",
    "image_msg",
    "point_cloud",
    "points_from_cloud",
    "pose_array",
    "shape_markers",
    "stamp_to_ns",
    "ns_to_stamp",
    "transforms_from_pose_array",
    "update_markers",
]


def stamp_to_ns(stamp: Time) -> int:
    """builtin_interfaces/Time to integer nanoseconds."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def ns_to_stamp(ns: int) -> Time:
    """Integer nanoseconds to builtin_interfaces/Time."""
    sec, nsec = divmod(int(ns), 1_000_000_000)
    return Time(sec=sec, nanosec=nsec)


def pose_array(positions: NDArray[np.float64], quaternions: NDArray[np.float64], header: Header) -> PoseArray:
    """PoseArray from (N, 3) positions (m) and (N, 4) quaternions (x, y, z, w)."""
    msg = PoseArray(header=header)
    poses = []
    for p, q in zip(positions.tolist(), quaternions.tolist(), strict=True):
        pose = Pose()
        pose.position.x, pose.position.y, pose.position.z = p
        pose.orientation.x, pose.orientation.y, pose.orientation.z, pose.orientation.w = q
        poses.append(pose)
    msg.poses = poses
    return msg


def _triangles(vertices: NDArray[np.float64], faces: NDArray[np.int64]) -> list[Point]:
    return [Point(x=x, y=y, z=z) for x, y, z in vertices[faces].reshape(-1, 3).tolist()]


def _marker_for(shape: CollisionShape, frame_id: str, color: ColorRGBA) -> Marker:
    m = Marker()
    m.header.frame_id = frame_id
    m.ns = shape.link
    m.id = shape.index
    m.action = Marker.ADD
    m.color = color
    m.frame_locked = False
    m.text = shape.name
    if shape.kind == "box":
        assert shape.size is not None
        m.type = Marker.CUBE
        m.scale.x, m.scale.y, m.scale.z = (float(v) for v in shape.size)
    elif shape.kind == "sphere":
        m.type = Marker.SPHERE
        m.scale.x = m.scale.y = m.scale.z = 2.0 * shape.radius
    elif shape.kind == "cylinder":
        m.type = Marker.CYLINDER
        m.scale.x = m.scale.y = 2.0 * shape.radius
        m.scale.z = shape.length
    else:
        import trimesh

        if shape.kind == "capsule":
            mesh = trimesh.creation.capsule(height=shape.length, radius=shape.radius, count=[16, 16])
            vertices, faces = np.asarray(mesh.vertices), np.asarray(mesh.faces)
        else:
            assert shape.vertices is not None and shape.faces is not None
            vertices, faces = shape.vertices, shape.faces
        m.type = Marker.TRIANGLE_LIST
        m.scale.x = m.scale.y = m.scale.z = 1.0
        m.points = _triangles(vertices, faces)
    return m


def shape_markers(model: RobotModel, frame_id: str, rgba: tuple[float, float, float, float]) -> MarkerArray:
    """One marker per collision shape (``ns`` = link, ``id`` = shape index, ``text`` = shape name).

    The poses are left at identity: :func:`update_markers` sets them for each state.
    """
    color = ColorRGBA(r=rgba[0], g=rgba[1], b=rgba[2], a=rgba[3])
    return MarkerArray(markers=[_marker_for(s, frame_id, color) for s in model.collision_shapes])


def update_markers(
    markers: MarkerArray, positions: NDArray[np.float64], quaternions: NDArray[np.float64], stamp: Time
) -> MarkerArray:
    """Set the stamp and pose of every marker in place (shape order) and return the array."""
    for m, p, q in zip(markers.markers, positions.tolist(), quaternions.tolist(), strict=True):
        m.header.stamp = stamp
        m.pose.position.x, m.pose.position.y, m.pose.position.z = p
        m.pose.orientation.x, m.pose.orientation.y, m.pose.orientation.z, m.pose.orientation.w = q
    return markers


# ------------------------------------------------------------------------------------------- images


def image_msg(
    pixels: NDArray[np.generic], encoding: str, header: Header, data: bytes | None = None, step: int | None = None
) -> Image:
    """sensor_msgs/Image from an (H, W[, C]) array (or from ready ``data``/``step`` bytes)."""
    h, w = pixels.shape[:2]
    if data is None:
        arr = np.ascontiguousarray(pixels)
        data, step = arr.tobytes(), arr.strides[0]
    msg = Image(header=header, height=h, width=w, encoding=encoding, is_bigendian=0, step=int(step))
    buf = array.array("B")
    buf.frombytes(data)  # an array.array is copied into the message in one block (no per-byte checks)
    msg.data = buf
    return msg


def color_msg(rgb: NDArray[np.uint8], header: Header, encoding: str = "rgb8") -> Image:
    """Colour image message, ``rgb8`` or ``bgr8``, from (H, W, 3) RGB."""
    if encoding == "bgr8":
        rgb = rgb[:, :, ::-1]
    elif encoding != "rgb8":
        raise ImageError(f"colour output encoding must be rgb8 or bgr8, got {encoding!r}")
    return image_msg(rgb, encoding, header)


def depth_msg(depth_m: NDArray[np.floating], header: Header, encoding: str = "16UC1") -> Image:
    """Depth image message, ``16UC1`` millimetres (0 = none) or ``32FC1`` metres (NaN = none)."""
    data, step = encode_depth(depth_m, encoding)
    return image_msg(depth_m, encoding, header, data, step)


def decode_color_msg(msg: Image) -> NDArray[np.uint8]:
    """(H, W, 3) RGB from a colour Image message (raises ImageError)."""
    return decode_color(msg.encoding, msg.height, msg.width, msg.step, bytes(msg.data), msg.is_bigendian)


def decode_depth_msg(msg: Image) -> NDArray[np.float32]:
    """(H, W) metres, NaN = none, from a depth Image message (raises ImageError)."""
    return decode_depth(msg.encoding, msg.height, msg.width, msg.step, bytes(msg.data), msg.is_bigendian)


def camera_info_msg(cam: CameraIntrinsics, header: Header) -> CameraInfo:
    """sensor_msgs/CameraInfo of a pinhole camera (P = [K | 0], R = I)."""
    msg = CameraInfo(header=header, width=cam.width, height=cam.height)
    msg.distortion_model = cam.distortion_model or "plumb_bob"
    msg.d = list(cam.d) if cam.d else [0.0] * 5
    msg.k = cam.K.ravel().tolist()
    msg.r = np.eye(3).ravel().tolist()
    msg.p = np.hstack([cam.K, np.zeros((3, 1))]).ravel().tolist()
    return msg


def camera_from_info(msg: CameraInfo) -> CameraIntrinsics:
    """Intrinsics from a CameraInfo (raises ImageError for zero size or an all-zero K)."""
    return CameraIntrinsics.from_k(msg.width, msg.height, msg.k, msg.distortion_model, msg.d)


def point_cloud(
    points: NDArray[np.floating], header: Header, extra: dict[str, NDArray[np.floating]] | None = None
) -> PointCloud2:
    """PointCloud2 of (N, 3) points as x, y, z float32 (unorganised, dense), plus optional float32 fields
    (``extra``: name -> (N,) values, e.g. ``{"valid": ...}``) after them."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    names = ["x", "y", "z", *(extra or {})]
    cols = [
        pts[:, 0],
        pts[:, 1],
        pts[:, 2],
        *[np.asarray(v, dtype=np.float64).reshape(-1) for v in (extra or {}).values()],
    ]
    data = np.ascontiguousarray(np.stack(cols, axis=1).astype("<f4"))
    step = 4 * len(names)
    msg = PointCloud2(
        header=header,
        height=1,
        width=len(pts),
        is_bigendian=False,
        point_step=step,
        row_step=step * len(pts),
        is_dense=True,
    )
    msg.fields = [PointField(name=n, offset=4 * i, datatype=PointField.FLOAT32, count=1) for i, n in enumerate(names)]
    buf = array.array("B")
    buf.frombytes(data.tobytes())
    msg.data = buf
    return msg


def points_from_cloud(msg: PointCloud2) -> NDArray[np.float32]:
    """(N, 3) float32 x, y, z from a PointCloud2 with float32 x, y, z fields (raises ImageError otherwise)."""
    return cloud_fields(msg, ("x", "y", "z"))


def cloud_fields(msg: PointCloud2, names: tuple[str, ...]) -> NDArray[np.float32]:
    """(N, len(names)) float32 columns of the named float32 fields, N = width * height (rows of an organised
    cloud in order, ``row_step`` padding skipped; big-endian clouds byte-swapped). The values are not
    checked (NaN/inf pass through: the caller decides).

    Raises:
        ImageError: a field is missing or not float32, lies beyond ``point_step``, ``row_step`` is shorter
            than a row, or the data is shorter than the layout needs.
    """
    offsets = {f.name: f.offset for f in msg.fields if f.datatype == PointField.FLOAT32}
    missing = [c for c in names if c not in offsets]
    if missing:
        raise ImageError(f"the point cloud has no float32 field(s) {', '.join(missing)}")
    step = int(msg.point_step)
    if any(offsets[c] + 4 > step for c in names):
        raise ImageError(f"a field lies beyond the point step {step}")
    if step < 12:
        raise ImageError(f"the point cloud's point step {step} is less than 12 (x, y, z float32)")
    width, height = int(msg.width), int(msg.height)
    n = width * height
    row = width * step
    # row_step: 0 (unset) or the packed row length are taken as packed rows
    row_step = int(msg.row_step) if height > 1 and msg.row_step not in (0, row) else row
    if row_step < row:
        raise ImageError(f"the point cloud's row step {row_step} is less than width*point_step = {row}")
    need = row_step * (height - 1) + row if n else 0
    if len(msg.data) < need:
        raise ImageError(f"the point cloud's data holds {len(msg.data)} bytes, need {need}")
    buf = np.frombuffer(bytes(msg.data), dtype=np.uint8)
    if row_step == row:
        raw = buf[: n * step].reshape(n, step)
    else:
        raw = np.concatenate([buf[r * row_step : r * row_step + row] for r in range(height)]).reshape(n, step)
    dtype = ">f4" if msg.is_bigendian else "<f4"
    cols = [raw[:, offsets[c] : offsets[c] + 4].copy().view(dtype)[:, 0].astype(np.float32) for c in names]
    return np.stack(cols, axis=1) if cols else np.zeros((n, 0), np.float32)


def transforms_from_pose_array(msg: PoseArray) -> NDArray[np.float64]:
    """(N, 4, 4) transforms of a PoseArray's poses.

    Raises:
        QuaternionError: an orientation that is not finite, zero, or further than
            ``transforms.UNIT_QUATERNION_TOLERANCE`` from unit norm (a publisher bug, not rounding).
        ValueError: a position that is not finite.
    """
    n = len(msg.poses)
    P = np.array([[p.position.x, p.position.y, p.position.z] for p in msg.poses], dtype=np.float64).reshape(n, 3)
    Q = np.array(
        [[p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w] for p in msg.poses], dtype=np.float64
    ).reshape(n, 4)
    if not np.isfinite(P).all():
        bad = int(np.flatnonzero(~np.isfinite(P).all(axis=1))[0])
        raise ValueError(f"pose {bad} has a non-finite position {P[bad].tolist()}")
    T = np.tile(np.eye(4), (n, 1, 1))
    if n == 0:
        return T
    try:
        T[:, :3, :3] = quat_xyzw_to_matrix(Q, strict=True)
    except QuaternionError:
        for k in range(n):  # find the bad pose, so the message names it
            try:
                quat_xyzw_to_matrix(Q[k], strict=True)
            except QuaternionError as exc:
                raise QuaternionError(f"pose {k}: {exc}") from exc
        raise
    T[:, :3, 3] = P
    return T
