# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Mesh recovery (ROS-free): one colour + depth pair in, the person's body mesh in ``world`` out.

Per frame (the reference method):

1. The pose network (BlazePose GHUM full) gives 33 2D landmarks with visibility, metric hip-centred 3D
   landmarks (camera-aligned axes: x right, y down, z away), and a person mask.
2. The body model (Anny) is posed by analytic IK: the body's orientation from the 3D hips and shoulders,
   and each limb segment (upper arm, forearm, thigh, shin) pointed along its 3D landmark direction. The shape
   is Anny's default adult; its overall size is the scale s', estimated over frames (the shape filter).
3. Depth at the 2D keypoints (median of the valid pixels in a window inside the person mask) is
   back-projected into measured 3D points X_m, with a validity flag each.
4. The camera sees the body's surface, not the keypoints inside it: each measured depth is corrected by the
   model's own offset between its keypoint and its front surface along the same pixel (the nearest
   projected model vertices), then s', t' align the model keypoints to X_m (robust weighted least squares,
   >= 3 joints, else the filter's prediction).
5. Optionally (``depth_fit``, :mod:`.depth_fit`) each limb is turned about its proximal joint to meet the
   measured surface (projective ICP on the z-buffer-visible vertices, the person's pixels only), then a seen
   wrist is snapped to its measured depth (two-bone IK).
6. ``s' M + t'`` for every vertex, then ``T_world_camera`` into world.
7. Constant-velocity Kalman filters: position (t'), pose (orientation angles, limb directions) and shape
   (s'), each with its own noise; short gaps are predicted with growing uncertainty up to ``max_gap``,
   then the person is dropped. The position filter's velocity is the person's velocity.

A skeleton-only baseline (``mode="skeleton"``: the depth-lifted 2D keypoints, no model) is the comparison.
Frames: camera optical frame (x right, y down, z forward) and ``world``; metres, seconds.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from .alignment import AlignmentError, align_scale_translation, translation_from_2d
from .body_model import AnnyBody, Phenotype
from .camera import CameraIntrinsics
from .contracts import COCO_KEYPOINTS
from .depth_fit import CHAINS, DepthFitConfig, refine_limbs
from .depth_scene import PERSON, DepthScene, SceneSegmentation
from .kalman import ConstantVelocityKalman
from .keypoint_depth import sample_keypoint_depth
from .pose_network import BLAZEPOSE_LANDMARKS, PoseDetection, PoseNetwork
from .shape_estimation import GirthConfig, GirthEstimator

__all__ = ["HumanEstimate", "MeshRecovery", "MeshRecoveryConfig", "explain_by_meshes", "refuted_by_depth"]

#: COCO keypoints (Anny's regressor) and the BlazePose landmark that measures each.
COCO_FROM_BLAZEPOSE = {n: BLAZEPOSE_LANDMARKS.index(n) for n in COCO_KEYPOINTS[:17]}
COCO_FROM_BLAZEPOSE |= {"left_big_toe": 31, "right_big_toe": 32, "left_heel": 29, "right_heel": 30}
FIT_KEYPOINTS = tuple(COCO_FROM_BLAZEPOSE)  # the keypoints used for alignment, in this order
#: Limb segments posed by IK: (Anny bone, Anny end bone, BlazePose start, BlazePose end)
SEGMENTS = (
    ("upperarm01.L", "lowerarm01.L", "left_shoulder", "left_elbow"),
    ("lowerarm01.L", "wrist.L", "left_elbow", "left_wrist"),
    ("upperarm01.R", "lowerarm01.R", "right_shoulder", "right_elbow"),
    ("lowerarm01.R", "wrist.R", "right_elbow", "right_wrist"),
    ("upperleg01.L", "lowerleg01.L", "left_hip", "left_knee"),
    ("lowerleg01.L", "foot.L", "left_knee", "left_ankle"),
    ("upperleg01.R", "lowerleg01.R", "right_hip", "right_knee"),
    ("lowerleg01.R", "foot.R", "right_knee", "right_ankle"),
)


@dataclass(frozen=True)
class MeshRecoveryConfig:
    """Parameters (lengths m, times s, noise densities in units²/s³ and variances in units²)."""

    mode: str = "mesh"  # "mesh" or "skeleton"
    window: int = 5  # depth window, px
    depth_range: tuple[float, float] = (0.3, 8.0)
    min_visibility: float = 0.5
    mask_threshold: float = 0.5
    surface_correction: bool = True
    lift_2d: bool = True  # pose from the 2D landmarks lifted with the network's relative depth
    r_2d_scale: float = 25.0  # position noise of a 2D-only placement, relative to r_position
    occlusion_margin: float = 0.12  # m, measured depth this far in front of the lifted keypoint = hidden
    bone_length_lifting: bool = True  # far joints on their rays at the model's segment lengths
    measured_limbs: bool = True  # limbs measured at both ends take their direction from depth
    limb_agreement: float = 0.15  # m, measured vs lifted depth agreement for that
    surface_depth_offset: float = 0.04  # m, joint centre behind the measured surface
    unseen_limb_prior: bool = True  # limbs whose joints lie outside the person mask relax to hanging down
    r_unseen_scale: float = 30.0  # noise of that prior, relative to r_pose
    foreign_margin: float = 0.5  # m, depth this far in front of a lifted landmark = hidden by another object
    snap_hands: bool = True  # a seen wrist reaches its measured depth point (two-bone IK, output only)
    snap_max: float = 0.5  # m, farther than this from the model's wrist: not snapped
    # a seen ankle reaches its measured depth point the same way (two-bone IK from the hip); off: on the 14 s
    # walk past the robot (424x240) it moved the ankles' median 10.5 -> 12.2 cm (left), 9.1 -> 6.9 cm (right),
    # their p95 (44 cm: hidden feet) unchanged
    snap_feet: bool = False
    # limbs refined against the measured surface (core/depth_fit: per segment, rotation about its proximal joint
    # by projective ICP on the z-buffer-visible vertices), after the alignment and before the hand snap. Off: on 11
    # generated bags (7 scenarios, 424x240) it lowered MPJPE (median by up to 0.8 cm, p95 by up to 3.5 cm) and
    # the feet, but added one raw-scale unsafe evaluation (reach, seed 1: a hidden hand's overestimate grew
    # 6 cm) and raised the hands' p95 by 10 cm while a box is carried
    depth_fit: bool = False
    depth_fit_iterations: int = 3
    depth_fit_gate: float = 0.15  # m, first iteration's correspondence gate
    depth_fit_gate_final: float = 0.05  # m, last iteration's (and the acceptance test's truncation)
    depth_fit_max_angle: float = 20.0  # deg, largest turn of one segment in one frame
    depth_fit_min_points: int = 15  # correspondences a segment needs
    # of them on the segment's far half (0: no such condition); 5 measured no better (11 bags: the same raw-scale
    # unsafe evaluation on the reach, one more on swinging arms, MPJPE p95 up to 1.5 cm worse)
    depth_fit_distal_points: int = 0
    depth_fit_legs: bool = True  # legs too (else the arms only)
    depth_fit_feedback: bool = False  # the refined limb directions replace the pose filter's (else output only)
    # re-pose Anny with the refined directions (one more skinning pass), else the refined vertices as fitted
    # (each segment turned rigidly about its joint; the keypoints regressed from them)
    depth_fit_repose: bool = False
    depth_fit_after_snap: bool = False  # the hand snap first, then the fit (else the fit, then the snap)
    max_gap: float = 0.5  # predict through gaps up to this long, then drop the person
    # m/s: the person's velocity goes out only once its standard deviation (largest axis) is at most this; a new
    # or coasting track has none, and the monitor then uses the unknown speed (1.6 m/s, ISO 13855)
    # (the filter settles at 0.245 m/s at 15 FPS and one missed frame takes it to 0.305; 0.4, which survives
    # three, with max_fit_residual 0.2 stopped the reach from above 68 % instead of 82 % but let the raw scale
    # exceed the safe one once, at a hand's acceleration onset: kept at 0.3)
    velocity_trust_std: float = 0.3
    mesh_explains: float = 0.1  # m: unknown foreground this close to the fitted mesh is the person's (0 = never)
    mesh_gate: float = 0.3  # m: without a learned background, person points farther from the mesh are dropped
    # m (plus the depth noise's sigmas): a mesh vertex measured within this along its ray is seen, one the camera
    # measured this far beyond (its whole 3x3 cell neighbourhood) is seen through (``HumanEstimate.support``)
    support_tolerance: float = 0.03
    # a new detection (no track yet) whose visible fit keypoints have at least this many measured cells, all on
    # the static background or the robot, with fewer foreground cells around them, is refuted: nobody (the pose
    # network saw a person in the robot or the empty cell; without this it could not be placed, and the withheld
    # mesh stopped the robot: 19 % of the empty cell's time; without the foreground condition a person behind
    # the robot was refuted in 21 frames of a walk past, and lost: 13 % of its time stopped); a track in progress
    # is never refuted, and unknown foreground stays unknown occupancy; 0: never
    refute_min_keypoints: int = 6
    # the body's girth estimated over frames from the measured surface at the torso (core/shape_estimation.py;
    # needs the depth scene): the phenotype's build and muscle then follow the person; else they stay as set
    shape_estimation: bool = False
    girth: GirthConfig = field(default_factory=GirthConfig)
    # m, an alignment whose inlier RMS exceeds this is not trusted (from above, the reach scenario's median RMS
    # is 0.107 m, so 0.12 rejects 42 % of its frames, which then coast; 0.2: see velocity_trust_std)
    max_fit_residual: float = 0.12
    # m: a fit above max_fit_residual but at most this still places the person, with its position noise scaled
    # by (RMS / max_fit_residual)^2 and the scale left to the filter (0: such a frame coasts, its velocity's
    # standard deviation grows, and one or two coasted frames put the track at the unknown speed; at 0.3 the
    # reach from above stopped 70 % of the time instead of 81 %, with 0 unsafe evaluations in 14 bags)
    soft_fit_residual: float = 0.3
    q_position: float = 0.5  # m²/s³
    r_position: float = 0.03**2
    q_pose: float = 30.0  # rad²/s³ (orientation) and 1/s³ (limb unit vectors)
    r_pose: float = 0.05**2
    q_shape: float = 1e-6
    r_shape: float = 0.03**2
    phenotype: Phenotype = field(default_factory=Phenotype)


@dataclass
class HumanEstimate:
    """One frame's result. ``vertices`` (V, 3) and ``keypoints`` (23, 3) in world (None in skeleton mode
    for vertices); ``keypoint_valid`` (23,); ``velocity`` (3,) m/s in world, None until the track's velocity is
    trusted (``velocity_trust_std``); ``status``: tracked /
    predicted / lost / no_person; timings in ms."""

    stamp_ns: int
    status: str
    vertices: NDArray[np.float64] | None = None
    keypoints: NDArray[np.float64] | None = None
    keypoint_valid: NDArray[np.bool_] | None = None
    pelvis: NDArray[np.float64] | None = None
    velocity: NDArray[np.float64] | None = None
    scale: float = float("nan")
    valid_depth_joints: int = 0
    fit_residual: float = float("nan")
    timings_ms: dict[str, float] = field(default_factory=dict)
    withheld: str = ""  # why no human/mesh may go out for this frame ("" = it may), see MeshRecovery.process
    scene: SceneSegmentation | None = None  # the measured layers of this frame (with a DepthScene)
    # (V,) int8 per vertex, what the frame's depth says of it (with a DepthScene): depth_scene.SUPPORT_HIDDEN
    # (nothing: hidden, unmeasured), SUPPORT_SEEN (measured there), SUPPORT_FREE (the camera saw through it)
    support: NDArray[np.int8] | None = None
    refuted: bool = False  # the network's detection was refuted by the depth (``refute_min_keypoints``): nobody


def _unit(v: NDArray[np.float64]) -> NDArray[np.float64]:
    n = np.linalg.norm(v)
    return v / n if n > 1e-9 else v


def refuted_by_depth(det: PoseDetection, seg: SceneSegmentation, cfg: MeshRecoveryConfig) -> bool:
    """Whether the frame's depth refutes a detection as a new person (``cfg.refute_min_keypoints``: its visible
    fit keypoints measured on the static background or the robot, :meth:`SceneSegmentation.refutes`; 0: never).
    Only a detection that would start a track is ever checked (a track in progress is never refuted)."""
    if cfg.refute_min_keypoints <= 0:
        return False
    bp = [COCO_FROM_BLAZEPOSE[n] for n in FIT_KEYPOINTS]
    uv = det.keypoints_2d[bp]
    vis = det.visibility[bp] >= cfg.min_visibility
    return seg.refutes(uv[vis], cfg.refute_min_keypoints)


def explain_by_meshes(
    seg: SceneSegmentation,
    meshes: list[tuple[int, NDArray[np.float64]]],
    learned: bool,
    mesh_explains: float,
    mesh_gate: float,
) -> SceneSegmentation:
    """The fitted meshes and the measured clouds: unknown foreground within ``mesh_explains`` (m) of a person's
    mesh is that person's (the mask missed it: an edge, a fast hand). Without a ``learned`` background (the
    static cell unknown: a table, a wall inside the dilated mask would read as a person), a person point
    farther than ``mesh_gate`` (m) from every mesh is dropped. The rest of the unknown stays unknown.

    ``meshes``: (track id, (V, 3) world vertices) per person. Every person point is attributed to the person
    whose mesh is nearest, within ``mesh_gate`` (else -1: a person's foreground no mesh explains), in the
    result's ``person_track``. With no mesh the segmentation is returned as it is (``person_track`` None)."""
    if not meshes:
        return seg
    from scipy.spatial import cKDTree

    sub = [V[::4] for _, V in meshes]
    owner = np.concatenate([np.full(len(v), tid, np.int32) for (tid, _), v in zip(meshes, sub, strict=True)])
    tree = cKDTree(np.concatenate(sub))
    cat = np.concatenate
    gate = mesh_gate if mesh_gate > 0 else np.inf
    d, k = tree.query(seg.person_points, distance_upper_bound=gate) if len(seg.person_points) else (np.zeros(0), [])
    near_p = np.isfinite(d)
    track = np.where(near_p, owner[np.minimum(np.asarray(k, dtype=np.int64), len(owner) - 1)], -1).astype(np.int32)
    out = replace(seg, person_track=track)
    if not learned and len(seg.person_points) and mesh_gate > 0:
        out = replace(
            out,
            person_points=seg.person_points[near_p],
            person_rays=seg.person_rays[near_p],
            person_distance=seg.person_distance[near_p],
            person_track=track[near_p],
        )
    if len(seg.unknown_points) and mesh_explains > 0:
        d, k = tree.query(seg.unknown_points, distance_upper_bound=mesh_explains)
        near = np.isfinite(d)
        if near.any():
            assert out.person_track is not None
            out = replace(
                out,
                person_points=cat([out.person_points, seg.unknown_points[near]]),
                person_rays=cat([out.person_rays, seg.unknown_rays[near]]),
                person_distance=cat([out.person_distance, seg.unknown_distance[near]]),
                person_track=cat([out.person_track, owner[np.asarray(k)[near]]]).astype(np.int32),
                unknown_points=seg.unknown_points[~near],
                unknown_rays=seg.unknown_rays[~near],
                unknown_distance=seg.unknown_distance[~near],
            )
    return out


BORDER_FRACTION = 0.02  # of the image width: a person last placed within this of the border may have left


class MeshRecovery:
    """The per-frame pipeline and its filters (one person)."""

    def __init__(
        self,
        camera: CameraIntrinsics,
        T_world_camera: NDArray[np.float64],
        network: PoseNetwork,
        body: AnnyBody | None = None,
        config: MeshRecoveryConfig | None = None,
        scene: DepthScene | None = None,
    ) -> None:
        self.camera = camera
        self.scene = scene  # the robot self-filter and background: the measured layers, and robot-hidden keypoints
        self.T_world_camera = np.asarray(T_world_camera, dtype=np.float64)
        self.network = network
        self.cfg = config or MeshRecoveryConfig()
        if self.cfg.mode not in ("mesh", "skeleton"):
            raise ValueError(f"mode must be mesh or skeleton, got {self.cfg.mode!r}")
        self.body = body if body is not None or self.cfg.mode == "skeleton" else AnnyBody()
        c = self.cfg
        self.kf_pos = ConstantVelocityKalman(3, c.q_position, c.r_position)
        self.kf_pose = ConstantVelocityKalman(
            3 + 3 * len(SEGMENTS), c.q_pose, c.r_pose, angles=[True] * 3 + [False] * (3 * len(SEGMENTS))
        )
        self.kf_shape = ConstantVelocityKalman(1, c.q_shape, c.r_shape, initial_velocity_var=1e-6)
        self._last_ns: int | None = None
        self._idx_fit = [COCO_KEYPOINTS.index(n) for n in FIT_KEYPOINTS]
        self._bp_fit = [COCO_FROM_BLAZEPOSE[n] for n in FIT_KEYPOINTS]
        # the last placed person lay inside the image, clear of its border (kept across tracking resets: a
        # person dropped after max_gap is still unaccounted for)
        self._last_inside = False
        self._seg: SceneSegmentation | None = None  # the current frame's, while it is processed
        # the body's shape: the configured phenotype, or with shape_estimation the girth the measured surface
        # asks for (core/shape_estimation.py; a new track starts from the configured one)
        self.phenotype = self.cfg.phenotype
        self.girth = (
            GirthEstimator(self.body, self.cfg.phenotype, self.cfg.girth)
            if self.cfg.shape_estimation and self.body is not None
            else None
        )

    # -------------------------------------------------------------------------------------- helpers
    def _orientation(self, lm: NDArray[np.float64]) -> NDArray[np.float64]:
        """R_cam_body from the 3D landmarks: body X = the person's left, Z = up (hips to shoulders), Y = back."""
        g = {n: lm[BLAZEPOSE_LANDMARKS.index(n)] for n in ("left_hip", "right_hip", "left_shoulder", "right_shoulder")}
        left = _unit((g["left_hip"] - g["right_hip"]) + (g["left_shoulder"] - g["right_shoulder"]))
        up = _unit((g["left_shoulder"] + g["right_shoulder"]) / 2 - (g["left_hip"] + g["right_hip"]) / 2)
        up = _unit(up - (up @ left) * left)
        back = np.cross(up, left)
        return np.stack([left, back, up], axis=1)

    def _observed_landmarks(self, det: PoseDetection) -> NDArray[np.bool_]:
        """(33,) True where a landmark's pixel (or one within 3 px) is inside the image and the person mask.

        A landmark outside the mask is hidden by something else (the table, the robot) or outside the view: its
        2D position is the network's guess. Self-occluded limbs (behind the torso) fall on the torso's pixels,
        inside the mask, and keep their network pose."""
        h, w = self.camera.height, self.camera.width
        uv = np.rint(det.keypoints_2d).astype(int)
        inside = (uv[:, 0] >= 0) & (uv[:, 0] < w) & (uv[:, 1] >= 0) & (uv[:, 1] < h)
        if det.mask is None:
            return inside
        m = det.mask > self.cfg.mask_threshold
        out = np.zeros(len(uv), bool)
        for i in np.flatnonzero(inside):
            u, v = uv[i]
            out[i] = bool(m[max(0, v - 3) : v + 4, max(0, u - 3) : u + 4].any())
        return out

    def _unseen_prior(self, pose_meas: NDArray[np.float64], observed: NDArray[np.bool_]) -> NDArray[np.float64]:
        """r scales for the pose measurement: a segment with an unobserved end is measured as hanging down
        (in the body frame of the measured orientation) with ``r_unseen_scale`` times the pose noise, so an
        occluded limb relaxes to rest instead of following the network's guess. Edits ``pose_meas``."""
        r_scale = np.ones(len(pose_meas))
        R = Rotation.from_euler("ZYX", pose_meas[:3]).as_matrix()
        down = R @ np.array([0.0, 0.0, -1.0])
        for k, (_, _, a, b) in enumerate(SEGMENTS):
            if not (observed[BLAZEPOSE_LANDMARKS.index(a)] and observed[BLAZEPOSE_LANDMARKS.index(b)]):
                pose_meas[3 + 3 * k : 6 + 3 * k] = down
                r_scale[3 + 3 * k : 6 + 3 * k] = self.cfg.r_unseen_scale
        return r_scale

    def _lifted_landmarks(
        self, det: PoseDetection, kd_depth: NDArray[np.float64], kd_valid: NDArray[np.bool_]
    ) -> NDArray[np.float64]:
        """The 33 landmarks in the camera frame: each 2D landmark's ray at the pelvis depth plus the network's
        metric depth of that landmark relative to the hips.

        The 2D landmarks are accurate (3.4 px median on the generated scenarios); the network's 3D limb
        directions are not (15 deg median, 55 deg p95), so the pose takes its image-plane geometry from 2D
        and only the relative depth from the network. (Mixing in the measured depth per landmark was worse:
        a limb with one end on the surface and one from the network points the wrong way.)"""
        rel_z = det.landmarks_3d[:, 2]
        bp = np.asarray(self._bp_fit)
        ok = kd_valid & np.isfinite(kd_depth)
        if ok.sum() >= 3:
            z_pelvis = float(np.median(kd_depth[ok] - rel_z[bp[ok]]))
        elif self.kf_pos.initialized:
            z_pelvis = float(self.kf_pos.position[2])
        else:
            return det.landmarks_3d
        lifted = self.camera.back_project(det.keypoints_2d, np.maximum(z_pelvis + rel_z, 0.2))
        if self.cfg.bone_length_lifting:
            lifted = self._lift_with_bone_lengths(det, lifted)
        if self.cfg.measured_limbs:
            # a limb whose two ends both have a measured depth that agrees with the lifted one (within
            # ``limb_agreement``) takes its direction from the measured points
            zl = lifted[:, 2]
            meas = {int(b): float(d) for b, d, v in zip(bp, kd_depth, ok, strict=True) if v}
            for _, _, a, b in SEGMENTS:
                ia, ib = BLAZEPOSE_LANDMARKS.index(a), BLAZEPOSE_LANDMARKS.index(b)
                if (
                    ia in meas
                    and ib in meas
                    and abs(meas[ia] - zl[ia]) < self.cfg.limb_agreement
                    and abs(meas[ib] - zl[ib]) < self.cfg.limb_agreement
                ):
                    for i in (ia, ib):
                        lifted[i] = self.camera.back_project(
                            det.keypoints_2d[i][None], np.array([meas[i] + self.cfg.surface_depth_offset])
                        )[0]
        return lifted

    def _segment_lengths(self) -> dict[tuple[str, str], float]:
        """Model keypoint-to-keypoint lengths of the limb segments (m, at scale 1), from the reference pose."""
        if not hasattr(self, "_lengths"):
            assert self.body is not None
            ref = self.body.forward(self.body.aim_pose({}, self.phenotype), self.phenotype)["keypoints"]
            idx = {n: i for i, n in enumerate(COCO_KEYPOINTS)}
            self._lengths = {(a, b): float(np.linalg.norm(ref[idx[b]] - ref[idx[a]])) for _, _, a, b in SEGMENTS}
        return self._lengths

    def _lift_with_bone_lengths(self, det: PoseDetection, lifted: NDArray[np.float64]) -> NDArray[np.float64]:
        """Place each limb's far joint on its pixel's ray at the model's segment length from the near joint
        (sphere-ray intersection); of the two solutions, the one nearer the network's depth. The image-plane
        geometry is then exact up to the 2D error, and the limb keeps the body's proportions."""
        out = lifted.copy()
        scale = float(self.kf_shape.position[0]) if self.kf_shape.initialized else 1.0
        lengths = self._segment_lengths()
        for _, _, a, b in SEGMENTS:  # listed proximal first, so a chain's start is placed before its end
            ia, ib = BLAZEPOSE_LANDMARKS.index(a), BLAZEPOSE_LANDMARKS.index(b)
            L = lengths[(a, b)] * scale
            ray = self.camera.back_project(det.keypoints_2d[ib][None], np.ones(1))[0]
            ray /= np.linalg.norm(ray)
            ps = out[ia]
            proj = float(ray @ ps)
            disc = proj * proj - float(ps @ ps) + L * L
            if disc < 0:
                lam = proj
            else:
                cands = np.array([proj - np.sqrt(disc), proj + np.sqrt(disc)])
                cands = cands[cands > 0.1]
                if len(cands) == 0:
                    continue
                lam = float(cands[np.argmin(np.abs(cands * ray[2] - lifted[ib, 2]))])
            out[ib] = lam * ray
        return out

    def _pose_vector(self, det: PoseDetection, lm: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
        """Orientation (ZYX Euler of R_cam_body) and limb unit vectors, from camera-frame landmarks ``lm``
        (default: the network's own 3D landmarks)."""
        lm = det.landmarks_3d if lm is None else lm
        R = self._orientation(lm)
        euler = Rotation.from_matrix(R).as_euler("ZYX")
        dirs = [_unit(lm[BLAZEPOSE_LANDMARKS.index(b)] - lm[BLAZEPOSE_LANDMARKS.index(a)]) for _, _, a, b in SEGMENTS]
        return np.concatenate([euler, *dirs])

    def _posed_model(self, pose_vec: NDArray[np.float64]) -> dict[str, NDArray[np.float64]]:
        """Anny posed by the pose vector, in camera-aligned axes, pelvis at the origin (before s', t')."""
        assert self.body is not None
        R = Rotation.from_euler("ZYX", pose_vec[:3]).as_matrix()
        targets = {}
        for k, (bone, end, _, _) in enumerate(SEGMENTS):
            d_cam = _unit(pose_vec[3 + 3 * k : 6 + 3 * k])
            targets[bone] = (end, (R.T @ d_cam).tolist())
        P = self.body.aim_pose(targets, self.phenotype)
        import torch

        P[0, 0, :3, :3] = torch.as_tensor(R, dtype=P.dtype)
        return self.body.forward(P, self.phenotype)

    def _snap_hands(
        self,
        model: dict[str, NDArray[np.float64]],
        pose_vec: NDArray[np.float64],
        meas: NDArray[np.float64],
        valid: NDArray[np.bool_],
        observed: NDArray[np.bool_],
    ) -> dict[str, NDArray[np.float64]]:
        """Reach each wrist (and with ``snap_feet`` each ankle) to its measured (surface-corrected) depth point
        when it is seen: two-bone IK from the placed shoulder (hip), the elbow (knee) bending in the plane of
        the current limb, the model's lengths kept. The depth at a visible wrist is the best measurement of the
        hand (the body part robots hurt most), which the arm chain (pelvis, orientation, two directions) does
        not reach; a foot the same. Output only: the filters keep their own state. Camera frame, metres."""
        new = self._snapped_pose(pose_vec, model, meas, valid, observed)
        return self._posed_model(new) if new is not None else model

    def _snapped_pose(
        self,
        pose_vec: NDArray[np.float64],
        model: dict[str, NDArray[np.float64]],
        meas: NDArray[np.float64],
        valid: NDArray[np.bool_],
        observed: NDArray[np.bool_],
    ) -> NDArray[np.float64] | None:
        """The pose vector of :meth:`_snap_hands` (None: nothing snapped)."""
        # the IK moves the COCO keypoints, but the pose aims bones, whose joints lie off the keypoints: a few cm
        # remain (measured: hands median 9.6 -> 4.5 cm on the walk past the robot; a second pass did not help)
        s = float(self.kf_shape.position[0])
        t = self.kf_pos.position
        kp = s * model["keypoints"] + t
        fit = {n: i for i, n in enumerate(FIT_KEYPOINTS)}
        coco = {n: i for i, n in enumerate(COCO_KEYPOINTS)}
        new = pose_vec.copy()
        changed = False
        limbs = []
        if self.cfg.snap_hands:
            limbs += [(side, ("shoulder", "elbow", "wrist"), ks) for side, ks in (("left", (0, 1)), ("right", (2, 3)))]
        if self.cfg.snap_feet:
            limbs += [(side, ("hip", "knee", "ankle"), ks) for side, ks in (("left", (4, 5)), ("right", (6, 7)))]
        for side, joints, (k_up, k_fore) in limbs:
            w = f"{side}_{joints[2]}"
            if not (valid[fit[w]] and observed[BLAZEPOSE_LANDMARKS.index(w)] and np.isfinite(meas[fit[w]]).all()):
                continue
            S, E0, W0 = (kp[coco[f"{side}_{j}"]] for j in joints)
            W = meas[fit[w]]
            if np.linalg.norm(W - W0) > self.cfg.snap_max:
                continue  # too far from where the body puts it: a wrong association, not a better hand
            L1, L2 = float(np.linalg.norm(E0 - S)), float(np.linalg.norm(W0 - E0))
            d = float(np.clip(np.linalg.norm(W - S), abs(L1 - L2) + 1e-3, L1 + L2 - 1e-3))
            u = _unit(W - S)
            v = (E0 - S) - ((E0 - S) @ u) * u
            if np.linalg.norm(v) < 1e-6:
                continue
            v = _unit(v)
            a = (L1 * L1 - L2 * L2 + d * d) / (2 * d)
            E = S + a * u + np.sqrt(max(L1 * L1 - a * a, 0.0)) * v
            Wn = S + d * u
            new[3 + 3 * k_up : 6 + 3 * k_up] = _unit(E - S)
            new[3 + 3 * k_fore : 6 + 3 * k_fore] = _unit(Wn - E)
            changed = True
        return new if changed else None

    def _depth_fit(
        self,
        model: dict[str, NDArray[np.float64]],
        pose_vec: NDArray[np.float64],
        depth_m: NDArray[np.float32],
        mask: NDArray[np.bool_] | None,
    ) -> tuple[dict[str, NDArray[np.float64]], NDArray[np.float64] | None]:
        """The limbs refined against the measured surface (:func:`~.depth_fit.refine_limbs`): the placed model
        (s', t' of the filters) in the camera frame, the frame's depth on the person's pixels (the network's
        mask, and with a :class:`DepthScene` its PERSON cells: no robot, no background). Returns the refined
        model (its vertices as fitted, the keypoints regressed from them; with ``depth_fit_repose`` Anny posed
        by the refined directions) and the pose vector with the refined limb directions (None: nothing
        refined, the model is returned as it came)."""
        assert self.body is not None
        c = self.cfg
        s = float(self.kf_shape.position[0])
        t = self.kf_pos.position
        valid = np.ones(depth_m.shape, bool) if mask is None else mask.copy()
        if self._seg is not None:
            g = self._seg.grid
            d = g.decimation
            person = np.repeat(np.repeat(self._seg.labels == PERSON, d, axis=0), d, axis=1)
            full = np.zeros(depth_m.shape, bool)
            full[: person.shape[0], : person.shape[1]] = person[: depth_m.shape[0], : depth_m.shape[1]]
            valid &= full
        lo, hi = c.depth_range
        valid &= np.isfinite(depth_m) & (depth_m >= lo) & (depth_m <= hi)
        bi = self.body._bone_index
        J = s * model["joints"] + t
        joints = {}
        for side, tag in (("left", "L"), ("right", "R")):
            for name, bone in (
                ("shoulder", "upperarm01"),
                ("elbow", "lowerarm01"),
                ("wrist", "wrist"),
                ("hip", "upperleg01"),
                ("knee", "lowerleg01"),
                ("ankle", "foot"),
            ):
                joints[f"{side}_{name}"] = J[bi[f"{bone}.{tag}"]]
        chains = CHAINS if c.depth_fit_legs else CHAINS[:2]
        cfg = DepthFitConfig(
            iterations=c.depth_fit_iterations,
            gate=c.depth_fit_gate,
            gate_final=c.depth_fit_gate_final,
            max_angle_deg=c.depth_fit_max_angle,
            min_points=c.depth_fit_min_points,
            distal_points=c.depth_fit_distal_points,
        )
        fit = refine_limbs(
            s * model["vertices"] + t, self.body.part_of_vertex, joints, depth_m, valid, self.camera, cfg, chains
        )
        name_of = {
            "upperarm01": "upper_arm",
            "lowerarm01": "forearm",
            "upperleg01": "thigh",
            "lowerleg01": "shin",
        }
        new = pose_vec.copy()
        changed = False
        for k, (bone, _, _, _) in enumerate(SEGMENTS):
            stem, tag = bone.split(".")
            R = fit.rotations.get(f"{name_of[stem]}_{'left' if tag == 'L' else 'right'}")
            if R is None or np.allclose(R, np.eye(3)):
                continue
            new[3 + 3 * k : 6 + 3 * k] = R @ pose_vec[3 + 3 * k : 6 + 3 * k]
            changed = True
        if not changed:
            return model, None
        if c.depth_fit_repose:
            return self._posed_model(new), new
        if not hasattr(self, "_kp_weights"):  # Anny's keypoints are a fixed linear blend of the vertices
            self._kp_weights = self.body.keypoints.regression_weights.double().numpy()
        V = (fit.vertices - t) / s
        return {**model, "vertices": V, "keypoints": self._kp_weights @ V}, new

    def _surface_offsets(
        self,
        model_kp: NDArray[np.float64],
        verts: NDArray[np.float64],
        s: float,
        t: NDArray[np.float64],
        uv: NDArray[np.float64],
    ) -> NDArray[np.float64]:
        """Per keypoint: the model's depth from its front surface to the keypoint, along the keypoint's pixel.

        The model's vertices are splatted into a z-buffer (nearest depth per pixel); the front surface at a
        keypoint is the nearest depth within 2 px of its pixel (0 where no vertex projects there)."""
        cam = self.camera
        Vc = s * verts + t
        pv = np.rint(cam.project(Vc)).astype(np.int64)
        ok = (pv[:, 0] >= 0) & (pv[:, 0] < cam.width) & (pv[:, 1] >= 0) & (pv[:, 1] < cam.height) & (Vc[:, 2] > 0)
        zbuf = np.full(cam.width * cam.height, np.inf)
        np.minimum.at(zbuf, pv[ok, 1] * cam.width + pv[ok, 0], Vc[ok, 2])
        zbuf = zbuf.reshape(cam.height, cam.width)
        kp_z = s * model_kp[:, 2] + t[2]
        out = np.zeros(len(uv))
        r = 2
        for i, (u, v) in enumerate(np.rint(uv).astype(np.int64)):
            if 0 <= u < cam.width and 0 <= v < cam.height:
                front = zbuf[max(0, v - r) : v + r + 1, max(0, u - r) : u + r + 1].min()
                if np.isfinite(front):
                    out[i] = max(0.0, kp_z[i] - front)
        return out

    # -------------------------------------------------------------------------------------- the frame
    def process(
        self,
        rgb: NDArray[np.uint8],
        depth_m: NDArray[np.float32],
        stamp_ns: int,
        detection: PoseDetection | None | bool = False,
        robot_poses: NDArray[np.float64] | None = None,
        robot_dt: float = 0.0,
    ) -> HumanEstimate:
        """Run one frame (see the module docstring). ``detection``: a network result computed elsewhere
        (None = no person), or False to run the network here. ``robot_poses``: (S, 4, 4) ``T_world_shape`` of
        the robot near the frame's stamp, ``robot_dt`` (s) the stamp difference between the two (None:
        unknown, the robot's pixels are then foreground); with a
        :class:`DepthScene` the frame's depth is explained (``est.scene``: the person's foreground points and
        unknown occupancy) and a keypoint on the robot's pixels is hidden by the robot (it gets no depth).

        The result's ``withheld`` says why it must not go out as a person's mesh, or "nobody here" (the
        separation monitor takes an empty mesh as safe), so that the monitor's human data goes stale and it
        stops instead: a person detected but not placed (status ``lost``: no usable depth on the body); a
        tracked person who vanished inside the image (hidden, or missed by the network, beyond ``max_gap``;
        last placed clear of the image border, so not seen leaving); in skeleton mode, any person in view (a
        skeleton has no volume to measure a distance to). The ``mesh_recovery`` node and ``rgbd-ssm
        evaluate`` both apply it."""
        t0 = time.perf_counter()
        det = self.network.detect(rgb) if detection is False else detection
        t_net = (time.perf_counter() - t0) * 1e3
        seg, t_scene = None, 0.0
        if self.scene is not None:
            t1 = time.perf_counter()
            mask = det.mask > self.cfg.mask_threshold if det is not None and det.mask is not None else None
            seg = self.scene.segment(depth_m, robot_poses, mask, robot_dt)
            t_scene = (time.perf_counter() - t1) * 1e3
        est = self.process_person(depth_m, stamp_ns, det, seg)
        est.timings_ms["network"] = t_net
        est.timings_ms["total"] = est.timings_ms.get("total", 0.0) + t_net
        if seg is not None:
            t1 = time.perf_counter()
            est.scene = self._explained_by_mesh(seg, est.vertices)
            t_seg = t_scene + (time.perf_counter() - t1) * 1e3
            est.timings_ms["scene"] = est.timings_ms.get("scene", 0.0) + t_seg
            est.timings_ms["total"] += t_seg
        if est.scene is not None:
            self._estimate_girth(est, est.scene.person_points, est.scene.person_rays)
        est.withheld = self._unaccounted(est)
        return est

    def process_person(
        self,
        depth_m: NDArray[np.float32],
        stamp_ns: int,
        det: PoseDetection | None,
        seg: SceneSegmentation | None,
    ) -> HumanEstimate:
        """This person's part of a frame, given the network's detection (None: not detected) and the frame's
        segmentation (None: no depth scene): refutation of a new detection, depth, fit, filters, and the mesh's
        surface support. ``est.scene``, the girth and ``est.withheld`` are the caller's (:meth:`process` for
        one person, ``core.multi_recovery`` for several)."""
        self._seg = seg
        refuted = self._refuted(det)
        est = self._process(depth_m, stamp_ns, None if refuted else det)
        est.refuted = refuted
        if seg is not None and est.vertices is not None:
            assert self.scene is not None
            t1 = time.perf_counter()
            est.support = self.scene.surface_support(seg, est.vertices, self.cfg.support_tolerance)
            est.timings_ms["scene"] = (time.perf_counter() - t1) * 1e3
            est.timings_ms["total"] = est.timings_ms.get("total", 0.0) + est.timings_ms["scene"]
        return est

    def _set_phenotype(self, ph: Phenotype) -> None:
        if ph != self.phenotype:
            self.phenotype = ph
            self.__dict__.pop("_lengths", None)  # the segment lengths are the body's

    def _estimate_girth(self, est: HumanEstimate, points: NDArray[np.float64], rays: NDArray[np.float64]) -> None:
        """One observation of the body's girth from this frame's measured points of this person (N, 3) world
        and their viewing rays (N, 3) (a tracked frame with the depth scene), and the change of body it asks
        for, which the next frame uses."""
        if self.girth is None or est.status != "tracked" or est.vertices is None:
            return
        t = time.perf_counter()
        self.girth.observe(est.vertices, points, rays)
        ph = self.girth.update(float(self.kf_shape.position[0]))
        if ph is not None:
            self._set_phenotype(ph)
        est.timings_ms["girth"] = (time.perf_counter() - t) * 1e3
        est.timings_ms["total"] = est.timings_ms.get("total", 0.0) + est.timings_ms["girth"]

    def _refuted(self, det: PoseDetection | None) -> bool:
        """A new detection the frame's depth refutes (``refute_min_keypoints``; needs the depth scene)."""
        if det is None or self._seg is None or self.kf_pos.initialized:
            return False
        return refuted_by_depth(det, self._seg, self.cfg)

    def _explained_by_mesh(self, seg: SceneSegmentation, vertices: NDArray[np.float64] | None) -> SceneSegmentation:
        """The fitted mesh and the measured clouds (:func:`explain_by_meshes` for this one person, id 0)."""
        learned = self.scene is not None and self.scene.background.learned
        meshes = [] if vertices is None else [(0, vertices)]
        return explain_by_meshes(seg, meshes, learned, self.cfg.mesh_explains, self.cfg.mesh_gate)

    def _unaccounted(self, est: HumanEstimate) -> str:
        """The rule of :meth:`process`'s docstring ("" = the estimate may go out)."""
        if est.vertices is not None and self.cfg.mode == "mesh":
            self._last_inside = self._inside(est.vertices)
            return ""
        if self.cfg.mode == "skeleton" and est.keypoints is not None:
            ok = est.keypoint_valid if est.keypoint_valid is not None else np.ones(len(est.keypoints), bool)
            self._last_inside = self._inside(est.keypoints[ok]) if ok.any() else True
            return "skeleton mode: a person is in view, but a skeleton has no volume to measure a distance to"
        if est.status == "lost":
            return "a person is in view but cannot be placed (no usable depth on the body)"
        if self._last_inside:
            return "the person was lost inside the image (hidden or missed), not seen leaving it"
        return ""

    def _inside(self, points_world: NDArray[np.float64]) -> bool:
        """(N, 3) world points all in front of the camera and inside the image, off its border margin."""
        T, cam = self.T_world_camera, self.camera
        Pc = (points_world - T[:3, 3]) @ T[:3, :3]
        if not (Pc[:, 2] > 0.05).all():
            return False
        m = BORDER_FRACTION * cam.width
        uv = cam.project(Pc)
        u, v = uv[:, 0], uv[:, 1]
        return bool(((u >= m) & (u <= cam.width - 1 - m) & (v >= m) & (v <= cam.height - 1 - m)).all())

    def _process(self, depth_m: NDArray[np.float32], stamp_ns: int, det: PoseDetection | None) -> HumanEstimate:
        """The frame after the network (``process`` ran it): depth, fit, filters."""
        c = self.cfg
        timings: dict[str, float] = {}
        t0 = time.perf_counter()
        dt = 0.0 if self._last_ns is None else max(0.0, (stamp_ns - self._last_ns) * 1e-9)
        if self._last_ns is not None and stamp_ns < self._last_ns:
            self.reset()  # the clock went back (a bag loop): start over
            dt = 0.0
        self._last_ns = stamp_ns
        for kf in (self.kf_pos, self.kf_pose, self.kf_shape):
            kf.predict(dt)
        if det is None:
            return self._coast(stamp_ns, timings, "no_person")
        t1 = time.perf_counter()
        mask = det.mask > c.mask_threshold if det.mask is not None else None
        uv = det.keypoints_2d[self._bp_fit]
        vis = det.visibility[self._bp_fit] >= c.min_visibility
        if self._seg is not None:  # a keypoint on the robot's pixels measures the robot: hidden by it
            vis &= ~self._seg.keypoint_on_robot(uv)
        kd_all = sample_keypoint_depth(depth_m, uv, self.camera, mask, c.window, c.depth_range)
        kd = replace(
            kd_all,
            valid=kd_all.valid & vis,
            depth=np.where(vis, kd_all.depth, np.nan),
            points=np.where(vis[:, None], kd_all.points, np.nan),
        )
        timings["depth"] = (time.perf_counter() - t1) * 1e3
        T = self.T_world_camera
        if c.mode == "skeleton":
            kp = np.full((len(COCO_KEYPOINTS), 3), np.nan)
            kp[self._idx_fit] = kd.points @ T[:3, :3].T + T[:3, 3]
            valid = np.zeros(len(COCO_KEYPOINTS), bool)
            valid[self._idx_fit] = kd.valid
            hips = kp[[COCO_KEYPOINTS.index("left_hip"), COCO_KEYPOINTS.index("right_hip")]]
            hips = hips[np.isfinite(hips).all(axis=1)]
            pelvis = hips.mean(axis=0) if len(hips) else np.full(3, np.nan)  # NaN: neither hip has depth
            timings["total"] = (time.perf_counter() - t0) * 1e3
            return HumanEstimate(
                stamp_ns,
                "tracked",
                None,
                kp,
                valid,
                pelvis,
                None,
                float("nan"),
                int(kd.valid.sum()),
                float("nan"),
                timings,
            )
        t2 = time.perf_counter()
        lifted = self._lifted_landmarks(det, kd.depth, kd.valid) if c.lift_2d else None
        observed = self._observed_landmarks(det)
        if lifted is not None and c.occlusion_margin > 0:
            # a keypoint whose measured depth is well in front of where the body puts it is hidden behind
            # something (the torso for the far-side limbs, the robot): its depth measures the occluder
            hidden = kd.valid & (kd.depth < lifted[self._bp_fit, 2] - c.occlusion_margin)
            # landmarks too faint to fit still say where an occluder is
            foreign = kd_all.valid & (kd_all.depth < lifted[self._bp_fit, 2] - c.foreign_margin)
            observed[np.asarray(self._bp_fit)[foreign]] = False
            if hidden.any():
                kd = replace(
                    kd,
                    valid=kd.valid & ~hidden,
                    depth=np.where(hidden, np.nan, kd.depth),
                    points=np.where(hidden[:, None], np.nan, kd.points),
                )
                lifted = self._lifted_landmarks(det, kd.depth, kd.valid)
        pose_meas = self._pose_vector(det, lifted)
        r_scale = None
        if c.unseen_limb_prior:
            r_scale = self._unseen_prior(pose_meas, observed)
            if self.kf_pose.x is not None:  # an unseen limb does not keep swinging
                unseen = np.flatnonzero(r_scale > 1.0)
                self.kf_pose.x[self.kf_pose.n + unseen] = 0.0
        self.kf_pose.update(pose_meas, r_scale=r_scale)
        pose_vec = self.kf_pose.position
        model = self._posed_model(pose_vec)
        timings["fit"] = (time.perf_counter() - t2) * 1e3
        t3 = time.perf_counter()
        m_kp = model["keypoints"][self._idx_fit]
        meas = kd.points.copy()
        try:
            a = align_scale_translation(m_kp, meas, kd.valid)
            if c.surface_correction:
                off = self._surface_offsets(m_kp, model["vertices"], a.scale, a.translation, uv)
                z = kd.depth + off
                meas = np.where(kd.valid[:, None], self.camera.back_project(uv, np.nan_to_num(z, nan=1.0)), np.nan)
                a = align_scale_translation(m_kp, meas, kd.valid)
        except AlignmentError:
            # too few joints with depth: place the body from its 2D keypoints with the filtered scale, only
            # while its position is tracked from depth (a dropout); a person whose position was never, or not
            # since a gap, measured (a revived track keeps its shape, not its position) is not placed by a guess
            timings["align"] = (time.perf_counter() - t3) * 1e3
            if self.kf_shape.initialized and self.kf_pos.initialized:
                cam = self.camera
                t2d = translation_from_2d(
                    m_kp, uv, vis, cam.fx, cam.fy, cam.cx, cam.cy, float(self.kf_shape.position[0])
                )
                if t2d is not None:
                    self.kf_pos.update(t2d, r_scale=c.r_2d_scale)
                    est = self._output(stamp_ns, model, "tracked_2d", timings)
                    timings["total"] = (time.perf_counter() - t0) * 1e3
                    return est
            return self._coast(stamp_ns, timings, "predicted", model)
        r_pos = self.position_noise_scale(a.rms)
        if r_pos is None:  # the model and the depth disagree: do not trust this fit
            timings["align"] = (time.perf_counter() - t3) * 1e3
            return self._coast(stamp_ns, timings, "predicted", model)
        if r_pos == 1.0:  # a close fit measures the scale too; a loose one leaves it to the filter
            self.kf_shape.update([a.scale])
        s = float(self.kf_shape.position[0])
        # translation measured with the filtered scale: t = mean(x - s m) over the inliers
        t_meas = np.mean(meas[a.inliers] - s * m_kp[a.inliers], axis=0)
        self.kf_pos.update(t_meas, r_scale=r_pos)
        timings["align"] = (time.perf_counter() - t3) * 1e3
        for step in ("fit", "snap") if c.depth_fit and not c.depth_fit_after_snap else ("snap", "fit"):
            if step == "snap" and (c.snap_hands or c.snap_feet):
                t4 = time.perf_counter()
                snapped = self._snapped_pose(pose_vec, model, meas, kd.valid, observed)
                if snapped is not None:
                    pose_vec = snapped
                    model = self._posed_model(snapped)
                timings["hands"] = (time.perf_counter() - t4) * 1e3
            if step == "fit" and c.depth_fit:
                t5 = time.perf_counter()
                model, fitted = self._depth_fit(model, pose_vec, depth_m, mask)
                if fitted is not None:
                    if c.depth_fit_feedback and self.kf_pose.x is not None:
                        limbs = slice(3, 3 + 3 * len(SEGMENTS))
                        self.kf_pose.x[limbs] = fitted[limbs]
                    pose_vec = fitted
                timings["depth_fit"] = (time.perf_counter() - t5) * 1e3
        est = self._output(stamp_ns, model, "tracked", timings)
        est.valid_depth_joints = int(kd.valid.sum())
        est.fit_residual = a.rms
        timings["total"] = (time.perf_counter() - t0) * 1e3
        return est

    def position_noise_scale(self, rms: float) -> float | None:
        """How much a fit of inlier RMS ``rms`` (m) is trusted to place the person: 1 (the position noise
        ``r_position`` as it is) up to ``max_fit_residual``; ``(rms / max_fit_residual)^2`` up to
        ``soft_fit_residual`` once the scale is established (a loose fit still measures where the body is, so
        the track's velocity stays measured); None above (the frame coasts)."""
        c = self.cfg
        if rms <= c.max_fit_residual:
            return 1.0
        if rms <= c.soft_fit_residual and self.kf_shape.initialized:
            return (rms / c.max_fit_residual) ** 2
        return None

    def _coast(
        self, stamp_ns: int, timings: dict[str, float], why: str, model: dict[str, NDArray[np.float64]] | None = None
    ) -> HumanEstimate:
        """No usable measurement: keep predicting within ``max_gap``, else drop the person."""
        if not self.kf_pos.initialized or self.kf_pos.age > self.cfg.max_gap or self.cfg.mode == "skeleton":
            if self.kf_pos.initialized and self.kf_pos.age > self.cfg.max_gap:
                self.reset()
            return HumanEstimate(stamp_ns, "lost" if why == "predicted" else why, timings_ms=timings)
        if self.kf_pose.x is not None:  # limbs do not keep swinging while unseen: hold the last pose
            self.kf_pose.x[self.kf_pose.n :] = 0.0
        if model is None:
            model = self._posed_model(self.kf_pose.position)
        return self._output(stamp_ns, model, "predicted", timings)

    def _output(
        self, stamp_ns: int, model: dict[str, NDArray[np.float64]], status: str, timings: dict[str, float]
    ) -> HumanEstimate:
        s = float(self.kf_shape.position[0])
        t = self.kf_pos.position
        T = self.T_world_camera
        V = (s * model["vertices"] + t) @ T[:3, :3].T + T[:3, 3]
        kp = (s * model["keypoints"] + t) @ T[:3, :3].T + T[:3, 3]
        pelvis = (s * model["joints"][0] + t) @ T[:3, :3].T + T[:3, 3]
        trusted = float(self.kf_pos.velocity_std.max()) <= self.cfg.velocity_trust_std
        vel = T[:3, :3] @ self.kf_pos.velocity if trusted else None
        return HumanEstimate(stamp_ns, status, V, kp, np.ones(len(kp), bool), pelvis, vel, s, timings_ms=timings)

    def shape_state(self) -> tuple[NDArray[np.float64], NDArray[np.float64], Phenotype]:
        """The body's shape as estimated so far: the scale filter's state (x, P) and the phenotype (a copy, to
        be given back by :meth:`restore_shape`)."""
        assert self.kf_shape.x is not None and self.kf_shape.P is not None
        return self.kf_shape.x.copy(), self.kf_shape.P.copy(), self.phenotype

    def restore_shape(self, state: tuple[NDArray[np.float64], NDArray[np.float64], Phenotype]) -> None:
        """Start from a shape of :meth:`shape_state` (the same person, re-identified after a gap)."""
        x, P, ph = state
        self.kf_shape.x, self.kf_shape.P, self.kf_shape.age = x.copy(), P.copy(), 0.0
        self._set_phenotype(ph)

    def reset(self) -> None:
        for kf in (self.kf_pos, self.kf_pose, self.kf_shape):
            kf.reset()
        if self.girth is not None:
            self.girth.reset()
            self._set_phenotype(self.cfg.phenotype)
        self._last_ns = None
