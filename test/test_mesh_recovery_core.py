# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Mesh-recovery building blocks: keypoint depth and back-projection, robust scale/translation, Kalman."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rgbd_human_ssm.core.alignment import AlignmentError, align_scale_translation
from rgbd_human_ssm.core.camera import CameraIntrinsics
from rgbd_human_ssm.core.kalman import ConstantVelocityKalman, wrap_angle
from rgbd_human_ssm.core.keypoint_depth import sample_keypoint_depth

pytestmark = pytest.mark.unit

CAM = CameraIntrinsics(64, 48, 50.0, 50.0, 31.5, 23.5)


def test_keypoint_depth_median_of_valid_masked_pixels():
    depth = np.full((48, 64), 2.0, np.float32)
    depth[10:15, 10:15] = np.nan  # a hole: keypoint 1 has no depth
    depth[30, 40] = 9.0  # a single outlier under keypoint 2: the median ignores it
    mask = np.ones((48, 64), bool)
    mask[:, 55:] = False  # keypoint 3 lies outside the person mask
    uv = np.array([[31.5, 23.5], [12, 12], [40, 30], [60, 20], [-5, 3]])
    kd = sample_keypoint_depth(depth, uv, CAM, mask, window=5)
    assert kd.valid.tolist() == [True, False, True, False, False]
    assert kd.depth[2] == pytest.approx(2.0)
    # back-projection: the principal point lies on the optical axis; others follow the pinhole model
    assert kd.points[0] == pytest.approx([0.0, 0.0, 2.0])
    assert kd.points[2] == pytest.approx([(40 - 31.5) / 50 * 2, (30 - 23.5) / 50 * 2, 2.0])
    assert np.isnan(kd.points[1]).all()


def test_keypoint_depth_against_a_tilted_plane():
    """Depth of a plane z = 2 + 0.01 u: the window median equals the value at the centre pixel."""
    u = np.arange(64)[None, :].repeat(48, 0)
    depth = (2.0 + 0.01 * u).astype(np.float32)
    kd = sample_keypoint_depth(depth, np.array([[20.0, 20.0], [50.0, 10.0]]), CAM, window=7)
    assert kd.depth == pytest.approx([2.2, 2.5], abs=1e-6)
    with pytest.raises(ValueError, match="odd"):
        sample_keypoint_depth(depth, np.zeros((1, 2)), CAM, window=4)


def _joints(rng, k=17):
    return rng.normal(0, 0.3, (k, 3)) + [0, 0, 0]


def test_alignment_recovers_known_scale_translation_with_outliers():
    rng = np.random.default_rng(0)
    m = _joints(rng)
    s_true, t_true = 1.07, np.array([0.3, -0.2, 2.5])
    x = s_true * m + t_true + rng.normal(0, 0.005, m.shape)
    x[[2, 9]] += [0.5, -0.4, 0.8]  # two gross outliers (depth on the background)
    valid = np.ones(len(m), bool)
    valid[5] = False  # a joint without depth
    x[5] = np.nan
    a = align_scale_translation(m, x, valid)
    assert a.scale == pytest.approx(s_true, abs=0.01)
    assert a.translation == pytest.approx(t_true, abs=0.01)
    assert not a.inliers[2] and not a.inliers[9] and not a.inliers[5]
    assert a.rms < 0.015


def test_alignment_exact_without_noise_and_refuses_too_few():
    rng = np.random.default_rng(1)
    m = _joints(rng, 6)
    a = align_scale_translation(m, 0.9 * m + [1, 2, 3])
    assert a.scale == pytest.approx(0.9) and a.translation == pytest.approx([1, 2, 3]) and a.rms < 1e-9
    with pytest.raises(AlignmentError, match="need 3"):
        align_scale_translation(m[:2], m[:2])
    with pytest.raises(AlignmentError, match="outside"):
        align_scale_translation(m, 3.0 * m)


