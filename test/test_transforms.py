# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""The one quaternion helper: ROS order (x, y, z, w), against hand-computed rotations."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from rgbd_human_ssm.core.transforms import (
    QuaternionError,
    matrix_to_quat_xyzw,
    pose_to_matrix,
    quat_xyzw_to_matrix,
    rpy_to_matrix,
    transform_points,
)

pytestmark = pytest.mark.unit

S = math.sqrt(0.5)


def test_known_rotations_in_ros_order():
    # 90 deg about z: (x, y, z, w) = (0, 0, sin45, cos45); maps x to y
    R = quat_xyzw_to_matrix([0, 0, S, S])
    assert R @ [1, 0, 0] == pytest.approx([0, 1, 0])
    # 180 deg about x: (1, 0, 0, 0); maps y to -y, z to -z
    R = quat_xyzw_to_matrix([1, 0, 0, 0])
    assert np.allclose(R, np.diag([1, -1, -1]))
    assert quat_xyzw_to_matrix([0, 0, 0, 1]) == pytest.approx(np.eye(3))


def test_matrix_to_quat_is_scalar_last_and_w_positive():
    Rz = np.array([[0, -1, 0], [1, 0, 0], [0, 0, 1.0]])
    assert matrix_to_quat_xyzw(Rz) == pytest.approx([0, 0, S, S])
    T = np.eye(4)
    T[:3, :3] = Rz
    assert matrix_to_quat_xyzw(np.stack([T, T]))[1] == pytest.approx([0, 0, S, S])
    assert matrix_to_quat_xyzw(np.diag([1.0, 1.0, 1.0]))[3] == pytest.approx(1.0)


@given(st.lists(st.floats(-1, 1, allow_nan=False), min_size=4, max_size=4).filter(lambda q: np.linalg.norm(q) > 0.1))
def test_round_trip(q):
    q = np.asarray(q) / np.linalg.norm(q)
    back = matrix_to_quat_xyzw(quat_xyzw_to_matrix(q))
    assert np.allclose(back, q, atol=1e-9) or np.allclose(back, -q, atol=1e-9)


def test_refusals():
    with pytest.raises(QuaternionError, match="zero norm"):
        quat_xyzw_to_matrix([0, 0, 0, 0])
    with pytest.raises(QuaternionError, match="not finite"):
        quat_xyzw_to_matrix([0, 0, math.nan, 1])
    with pytest.raises(QuaternionError, match="4 components"):
        quat_xyzw_to_matrix([0, 0, 1])
    with pytest.raises(QuaternionError, match="not of unit norm"):
        quat_xyzw_to_matrix([0, 0, 0, 2], strict=True)
    assert quat_xyzw_to_matrix([0, 0, 0, 2]) == pytest.approx(np.eye(3))  # lenient: normalised


def test_rpy_is_urdf_convention():
    # URDF rpy: fixed-axis roll about x, then pitch about y, then yaw about z: R = Rz Ry Rx
    r, p, y = 0.3, -0.2, 1.1
    cx, sx, cy, sy, cz, sz = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    Rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    Ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    Rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    assert rpy_to_matrix([r, p, y]) == pytest.approx(Rz @ Ry @ Rx)


def test_pose_to_matrix_and_transform_points():
    T = pose_to_matrix([1, 2, 3], [0, 0, S, S])
    assert transform_points(T, [[1, 0, 0]])[0] == pytest.approx([1, 3, 3])
    with pytest.raises(ValueError, match="3 finite numbers"):
        pose_to_matrix([1, 2], [0, 0, 0, 1])
