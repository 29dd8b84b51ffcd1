# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""The contracts of every message decoder and validator, and the hypothesis strategies of their inputs: for any
input, each decoder either returns a well-formed result (shapes, dtypes, finite where promised) or raises its
documented error type, never anything else.

The ``check_*`` functions state each contract (they return ``ACCEPTED`` or ``REJECTED`` and fail on anything
else) and the strategies generate the inputs. ``test/test_decoders_property.py`` runs them as property tests
(in CI); ``benchmarks/fuzz_decoders.py`` runs the same checks for much longer, and on byte-mutated CDR messages.

decoder / validator                                  documented error
``conversions.decode_color_msg`` (sensor_msgs/Image)  ImageError
``conversions.decode_depth_msg`` (sensor_msgs/Image)  ImageError
``conversions.camera_from_info`` (CameraInfo)         ImageError
``CameraIntrinsics.from_dict`` (intrinsics file)      ImageError
``conversions.cloud_fields`` (PointCloud2)            ImageError
``RobotTwin.update`` / ``JointStateTracker`` (JointState)  JointStateRejected
``conversions.transforms_from_pose_array`` (PoseArray)     ValueError (QuaternionError is one)
``transforms.pose_to_matrix`` (PoseStamped, strict)    ValueError (QuaternionError is one)
``transforms.quat_xyzw_to_matrix`` (strict or not)     QuaternionError
``bag_io.calibration_from_dict`` / ``read_calibration``    BagError
``robot_model.load_robot_model`` (robot_description)  URDFError
``bag_io.read_bag`` (a byte-mutated mcap bag)          BagError
"""

from __future__ import annotations

import math
import string
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from geometry_msgs.msg import Pose, PoseArray
from hypothesis import assume
from hypothesis import strategies as st
from sensor_msgs.msg import CameraInfo, Image, JointState, PointCloud2, PointField
from std_msgs.msg import Header

from rgbd_human_ssm.core.camera import COLOR_ENCODINGS, DEPTH_ENCODINGS, CameraIntrinsics, ImageError
from rgbd_human_ssm.core.joint_state import JointStateRejected
from rgbd_human_ssm.core.robot_model import RobotModel, URDFError, load_robot_model
from rgbd_human_ssm.core.robot_twin import RobotTwin
from rgbd_human_ssm.core.transforms import (
    UNIT_QUATERNION_TOLERANCE,
    QuaternionError,
    pose_to_matrix,
    quat_xyzw_to_matrix,
)
from rgbd_human_ssm.ros.conversions import (
    camera_from_info,
    cloud_fields,
    decode_color_msg,
    decode_depth_msg,
    transforms_from_pose_array,
)
from rgbd_human_ssm.tools.bag_io import BagError, Calibration, calibration_from_dict, read_bag, read_calibration

ACCEPTED, REJECTED = "accepted", "rejected"
REPO = Path(__file__).resolve().parents[1]
UR5E_XML = (REPO / "urdf" / "ur5e.urdf").read_text()
UR5E = load_robot_model(robot_description=UR5E_XML)
NAMES = list(UR5E.actuated_joint_names)
U32 = 2**32 - 1

floats = st.floats(allow_nan=True, allow_infinity=True, width=64)
small_floats = st.floats(-10.0, 10.0, allow_nan=False)

# ------------------------------------------------------------------------------------------------ contracts


def check_color(msg: Image) -> str:
    try:
        out = decode_color_msg(msg)
    except ImageError:
        return REJECTED
    assert out.dtype == np.uint8 and out.shape == (msg.height, msg.width, 3) and out.flags.c_contiguous
    return ACCEPTED


def check_depth(msg: Image) -> str:
    try:
        out = decode_depth_msg(msg)
    except ImageError:
        return REJECTED
    assert out.dtype == np.float32 and out.shape == (msg.height, msg.width)
    valid = ~np.isnan(out)
    assert np.isfinite(out[valid]).all() and (out[valid] > 0).all()  # metres, NaN = none, nothing else
    if msg.encoding in ("16UC1", "mono16"):
        assert (out[valid] <= 65.535 + 1e-3).all()
    return ACCEPTED


def _check_intrinsics(cam: CameraIntrinsics) -> None:
    assert cam.width > 0 and cam.height > 0
    assert all(math.isfinite(v) for v in (cam.fx, cam.fy, cam.cx, cam.cy)) and cam.fx > 0 and cam.fy > 0
    assert all(math.isfinite(v) for v in cam.d)
    assert np.isfinite(cam.K).all()


def check_camera_info(msg: CameraInfo) -> str:
    try:
        cam = camera_from_info(msg)
    except ImageError:
        return REJECTED
    _check_intrinsics(cam)
    assert (cam.width, cam.height) == (msg.width, msg.height)
    return ACCEPTED


def check_intrinsics_dict(data: Any) -> str:
    try:
        cam = CameraIntrinsics.from_dict(data)
    except ImageError:
        return REJECTED
    _check_intrinsics(cam)
    return ACCEPTED


def check_cloud(msg: PointCloud2, names: tuple[str, ...] = ("x", "y", "z")) -> str:
    try:
        out = cloud_fields(msg, names)
    except ImageError:
        return REJECTED
    assert out.dtype == np.float32 and out.shape == (msg.width * msg.height, len(names))
    return ACCEPTED


_TWIN = RobotTwin(UR5E, initial_positions=[0.0] * len(NAMES))
_LO, _HI = UR5E.limits()


def check_joint_state(msg: JointState, stamp_ns: int = 1) -> str:
    """The twin's path: validate and merge (whole or not at all), then pose the shapes."""
    twin = _TWIN
    twin.tracker.reset()
    before = twin.tracker.positions
    try:
        state = twin.update(msg.name, msg.position, stamp_ns)
    except JointStateRejected as exc:
        assert exc.reason in (
            "length_mismatch",
            "duplicate_names",
            "non_finite",
            "unknown_names",
            "out_of_limits",
            "stamp_backwards",
        )
        assert np.array_equal(twin.tracker.positions, before)  # nothing half-applied
        return REJECTED
    assert state is not None
    q = state.joint_positions
    assert q.shape == (len(NAMES),) and np.isfinite(q).all() and (q >= _LO).all() and (q <= _HI).all()
    assert state.shape_poses.shape == (len(UR5E.collision_shapes), 4, 4) and np.isfinite(state.shape_poses).all()
    twin.tracker.update(NAMES, [0.0] * len(NAMES), stamp_ns)  # back to the start state for the next example
    return ACCEPTED