def test_kalman_tracks_a_constant_velocity_and_reduces_noise():
    rng = np.random.default_rng(2)
    kf = ConstantVelocityKalman(3, q=0.05, r=0.02**2)
    dt, v = 1 / 30, np.array([1.0, -0.5, 0.0])
    err_raw, err_kf, along = [], [], []
    vhat = v / np.linalg.norm(v)
    for i in range(300):
        truth = v * i * dt
        z = truth + rng.normal(0, 0.02, 3)
        kf.predict(dt)
        kf.update(z)
        if i > 60:
            err_raw.append(np.linalg.norm(z - truth))
            err_kf.append(np.linalg.norm(kf.position - truth))
            along.append((kf.position - truth) @ vhat)
    assert np.mean(err_kf) < 0.6 * np.mean(err_raw)  # noise reduced
    assert kf.velocity == pytest.approx(v, abs=0.1)
    # lag on a ramp: the mean signed error along the motion (behind = negative) is ~0 for a CV model
    assert abs(np.mean(along)) < 0.003


def test_kalman_gap_grows_uncertainty_and_predicts():
    kf = ConstantVelocityKalman(1, q=0.1, r=1e-4)
    for i in range(30):
        kf.predict(0.1)
        kf.update([0.1 * i])  # 1 m/s
    std0 = kf.position_std[0]
    for _ in range(10):
        kf.predict(0.1)  # 1 s without measurements
    assert kf.position[0] == pytest.approx(3.9, abs=0.05)
    assert kf.position_std[0] > 5 * std0 and kf.age == pytest.approx(1.0)


def test_kalman_wraps_angles():
    assert wrap_angle([3 * math.pi / 2, -3 * math.pi / 2, math.pi]) == pytest.approx(
        [-math.pi / 2, math.pi / 2, math.pi]
    )
    kf = ConstantVelocityKalman(1, q=1.0, r=0.01, angles=[True])
    kf.update([math.pi - 0.05])
    kf.predict(0.1)
    kf.update([-math.pi + 0.05])  # across the wrap: a 0.1 rad step, not 2 pi
    assert abs(wrap_angle(kf.position[0] - math.pi)) < 0.1


def test_analytic_ik_reproduces_a_known_pose():
    """Given exact 3D landmarks of a posed Anny body (turned and tilted into a camera frame), the IK poses the
    model so that, after scale and translation, its keypoints lie within 5 cm of the truth."""
    from scipy.spatial.transform import Rotation

    from rgbd_human_ssm.core.body_model import COCO_KEYPOINTS, AnnyBody, Phenotype
    from rgbd_human_ssm.core.mesh_recovery import MeshRecovery
    from rgbd_human_ssm.core.pose_network import BLAZEPOSE_LANDMARKS, PoseDetection
    from rgbd_human_ssm.simulation.synth import gait_targets

    body = AnnyBody()
    ph = Phenotype()
    truth = body.forward(body.aim_pose(gait_targets(1.0), ph), ph)
    rot = Rotation.from_euler("x", -90, degrees=True) * Rotation.from_euler("z", 40, degrees=True)
    kp = rot.apply(truth["keypoints"])
    lm = np.zeros((33, 3))
    for i, name in enumerate(COCO_KEYPOINTS[:17]):
        lm[BLAZEPOSE_LANDMARKS.index(name)] = kp[i]
    det = PoseDetection(np.zeros((33, 2)), np.ones(33), lm, None)
    mr = MeshRecovery(CAM, np.eye(4), network=None, body=body)  # type: ignore[arg-type]
    model = mr._posed_model(mr._pose_vector(det))
    a = align_scale_translation(model["keypoints"][:17], kp[:17])
    err = np.linalg.norm(a.apply(model["keypoints"][:17]) - kp[:17], axis=1)
    assert err.max() < 0.05, err
    assert a.scale == pytest.approx(1.0, abs=0.02)


