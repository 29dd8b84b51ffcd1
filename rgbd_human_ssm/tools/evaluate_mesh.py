# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Accuracy of mesh recovery on a bag with ground truth: the mesh method and the skeleton baseline.

Both methods see the same BlazePose result per frame. Errors are in world, metres:
MPJPE over the 17 COCO body keypoints (Anny's regressor on the true mesh is the truth); hands = the two wrists;
feet = the two ankles;
V2V = per-vertex distance to the true mesh (same topology); pelvis = the root joint (the skeleton's: the
mean of its depth-lifted hips, which lie on the surface, one if the other has no depth). Frames count when the person
is in view (half of the body inside the image, :meth:`Evaluation.rows`) and are split by the truth's
``visible_fraction`` (occluded: below 0.9).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from ..core.body_model import AnnyBody
from ..core.contracts import COCO_KEYPOINTS
from ..core.mesh_recovery import HumanEstimate, MeshRecovery, MeshRecoveryConfig
from ..core.pose_network import BlazePose
from .bag_frames import load_frames
from .bag_io import BagError, read_calibration

BODY17 = list(range(17))
HANDS = [COCO_KEYPOINTS.index("left_wrist"), COCO_KEYPOINTS.index("right_wrist")]
FEET = [COCO_KEYPOINTS.index("left_ankle"), COCO_KEYPOINTS.index("right_ankle")]


@dataclass
class MethodErrors:
    """Per-frame arrays: joint errors (F, 17) m (NaN = not estimated), v2v (F,), pelvis (F,)."""

    joints: list[NDArray[np.float64]] = field(default_factory=list)
    v2v: list[float] = field(default_factory=list)
    pelvis: list[float] = field(default_factory=list)
    pelvis_xyz: list[NDArray[np.float64]] = field(default_factory=list)
    right_wrist_depth: list[float] = field(default_factory=list)
    ms: list[float] = field(default_factory=list)

    def summary(self, rows: NDArray[np.bool_] | None = None) -> dict[str, float]:
        J = np.array(self.joints)
        if rows is not None:
            J = J[rows]
        flat = J[np.isfinite(J)]
        hands = J[:, HANDS]
        hands = hands[np.isfinite(hands)]
        feet = J[:, FEET]
        feet = feet[np.isfinite(feet)]
        out = {
            "mpjpe_median": _pct(flat, 50),
            "mpjpe_p95": _pct(flat, 95),
            "hands_median": _pct(hands, 50),
            "hands_p95": _pct(hands, 95),
            "feet_median": _pct(feet, 50),
            "feet_p95": _pct(feet, 95),
            "joint_coverage": float(np.isfinite(J).mean()) if J.size else 0.0,
        }
        if self.pelvis:
            p = np.array(self.pelvis) if rows is None else np.array(self.pelvis)[rows]
            out |= {"pelvis_median": _pct(p[np.isfinite(p)], 50), "pelvis_p95": _pct(p[np.isfinite(p)], 95)}
        if self.v2v:
            v = np.array(self.v2v) if rows is None else np.array(self.v2v)[rows]
            out |= {"v2v_median": _pct(v[np.isfinite(v)], 50), "v2v_p95": _pct(v[np.isfinite(v)], 95)}
        return out


def _pct(a: NDArray[np.float64], q: float) -> float:
    return float(np.percentile(a, q)) if a.size else float("nan")


@dataclass
class Evaluation:
    frames: int
    stamps_s: list[float]
    visible: NDArray[np.float64]
    mesh: MethodErrors
    skeleton: MethodErrors
    truth_pelvis: list[NDArray[np.float64]]
    truth_right_wrist_depth: list[float]
    in_view: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))

    def rows(self, occluded: bool | None = None, min_in_view: float = 0.5) -> NDArray[np.bool_]:
        """Frames with the person in view (at least ``min_in_view`` of the body inside the image); with
        ``occluded`` True/False only those below / at or above 0.9 visible."""
        r = self.in_view >= min_in_view
        if occluded is not None:
            r &= (self.visible < 0.9) if occluded else (self.visible >= 0.9)
        return r


