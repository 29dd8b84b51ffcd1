# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""The shipped robots' collision geometry encloses the arm: no gaps along the kinematic chain."""

from __future__ import annotations

import numpy as np
import pytest

from rgbd_human_ssm.core.kinematics import RobotKinematics
from rgbd_human_ssm.core.robot_model import CollisionShape, load_robot_model

from conftest import URDF_DIR

pytestmark = pytest.mark.unit

SAMPLES_PER_SEGMENT = 50
N_CONFIGS = 25


def inside(shape: CollisionShape, T_world_shape: np.ndarray, p: np.ndarray, eps: float = 1e-9) -> bool:
    """Analytic point-in-primitive test in the shape's own frame."""
    local = np.linalg.solve(T_world_shape, np.append(p, 1.0))[:3]
    if shape.kind == "box":
        return bool(np.all(np.abs(local) <= shape.size / 2 + eps))
    if shape.kind == "sphere":
        return bool(np.linalg.norm(local) <= shape.radius + eps)
    if shape.kind == "cylinder":
        return bool(np.hypot(local[0], local[1]) <= shape.radius + eps and abs(local[2]) <= shape.length / 2 + eps)
    if shape.kind == "capsule":
        z = np.clip(local[2], -shape.length / 2, shape.length / 2)
        return bool(np.linalg.norm(local - [0, 0, z]) <= shape.radius + eps)
    raise AssertionError(f"unexpected shape kind {shape.kind}")


@pytest.mark.parametrize("urdf", ["ur5e.urdf", "indy_rp2.urdf"])
def test_segments_between_joint_origins_are_covered(urdf):
    model = load_robot_model(URDF_DIR / urdf)
    kin = RobotKinematics(model)
    rng = np.random.default_rng(7)
    lo, hi = model.limits()
    Q = np.vstack([np.zeros(len(lo)), rng.uniform(lo, hi, size=(N_CONFIGS, len(lo)))])
    T_links = kin.link_transforms(Q)
    T_shapes = kin.shape_transforms(Q)
    li = {n: i for i, n in enumerate(model.links)}
    tip = model.links[-1]
    chain = model.joint_origin_chain(tip)
    assert len(chain) >= 7, chain
    t = np.linspace(0.0, 1.0, SAMPLES_PER_SEGMENT)
    for b in range(len(Q)):
        # world position of each joint origin along the chain (joint origin = parent link frame @ origin)
        origins = [T_links[b, li[model.joint(j).parent]] @ model.joint(j).origin for j in chain]
        pts = [o[:3, 3] for o in origins]
        for k in range(len(pts) - 1):
            if np.linalg.norm(pts[k + 1] - pts[k]) < 1e-9:
                continue
            for s in t:
                p = (1 - s) * pts[k] + s * pts[k + 1]
                ok = any(inside(sh, T_shapes[b, sh.index], p) for sh in model.collision_shapes)
                assert ok, (
                    f"{urdf}: point {p} between joints {chain[k]} and {chain[k + 1]} (s={s:.2f}, config {b}) "
                    "is outside every collision shape"
                )


@pytest.mark.parametrize("urdf", ["ur5e.urdf", "indy_rp2.urdf"])
def test_every_moving_link_has_collision_geometry(urdf):
    model = load_robot_model(URDF_DIR / urdf)
    with_shapes = {s.link for s in model.collision_shapes}
    for j in model.actuated_joints:
        assert j.child in with_shapes, f"{j.child} (moved by {j.name}) has no collision geometry"


def test_inside_oracle_itself():
    """The point-in-shape oracle on hand-made shapes (so the enclosure test cannot pass vacuously)."""
    eye = np.eye(4)
    box = CollisionShape(0, "l", "b", "box", eye, size=np.array([0.2, 0.4, 0.6]))
    assert inside(box, eye, np.array([0.09, -0.19, 0.29]))
    assert not inside(box, eye, np.array([0.11, 0.0, 0.0]))
    cyl = CollisionShape(1, "l", "c", "cylinder", eye, radius=0.1, length=1.0)
    assert inside(cyl, eye, np.array([0.07, 0.07, 0.49]))
    assert not inside(cyl, eye, np.array([0.08, 0.08, 0.0]))
    assert not inside(cyl, eye, np.array([0.0, 0.0, 0.51]))
    T = eye.copy()
    T[:3, 3] = [1.0, 0.0, 0.0]
    cap = CollisionShape(2, "l", "k", "capsule", eye, radius=0.1, length=1.0)
    assert inside(cap, T, np.array([1.0, 0.0, 0.59]))
    assert not inside(cap, T, np.array([1.0, 0.0, 0.61]))