def test_limb_outside_the_person_mask_relaxes_to_hanging_down():
    """A landmark whose pixel is off the person mask (the table, the robot) is unobserved: its segment is
    measured as hanging down in the body frame with a larger noise; a landmark on the mask keeps its pose."""
    from rgbd_human_ssm.core.mesh_recovery import SEGMENTS, MeshRecovery, MeshRecoveryConfig
    from rgbd_human_ssm.core.pose_network import BLAZEPOSE_LANDMARKS, PoseDetection

    mr = MeshRecovery(CAM, np.eye(4), network=None, body=None, config=MeshRecoveryConfig(mode="skeleton"))
    uv = np.full((33, 2), 20.0)
    uv[BLAZEPOSE_LANDMARKS.index("left_ankle")] = [50.0, 40.0]  # off the mask
    uv[BLAZEPOSE_LANDMARKS.index("right_ankle")] = [70.0, 40.0]  # outside the image
    mask = np.zeros((48, 64), np.float32)
    mask[10:30, 10:30] = 1.0
    det = PoseDetection(uv, np.ones(33), np.zeros((33, 3)), mask)
    obs = mr._observed_landmarks(det)
    assert not obs[BLAZEPOSE_LANDMARKS.index("left_ankle")] and not obs[BLAZEPOSE_LANDMARKS.index("right_ankle")]
    assert obs[BLAZEPOSE_LANDMARKS.index("left_knee")]
    # orientation ZYX = (0, 0, -90 deg): R_x(-90) maps the body's down (0, 0, -1) to the camera's (0, -1, 0)
    pose = np.zeros(3 + 3 * len(SEGMENTS))
    pose[:3] = [0.0, 0.0, -math.pi / 2]
    for k in range(len(SEGMENTS)):
        pose[3 + 3 * k : 6 + 3 * k] = [0.0, 0.0, 1.0]
    r = mr._unseen_prior(pose, obs)
    names = [s[3] for s in SEGMENTS]
    for k, n in enumerate(names):
        seg = pose[3 + 3 * k : 6 + 3 * k]
        if n in ("left_ankle", "right_ankle"):
            assert seg == pytest.approx([0.0, -1.0, 0.0]) and r[3 + 3 * k] == mr.cfg.r_unseen_scale
        else:
            assert seg.tolist() == [0.0, 0.0, 1.0] and r[3 + 3 * k] == 1.0


def test_body_forward_with_the_cached_rest_shape_equals_annys_own():
    """AnnyBody.forward caches the rest shape per phenotype; its output equals Anny's full forward pass,
    also after the phenotype changes."""
    import torch

    from rgbd_human_ssm.core.body_model import AnnyBody, Phenotype
    from rgbd_human_ssm.simulation.synth import gait_targets

    body = AnnyBody()
    for ph in (Phenotype(), Phenotype(height_m=1.6, build=0.7), Phenotype()):
        P = body.aim_pose(gait_targets(0.7), ph)
        ours = body.forward(P, ph)
        with torch.no_grad():
            ref = body.model(pose_parameters=P, phenotype_kwargs=body.phenotype_kwargs(ph))
            kp = body.keypoints(ref)
        assert np.abs(ours["vertices"] - ref["vertices"][0].double().numpy()).max() < 1e-6
        assert np.abs(ours["keypoints"] - kp[0].double().numpy()).max() < 1e-6
        assert np.abs(ours["joints"] - ref["bone_poses"][0, :, :3, 3].double().numpy()).max() < 1e-6


