# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Limb refinement against the measured depth surface (ROS-free): model-to-depth ICP per limb segment.

The keypoint fit places the body and points each limb along its 2D landmarks, with a depth that comes from the
network's relative depth (or, when both ends agree, from two depth samples). The image-plane geometry is then
good (the 2D landmarks are accurate) but a reaching or swinging limb can be wrong in depth. Here each limb is
rotated about its proximal joint so that its visible surface meets the measured depth:

1. **Visibility (the z-buffer).** The model's vertices are splatted into a z-buffer of ``cell`` px cells; a
   vertex within ``visible_tolerance`` of its cell's front is visible (the camera sees the front surface only).
2. **Projective correspondences.** A visible vertex ``m`` of the segment's parts, at pixel ``q``, corresponds
   to the measured point on its own ray at the measured depth ``z(q)``: ``p = m z(q) / m_z`` (where ``q`` is
   a person pixel with a valid depth). Pairs farther apart than the gate are dropped (another body part, the
   background); the gate shrinks over the iterations from ``gate`` to ``gate_final``.
3. **Rotation about the pivot** (Kabsch with the pivot fixed: the SVD of the cross-covariance of ``m - j``
   and ``p - j``), its twist about the segment's axis removed (a swing: the surface of a limb does not
   determine its twist, and the pose has none), capped at ``max_angle_deg`` per frame; re-associate and
   repeat ``iterations`` times. A segment keeps its fit only if it lowers the mean truncated quadratic (at
   ``gate_final``) of its correspondences (re-associated after the fit); optionally (``distal_points``) it is
   refined at all only with enough correspondences on its far half (a limb seen only near its joint).
4. **Hierarchy.** Per chain, the whole limb about its root first (upper arm + forearm + hand about the
   shoulder, fitted to the upper arm's own surface, or to the whole limb's when the upper arm has too few
   correspondences; thigh + shin + foot about the hip likewise), then its distal segment about the (moved)
   middle joint (forearm + hand about the elbow; shin + foot about the knee).