def _check_transforms(T: np.ndarray) -> None:
    assert np.isfinite(T).all()
    R = T[..., :3, :3]
    assert np.allclose(R @ np.swapaxes(R, -1, -2), np.eye(3), atol=1e-9)
    assert np.allclose(np.linalg.det(R), 1.0, atol=1e-9) if R.size else True
    assert np.array_equal(T[..., 3, :], np.broadcast_to([0.0, 0.0, 0.0, 1.0], T[..., 3, :].shape))


def check_pose_array(msg: PoseArray) -> str:
    try:
        T = transforms_from_pose_array(msg)
    except ValueError:  # QuaternionError is a ValueError
        return REJECTED
    assert T.shape == (len(msg.poses), 4, 4)
    _check_transforms(T)
    for k, p in enumerate(msg.poses):
        assert T[k, :3, 3].tolist() == [p.position.x, p.position.y, p.position.z]
    return ACCEPTED


def check_pose(position: list[float], quaternion: list[float]) -> str:
    """mesh_recovery's camera pose (and every strict pose parameter)."""
    try:
        T = pose_to_matrix(position, quaternion, strict=True)
    except ValueError:
        return REJECTED
    assert T.shape == (4, 4)
    _check_transforms(T)
    return ACCEPTED


def check_quaternion(q: list[float], strict: bool) -> str:
    try:
        R = quat_xyzw_to_matrix(q, strict=strict)
    except QuaternionError:
        return REJECTED
    assert R.shape == (3, 3)
    _check_transforms(np.block([[R, np.zeros((3, 1))], [np.zeros((1, 3)), np.ones((1, 1))]]))
    if strict:
        assert abs(np.linalg.norm(q) - 1.0) <= UNIT_QUATERNION_TOLERANCE
    return ACCEPTED


def _check_calibration(c: Calibration) -> None:
    for q in (c.camera_orientation, c.robot_base_orientation):
        assert len(q) == 4 and abs(np.linalg.norm(q) - 1.0) < 1e-12
    for p in (c.camera_position, c.robot_base_position):
        assert len(p) == 3 and np.isfinite(p).all()
    assert isinstance(c.world_frame, str) and c.world_frame.strip() and isinstance(c.robot_urdf, str)
    _check_transforms(c.T_world_camera)
    _check_transforms(c.T_world_robot)