@pytest.mark.parametrize(
    ("end", "root", "mid", "other", "tol"),
    [
        ("right_wrist", "right_shoulder", "right_elbow", "left_wrist", 0.05),
        ("right_ankle", "right_hip", "right_knee", "left_ankle", 0.06),  # the ankle keypoint lies further off
    ],
)
def test_a_seen_wrist_or_ankle_reaches_its_measured_point(end, root, mid, other, tol):
    """Two-bone IK of the hand (foot) snap: a wrist (ankle) target 21 cm from the model's, within reach of the
    placed shoulder (hip), is approached to within 5 cm (6 cm) (the IK moves keypoints while the pose aims bones, whose
    joints lie a few cm off them), the limb's lengths are kept; an unmeasured one is unchanged, a hidden one
    left alone."""
    from rgbd_human_ssm.core.body_model import COCO_KEYPOINTS, AnnyBody
    from rgbd_human_ssm.core.kalman import ConstantVelocityKalman
    from rgbd_human_ssm.core.mesh_recovery import FIT_KEYPOINTS, SEGMENTS, MeshRecovery
    from rgbd_human_ssm.core.pose_network import BLAZEPOSE_LANDMARKS

    body = AnnyBody()
    from rgbd_human_ssm.core.mesh_recovery import MeshRecoveryConfig

    mr = MeshRecovery(CAM, np.eye(4), network=None, body=body, config=MeshRecoveryConfig(snap_feet=True))  # type: ignore[arg-type]
    pose = np.zeros(3 + 3 * len(SEGMENTS))
    pose[:3] = [0.0, 0.0, -np.pi / 2]  # upright in the camera frame (body up = camera -y)
    for k in range(len(SEGMENTS)):
        pose[3 + 3 * k : 6 + 3 * k] = [0.0, 1.0, 0.0]  # limbs hanging down (camera +y)
    model = mr._posed_model(pose)
    mr.kf_shape = ConstantVelocityKalman(1, 1e-6, 1e-4)
    mr.kf_shape.update([1.0])
    mr.kf_pos = ConstantVelocityKalman(3, 0.1, 1e-4)
    mr.kf_pos.update([0.0, 0.0, 3.0])
    kp = model["keypoints"] + [0.0, 0.0, 3.0]
    ci = {n: i for i, n in enumerate(COCO_KEYPOINTS)}
    target = kp[ci[end]] + [0.0, -0.15, -0.15]  # the hand (foot) raised and forward
    meas = np.full((len(FIT_KEYPOINTS), 3), np.nan)
    valid = np.zeros(len(FIT_KEYPOINTS), bool)
    j = FIT_KEYPOINTS.index(end)
    meas[j], valid[j] = target, True
    observed = np.ones(len(BLAZEPOSE_LANDMARKS), bool)
    out = mr._snap_hands(model, pose, meas, valid, observed)
    kp2 = out["keypoints"] + [0.0, 0.0, 3.0]
    assert np.linalg.norm(kp2[ci[end]] - target) < tol
    for a, b in ((root, mid), (mid, end)):
        assert np.linalg.norm(kp2[ci[b]] - kp2[ci[a]]) == pytest.approx(np.linalg.norm(kp[ci[b]] - kp[ci[a]]), abs=0.02)
    assert np.linalg.norm(kp2[ci[other]] - kp[ci[other]]) < 1e-6  # not measured: unchanged
    observed[BLAZEPOSE_LANDMARKS.index(end)] = False
    assert mr._snap_hands(model, pose, meas, valid, observed) is model  # hidden: left alone


def test_aim_pose_matches_a_torch_reference():
    """aim_pose (numpy) equals the same construction in torch with roma's rotation-vector map."""
    import math as _m

    import roma
    import torch

    from rgbd_human_ssm.core.body_model import AnnyBody, Phenotype
    from rgbd_human_ssm.simulation.synth import STILL_POSES, gait_targets

    body = AnnyBody()
    ph = Phenotype()
    with torch.no_grad():
        J = body.model(phenotype_kwargs=body.phenotype_kwargs(ph))["bone_poses"][0, :, :3, 3].double()

    def rot(a, b):
        a, b = a / a.norm(), b / b.norm()
        v = torch.linalg.cross(a, b)
        if v.norm() < 1e-8:
            return (
                torch.eye(3, dtype=a.dtype)
                if torch.dot(a, b) > 0
                else roma.rotvec_to_rotmat(torch.tensor([0.0, 0.0, _m.pi], dtype=a.dtype))
            )
        return roma.rotvec_to_rotmat(v / v.norm() * torch.atan2(v.norm(), torch.dot(a, b)))

    for targets in (gait_targets(0.7), STILL_POSES["raise"], STILL_POSES["reach"]):
        n = body.model.bone_count
        D = torch.eye(3, dtype=torch.float64).repeat(n, 1, 1)
        V = D.clone()
        for c in range(1, n):
            p = int(body.model.bone_parents[c])
            label = body.bone_labels[c]
            if label in targets:
                end, d = targets[label]
                D[c] = rot(J[body._bone_index[end]] - J[c], V[p].T @ torch.tensor(d, dtype=torch.float64))
            V[c] = V[p] @ D[c]
        ours = body.aim_pose(targets, ph)[0, :, :3, :3].double()
        assert torch.allclose(ours, D, atol=1e-5)


