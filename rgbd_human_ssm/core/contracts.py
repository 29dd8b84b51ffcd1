# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""The contracts between the nodes, without torch: what the numbers in the messages mean.

Everything here is what a process needs to read or write the graph's messages without the body model:
``separation_monitor``, the tools that read bags and reports, the Foxglove bridge. It imports numpy only
(``test_contracts`` checks that a fresh interpreter importing the monitor never loads torch,
pytorch_kinematics or mediapipe).

- :class:`BodyPart`: the 14 body parts of the mesh's vertices. On the wire (``human/mesh``'s ``part``
  field, float32) a part is its integer value; :func:`decode_body_parts` validates such a field once.
- :data:`COCO_KEYPOINTS`: the 23 keypoints of ``human/joints`` (the order of the points).
- :data:`SHAPE_PARAMETERS`: the body's shape parameters (``body_model.Phenotype``'s fields, in order).
- :class:`Support`: ``human/mesh``'s ``support`` field, what the depth said of each vertex.
- The PointCloud2 field layouts: :data:`MESH_FIELDS`, :data:`JOINTS_FIELDS`, :data:`RAY_FIELDS`,
  :data:`PERSON_POINTS_FIELDS`, :data:`VELOCITY_FIELDS`; several people share one message, each point naming its
  person (``person`` field, a track id), which :func:`decode_person` validates.
- :class:`SsmState`: the monitor's state, as ``/ssm/status`` writes it (its ``state`` value and message).
"""

from __future__ import annotations

import math
from enum import IntEnum, StrEnum
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "BODY_PARTS",
    "COCO_KEYPOINTS",
    "JOINTS_FIELDS",
    "JOINTS_OPTIONAL_FIELDS",
    "MAX_PERSON_ID",
    "MESH_FIELDS",
    "MESH_OPTIONAL_FIELDS",
    "PART_FIELD",
    "PERSON_FIELD",
    "PERSON_POINTS_FIELDS",
    "RAY_FIELDS",
    "SHAPE_PARAMETERS",
    "SUPPORT_FIELD",
    "SUPPORT_FREE",
    "SUPPORT_HIDDEN",
    "SUPPORT_SEEN",
    "UNATTRIBUTED",
    "VALID_FIELD",
    "VELOCITY_FIELDS",
    "XYZ",
    "BodyPart",
    "SsmState",
    "Support",
    "as_float",
    "decode_body_parts",
    "decode_person",
    "decode_support",
]


class BodyPart(IntEnum):
    """A body part of the mesh's vertices; the value is the ``part`` field's number (wire format: never
    reorder). :attr:`label` is the name in parameters (``body_part_padding``), ``/ssm/status``
    (``closest_body_part``) and reports."""

    HEAD = 0
    TORSO = 1
    UPPER_ARM_LEFT = 2
    UPPER_ARM_RIGHT = 3
    FOREARM_LEFT = 4
    FOREARM_RIGHT = 5
    HAND_LEFT = 6
    HAND_RIGHT = 7
    THIGH_LEFT = 8
    THIGH_RIGHT = 9
    SHIN_LEFT = 10
    SHIN_RIGHT = 11
    FOOT_LEFT = 12
    FOOT_RIGHT = 13

    @property
    def label(self) -> str:
        """The part's name as written in parameters, status and reports (``hand_left``)."""
        return self.name.lower()

    @classmethod
    def from_label(cls, label: str) -> BodyPart:
        """The part named ``label`` (``hand_left``); ValueError naming the known ones otherwise."""
        if label != label.lower() or label.upper() not in cls.__members__:
            raise ValueError(f"unknown body part {label!r} (known: {', '.join(BODY_PARTS)})")
        return cls[label.upper()]


#: The body parts' labels, index = :class:`BodyPart` value.
BODY_PARTS: tuple[str, ...] = tuple(p.label for p in BodyPart)