The result is one rotation per segment (camera frame, the total one applied to that segment, so the caller
rotates the segment's direction by it). Frames: the camera's optical frame (x right, y down, z forward);
metres; pixels of the full-resolution image.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from .camera import CameraIntrinsics
from .contracts import BODY_PARTS

__all__ = ["CHAINS", "DepthFitConfig", "LimbFit", "SegmentSpec", "fit_rotation_about", "refine_limbs"]


@dataclass(frozen=True)
class SegmentSpec:
    """One refined segment: ``name`` (the key of the result), the joint it turns about (``pivot``, a key of
    the caller's joint table), the body parts it moves, and the parts whose correspondences fit it (``fit``;
    empty = all it moves; with too few of them, all it moves). With ``end`` (the joint at the segment's far
    end) the turn is a swing only: its twist about the segment's axis (which a cylinder's surface does not
    determine) is removed."""

    name: str
    pivot: str
    parts: tuple[str, ...]
    fit: tuple[str, ...] = ()
    end: str = ""


def _chain(side: str, limb: str) -> tuple[SegmentSpec, SegmentSpec]:
    if limb == "arm":
        up, fore, hand = f"upper_arm_{side}", f"forearm_{side}", f"hand_{side}"
        return (
            SegmentSpec(f"upper_arm_{side}", f"{side}_shoulder", (up, fore, hand), (up,), f"{side}_elbow"),
            SegmentSpec(f"forearm_{side}", f"{side}_elbow", (fore, hand), (), f"{side}_wrist"),
        )
    thigh, shin, foot = f"thigh_{side}", f"shin_{side}", f"foot_{side}"
    return (
        SegmentSpec(f"thigh_{side}", f"{side}_hip", (thigh, shin, foot), (thigh,), f"{side}_knee"),
        SegmentSpec(f"shin_{side}", f"{side}_knee", (shin, foot), (), f"{side}_ankle"),
    )


#: The four limbs, each proximal segment first (the distal one turns about the moved middle joint).
CHAINS: tuple[tuple[SegmentSpec, SegmentSpec], ...] = tuple(
    _chain(side, limb) for limb in ("arm", "leg") for side in ("left", "right")
)


@dataclass(frozen=True)
class DepthFitConfig:
    """Parameters (m, px, degrees)."""

    iterations: int = 3  # re-associations per segment
    gate: float = 0.15  # m, the first iteration's largest model-to-measurement distance
    gate_final: float = 0.05  # m, the last iteration's
    visible_tolerance: float = 0.03  # m behind its cell's front surface a vertex still counts as visible
    cell: int = 2  # px, the z-buffer cell
    min_points: int = 15  # correspondences a segment needs to be refined
    max_angle_deg: float = 20.0  # largest rotation of one segment in one frame
    # correspondences a segment with an ``end`` needs on its distal half (beyond half its length from the
    # pivot), so that a limb seen only near its joint (the hand hidden) is not swung by its proximal surface;
    # 0 = no such condition (the default: measured no better, see MeshRecoveryConfig.depth_fit_distal_points)
    distal_points: int = 0

    def __post_init__(self) -> None:
        if self.iterations < 1 or self.cell < 1 or self.min_points < 3:
            raise ValueError("iterations and cell must be >= 1, min_points >= 3")
        if not 0 < self.gate_final <= self.gate:
            raise ValueError("need 0 < gate_final <= gate")


@dataclass
class LimbFit:
    """The result: ``rotations`` {segment name: (3, 3)} the total rotation of each refined segment about its
    (original) pivot, camera frame (identity for a segment left alone); ``vertices`` (V, 3) the refined
    vertices, camera frame; per segment the correspondences used (``points``) and their RMS before and after
    (the root of the truncated quadratic of :func:`refine_limbs`, m; NaN without enough pairs)."""

    rotations: dict[str, NDArray[np.float64]]
    vertices: NDArray[np.float64]
    points: dict[str, int] = field(default_factory=dict)
    rms_before: dict[str, float] = field(default_factory=dict)
    rms_after: dict[str, float] = field(default_factory=dict)


def fit_rotation_about(
    pivot: NDArray[np.float64], model: NDArray[np.float64], measured: NDArray[np.float64]
) -> NDArray[np.float64]:
    """(3, 3) the proper rotation R minimising sum ||R (m - j) + j - p||² over the pairs (``model`` (N, 3),
    ``measured`` (N, 3)) about the fixed point ``pivot`` j (3,): Kabsch on the pivot-centred pairs."""
    a = model - pivot
    b = measured - pivot
    R, _ = Rotation.align_vectors(b, a)
    return np.asarray(R.as_matrix(), dtype=np.float64)


def _cap(R: NDArray[np.float64], max_angle: float) -> NDArray[np.float64]:
    """R with its angle limited to ``max_angle`` (rad) about the same axis."""
    rv = Rotation.from_matrix(R).as_rotvec()
    ang = float(np.linalg.norm(rv))
    if ang <= max_angle:
        return R
    return np.asarray(Rotation.from_rotvec(rv * (max_angle / ang)).as_matrix(), dtype=np.float64)


def _swing(R: NDArray[np.float64], axis: NDArray[np.float64]) -> NDArray[np.float64]:
    """The swing part of R about the unit ``axis`` (3,): the smallest rotation taking ``axis`` to ``R axis``
    (R without its twist about ``axis``)."""
    b = R @ axis
    v = np.cross(axis, b)
    sv = float(np.linalg.norm(v))
    if sv < 1e-12:
        return np.eye(3)
    return np.asarray(Rotation.from_rotvec(v / sv * np.arctan2(sv, float(axis @ b))).as_matrix(), dtype=np.float64)


def _zbuffer(
    cells: NDArray[np.int64], z: NDArray[np.float64], n_cells: int, base: NDArray[np.float64] | None = None
) -> NDArray[np.float64]:
    """(n_cells,) nearest depth per cell of the points with flat cell index ``cells`` (-1 = outside)."""
    zb = np.full(n_cells, np.inf) if base is None else base.copy()
    ok = cells >= 0
    np.minimum.at(zb, cells[ok], z[ok])
    return zb


class _Projector:
    """Pixels, z-buffer cells and measured depth of camera-frame points."""

    def __init__(
        self, camera: CameraIntrinsics, depth: NDArray[np.floating], valid: NDArray[np.bool_], cell: int
    ) -> None:
        self.cam = camera
        self.depth = np.where(valid & np.isfinite(depth) & (depth > 0), depth, np.nan).astype(np.float64)
        self.cell = cell
        self.cw = -(-camera.width // cell)
        self.n_cells = self.cw * -(-camera.height // cell)

    def project(self, P: NDArray[np.float64]) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.float64]]:
        """For points (N, 3): flat z-buffer cell (-1 outside or behind), flat pixel (-1 likewise), and the
        measured depth at the pixel (NaN: none, or not the person's)."""
        cam = self.cam
        z = P[:, 2]
        front = z > 1e-3
        uv = np.full((len(P), 2), -1.0)
        uv[front] = cam.project(P[front])
        pu = np.rint(uv[:, 0]).astype(np.int64)
        pv = np.rint(uv[:, 1]).astype(np.int64)
        ok = front & (pu >= 0) & (pu < cam.width) & (pv >= 0) & (pv < cam.height)
        cells = np.where(ok, (pv // self.cell) * self.cw + pu // self.cell, -1)
        pix = np.where(ok, pv * cam.width + pu, -1)
        zm = np.full(len(P), np.nan)
        zm[ok] = self.depth.ravel()[pix[ok]]
        return cells, pix, zm


def refine_limbs(
    vertices: NDArray[np.float64],
    part_of_vertex: NDArray[np.integer],
    joints: Mapping[str, NDArray[np.float64]],
    depth: NDArray[np.floating],
    valid: NDArray[np.bool_],
    camera: CameraIntrinsics,
    config: DepthFitConfig | None = None,
    chains: Sequence[Sequence[SegmentSpec]] = CHAINS,
) -> LimbFit:
    """Rotate each limb segment about its pivot to fit the measured surface (see the module docstring).

    Args:
        vertices: (V, 3) the placed model's vertices, camera frame, m.
        part_of_vertex: (V,) index into :data:`BODY_PARTS` per vertex.
        joints: camera-frame joints (3,) by name, the segments' pivots and ends (``left_shoulder``,
            ``left_elbow``, ``left_wrist``, ``left_hip``, ``left_knee``, ``left_ankle``, ...).
        depth: (H, W) the measured depth of the full-resolution image, m (NaN or 0 = none).
        valid: (H, W) True where a pixel is the person's (the mask, without robot and background).
        camera: the image's intrinsics.
        config: :class:`DepthFitConfig`.
        chains: the segments, per chain proximal first (default :data:`CHAINS`).
    """
    cfg = config or DepthFitConfig()
    proj = _Projector(camera, depth, valid, cfg.cell)
    V = np.array(vertices, dtype=np.float64, copy=True)
    part_id = {p: i for i, p in enumerate(BODY_PARTS)}
    parts = np.asarray(part_of_vertex)
    out = LimbFit({}, V)
    max_angle = np.deg2rad(cfg.max_angle_deg)
    gates = np.geomspace(cfg.gate, cfg.gate_final, cfg.iterations) if cfg.iterations > 1 else np.array([cfg.gate])
    cells_all, _, _ = proj.project(V)
    for chain in chains:
        total = np.eye(3)  # the chain's rotation so far (applied to its distal pivots)
        root = None
        for seg in chain:
            pivot0 = np.asarray(joints[seg.pivot], dtype=np.float64)
            # the pivot after the chain's earlier segments turned (about their own pivot)
            pivot = pivot0 if root is None else root[1] + total @ (pivot0 - root[1])
            moving = np.isin(parts, [part_id[p] for p in seg.parts])
            idx = np.flatnonzero(moving)
            out.rotations[seg.name] = total.copy()
            if idx.size == 0:
                continue
            static = _zbuffer(cells_all[~moving], V[~moving, 2], proj.n_cells)
            M0 = V[idx]
            own = np.isin(parts[idx], [part_id[p] for p in seg.fit]) if seg.fit else np.ones(len(idx), bool)
            axis = None
            if seg.end:
                end0 = np.asarray(joints[seg.end], dtype=np.float64)
                end = end0 if root is None else root[1] + total @ (end0 - root[1])
                n = float(np.linalg.norm(end - pivot))
                axis = (end - pivot) / n if n > 1e-6 else None

            def pairs(
                R: NDArray[np.float64], use: NDArray[np.bool_]
            ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
                """The segment turned by R about the pivot: its visible vertices (of ``use``) with a measured
                depth, their measured points on the same rays, and the distances between them."""
                M = (M0 - pivot) @ R.T + pivot  # noqa: B023 - used within this iteration only
                cells, _, zm = proj.project(M)
                zb = _zbuffer(cells, M[:, 2], proj.n_cells, static)  # noqa: B023
                vis = (cells >= 0) & (M[:, 2] <= zb[np.maximum(cells, 0)] + cfg.visible_tolerance)
                ok = vis & np.isfinite(zm) & use
                Mv = M[ok]
                P = Mv * (zm[ok] / Mv[:, 2])[:, None]
                return Mv, P, np.linalg.norm(P - Mv, axis=1)

            def score(d: NDArray[np.float64]) -> float:
                """Truncated quadratic (gate_final): the mean over the pairs, NaN without enough of them."""
                if int((d < cfg.gate).sum()) < cfg.min_points:
                    return float("nan")
                return float(np.mean(np.minimum(d, cfg.gate_final) ** 2))

            R_seg = np.eye(3)
            Mv, P, d = pairs(R_seg, own)
            if int((d < cfg.gate).sum()) < cfg.min_points and not own.all():
                own = np.ones(len(idx), bool)  # the fitted part is hardly seen: the whole moved limb
                Mv, P, d = pairs(R_seg, own)
            before = score(d)
            if axis is not None and cfg.distal_points > 0:
                half = 0.5 * float(np.linalg.norm(end - pivot))
                if int(((d < cfg.gate) & ((Mv - pivot) @ axis > half)).sum()) < cfg.distal_points:
                    out.points[seg.name] = 0
                    out.rms_before[seg.name] = out.rms_after[seg.name] = float(np.sqrt(before))
                    continue  # the far half is not seen: left alone
            n_used = 0
            for gate in gates:
                keep = d < gate
                if keep.sum() < cfg.min_points:
                    break
                R_step = fit_rotation_about(pivot, Mv[keep], P[keep])
                R_seg = R_step @ R_seg
                R_seg = _cap(R_seg if axis is None else _swing(R_seg, axis), max_angle)
                n_used = int(keep.sum())
                Mv, P, d = pairs(R_seg, own)
            after = score(d) if n_used else float("nan")
            out.points[seg.name] = n_used
            out.rms_before[seg.name] = float(np.sqrt(before))
            out.rms_after[seg.name] = float(np.sqrt(after))
            if not (np.isfinite(after) and np.isfinite(before) and after < before):
                continue  # nothing measured, or no better: left alone
            V[idx] = (M0 - pivot) @ R_seg.T + pivot
            cells_all[idx], _, _ = proj.project(V[idx])
            # rotation about ``pivot`` composed onto the chain's earlier one (directions turn by the product)
            total = R_seg @ total
            out.rotations[seg.name] = total.copy()
            if root is None:
                root = (seg.name, pivot0)
    out.vertices = V
    return out