def check_calibration_dict(data: Any) -> str:
    try:
        c = calibration_from_dict(data)
    except BagError:
        return REJECTED
    _check_calibration(c)
    return ACCEPTED


def check_calibration_yaml(text: str, folder: Path) -> str:
    (folder / "calibration.yaml").write_text(text, encoding="utf-8", errors="surrogatepass")
    try:
        c = read_calibration(folder)
    except BagError:
        return REJECTED
    assert c is not None
    _check_calibration(c)
    return ACCEPTED


def check_urdf(xml: str) -> str:
    try:
        m = load_robot_model(robot_description=xml)
    except URDFError:
        return REJECTED
    assert isinstance(m, RobotModel) and m.links and m.root_link in m.links
    assert [s.index for s in m.collision_shapes] == list(range(len(m.collision_shapes)))
    lo, hi = m.limits()
    assert (lo <= hi).all()
    for s in m.collision_shapes:
        assert np.isfinite(s.origin).all() and s.bounding_radius() >= 0.0
    return ACCEPTED


def check_bag(bag: Path) -> str:
    try:
        msgs = list(read_bag(bag, on_skip=lambda s: None))
    except BagError:
        return REJECTED
    assert all(isinstance(m.data, bytes) for m in msgs)
    return ACCEPTED


# ------------------------------------------------------------------------------------------------ strategies

encodings = st.one_of(
    st.sampled_from(COLOR_ENCODINGS + DEPTH_ENCODINGS),
    st.sampled_from(["RGB8", "yuv422", "8UC3", "16SC1", "64FC1", "bayer_rggb8", ""]),
    st.text(string.printable, max_size=8),
)
dims = st.one_of(st.integers(0, 6), st.sampled_from([U32, 2**31, 65536]))
BYTES_PER_PIXEL = {"rgb8": 3, "bgr8": 3, "rgba8": 4, "bgra8": 4, "mono8": 1, "16UC1": 2, "mono16": 2, "32FC1": 4}
#: one field of a well-formed message set wrong (None: left well-formed)
OFF = st.sampled_from([None, None, None, None, "a", "b", "c", "d", "e"])


@st.composite
def images(draw: Any) -> Image:
    """Half well-formed (with row padding, the last row with or without it; depth values valid, 0, NaN, inf,
    negative) with at most one field off; half anything (wrong encodings, huge sizes and steps, short data)."""
    if draw(st.booleans()):
        enc = draw(st.sampled_from(COLOR_ENCODINGS + DEPTH_ENCODINGS))
        h, w = draw(st.integers(1, 6)), draw(st.integers(1, 6))
        row = w * BYTES_PER_PIXEL[enc]
        step = row + draw(st.integers(0, 4))
        if enc == "32FC1":
            vals = st.one_of(st.floats(0.125, 20.0, width=32), st.sampled_from([0.0, -0.0, math.nan, math.inf]))
            px = np.array(draw(st.lists(vals, min_size=h * w, max_size=h * w)), dtype="<f4").reshape(h, w)
            rows = np.hstack([px.view(np.uint8).reshape(h, row), np.zeros((h, step - row), np.uint8)])
            data = rows.tobytes()
        else:
            data = draw(st.binary(min_size=step * h, max_size=step * h))
        if draw(st.booleans()):
            data = data[: step * (h - 1) + row]  # the last row without its padding
        msg = Image(height=h, width=w, encoding=enc, is_bigendian=0, step=step)
        off = draw(OFF)
        if off == "a":
            msg.encoding = draw(encodings)
        elif off == "b":
            msg.height, msg.width = draw(dims), draw(dims)
        elif off == "c":
            msg.step = draw(st.one_of(st.integers(0, step + 8), st.just(U32)))
        elif off == "d":
            data = data[: draw(st.integers(0, len(data)))] + draw(st.binary(max_size=8))
        elif off == "e":
            msg.is_bigendian = draw(st.integers(0, 255))
        msg.data = data
        return msg
    enc = draw(encodings)
    h, w = draw(dims), draw(dims)
    bpp = BYTES_PER_PIXEL.get(enc.lower() if enc.lower() in COLOR_ENCODINGS else enc) or draw(st.integers(1, 4))
    row = w * bpp  # the step a valid image of this encoding has
    step = draw(
        st.one_of(
            st.sampled_from([0, U32, min(row, U32)]),
            st.integers(min(row, U32), min(row + 8, U32)),
            st.integers(0, min(max(0, row - 1), U32)),
        )
    )
    need = step * (h - 1) + row if h > 0 else 0
    n = draw(st.one_of(st.just(need), st.just(step * h), st.integers(max(0, need - 4), need + 4), st.integers(0, 64)))
    assume(n <= 4096)  # (the big layouts come with little data: that is the point)
    data = draw(st.one_of(st.binary(min_size=n, max_size=n), st.just(bytes(n))))
    msg = Image(height=h, width=w, encoding=enc, is_bigendian=draw(st.integers(0, 255)), step=step)
    msg.data = data
    return msg