#: ``human/joints``' points, in order (Anny's keypoint regressor): the 17 COCO keypoints, then six
#: COCO-WholeBody foot points.
COCO_KEYPOINTS: tuple[str, ...] = (
    "nose",
    "left_eye",
    "right_eye",
    "left_ear",
    "right_ear",
    "left_shoulder",
    "right_shoulder",
    "left_elbow",
    "right_elbow",
    "left_wrist",
    "right_wrist",
    "left_hip",
    "right_hip",
    "left_knee",
    "right_knee",
    "left_ankle",
    "right_ankle",
    "left_big_toe",
    "right_big_toe",
    "left_small_toe",
    "right_small_toe",
    "left_heel",
    "right_heel",
)

#: The body's shape parameters, in order (``body_model.Phenotype``'s fields): height (m), build in [0, 1]
#: (slim .. heavy), gender in [0, 1] (male .. female), age (years), muscle in [0, 1].
SHAPE_PARAMETERS: tuple[str, ...] = ("height_m", "build", "gender", "age_years", "muscle")


class Support(IntEnum):
    """``human/mesh``'s ``support`` field (float32 on the wire): what the frame's depth said of a vertex."""

    HIDDEN = 0  # nothing: hidden behind something nearer, or unmeasured
    SEEN = 1  # measured there (within the support tolerance and the depth noise)
    FREE = 2  # the camera saw through it: measured well beyond


SUPPORT_HIDDEN, SUPPORT_SEEN, SUPPORT_FREE = int(Support.HIDDEN), int(Support.SEEN), int(Support.FREE)

#: Every cloud's first three fields: position, float32, m.
XYZ: tuple[str, ...] = ("x", "y", "z")
PART_FIELD = "part"  # human/mesh: the vertex's BodyPart value
SUPPORT_FIELD = "support"  # human/mesh: the vertex's Support value
VALID_FIELD = "valid"  # human/joints: 1.0 where the keypoint was placed, else 0.0
#: Every per-person cloud (``human/mesh``, ``human/joints``, ``human/velocities``, ``human/points``): the point's
#: person, the track id (float32, an integer in [0, :data:`MAX_PERSON_ID`)); ``human/points`` also
#: :data:`UNATTRIBUTED`. Validated by :func:`decode_person`.
PERSON_FIELD = "person"
#: Person ids are below this: every integer in [0, 2**24] is exact in float32, the field's type.
MAX_PERSON_ID = 2**24
#: ``human/points``' ``person`` of a person's foreground point that no person's mesh explains.
UNATTRIBUTED = -1
#: ``human/mesh``'s optional fields after x, y, z: ``part`` (:class:`BodyPart` value), ``support``
#: (:class:`Support` value), ``person`` (the track id), all float32. Every person's vertices are one contiguous
#: block in the body model's order (``human/faces`` index each block); without ``person``: one person, id 0.
MESH_OPTIONAL_FIELDS: tuple[str, ...] = (PART_FIELD, SUPPORT_FIELD, PERSON_FIELD)
MESH_FIELDS: tuple[str, ...] = (*XYZ, *MESH_OPTIONAL_FIELDS)
#: ``human/joints``: x, y, z and ``valid`` (1.0 / 0.0), the points in :data:`COCO_KEYPOINTS` order, 23 a person,
#: the people concatenated; then :data:`JOINTS_OPTIONAL_FIELDS` (``person``; without it: one person, id 0).
JOINTS_FIELDS: tuple[str, ...] = (*XYZ, VALID_FIELD)
JOINTS_OPTIONAL_FIELDS: tuple[str, ...] = (PERSON_FIELD,)
#: The measured layers ``human/points`` and ``scene/unknown_points``: x, y, z (world, m) and vx, vy, vz, the
#: unit viewing direction (camera -> point).
RAY_FIELDS: tuple[str, ...] = (*XYZ, "vx", "vy", "vz")
#: ``human/points`` with its ``person`` field: the track whose mesh explains the point, or :data:`UNATTRIBUTED`
#: (without the field: the points of the mesh's one person).
PERSON_POINTS_FIELDS: tuple[str, ...] = (*RAY_FIELDS, PERSON_FIELD)
#: ``human/velocities``: one point per person whose velocity is trusted, x, y, z = its velocity (world, m/s),
#: and ``person``; stamped with its camera frame's stamp. A person absent from it has no trusted velocity.
VELOCITY_FIELDS: tuple[str, ...] = (*XYZ, PERSON_FIELD)


