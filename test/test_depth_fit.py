# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Limb refinement against depth (core/depth_fit) on synthetic cylinders with an analytic depth image."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from rgbd_human_ssm.core.body_model import BODY_PARTS
from rgbd_human_ssm.core.camera import CameraIntrinsics
from rgbd_human_ssm.core.depth_fit import DepthFitConfig, SegmentSpec, fit_rotation_about, refine_limbs

pytestmark = pytest.mark.unit

CAM = CameraIntrinsics(160, 120, 150.0, 150.0, 79.5, 59.5)
PIVOT = np.array([-0.2, -0.2, 2.0])
RADIUS, LENGTH = 0.05, 0.6
SEG = [[SegmentSpec("seg", "pivot", ("upper_arm_left",))]]
PART = BODY_PARTS.index("upper_arm_left")


def _cylinder_vertices(axis: np.ndarray, n_len: int = 60, n_around: int = 48) -> np.ndarray:
    """(N, 3) surface points of the cylinder from PIVOT along ``axis`` (unit), radius RADIUS."""
    a = axis / np.linalg.norm(axis)
    e1 = np.cross(a, [0.0, 0.0, 1.0])
    if np.linalg.norm(e1) < 1e-6:
        e1 = np.cross(a, [1.0, 0.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(a, e1)
    s = np.linspace(0.0, LENGTH, n_len)[:, None, None]
    th = np.linspace(0.0, 2 * np.pi, n_around, endpoint=False)[None, :, None]
    P = PIVOT + s * a + RADIUS * (np.cos(th) * e1 + np.sin(th) * e2)
    return P.reshape(-1, 3)


def _depth_of_cylinder(axis: np.ndarray) -> np.ndarray:
    """(H, W) the exact depth of the capped-free cylinder (ray-cylinder intersection; NaN = missed)."""
    a = axis / np.linalg.norm(axis)
    uu, vv = np.meshgrid(np.arange(CAM.width, dtype=float), np.arange(CAM.height, dtype=float))
    d = np.stack([(uu - CAM.cx) / CAM.fx, (vv - CAM.cy) / CAM.fy, np.ones_like(uu)], -1)  # z = 1 rays
    # |(t d - c) x a|^2 = r^2  ->  quadratic in t (t is the depth since d_z = 1)
    c = PIVOT
    dp = d - (d @ a)[..., None] * a
    cp = c - (c @ a) * a
    A = np.sum(dp * dp, -1)
    B = -2 * np.sum(dp * cp, -1)
    C = cp @ cp - RADIUS**2
    disc = B * B - 4 * A * C
    t = np.where(disc >= 0, (-B - np.sqrt(np.maximum(disc, 0))) / (2 * A), np.nan)
    along = (t[..., None] * d - c) @ a
    return np.where((along >= 0) & (along <= LENGTH), t, np.nan)


def _angle_deg(u: np.ndarray, v: np.ndarray) -> float:
    return float(np.degrees(np.arccos(np.clip(u @ v / np.linalg.norm(u) / np.linalg.norm(v), -1, 1))))


def test_kabsch_about_a_pivot_recovers_a_known_rotation():
    rng = np.random.default_rng(0)
    R = Rotation.from_rotvec([0.2, -0.4, 0.1]).as_matrix()
    m = rng.normal(0, 0.2, (50, 3)) + [1, 2, 3]
    j = np.array([0.5, 0.1, 2.0])
    p = (m - j) @ R.T + j
    assert fit_rotation_about(j, m, p) == pytest.approx(R, abs=1e-9)


@pytest.mark.parametrize("angle_deg", [15.0, 25.0, -20.0])
def test_a_limb_turned_in_depth_is_recovered(angle_deg):
    """The model limb hangs to the camera's right and down; the measured one is the same limb turned by a known
    angle toward (or away from) the camera about the pivot: the refined direction matches it to 2 degrees."""
    axis0 = np.array([0.6, 0.8, 0.0])
    turn = Rotation.from_rotvec(np.radians(angle_deg) * np.array([-0.8, 0.6, 0.0])).as_matrix()
    axis_true = turn @ axis0
    V = _cylinder_vertices(axis0)
    depth = _depth_of_cylinder(axis_true)
    cfg = DepthFitConfig(max_angle_deg=40.0)
    fit = refine_limbs(V, np.full(len(V), PART), {"pivot": PIVOT}, depth, np.isfinite(depth), CAM, cfg, SEG)
    axis_fit = fit.rotations["seg"] @ axis0
    assert _angle_deg(axis0, axis_true) == pytest.approx(abs(angle_deg), abs=1e-6)
    assert _angle_deg(axis_fit, axis_true) < 2.0
    assert fit.rms_after["seg"] < fit.rms_before["seg"]
    # a rigid turn about the pivot: every vertex keeps its distance to it
    assert np.linalg.norm(fit.vertices - PIVOT, axis=1) == pytest.approx(np.linalg.norm(V - PIVOT, axis=1))
    # one frame turns a segment by at most max_angle_deg (default 20): the 25 degree turn stops there
    capped = refine_limbs(V, np.full(len(V), PART), {"pivot": PIVOT}, depth, np.isfinite(depth), CAM, None, SEG)
    R = capped.rotations["seg"]
    assert np.degrees(np.linalg.norm(Rotation.from_matrix(R).as_rotvec())) <= 20.0 + 1e-6
    if abs(angle_deg) > 20:
        assert 15.0 < _angle_deg(R @ axis0, axis0) <= 20.0 + 1e-6


def test_far_points_are_gated_out_and_no_points_leave_the_limb_alone():
    axis0 = np.array([0.6, 0.8, 0.0])
    V = _cylinder_vertices(axis0)
    parts = np.full(len(V), PART)
    cfg = DepthFitConfig()
    # the measured surface 0.5 m behind the limb (a wall behind an arm that is not there): beyond the gate
    depth = _depth_of_cylinder(axis0) + 0.5
    fit = refine_limbs(V, parts, {"pivot": PIVOT}, depth, np.isfinite(depth), CAM, cfg, SEG)
    assert fit.rotations["seg"] == pytest.approx(np.eye(3))
    assert fit.vertices == pytest.approx(V)
    # no measurement at all
    empty = np.full((CAM.height, CAM.width), np.nan)
    fit = refine_limbs(V, parts, {"pivot": PIVOT}, empty, np.zeros(empty.shape, bool), CAM, cfg, SEG)
    assert fit.rotations["seg"] == pytest.approx(np.eye(3)) and fit.points["seg"] == 0
    # measured but not the person's pixels (mask false): unchanged too
    depth = _depth_of_cylinder(Rotation.from_rotvec([0.3, 0, 0]).as_matrix() @ axis0)
    fit = refine_limbs(V, parts, {"pivot": PIVOT}, depth, np.zeros(depth.shape, bool), CAM, cfg, SEG)
    assert fit.rotations["seg"] == pytest.approx(np.eye(3))


def test_the_distal_segment_turns_about_the_moved_middle_joint():
    """A two-segment chain (upper arm + forearm about the shoulder, then the forearm about the elbow): the
    measured arm has its forearm bent toward the camera by 30 degrees; the refined forearm follows it."""
    up = np.array([0.0, 1.0, 0.0])
    elbow = PIVOT + 0.3 * up
    bend = Rotation.from_rotvec(np.radians(30.0) * np.array([1.0, 0.0, 0.0])).as_matrix()
    fore_true = bend @ up

    def cyl(start, axis, n):
        a = axis / np.linalg.norm(axis)
        e1 = np.cross(a, [0.0, 0.0, 1.0])
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(a, e1)
        s = np.linspace(0.0, 0.3, n)[:, None, None]
        th = np.linspace(0.0, 2 * np.pi, 48, endpoint=False)[None, :, None]
        return (start + s * a + RADIUS * (np.cos(th) * e1 + np.sin(th) * e2)).reshape(-1, 3)

    V = np.concatenate([cyl(PIVOT, up, 30), cyl(elbow, up, 30)])
    parts = np.r_[
        np.full(30 * 48, BODY_PARTS.index("upper_arm_left")), np.full(30 * 48, BODY_PARTS.index("forearm_left"))
    ]
    # the measured arm: a z-buffer of a densely sampled true surface (an independent render, 4x denser)
    true = np.concatenate([cyl(PIVOT, up, 120), cyl(elbow, fore_true, 120)])
    uv = np.rint(CAM.project(true)).astype(int)
    depth = np.full((CAM.height, CAM.width), np.inf)
    np.minimum.at(depth, (uv[:, 1], uv[:, 0]), true[:, 2])
    depth[~np.isfinite(depth)] = np.nan
    chain = [
        [
            SegmentSpec("upper", "shoulder", ("upper_arm_left", "forearm_left"), ("upper_arm_left",), "elbow"),
            SegmentSpec("fore", "elbow", ("forearm_left",), (), "wrist"),
        ]
    ]
    joints = {"shoulder": PIVOT, "elbow": elbow, "wrist": elbow + 0.3 * up}
    cfg = DepthFitConfig(max_angle_deg=40.0)
    fit = refine_limbs(V, parts, joints, depth, np.isfinite(depth), CAM, cfg, chain)
    assert _angle_deg(fit.rotations["upper"] @ up, up) < 2.0  # the upper arm stays where it was
    assert _angle_deg(fit.rotations["fore"] @ up, fore_true) < 4.0
    # a swing only: the forearm's turn has no twist about the forearm's axis (its axis of rotation is normal to it)
    rv = Rotation.from_matrix(fit.rotations["fore"] @ fit.rotations["upper"].T).as_rotvec()
    assert abs(rv @ (fit.rotations["upper"] @ up)) < 1e-6 * max(1.0, np.linalg.norm(rv))


def test_a_limb_seen_only_near_its_joint_is_left_alone():
    """With ``distal_points`` and an ``end`` joint, a segment whose far half has no measured surface (the hand
    hidden) is not swung by its proximal surface; with the far half seen it is refined."""
    axis0 = np.array([0.6, 0.8, 0.0])
    turn = Rotation.from_rotvec(np.radians(15.0) * np.array([-0.8, 0.6, 0.0])).as_matrix()
    V = _cylinder_vertices(axis0)
    depth = _depth_of_cylinder(turn @ axis0)
    seg = [[SegmentSpec("seg", "pivot", ("upper_arm_left",), (), "end")]]
    joints = {"pivot": PIVOT, "end": PIVOT + LENGTH * axis0}
    # the person's pixels: only those within 40 % of the limb's length (in the image) of the pivot's pixel
    p0 = CAM.project(PIVOT[None])[0]
    r = np.linalg.norm(CAM.project((PIVOT + 0.4 * LENGTH * axis0)[None])[0] - p0)
    uu, vv = np.meshgrid(np.arange(CAM.width), np.arange(CAM.height))
    near = np.hypot(uu - p0[0], vv - p0[1]) <= r
    parts = np.full(len(V), PART)
    cfg = DepthFitConfig(distal_points=5)
    hidden = refine_limbs(V, parts, joints, depth, np.isfinite(depth) & near, CAM, cfg, seg)
    assert hidden.rotations["seg"] == pytest.approx(np.eye(3))
    seen = refine_limbs(V, parts, joints, depth, np.isfinite(depth), CAM, cfg, seg)
    assert _angle_deg(seen.rotations["seg"] @ axis0, turn @ axis0) < 2.0