def test_a_new_track_has_no_velocity_until_it_is_trusted():
    """A new (or long-coasting) track publishes no velocity, so the monitor uses the unknown speed (1.6 m/s);
    the velocity goes out once its standard deviation is at most velocity_trust_std (4 frames at 15 FPS)."""
    from rgbd_human_ssm.core.mesh_recovery import MeshRecovery, MeshRecoveryConfig

    mr = MeshRecovery(CAM, np.eye(4), network=None, body=None, config=MeshRecoveryConfig(mode="skeleton"))
    model = {"vertices": np.zeros((4, 3)), "keypoints": np.zeros((23, 3)), "joints": np.zeros((2, 3))}
    mr.kf_shape.update([1.0])
    got = []
    for k in range(8):
        mr.kf_pos.predict(1 / 15)
        mr.kf_pos.update([0.8 * k / 15, 0.0, 3.0])  # walking at 0.8 m/s along x
        got.append(mr._output(k, model, "tracked", {}).velocity)
    assert got[0] is None and got[1] is None  # the first frames: the velocity is not established
    first = next(k for k, v in enumerate(got) if v is not None)
    assert 2 <= first <= 4
    assert mr.kf_pos.velocity_std.max() <= 0.3 and all(v is not None for v in got[first:])
    for _ in range(10):  # coasting: the uncertainty grows and the velocity is withheld again
        mr.kf_pos.predict(1 / 15)
    assert mr._output(99, model, "predicted", {}).velocity is None


def test_a_loose_fit_still_places_the_person_and_keeps_the_velocity_measured():
    """``position_noise_scale``: a fit within max_fit_residual counts in full, one up to soft_fit_residual with
    its position noise scaled by (RMS / max_fit_residual)^2 (once the scale is known), a worse one coasts.
    Walking at 0.8 m/s with every other frame loose: the velocity stays published (within velocity_trust_std)
    and near 0.8 m/s, where coasting those frames withholds it (the monitor's unknown speed)."""
    from rgbd_human_ssm.core.mesh_recovery import MeshRecovery, MeshRecoveryConfig

    cfg = MeshRecoveryConfig(mode="skeleton", max_fit_residual=0.12, soft_fit_residual=0.3)
    mr = MeshRecovery(CAM, np.eye(4), network=None, body=None, config=cfg)
    assert mr.position_noise_scale(0.2) is None  # no scale yet: a loose first fit does not start a track
    mr.kf_shape.update([1.0])
    assert mr.position_noise_scale(0.05) == 1.0 and mr.position_noise_scale(0.12) == 1.0
    assert mr.position_noise_scale(0.24) == pytest.approx(4.0) and mr.position_noise_scale(0.31) is None
    model = {"vertices": np.zeros((4, 3)), "keypoints": np.zeros((23, 3)), "joints": np.zeros((2, 3))}
    rng = np.random.default_rng(3)
    out = {}
    for soft in (True, False):
        mr.reset()
        mr.kf_shape.update([1.0])
        published = []
        for k in range(30):
            mr.kf_pos.predict(1 / 15)
            rms = 0.24 if k % 2 else 0.08
            r = mr.position_noise_scale(rms) if soft else (1.0 if rms <= cfg.max_fit_residual else None)
            if r is not None:
                noise = rng.normal(0.0, 0.03 * math.sqrt(r), 3)
                mr.kf_pos.update(np.array([0.8 * k / 15, 0.0, 3.0]) + noise, r_scale=r)
            published.append(mr._output(k, model, "tracked", {}).velocity)
        out[soft] = published[10:]
    assert all(v is not None for v in out[True])
    assert np.median([v[0] for v in out[True]]) == pytest.approx(0.8, abs=0.15)
    assert sum(v is None for v in out[False]) >= 5  # each coasted frame takes the velocity past the trust


