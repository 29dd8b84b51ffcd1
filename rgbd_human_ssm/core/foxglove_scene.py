# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""The graph's scene for a viewer (the Foxglove bridge), ROS-free and Foxglove-SDK-free: numpy only.

What the bridge (``nodes/foxglove_bridge_node.py``) shows, computed here so that it is tested without ROS:

* :func:`robot_primitives`: the robot's collision shapes (``core.robot_model.CollisionShape``, in the order of
  ``/robot/collision_poses``) at their world poses, as the primitives of a Foxglove ``SceneEntity``: a box is
  a cube, a cylinder a cylinder (both centred, the cylinder along its z axis, as in URDF), a sphere a sphere,
  a capsule a cylinder with a sphere at each end of its cylindrical part, a mesh a triangle list. Sizes are
  full extents, m (a cylinder of radius r and length l: ``(2r, 2r, l)``).
* :func:`mesh_vertex_colors`: the body mesh's colour per vertex from ``human/mesh``'s ``support`` field (what
  the frame's depth said of each vertex) or one flat colour.
* :func:`encode_triangle_update` and the ``encode_*`` helpers: a ``foxglove.SceneUpdate`` whose entity holds
  triangle lists, in the protobuf wire format of the Foxglove schema (field numbers below, checked against the
  SDK's schema by ``test/test_foxglove_bridge.py``), built with numpy. The body mesh has 13,718 vertices and
  27,420 triangles: built from the SDK's message classes (one Python object per vertex) it costs ~25 ms a mesh
  on this machine; encoded here, 1-3 ms (the points, colours and indices as numpy records, joined once).
* :func:`state_message`: ``/ssm/status``'s key values as a JSON object with numbers (plot-able; NaN/inf as
  null, which JSON has no word for) and ``state_level`` (CLEAR 0 .. STOP 3), its JSON schema
  :data:`STATE_SCHEMA`.
* :func:`closest_label`: the closest-point line's length (m) and the label at its middle.

Frames: everything is in the graph's ``world`` frame (REP 103), m; quaternions x, y, z, w.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .contracts import SUPPORT_FREE, SUPPORT_HIDDEN, SUPPORT_SEEN, SsmState, as_float
from .transforms import quat_xyzw_to_matrix

if TYPE_CHECKING:  # (only its attributes are read: the bridge needs no URDF machinery to import this)
    from .robot_model import CollisionShape

__all__ = [
    "Primitive",
    "RGBA",
    "STATE_LEVELS",
    "STATE_SCHEMA",
    "SUPPORT_FREE",
    "SUPPORT_HIDDEN",
    "SUPPORT_SEEN",
    "closest_label",
    "encode_colors",
    "encode_indices",
    "encode_points",
    "encode_scene_update",
    "encode_triangle_list",
    "encode_triangle_update",
    "mesh_vertex_colors",
    "robot_primitives",
    "state_message",
]

RGBA = tuple[float, float, float, float]

#: The monitor's states in order of severity (``state_level`` in :func:`state_message`): ``SsmState.level``.
STATE_LEVELS = {s.value: s.level for s in SsmState}


# ------------------------------------------------------------------------------------------ robot


@dataclass(frozen=True)
class Primitive:
    """One primitive of the robot's scene entity.

    Attributes:
        kind: cube | cylinder | sphere | triangles.
        shape_index: the collision shape it draws (index into ``/robot/collision_poses``).
        position: (3,) centre in world, m.
        orientation: (4,) x, y, z, w (the shape's own frame; a cylinder's axis is its z).
        size: (3,) full extents along the primitive's x, y, z, m (triangles: (1, 1, 1)).
        vertices: (V, 3) in the primitive's frame, m (triangles only).
        faces: (F, 3) vertex indices (triangles only).
    """

    kind: Literal["cube", "cylinder", "sphere", "triangles"]
    shape_index: int
    position: NDArray[np.float64]
    orientation: NDArray[np.float64]
    size: NDArray[np.float64]
    vertices: NDArray[np.float64] | None = None
    faces: NDArray[np.int64] | None = None


def robot_primitives(
    shapes: Sequence[CollisionShape], positions: ArrayLike, orientations: ArrayLike
) -> list[Primitive]:
    """The collision shapes at their world poses (``T_world_shape`` of ``/robot/collision_poses``: ``positions``
    (S, 3) m, ``orientations`` (S, 4) x, y, z, w) as primitives, in shape order (a capsule gives three).

    Raises:
        ValueError: not one pose per shape, or a pose that is not finite.
    """
    P = np.asarray(positions, dtype=np.float64).reshape(-1, 3)
    Q = np.asarray(orientations, dtype=np.float64).reshape(-1, 4)
    if len(P) != len(shapes) or len(Q) != len(shapes):
        raise ValueError(f"{len(P)} positions and {len(Q)} orientations for {len(shapes)} collision shapes")
    if not (np.isfinite(P).all() and np.isfinite(Q).all()):
        raise ValueError("a collision pose is not finite")
    out: list[Primitive] = []
    for s, p, q in zip(shapes, P, Q, strict=True):
        i = s.index
        if s.kind == "box":
            assert s.size is not None
            out.append(Primitive("cube", i, p, q, np.asarray(s.size, dtype=np.float64)))
        elif s.kind == "sphere":
            out.append(Primitive("sphere", i, p, q, np.full(3, 2.0 * s.radius)))
        elif s.kind in ("cylinder", "capsule"):
            d = 2.0 * s.radius
            out.append(Primitive("cylinder", i, p, q, np.array([d, d, s.length])))
            if s.kind == "capsule":  # the caps: spheres at the ends of the cylindrical part, along z
                axis = quat_xyzw_to_matrix(q)[:, 2]
                for sign in (1.0, -1.0):
                    out.append(Primitive("sphere", i, p + sign * 0.5 * s.length * axis, q, np.full(3, d)))
        else:  # mesh: vertices in the shape frame (scale applied)
            assert s.vertices is not None and s.faces is not None
            out.append(Primitive("triangles", i, p, q, np.ones(3), s.vertices, s.faces))
    return out


# ------------------------------------------------------------------------------------------ mesh colours

#: Colours of the body mesh by ``support``: measured (blue), hidden or unmeasured (grey, where the mesh is
#: the model's guess), seen through (magenta: the camera measured free space where the mesh is).
SUPPORT_COLORS: dict[int, RGBA] = {
    SUPPORT_SEEN: (0.20, 0.60, 0.90, 0.90),
    SUPPORT_HIDDEN: (0.62, 0.62, 0.66, 0.60),
    SUPPORT_FREE: (0.90, 0.20, 0.70, 0.90),
}


def mesh_vertex_colors(n: int, support: ArrayLike | None, mode: str = "support") -> NDArray[np.float64] | None:
    """(n, 4) RGBA per vertex for ``mode`` ``support`` (:data:`SUPPORT_COLORS`; a vertex with another value is
    grey), or None for ``flat`` or when there is no support field (one colour for the whole mesh)."""
    if mode != "support" or support is None:
        return None
    sup = np.asarray(support).reshape(-1)
    if len(sup) != n:
        raise ValueError(f"{len(sup)} support values for {n} vertices")
    out = np.empty((n, 4))
    out[:] = SUPPORT_COLORS[SUPPORT_HIDDEN]
    for value in (SUPPORT_SEEN, SUPPORT_FREE):
        out[sup == value] = SUPPORT_COLORS[value]
    return out


# ------------------------------------------------------------------------------------------ protobuf
# The Foxglove schemas' field numbers (foxglove.SceneUpdate's file descriptors, as the SDK ships them):
# SceneUpdate: 1 deletions, 2 entities. SceneEntityDeletion: 1 timestamp, 2 type (0 matching id, 1 all), 3 id.
# SceneEntity: 1 timestamp, 2 frame_id, 3 id, 4 lifetime, 5 frame_locked, 12 triangles.
# TriangleListPrimitive: 1 pose, 2 points (Point3), 3 color, 4 colors (Color), 5 indices (packed fixed32).
# Pose: 1 position (Vector3), 2 orientation (Quaternion). Vector3 / Point3: 1 x, 2 y, 3 z; Quaternion: 1 x,
# 2 y, 3 z, 4 w; Color: 1 r, 2 g, 3 b, 4 a (all double). google.protobuf.Timestamp: 1 seconds, 2 nanos.

_VARINT, _I64, _LEN = 0, 1, 2


def _varint(n: int) -> bytes:
    if n < 0:
        n += 1 << 64  # two's complement, as protobuf writes a negative int64
    out = bytearray()
    while True:
        b = n & 0x7F
        n >>= 7
        if n:
            out.append(b | 0x80)
        else:
            out.append(b)
            return bytes(out)


def _key(field: int, wire: int) -> bytes:
    return _varint(field << 3 | wire)


def _len_field(field: int, payload: bytes) -> bytes:
    return _key(field, _LEN) + _varint(len(payload)) + payload


def _doubles(values: Sequence[float]) -> bytes:
    """A message of doubles numbered 1, 2, ... (Vector3, Point3, Quaternion, Color)."""
    return b"".join(_key(k, _I64) + struct.pack("<d", float(v)) for k, v in enumerate(values, 1))


def _timestamp(stamp_ns: int) -> bytes:
    sec, nsec = divmod(int(stamp_ns), 1_000_000_000)
    return (_key(1, _VARINT) + _varint(sec) if sec else b"") + (_key(2, _VARINT) + _varint(nsec) if nsec else b"")


def _pose(position: ArrayLike, orientation: ArrayLike) -> bytes:
    return _len_field(1, _doubles(np.asarray(position, dtype=np.float64).tolist())) + _len_field(
        2, _doubles(np.asarray(orientation, dtype=np.float64).tolist())
    )


def _repeated_doubles(field: int, values: NDArray[np.float64]) -> bytes:
    """``values`` (N, k) as N entries of repeated message field ``field``, each a message of k doubles numbered
    1..k: one fixed-size record per row, written with a numpy structured array."""
    n, k = values.shape
    size = 9 * k  # a double field: one key byte and 8 bytes
    parts: list[tuple[str, str]] = [("key", "u1"), ("len", "u1")]
    for j in range(k):
        parts += [(f"k{j}", "u1"), (f"v{j}", "<f8")]
    rec = np.empty(n, dtype=np.dtype(parts))  # (packed: no alignment padding)
    rec["key"] = field << 3 | _LEN
    rec["len"] = size
    for j in range(k):
        rec[f"k{j}"] = (j + 1) << 3 | _I64
        rec[f"v{j}"] = values[:, j]
    return rec.tobytes()


def encode_points(vertices: ArrayLike) -> bytes:
    """TriangleListPrimitive's ``points`` (field 2): (N, 3) m, as N Point3 messages (29 bytes each)."""
    return _repeated_doubles(2, np.asarray(vertices, dtype=np.float64).reshape(-1, 3))


def encode_colors(colors: ArrayLike) -> bytes:
    """TriangleListPrimitive's ``colors`` (field 4): (N, 4) RGBA in [0, 1], one per point (38 bytes each)."""
    return _repeated_doubles(4, np.asarray(colors, dtype=np.float64).reshape(-1, 4))


def encode_indices(faces: ArrayLike) -> bytes:
    """TriangleListPrimitive's ``indices`` (field 5, packed fixed32): (F, 3) vertex indices, three a triangle."""
    idx = np.asarray(faces).reshape(-1)
    if idx.size and (idx.min() < 0 or idx.max() >= 2**32):
        raise ValueError("triangle indices must lie in [0, 2^32)")
    data = idx.astype("<u4").tobytes()
    return _key(5, _LEN) + _varint(len(data)) + data


def _len_parts(field: int, parts: list[bytes]) -> list[bytes]:
    """A length-delimited field around already encoded ``parts``, without copying them (joined once, at the
    end: a 1.3 MB mesh copied at each level of nesting cost 5 ms)."""
    return [_key(field, _LEN) + _varint(sum(len(p) for p in parts)), *parts]


def encode_triangle_list(
    points: bytes,
    indices: bytes,
    color: RGBA,
    colors: bytes = b"",
    position: ArrayLike = (0.0, 0.0, 0.0),
    orientation: ArrayLike = (0.0, 0.0, 0.0, 1.0),
) -> list[bytes]:
    """One TriangleListPrimitive message (as parts to join) from its encoded ``points``, ``indices`` (and
    per-point ``colors``, which take precedence over ``color`` in the viewer), posed at ``position`` (m) /
    ``orientation`` (x, y, z, w) in its entity's frame."""
    return [_len_field(1, _pose(position, orientation)), points, _len_field(3, _doubles(color)), colors, indices]


def encode_scene_update(
    entities: Sequence[tuple[int, str, str, Sequence[list[bytes]]]] = (),
    deletions: Sequence[tuple[int, str]] = (),
) -> bytes:
    """A SceneUpdate: ``deletions`` (stamp ns, entity id) first, then ``entities`` (stamp ns, frame_id, id,
    TriangleListPrimitives from :func:`encode_triangle_list`). An entity replaces the one of the same id on its
    topic; its lifetime is 0 (until replaced or deleted)."""
    out: list[bytes] = [
        _len_field(1, _len_field(1, _timestamp(st)) + _len_field(3, eid.encode())) for st, eid in deletions
    ]  # (type 0: matching id, the default, not written)
    for st, frame_id, eid, triangles in entities:
        body = [_len_field(1, _timestamp(st)) + _len_field(2, frame_id.encode()) + _len_field(3, eid.encode())]
        for t in triangles:
            body += _len_parts(12, t)
        out += _len_parts(2, body)
    return b"".join(out)


def encode_triangle_update(
    stamp_ns: int,
    frame_id: str,
    entity_id: str,
    vertices: ArrayLike,
    faces: ArrayLike | bytes,
    color: RGBA,
    vertex_colors: ArrayLike | None = None,
) -> bytes:
    """A SceneUpdate with one entity of one triangle list: ``vertices`` (N, 3) m in ``frame_id``, ``faces``
    (F, 3) indices into them (or their :func:`encode_indices` bytes, which do not change between meshes),
    ``color`` RGBA or ``vertex_colors`` (N, 4)."""
    V = np.asarray(vertices, dtype=np.float64).reshape(-1, 3)
    idx = faces if isinstance(faces, bytes) else encode_indices(faces)
    cols = b"" if vertex_colors is None else encode_colors(vertex_colors)
    tri = encode_triangle_list(encode_points(V), idx, color, cols)
    return encode_scene_update([(stamp_ns, frame_id, entity_id, [tri])])


# ------------------------------------------------------------------------------------------ SSM state

#: ``/ssm/status`` keys carried as numbers (m, m/s, s, 0..1); the others are strings (state, reason, the
#: closest layer, link and body part).
_NUMBERS = (
    "speed_scale", "raw_speed_scale", "min_distance_m", "S_p_m", "S_h_m", "S_r_m", "S_s_m", "C_m", "Z_d_m",
    "Z_r_m", "human_speed_mps", "robot_speed_mps", "human_age_s", "robot_state_age_s", "human_data_age_s",
)  # fmt: skip
_INTEGERS = ("robot_stamp_ns", "human_stamp_ns")

_NUMBER = {"type": ["number", "null"]}
#: JSON schema of :func:`state_message` (the bridge's ``/ssm/state`` channel): units in the names (m, mps, s).
STATE_SCHEMA: dict[str, Any] = {
    "type": "object",
    "title": "rgbd_human_ssm.SsmState",
    "properties": {
        "state": {"type": "string", "enum": list(STATE_LEVELS)},
        "state_level": {"type": "integer", "description": "CLEAR 0, WARNING 1, REDUCED 2, STOP 3"},
        "protective_stop": {"type": "boolean"},
        **{k: dict(_NUMBER) for k in _NUMBERS},
        **{k: {"type": ["integer", "null"]} for k in _INTEGERS},
        **{k: {"type": "string"} for k in ("reason", "closest_layer", "closest_link", "closest_body_part")},
        "stamp_ns": {"type": "integer", "description": "the status's stamp (its newest input), ns"},
    },
    "required": ["state", "state_level", "protective_stop", "speed_scale", "min_distance_m"],
}


def _number(text: str | None) -> float | None:
    """A finite number of a ``/ssm/status`` value, else None."""
    v = as_float(text)
    return v if math.isfinite(v) else None


def state_message(values: Mapping[str, str]) -> dict[str, Any]:
    """The monitor's ``/ssm/status`` key values (strings) as :data:`STATE_SCHEMA`'s object: the numbers as
    numbers, NaN / inf / missing as None (``min_distance_m`` is None with no person in view), the protective
    stop as a bool, ``state_level`` from the state (an unknown state counts as STOP). Keys the schema does not
    know are passed on as strings."""
    state = values.get("state", "")
    out: dict[str, Any] = {
        "state": state,
        "state_level": SsmState.parse(state).level,
        "protective_stop": values.get("protective_stop", "True").strip().lower() == "true",
    }
    for k in _NUMBERS:
        out[k] = _number(values.get(k))
    for k in _INTEGERS:
        v = values.get(k, "")
        out[k] = int(v) if v.isdigit() else None
    for k, v in values.items():
        out.setdefault(k, v)
    return out


def closest_label(point_human: ArrayLike, point_robot: ArrayLike) -> tuple[float, NDArray[np.float64], str]:
    """The closest-point line from the person's point to the robot's (world, m): its length (m), its middle
    (where the label goes) and the label text."""
    a = np.asarray(point_human, dtype=np.float64).reshape(3)
    b = np.asarray(point_robot, dtype=np.float64).reshape(3)
    d = float(np.linalg.norm(b - a))
    return d, 0.5 * (a + b), f"{d:.2f} m"