@st.composite
def camera_infos(draw: Any) -> CameraInfo:
    k = draw(
        st.one_of(
            st.lists(floats, min_size=9, max_size=9),
            st.builds(lambda fx, cx: [fx, 0.0, cx, 0.0, fx, cx, 0.0, 0.0, 1.0], floats, floats),
            st.builds(
                lambda fx, cx: [fx, 0.0, cx, 0.0, fx, cx, 0.0, 0.0, 1.0], st.floats(1.0, 2000.0), st.floats(0, 1000)
            ),
            st.just([0.0] * 9),
        )
    )
    msg = CameraInfo(width=draw(dims), height=draw(dims), k=k, distortion_model=draw(st.text(max_size=20)))
    msg.d = draw(st.one_of(st.lists(floats, max_size=8), st.lists(st.floats(-1, 1), max_size=8)))
    return msg


json_values = st.recursive(
    st.none() | st.booleans() | floats | st.integers(-(2**1100), 2**1100) | st.text(max_size=8),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=6), inner, max_size=4),
    max_leaves=10,
)


@st.composite
def intrinsics_dicts(draw: Any) -> Any:
    """Well-formed intrinsics files with at most one value replaced by anything, or anything."""
    if not draw(st.booleans()):
        return draw(json_values)
    d: dict[str, Any] = {
        "width": draw(st.integers(1, 4096)),
        "height": draw(st.integers(1, 4096)),
        "fx": draw(st.floats(1.0, 5000.0)),
        "fy": draw(st.floats(1.0, 5000.0)),
        "cx": draw(st.floats(-10.0, 4000.0)),
        "cy": draw(st.floats(-10.0, 4000.0)),
    }
    if draw(st.booleans()):
        d["distortion_model"] = "plumb_bob"
        d["d"] = draw(st.lists(st.floats(-1.0, 1.0), max_size=8))
    if draw(OFF) is not None:
        key = draw(st.sampled_from([*d, "d"]))
        if draw(st.integers(0, 3)) == 0:
            d.pop(key, None)
        else:
            special = st.sampled_from([0, -1, math.inf, -math.inf, math.nan, 2**1100, "640", "x", None, [1], {}])
            d[key] = draw(st.one_of(special, json_values))
    return d


field_names = st.sampled_from(["x", "y", "z", "part", "valid", "rgb", "", "X"])