def test_depth_fit_turns_a_forearm_to_its_measured_depth():
    """The depth fit (MeshRecovery._depth_fit): the measured surface is the same body with its right forearm
    turned 35 degrees toward the camera (an independent render: the true mesh's vertices splatted into a
    z-buffer); the refined forearm direction is within 12 degrees of the truth, the untouched left arm keeps
    its direction, the keypoints are Anny's regressor on the refined vertices; no depth leaves the model alone."""
    from scipy.spatial.transform import Rotation

    from rgbd_human_ssm.core.body_model import AnnyBody
    from rgbd_human_ssm.core.kalman import ConstantVelocityKalman
    from rgbd_human_ssm.core.mesh_recovery import SEGMENTS, MeshRecovery, MeshRecoveryConfig

    cam = CameraIntrinsics(320, 240, 160.0, 160.0, 159.5, 119.5)
    body = AnnyBody()
    cfg = MeshRecoveryConfig(depth_fit=True, depth_fit_max_angle=40.0)  # the default 20 deg a frame would stop short
    mr = MeshRecovery(cam, np.eye(4), network=None, body=body, config=cfg)  # type: ignore[arg-type]
    pose = np.zeros(3 + 3 * len(SEGMENTS))
    pose[:3] = [0.0, 0.0, -np.pi / 2]  # upright, facing the camera (body up = camera -y)
    down = np.array([0.0, 1.0, 0.0])
    for k in range(len(SEGMENTS)):
        pose[3 + 3 * k : 6 + 3 * k] = down
    k_fore = [s[0] for s in SEGMENTS].index("lowerarm01.R")
    k_left = [s[0] for s in SEGMENTS].index("lowerarm01.L")
    bent = Rotation.from_rotvec(np.radians(-35.0) * np.array([1.0, 0.0, 0.0])).as_matrix() @ down  # toward -z
    true_pose = pose.copy()
    true_pose[3 + 3 * k_fore : 6 + 3 * k_fore] = bent
    mr.kf_shape = ConstantVelocityKalman(1, 1e-6, 1e-4)
    mr.kf_shape.update([1.0])
    mr.kf_pos = ConstantVelocityKalman(3, 0.1, 1e-4)
    mr.kf_pos.update([0.0, 0.0, 2.5])
    model = mr._posed_model(pose)
    V = mr._posed_model(true_pose)["vertices"] + [0.0, 0.0, 2.5]
    uv = np.rint(cam.project(V)).astype(int)
    depth = np.full((cam.height, cam.width), np.inf)
    np.minimum.at(depth, (uv[:, 1], uv[:, 0]), V[:, 2])
    depth = np.where(np.isfinite(depth), depth, np.nan).astype(np.float32)
    out, new = mr._depth_fit(model, pose, depth, np.isfinite(depth))
    assert new is not None

    def ang(a, b):
        return np.degrees(np.arccos(np.clip(a @ b / np.linalg.norm(a) / np.linalg.norm(b), -1.0, 1.0)))

    assert ang(new[3 + 3 * k_fore : 6 + 3 * k_fore], bent) < 12.0
    assert ang(new[3 + 3 * k_left : 6 + 3 * k_left], down) < 5.0
    assert out["keypoints"] == pytest.approx(body.keypoints.regression_weights.double().numpy() @ out["vertices"])
    same, none = mr._depth_fit(model, pose, np.full_like(depth, np.nan), np.zeros(depth.shape, bool))
    assert same is model and none is None
