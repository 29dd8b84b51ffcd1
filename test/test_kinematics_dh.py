# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Forward kinematics of the shipped robots against an independent DH oracle."""

from __future__ import annotations

import numpy as np
import pytest

from rgbd_human_ssm.core.kinematics import RobotKinematics
from rgbd_human_ssm.core.robot_model import load_robot_model
from ssm_testkit.dh_oracle import INDY_RP2, UR5E, modified_dh, standard_dh

from conftest import URDF_DIR

pytestmark = pytest.mark.unit

N_CONFIGS = 100
TOL_M = 1e-4  # 0.1 mm, the requirement
ROT_TOL = 1e-6  # rad-equivalent on the rotation matrix entries


def _random_q(model, rng):
    lo, hi = model.limits()
    return rng.uniform(lo, hi, size=(N_CONFIGS, len(lo)))


def test_ur5e_tool0_matches_standard_dh():
    model = load_robot_model(URDF_DIR / "ur5e.urdf")
    kin = RobotKinematics(model)
    rng = np.random.default_rng(1)
    Q = _random_q(model, rng)
    T = kin.link_transforms(Q)
    li = {n: i for i, n in enumerate(model.links)}
    # UR convention: the DH base frame `base` is base_link rotated by pi about z.
    T_baselink_base = np.diag([-1.0, -1.0, 1.0, 1.0])
    errs, rot_errs = [], []
    for b in range(N_CONFIGS):
        oracle = T_baselink_base @ standard_dh(Q[b], UR5E["a"], UR5E["d"], UR5E["alpha"])[-1]
        got = T[b, li["tool0"]]
        errs.append(np.linalg.norm(got[:3, 3] - oracle[:3, 3]))
        rot_errs.append(np.abs(got[:3, :3] - oracle[:3, :3]).max())
        # and the `base` frame itself
        assert np.allclose(T[b, li["base"]], T_baselink_base, atol=1e-6)  # pk builds origins in float32
    assert max(errs) < TOL_M, f"tool0 position error up to {max(errs) * 1e3:.4f} mm"
    assert max(rot_errs) < ROT_TOL


def test_ur5e_every_dh_frame():
    """Each intermediate joint frame too: joint i+1's origin is DH frame i."""
    model = load_robot_model(URDF_DIR / "ur5e.urdf")
    kin = RobotKinematics(model)
    Q = _random_q(model, np.random.default_rng(2))[:20]
    T = kin.link_transforms(Q)
    li = {n: i for i, n in enumerate(model.links)}
    T_bl_base = np.diag([-1.0, -1.0, 1.0, 1.0])
    # frame of link k (child of joint k) composed with joint k+1's origin is DH frame k.
    links = ["shoulder_link", "upper_arm_link", "forearm_link", "wrist_1_link", "wrist_2_link", "wrist_3_link"]
    child_joint_origin = {j.parent: j.origin for j in model.joints if j.type != "fixed" or j.child == "tool0"}
    for b in range(len(Q)):
        frames = standard_dh(Q[b], UR5E["a"], UR5E["d"], UR5E["alpha"])
        for k, link in enumerate(links, start=1):
            got = T[b, li[link]] @ child_joint_origin[link]
            assert np.linalg.norm(got[:3, 3] - (T_bl_base @ frames[k])[:3, 3]) < TOL_M


def test_indy_rp2_tcp_matches_modified_dh():
    model = load_robot_model(URDF_DIR / "indy_rp2.urdf")
    assert model.actuated_joint_names == tuple(f"joint{i}" for i in range(7))
    kin = RobotKinematics(model)
    Q = _random_q(model, np.random.default_rng(3))
    T = kin.link_transforms(Q)
    li = {n: i for i, n in enumerate(model.links)}
    errs = []
    for b in range(N_CONFIGS):
        frames = modified_dh(Q[b], INDY_RP2["a"], INDY_RP2["d"], INDY_RP2["alpha"])
        for k in range(1, 8):  # link k is DH frame k
            err = np.linalg.norm(T[b, li[f"link{k}"]][:3, 3] - frames[k][:3, 3])
            errs.append(err)
        assert np.abs(T[b, li["tcp"]][:3, :3] - frames[7][:3, :3]).max() < ROT_TOL
    assert max(errs) < TOL_M, f"frame position error up to {max(errs) * 1e3:.4f} mm"


def test_ur5e_zero_pose_known_values():
    """At q = 0 the UR5e's tool0 sits at (a2 + a3, d4 + d6, d1 - d5) in base_link (UR's published home)."""
    model = load_robot_model(URDF_DIR / "ur5e.urdf")
    T = RobotKinematics(model).link_transforms(np.zeros(6))
    tool = T[model.links.index("tool0")][:3, 3]
    assert tool == pytest.approx([0.425 + 0.3922, 0.1333 + 0.0996, 0.1625 - 0.0997], abs=1e-6)


def test_single_and_batch_agree():
    model = load_robot_model(URDF_DIR / "ur5e.urdf")
    kin = RobotKinematics(model)
    Q = _random_q(model, np.random.default_rng(4))[:10]
    batch = kin.shape_transforms(Q)
    for b in range(10):
        assert np.allclose(kin.shape_transforms(Q[b]), batch[b], atol=1e-12)


def test_wrong_width_is_refused():
    kin = RobotKinematics(load_robot_model(URDF_DIR / "ur5e.urdf"))
    with pytest.raises(ValueError, match="expected 6 joint positions"):
        kin.link_transforms(np.zeros(5))