@st.composite
def clouds(draw: Any) -> PointCloud2:
    """Half well-formed (x, y, z [, part] float32, padding in points and rows, either endianness) with at
    most one field off; half anything."""
    if draw(st.booleans()):
        names = ["x", "y", "z"] + (["part"] if draw(st.booleans()) else [])
        step = 4 * len(names) + draw(st.sampled_from([0, 0, 4, 7]))
        w, h = draw(st.integers(0, 6)), draw(st.integers(1, 3))
        row_step = w * step + (draw(st.integers(0, 9)) if h > 1 else 0)
        msg = PointCloud2(height=h, width=w, point_step=step, row_step=row_step, is_bigendian=draw(st.booleans()))
        msg.fields = [
            PointField(name=c, offset=4 * i, datatype=PointField.FLOAT32, count=1) for i, c in enumerate(names)
        ]
        data = draw(st.binary(min_size=row_step * h, max_size=row_step * h))
        off = draw(OFF)
        if off == "a":
            f = msg.fields[draw(st.integers(0, len(names) - 1))]
            f.datatype, f.offset = draw(st.integers(0, 9)), draw(st.one_of(st.integers(0, 40), st.just(U32)))
        elif off == "b":
            msg.width, msg.height = draw(st.one_of(st.integers(0, 8), st.just(U32))), draw(st.integers(0, 4))
        elif off == "c":
            msg.point_step = draw(st.one_of(st.integers(0, 20), st.just(U32)))
        elif off == "d":
            data = data[: draw(st.integers(0, len(data)))]
        elif off == "e":
            msg.row_step = draw(st.one_of(st.integers(0, row_step + 8), st.just(U32)))
        msg.data = data
        return msg
    fields = [
        PointField(
            name=draw(field_names),
            offset=draw(st.one_of(st.integers(0, 40), st.just(U32))),
            datatype=draw(st.one_of(st.just(PointField.FLOAT32), st.integers(0, 9))),
            count=draw(st.integers(0, 3)),
        )
        for _ in range(draw(st.integers(0, 6)))
    ]
    w, h = draw(st.one_of(st.integers(0, 6), st.just(U32))), draw(st.one_of(st.integers(0, 3), st.just(U32)))
    step = draw(st.one_of(st.sampled_from([12, 16, 20]), st.integers(0, 48), st.just(U32)))
    packed = min(w * step, U32)
    row_step = draw(st.one_of(st.just(packed), st.just(0), st.integers(0, min(packed + 16, U32))))
    need = row_step * (h - 1) + w * step if w * h else 0
    n = draw(st.one_of(st.just(need), st.integers(max(0, need - 8), need + 8), st.integers(0, 128)))
    assume(n <= 8192)
    msg = PointCloud2(
        height=h, width=w, point_step=step, row_step=row_step, is_bigendian=draw(st.booleans()), fields=fields
    )
    msg.data = draw(st.binary(min_size=n, max_size=n))
    return msg


@st.composite
def joint_states(draw: Any) -> JointState:
    """Half well-formed (a subset of the joints in any order, within the limits) with at most one thing off;
    half anything."""
    if draw(st.booleans()):
        names = draw(st.permutations(NAMES))[: draw(st.integers(1, len(NAMES)))]
        pos = [draw(st.floats(-6.0, 6.0)) for _ in names]
        off = draw(OFF)
        if off == "a":
            pos[draw(st.integers(0, len(pos) - 1))] = draw(st.sampled_from([math.nan, math.inf, -math.inf, 1e300]))
        elif off == "b":
            names = [*names, draw(st.sampled_from(names))]
            pos.append(0.0)
        elif off == "c":
            pos = pos[: draw(st.integers(0, len(pos)))] + draw(st.lists(st.floats(-1, 1), max_size=2))
        elif off == "d":
            names[draw(st.integers(0, len(names) - 1))] = draw(st.text(max_size=12))
        return JointState(name=names, position=pos)
    name = st.one_of(st.sampled_from(NAMES), st.sampled_from(["", "gripper", "x"]), st.text())
    names = draw(st.lists(name, max_size=9))
    k = draw(st.one_of(st.just(len(names)), st.integers(0, 9)))
    pos = draw(st.lists(st.one_of(floats, st.floats(-7.0, 7.0)), min_size=k, max_size=k))
    return JointState(name=names, position=pos)


@st.composite
def quaternions(draw: Any) -> list[float]:
    """Mostly near-unit quaternions (to reach both sides of the tolerance), and anything."""
    kind = draw(st.integers(0, 2))
    if kind == 0:
        return draw(st.lists(floats, min_size=4, max_size=4))
    q = np.array(draw(st.lists(st.floats(-1.0, 1.0), min_size=4, max_size=4)))
    norm = float(np.linalg.norm(q))
    assume(norm > 1e-6)
    scale = 1.0 + draw(st.floats(-3 * UNIT_QUATERNION_TOLERANCE, 3 * UNIT_QUATERNION_TOLERANCE)) if kind == 1 else 1.0
    return (q / norm * scale).tolist()