def record_frame(
    ev: Evaluation,
    est_mesh: HumanEstimate,
    est_skel: HumanEstimate,
    truth: dict,
    stamp_ns: int,
    T_world_camera: NDArray[np.float64],
    vis: list[float],
    in_view: list[float],
    with_v2v: bool,
) -> None:
    """Add one frame's errors of both methods against ``truth`` (``keypoints`` and optionally ``pelvis``,
    ``mesh``, ``separation``) to ``ev``; ``vis`` / ``in_view`` collect the truth's view fractions."""
    T = T_world_camera
    R_cw = T[:3, :3].T
    rw = COCO_KEYPOINTS.index("right_wrist")
    for est, errs in ((est_mesh, ev.mesh), (est_skel, ev.skeleton)):
        errs.ms.append(est.timings_ms.get("total", float("nan")) - est.timings_ms.get("network", 0.0))
        je = np.full(17, np.nan)
        if est.keypoints is not None:
            je = np.linalg.norm(est.keypoints[:17] - truth["keypoints"][:17], axis=1)
            if est.keypoint_valid is not None:
                je[~est.keypoint_valid[:17]] = np.nan
        errs.joints.append(je)
        errs.right_wrist_depth.append(
            float(((est.keypoints[rw] - T[:3, 3]) @ R_cw.T)[2])
            if est.keypoints is not None and np.isfinite(est.keypoints[rw]).all()
            else float("nan")
        )
        if with_v2v and est is est_mesh:
            errs.v2v.append(
                float(np.mean(np.linalg.norm(est.vertices - truth["mesh"], axis=1)))
                if est.vertices is not None and "mesh" in truth
                else float("nan")
            )
        errs.pelvis.append(
            float(np.linalg.norm(est.pelvis - truth["pelvis"]))
            if est.pelvis is not None and "pelvis" in truth
            else float("nan")
        )
        errs.pelvis_xyz.append(est.pelvis if est.pelvis is not None else np.full(3, np.nan))
    ev.truth_pelvis.append(truth.get("pelvis", np.full(3, np.nan)))
    ev.truth_right_wrist_depth.append(float(((truth["keypoints"][rw] - T[:3, 3]) @ R_cw.T)[2]))
    ev.stamps_s.append(stamp_ns * 1e-9)
    sep = truth.get("separation", {})
    vis.append(float(sep.get("visible_fraction", 1.0)))
    in_view.append(float(sep.get("in_view_fraction", 1.0)))
    ev.frames += 1


def evaluate_bag(
    bag: str | Path,
    body: AnnyBody | None = None,
    config: MeshRecoveryConfig | None = None,
    max_frames: int | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> Evaluation:
    """Run both methods over ``bag`` (colour, depth, camera_info, ground truth) and collect their errors;
    ``progress(done, total)`` after each frame."""
    calib = read_calibration(bag)
    if calib is None:
        raise BagError(f"{bag}: no calibration.yaml")
    T = calib.T_world_camera
    cam, by_stamp = load_frames(bag, ["rgb", "depth", "keypoints", "mesh", "pelvis", "separation"])
    body = body or AnnyBody()
    cfg = config or MeshRecoveryConfig()
    net = BlazePose(tracking=True)
    mesh_m = MeshRecovery(cam, T, net, body, cfg)
    skel_m = MeshRecovery(cam, T, net, body, MeshRecoveryConfig(**{**cfg.__dict__, "mode": "skeleton"}))
    ev = Evaluation(0, [], np.zeros(0), MethodErrors(), MethodErrors(), [], [])
    vis: list[float] = []
    in_view: list[float] = []
    stamps = [st for st in sorted(by_stamp) if {"rgb", "depth", "keypoints"} <= set(by_stamp[st])]
    total = min(len(stamps), max_frames) if max_frames is not None else len(stamps)
    for st in stamps:
        d = by_stamp[st]
        det = net.detect(d["rgb"])
        est_mesh = mesh_m.process(d["rgb"], d["depth"], st, det)
        est_skel = skel_m.process(d["rgb"], d["depth"], st, det)
        record_frame(ev, est_mesh, est_skel, d, st, T, vis, in_view, with_v2v=True)
        if progress is not None:
            progress(ev.frames, total)
        if max_frames is not None and ev.frames >= max_frames:
            break
    net.close()
    ev.visible = np.array(vis)
    ev.in_view = np.array(in_view)
    return ev
