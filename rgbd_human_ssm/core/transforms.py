# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Rigid transforms and the one quaternion convention of the package.

Quaternions are always in ROS order ``(x, y, z, w)`` (scalar last), as in geometry_msgs/Quaternion.
Homogeneous transforms are ``(..., 4, 4)`` float64 arrays; ``T_a_b`` maps coordinates in frame b to
frame a (``p_a = T_a_b @ p_b``). Lengths are metres, angles radians.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation

__all__ = [
    "QuaternionError",
    "matrix_to_quat_xyzw",
    "pose_to_matrix",
    "quat_xyzw_to_matrix",
    "rpy_to_matrix",
    "transform_points",
]

#: A quaternion whose norm differs from 1 by more than this is refused rather than silently normalised.
UNIT_QUATERNION_TOLERANCE = 1e-3


class QuaternionError(ValueError):
    """A quaternion that is not finite, zero, or (when strict) not of unit norm."""


def quat_xyzw_to_matrix(q: ArrayLike, *, strict: bool = False) -> NDArray[np.float64]:
    """Rotation matrix (..., 3, 3) of quaternion(s) ``q`` (..., 4) in ROS order (x, y, z, w).

    The quaternion is normalised. With ``strict=True`` a norm further than ``UNIT_QUATERNION_TOLERANCE``
    from 1 raises :class:`QuaternionError` (used for calibration files, where a non-unit quaternion is a
    typo, not rounding). A zero or non-finite quaternion always raises.
    """
    q = np.asarray(q, dtype=np.float64)
    if q.ndim == 0 or q.shape[-1] != 4:
        raise QuaternionError(f"a quaternion has 4 components (x, y, z, w), got shape {q.shape}")
    if not np.all(np.isfinite(q)):
        raise QuaternionError(f"quaternion is not finite: {q.tolist()}")
    with np.errstate(over="ignore"):
        norm = np.linalg.norm(q, axis=-1)
    if not np.all(np.isfinite(norm)):  # finite components whose norm overflows (1e308)
        raise QuaternionError(f"quaternion norm is not finite: {q.tolist()}")
    if np.any(norm < 1e-9):
        raise QuaternionError("quaternion has zero norm")
    if strict and np.any(np.abs(norm - 1.0) > UNIT_QUATERNION_TOLERANCE):
        raise QuaternionError(f"quaternion is not of unit norm (norm {np.ravel(norm).tolist()})")
    flat = (q / norm[..., None]).reshape(-1, 4)
    return Rotation.from_quat(flat).as_matrix().reshape(*q.shape[:-1], 3, 3)


def matrix_to_quat_xyzw(R: ArrayLike) -> NDArray[np.float64]:
    """Quaternion(s) (..., 4) in ROS order (x, y, z, w), w >= 0, of rotation matrices ``R`` (..., 3, 3).

    Also accepts (..., 4, 4) transforms (the rotation block is used).
    """
    R = np.asarray(R, dtype=np.float64)
    R = R[..., :3, :3]
    flat = R.reshape(-1, 3, 3)
    q = Rotation.from_matrix(flat).as_quat()  # scipy: scalar last = ROS order
    q = np.where(q[:, 3:4] < 0.0, -q, q)
    return q.reshape(*R.shape[:-2], 4)


def rpy_to_matrix(rpy: Sequence[float]) -> NDArray[np.float64]:
    """URDF roll-pitch-yaw (fixed axes x, y, z; R = Rz(yaw) Ry(pitch) Rx(roll)) to a 3x3 matrix."""
    return Rotation.from_euler("xyz", np.asarray(rpy, dtype=np.float64)).as_matrix()


def pose_to_matrix(position: ArrayLike, quat_xyzw: ArrayLike, *, strict: bool = False) -> NDArray[np.float64]:
    """4x4 transform from a position (3,) in metres and a quaternion (4,) in ROS order."""
    p = np.asarray(position, dtype=np.float64)
    if p.shape != (3,) or not np.all(np.isfinite(p)):
        raise ValueError(f"position must be 3 finite numbers, got {np.asarray(position).tolist()}")
    T = np.eye(4)
    T[:3, :3] = quat_xyzw_to_matrix(quat_xyzw, strict=strict)
    T[:3, 3] = p
    return T


def transform_points(T: ArrayLike, points: ArrayLike) -> NDArray[np.float64]:
    """Apply a 4x4 transform ``T`` to points (N, 3); returns (N, 3)."""
    T = np.asarray(T, dtype=np.float64)
    P = np.asarray(points, dtype=np.float64)
    return P @ T[:3, :3].T + T[:3, 3]