@st.composite
def pose_arrays(draw: Any) -> PoseArray:
    """Half well-formed (unit quaternions, finite positions) with at most one pose off; half anything."""
    well_formed = draw(st.booleans())
    n = draw(st.integers(0, 10))
    bad = draw(st.integers(0, n)) if well_formed and draw(st.booleans()) else None  # the pose off (n: none)
    poses = []
    for k in range(n):
        p = Pose()
        if well_formed and k != bad:
            xyz = draw(st.lists(small_floats, min_size=3, max_size=3))
            q = np.array(draw(st.lists(st.floats(-1.0, 1.0), min_size=4, max_size=4)))
            assume(np.linalg.norm(q) > 1e-3)
            quat = (q / np.linalg.norm(q)).tolist()
        else:
            xyz = draw(st.lists(st.one_of(small_floats, floats), min_size=3, max_size=3))
            quat = draw(quaternions())
        p.position.x, p.position.y, p.position.z = xyz
        p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w = quat
        poses.append(p)
    return PoseArray(poses=poses)


vec3 = st.lists(st.one_of(small_floats, floats, st.text(max_size=3), st.none()), min_size=0, max_size=4)
calib_dicts = st.one_of(
    json_values,
    st.fixed_dictionaries(
        {},
        optional={
            "world_frame": st.one_of(st.just("world"), json_values),
            "camera": st.one_of(
                st.fixed_dictionaries(
                    {},
                    optional={
                        "frame_id": st.one_of(st.just("cam"), json_values),
                        "position": st.one_of(st.lists(small_floats, min_size=3, max_size=3), vec3, json_values),
                        "orientation": st.one_of(quaternions(), vec3, json_values),
                    },
                ),
                json_values,
            ),
            "robot": st.one_of(
                st.fixed_dictionaries(
                    {},
                    optional={
                        "urdf": st.one_of(st.just("package://rgbd_human_ssm/urdf/ur5e.urdf"), json_values),
                        "base_position": st.one_of(st.lists(small_floats, min_size=3, max_size=3), vec3),
                        "base_orientation": st.one_of(quaternions(), vec3),
                    },
                ),
                json_values,
            ),
        },
    ),
)


@st.composite
def mutated_text(draw: Any, base: str, max_edits: int = 4) -> str:
    """``base`` with a few characters deleted, replaced or inserted (XML/YAML-ish junk)."""
    s = base
    for _ in range(draw(st.integers(1, max_edits))):
        i = draw(st.integers(0, len(s)))
        j = min(len(s), i + draw(st.integers(0, 12)))
        s = s[:i] + draw(st.text(alphabet=string.printable + "<>/=\"'&é\u0000", max_size=6)) + s[j:]
    return s


# ------------------------------------------------------------------------------------------------ helpers


def calibration_text() -> str:
    """A valid calibration.yaml (the text that ``mutated_text`` edits)."""
    return yaml.safe_dump(
        {
            "world_frame": "world",
            "camera": {"frame_id": "cam", "position": [1.0, 2.0, 1.5], "orientation": [0.0, 0.0, 0.0, 1.0]},
            "robot": {
                "urdf": "x.urdf",
                "base_position": [0, 0, 0.75],
                "base_orientation": [0, 0, 0.7071068, 0.7071068],
            },
        }
    )


def mutate_bag(data: st.DataObject, bag: Path, raw: bytes, edits: int, chunk: int) -> None:
    """Overwrite 1..``edits`` spans (1..``chunk`` bytes each) of the bag's mcap file ``raw`` with drawn bytes,
    maybe truncate it, and write it back."""
    out = bytearray(raw)
    for _ in range(data.draw(st.integers(1, edits))):
        i = data.draw(st.integers(0, len(out) - 1))
        span = data.draw(st.binary(min_size=1, max_size=chunk))
        out[i : i + len(span)] = span
    if data.draw(st.booleans()):
        out = out[: data.draw(st.integers(0, len(out)))]
    next(bag.glob("*.mcap")).write_bytes(bytes(out))


def seed_bag(path: Path) -> bytes:
    """Write a small valid mcap bag (4 colour images, 4 joint states) at ``path``; return its mcap file's bytes
    (what ``mutate_bag`` mutates)."""
    from rgbd_human_ssm.ros.conversions import color_msg, ns_to_stamp
    from rgbd_human_ssm.tools.bag_io import BagWriter

    with BagWriter(path) as w:
        for i in range(4):
            t = 10**9 + i * 10**8
            w.write("/img", t, color_msg(np.full((8, 10, 3), i, np.uint8), Header(stamp=ns_to_stamp(t))))
            w.write("/js", t, JointState(name=["a"], position=[float(i)]))
    return next(path.glob("*.mcap")).read_bytes()