class SsmState(StrEnum):
    """The SSM state (``core.ssm.SSMMonitor``), least to most restrictive. A ``str``: the value is the text
    of ``/ssm/status`` (``state`` and the status message), of the offline timeline and of the reports, so
    ``SsmState(text)`` parses it back (ValueError for anything else)."""

    CLEAR = "CLEAR"  # full speed
    WARNING = "WARNING"  # full speed, the separation within warning_margin of S_p at full speed
    REDUCED = "REDUCED"  # speed scale < 1
    STOP = "STOP"  # protective stop (latched)

    @property
    def level(self) -> int:
        """0 (CLEAR) .. 3 (STOP): the order of the members."""
        return _STATE_ORDER.index(self)

    @classmethod
    def parse(cls, text: object) -> SsmState:
        """The state ``text`` names (a ``/ssm/status`` value, a timeline cell); STOP for anything else: a
        missing or unknown state is read fail-safe."""
        try:
            return cls(str(text).strip())
        except ValueError:
            return cls.STOP


_STATE_ORDER = tuple(SsmState)


def _small_ints(values: ArrayLike, n: int, what: str) -> NDArray[np.int8]:
    """(N,) int8 from float values that must be integers in [0, n); ValueError naming the first bad one."""
    a = np.asarray(values, dtype=np.float64).reshape(-1)
    bad = ~(np.isfinite(a) & (a >= 0) & (a < n) & (a == np.round(a)))
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ValueError(f"{what}: {int(bad.sum())} of {len(a)} values are not one of 0..{n - 1} (e.g. {a[i]!r})")
    return a.astype(np.int8)


def decode_body_parts(values: ArrayLike) -> NDArray[np.int8]:
    """``human/mesh``'s ``part`` field (N,) float -> (N,) int8 :class:`BodyPart` values, validated once.

    Raises:
        ValueError: a value that is not a :class:`BodyPart` (not an integer, out of range, NaN).
    """
    return _small_ints(values, len(BodyPart), "part")


def decode_support(values: ArrayLike) -> NDArray[np.int8]:
    """``human/mesh``'s ``support`` field (N,) float -> (N,) int8 :class:`Support` values, validated.

    Raises:
        ValueError: a value that is not a :class:`Support`.
    """
    return _small_ints(values, len(Support), "support")


def decode_person(values: ArrayLike, allow_unattributed: bool = False) -> NDArray[np.int32]:
    """A ``person`` field (N,) float -> (N,) int32 track ids, validated once: finite integers in
    [0, :data:`MAX_PERSON_ID`), and :data:`UNATTRIBUTED` (-1) where ``allow_unattributed`` (``human/points``).

    Raises:
        ValueError: any other value (a fraction, out of range, NaN, inf; -1 unless allowed), naming the first.
    """
    a = np.asarray(values, dtype=np.float64).reshape(-1)
    ok = np.isfinite(a) & (a == np.round(a)) & (a >= 0) & (a < MAX_PERSON_ID)
    if allow_unattributed:
        ok |= a == UNATTRIBUTED
    if not ok.all():
        i = int(np.flatnonzero(~ok)[0])
        lo = f"{UNATTRIBUTED} or " if allow_unattributed else ""
        raise ValueError(
            f"person: {int((~ok).sum())} of {len(a)} values are not {lo}an integer in 0..{MAX_PERSON_ID - 1} "
            f"(e.g. {a[i]!r})"
        )
    return a.astype(np.int32)


def as_float(v: Any) -> float:
    """A number from a ``/ssm/status`` value or a timeline cell (a float, an int or its text); nan when it is
    none (an empty cell, a missing key, a word)."""
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan
