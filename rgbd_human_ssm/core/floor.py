# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Floor-plane calibration check (ROS-free): is the camera where ``calibration.yaml`` says it is?

A wrong camera calibration shifts every human-robot distance. The floor is a plane the camera measures and
the calibration predicts: the plane ``z = floor_height`` of ``world`` (0 in the generated scenes:
``simulation/synth.py``'s room floor). Fitting the floor in the camera's own measurements and comparing it
with the floor the calibration predicts tells the camera's height above the floor and its tilt (pitch and
roll) against the calibration's; the camera's yaw and its x, y in ``world`` cannot be seen from a floor.

Frames and units: the camera optical frame (REP 103 optical: x right, y down, z forward; ``camera`` below),
``world`` (z up), ``T_world_camera`` (4, 4) maps camera points to world. Lengths in m, angles in degrees
unless a name says otherwise. A :class:`Plane` is ``n . x = d`` with a unit normal ``n``; planes of the
floor are oriented with ``n`` pointing to the camera's side (up), so the camera's height above the plane is
``-d`` (the camera is at the camera frame's origin).

What measures the floor:

* :func:`floor_from_background`: the depth background of the empty cell (:class:`BackgroundModel`, the
  per-cell median depth over many frames on the analysis grid: people passing through do not count),
  back-projected to camera-frame points. Only the *learned* cells are used (never ``SOURCE_FLOOR``, which
  is the calibration's own floor and would make the check circular). The floor is chosen by the rule of
  :func:`find_floor`: among the planes whose normal is within ``max_normal_angle`` of the calibration's
  world up (walls are out), extracted one after the other by RANSAC, those with at least ``min_fraction``
  of the largest one's inliers (a table top, a shelf, a strip of wall are small) are candidates, and the
  lowest of them (farthest below the camera along its normal) is the floor (a table top is above it).
* :class:`FeetFloor`: people's feet over time (foot keypoints in the camera frame): each still foot's lowest
  keypoint (heel or toe) is a point ``foot_offset`` above the floor; a RANSAC fit once the points cover
  enough of the floor.

:class:`FloorCheck` compares the measured plane with the calibration and flags a disagreement;
:func:`proposed_camera_pose` corrects the calibration (height, pitch and roll; yaw, x and y kept);
:func:`floor_report` / :func:`floor_report_lines` are what a report or ``/diagnostics`` shows.

Tolerances (:class:`FloorCheck`'s defaults, 5 cm and 2 deg): on the generated bags (640x480, the D455-like
depth noise of :class:`StereoDepthNoise`: one frame's floor points lie 1.7 cm RMS from the true floor, the
per-pixel median of 100-140 frames' 1.15 cm, the far floor dominating) the floor fit puts the camera's
height within 0.2 cm and its tilt within 0.06 deg of the truth (``benchmarks/floor_check.py``: 9 bags, 3
scenarios x 3 seeds). The tolerances are half of the errors to catch (10 cm, 5 deg) and 25 (height) and 35
(tilt) times the measured error, a margin for what the generated bags do not have (an uneven floor, a
depth scale error: 1 % of 1.6 m is 1.6 cm).
"""

from __future__ import annotations

import math
from collections.abc import Hashable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .contracts import COCO_KEYPOINTS
from .depth_scene import SOURCE_LEARNED, BackgroundModel

__all__ = [
    "FOOT_KEYPOINTS",
    "FeetFloor",
    "FloorCheck",
    "FloorCheckResult",
    "FloorMonitor",
    "FloorNotFound",
    "Plane",
    "background_points",
    "camera_tilt",
    "find_floor",
    "fit_plane",
    "floor_from_background",
    "floor_report",
    "floor_report_lines",
    "proposed_camera_pose",
    "ransac_plane",
    "up_in_camera",
]

#: Indices into :data:`COCO_KEYPOINTS` (``human/joints``' order) of each foot's floor points: (left, right),
#: each (big toe, small toe, heel).
FOOT_KEYPOINTS: tuple[tuple[int, ...], tuple[int, ...]] = tuple(  # type: ignore[assignment]
    tuple(COCO_KEYPOINTS.index(f"{side}_{p}") for p in ("big_toe", "small_toe", "heel")) for side in ("left", "right")
)


class FloorNotFound(ValueError):
    """No plane that could be the floor in the points (too few points, none near horizontal)."""


# ---------------------------------------------------------------------------------------------- planes


@dataclass(frozen=True)
class Plane:
    """The plane ``normal . x = offset`` (a unit normal, m), in the frame of the points it was fitted to.

    Attributes:
        normal: (3,) unit normal.
        offset: d of ``n . x = d``, m (the signed distance of the frame's origin is ``-d``).
        inliers: points the fit used (all of them for :func:`fit_plane`).
        rms: RMS distance of those points from the plane, m.
    """

    normal: NDArray[np.float64]
    offset: float
    inliers: int = 0
    rms: float = 0.0

    def __post_init__(self) -> None:
        n = np.asarray(self.normal, dtype=np.float64).reshape(3)
        norm = float(np.linalg.norm(n))
        if not (math.isfinite(norm) and norm > 1e-12) or not math.isfinite(self.offset):
            raise ValueError(f"a plane needs a finite non-zero normal and offset, got {n.tolist()}, {self.offset}")
        object.__setattr__(self, "normal", n / norm)
        object.__setattr__(self, "offset", float(self.offset) / norm)

    def distance(self, points: ArrayLike) -> NDArray[np.float64]:
        """(N,) signed distances (m) of ``points`` (N, 3) from the plane, positive on the normal's side."""
        return np.asarray(points, dtype=np.float64).reshape(-1, 3) @ self.normal - self.offset

    def oriented(self, toward: ArrayLike) -> Plane:
        """The same plane with the normal turned to the side of the point ``toward`` (3,) (unchanged if on it)."""
        if float(np.dot(self.normal, np.asarray(toward, dtype=np.float64)) - self.offset) < 0.0:
            return Plane(-self.normal, -self.offset, self.inliers, self.rms)
        return self

    def transformed(self, T: ArrayLike) -> Plane:
        """The plane in another frame: ``T`` (4, 4) maps this frame's points to that frame's."""
        T = np.asarray(T, dtype=np.float64)
        n = T[:3, :3] @ self.normal
        return Plane(n, self.offset + float(n @ T[:3, 3]), self.inliers, self.rms)

    def angle_to(self, direction: ArrayLike) -> float:
        """Angle (deg, 0..180) between the normal and ``direction`` (3,)."""
        v = np.asarray(direction, dtype=np.float64)
        c = float(self.normal @ v) / max(float(np.linalg.norm(v)), 1e-300)
        return math.degrees(math.acos(max(-1.0, min(1.0, c))))


def _finite_weighted(points: ArrayLike, weights: ArrayLike | None) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(N, 3) points and (N,) weights (default 1) as float64, the rows with a non-finite point or weight, or a
    weight <= 0, dropped; ValueError for other shapes."""
    P = np.asarray(points, dtype=np.float64)
    if P.ndim != 2 or P.shape[1] != 3:
        raise ValueError(f"points must be (N, 3), got {P.shape}")
    W = np.ones(len(P)) if weights is None else np.asarray(weights, dtype=np.float64).reshape(-1)
    if len(W) != len(P):
        raise ValueError(f"weights must be ({len(P)},), got {W.shape}")
    keep = np.all(np.isfinite(P), axis=1) & np.isfinite(W) & (W > 0)
    return P[keep], W[keep]


def fit_plane(points: ArrayLike, weights: ArrayLike | None = None) -> Plane:
    """Least-squares plane (total least squares: perpendicular distances) through ``points`` (N, 3), m.

    The normal is the right singular vector of the (weighted) centred points with the smallest singular
    value; the plane passes through their (weighted) centroid. Non-finite rows are dropped. ``weights`` (N,)
    >= 0 (e.g. 1 / sigma^2 of each point's distance noise). ``rms`` is the unweighted RMS distance.

    Raises:
        FloorNotFound: fewer than 3 points, or all on a line (no plane is determined).
    """
    P, w = _finite_weighted(points, weights)
    if len(P) < 3:
        raise FloorNotFound(f"a plane needs at least 3 points, got {len(P)}")
    c = (w[:, None] * P).sum(axis=0) / w.sum()
    X = (P - c) * np.sqrt(w)[:, None]
    _, s, Vt = np.linalg.svd(X, full_matrices=False)
    if s[1] <= 1e-9 * max(s[0], 1e-300):
        raise FloorNotFound("the points lie on a line: no plane is determined")
    n = Vt[2]
    d = float(n @ c)
    r = P @ n - d
    return Plane(n, d, len(P), float(np.sqrt(np.mean(r * r))))


def ransac_plane(
    points: ArrayLike,
    threshold: float = 0.03,
    iterations: int = 300,
    rng: np.random.Generator | int | None = None,
    *,
    axis: ArrayLike | None = None,
    max_angle: float = 90.0,
    refine: int = 3,
    weights: ArrayLike | None = None,
) -> Plane:
    """Robust plane: RANSAC on 3-point samples, then least squares on the inliers.

    Args:
        points: (N, 3), m (non-finite rows dropped).
        threshold: m, a point within this perpendicular distance is an inlier.
        iterations: 3-point samples tried.
        rng: a Generator or a seed (None: seed 0, so the result is repeatable).
        axis: with ``max_angle``: only planes whose normal is within ``max_angle`` deg of ``axis`` (3,) (either
            sign) are hypotheses (e.g. near-horizontal planes).
        refine: rounds of (least-squares fit on the inliers, inliers again) after the best sample.
        weights: (N,) > 0, the points' weights in those least-squares fits (e.g. 1 / sigma^2 of each point's
            distance noise; None: equal).

    The best sample is the one with the most inliers (ties: the smaller inlier RMS); the returned plane's
    ``inliers`` and ``rms`` are those of the final least-squares fit.

    Raises:
        FloorNotFound: fewer than 3 points, or no hypothesis with 3 inliers within the angle.
    """
    P, W = _finite_weighted(points, weights)
    if len(P) < 3:
        raise FloorNotFound(f"a plane needs at least 3 points, got {len(P)}")
    if not threshold > 0 or iterations < 1:
        raise ValueError(f"threshold must be > 0 and iterations >= 1, got {threshold}, {iterations}")
    gen = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(0 if rng is None else rng)
    idx = np.stack([gen.choice(len(P), 3, replace=False) for _ in range(iterations)])
    a, b, c = P[idx[:, 0]], P[idx[:, 1]], P[idx[:, 2]]
    N = np.cross(b - a, c - a)  # (I, 3) hypotheses' normals
    norms = np.linalg.norm(N, axis=1)
    good = norms > 1e-9
    N[good] /= norms[good, None]
    if axis is not None:
        ax = np.asarray(axis, dtype=np.float64)
        ax = ax / np.linalg.norm(ax)
        good &= np.abs(N @ ax) >= math.cos(math.radians(max_angle)) - 1e-12
    if not good.any():
        raise FloorNotFound(f"no 3-point sample gives a plane within {max_angle:g} deg of the axis")
    N, D = N[good], np.einsum("ij,ij->i", N[good], a[good])
    best_count, best_rms, best = -1, math.inf, 0
    for k in range(0, len(N), 64):  # (64 hypotheses x N points at a time: bounded memory)
        r = np.abs(P @ N[k : k + 64].T - D[k : k + 64])  # (N, 64)
        inl = r <= threshold
        counts = inl.sum(axis=0)
        with np.errstate(invalid="ignore", divide="ignore"):
            rms = np.sqrt(np.where(inl, r * r, 0.0).sum(axis=0) / np.maximum(counts, 1))
        for j in np.flatnonzero(counts >= max(best_count, 3)):
            if counts[j] > best_count or rms[j] < best_rms:
                best_count, best_rms, best = int(counts[j]), float(rms[j]), k + int(j)
    if best_count < 3:
        raise FloorNotFound("no plane hypothesis has 3 inliers")
    plane = Plane(N[best], float(D[best]))
    for _ in range(max(refine, 0)):
        inl = np.abs(plane.distance(P)) <= threshold
        if inl.sum() < 3:
            break
        try:
            new = fit_plane(P[inl], W[inl])
        except FloorNotFound:
            break
        if new.normal @ plane.normal < 0:
            new = Plane(-new.normal, -new.offset, new.inliers, new.rms)
        plane = new
    inl = np.abs(plane.distance(P)) <= threshold
    r = plane.distance(P[inl])
    return Plane(plane.normal, plane.offset, int(inl.sum()), float(np.sqrt(np.mean(r * r))) if len(r) else 0.0)


# ------------------------------------------------------------------------------------------ the floor


def up_in_camera(T_world_camera: ArrayLike) -> NDArray[np.float64]:
    """(3,) world up (+z) in the camera frame, as the calibration ``T_world_camera`` (4, 4) says."""
    T = np.asarray(T_world_camera, dtype=np.float64)
    if T.shape != (4, 4):
        raise ValueError(f"T_world_camera must be (4, 4), got {T.shape}")
    return T[2, :3].copy()  # R^T e_z


def background_points(
    background: BackgroundModel, max_depth: float | None = None, *, learned_only: bool = True
) -> NDArray[np.float64]:
    """(N, 3) camera-frame points (m) of a background model's cells: each cell's pixel ray times its depth.

    Only ``SOURCE_LEARNED`` cells (measured) unless ``learned_only`` is False: the ``SOURCE_FLOOR`` cells
    are the calibration's own floor plane. ``max_depth``: cells deeper than this (m, along the optical axis)
    are left out (None: all).
    """
    z = np.asarray(background.depth, dtype=np.float64)
    use = np.isfinite(z) & (z > 0)
    if learned_only:
        use &= background.source == SOURCE_LEARNED
    if max_depth is not None:
        use &= z <= max_depth
    rays = background.grid.rays_camera()  # (h, w, 3), z = 1
    return rays[use] * z[use][:, None]


def find_floor(
    points: ArrayLike,
    up: ArrayLike,
    *,
    threshold: float = 0.03,
    max_normal_angle: float = 20.0,
    iterations: int = 400,
    max_planes: int = 6,
    min_inliers: int = 50,
    min_fraction: float = 0.25,
    min_extent: float = 0.2,
    weights: ArrayLike | None = None,
    rng: np.random.Generator | int | None = None,
) -> Plane:
    """The floor among camera-frame ``points`` (N, 3), m: the rule of the module docstring.

    Planes are extracted one after the other (RANSAC, ``threshold`` m, normals within ``max_normal_angle``
    deg of ``up``, the expected world up in the points' frame; each plane's inliers are removed before the
    next) until ``max_planes`` or one with fewer than ``min_inliers`` inliers. A plane whose inliers do not
    spread ``min_extent`` m (standard deviation along their second principal axis) in it is no candidate: a
    horizontal plane cutting a wall has a strip of the wall as inliers, a line. Candidates are those with at
    least ``min_fraction`` of the largest plane's inliers; the floor is the lowest candidate (the one whose
    points lie farthest along ``-up``: the largest ``-d`` with the normal turned to the frame's origin, the
    camera, i.e. the camera's height above it). Returned oriented to the camera (``offset < 0``).
    ``weights`` (N,): the points' weights in the least-squares refinements (:func:`ransac_plane`).

    Raises:
        FloorNotFound: no near-horizontal plane with ``min_inliers`` inliers.
    """
    P, W = _finite_weighted(points, weights)
    u = np.asarray(up, dtype=np.float64)
    u = u / np.linalg.norm(u)
    gen = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(0 if rng is None else rng)
    planes: list[Plane] = []
    rest, rest_w = P, W
    for _ in range(max_planes):
        if len(rest) < max(min_inliers, 3):
            break
        try:
            pl = ransac_plane(rest, threshold, iterations, gen, axis=u, max_angle=max_normal_angle, weights=rest_w)
        except FloorNotFound:
            break
        if pl.inliers < min_inliers:
            break
        inl = np.abs(pl.distance(rest)) <= threshold
        spread = np.linalg.svd(rest[inl] - rest[inl].mean(axis=0), compute_uv=False)[1] / math.sqrt(inl.sum())
        # (the refined fit can leave the window)
        if min(pl.angle_to(u), pl.angle_to(-u)) <= max_normal_angle and spread >= min_extent:
            planes.append(pl.oriented(np.zeros(3)))
        rest, rest_w = rest[~inl], rest_w[~inl]
    if not planes:
        raise FloorNotFound(
            f"no plane within {max_normal_angle:g} deg of the calibration's up with {min_inliers} points (of {len(P)})"
        )
    largest = max(p.inliers for p in planes)
    candidates = [p for p in planes if p.inliers >= min_fraction * largest]
    return max(candidates, key=lambda p: -p.offset)


def floor_from_background(
    background: BackgroundModel,
    T_world_camera: ArrayLike | None = None,
    *,
    max_depth: float | None = None,
    **kw: Any,
) -> Plane:
    """The floor plane (camera frame) in a depth background (:func:`background_points`, :func:`find_floor`).

    ``T_world_camera`` gives the expected up (default: the pose the background was learned with); ``kw``
    go to :func:`find_floor`. The least-squares refinements weight each point by ``1 / sigma^2`` of its
    distance from a plane of normal ``up``: the stereo depth noise grows as z^2 along the ray
    (:class:`StereoDepthNoise`), so ``sigma ~ z^2 |r . up|`` with ``r`` the pixel's ray at z = 1 (~ z h on
    the floor, h the camera's height): the far, grazing floor (noisier, and biased near the sensor's range
    limit, where the median keeps only the nearer samples) counts less. Raises FloorNotFound.
    """
    T = background.T_world_camera if T_world_camera is None else np.asarray(T_world_camera, dtype=np.float64)
    P = background_points(background, max_depth)
    if len(P) < 3:
        raise FloorNotFound("the background has no measured cells")
    up = up_in_camera(T)
    z = P[:, 2]
    sigma = z * np.abs(P @ up)  # z^2 |r . up|, with r = P / z
    kw.setdefault("weights", 1.0 / np.maximum(sigma, 1e-6) ** 2)
    return find_floor(P, up, **kw)


# ------------------------------------------------------------------------------------------- feet


@dataclass
class FeetFloor:
    """The floor from people's feet over time: foot keypoints in the camera frame, fitted once enough are in.

    Per person and frame (:meth:`add`), each foot (its big toe, small toe and heel: :data:`FOOT_KEYPOINTS`)
    is *still* when every one of its valid points moved less than ``still_speed`` since the same person's
    previous frame (at most ``max_gap`` s before; the first frame of a person says nothing): a foot in stance
    on the floor, not one swinging. A still foot's lowest point along ``up`` (the calibration's world up in
    the camera frame: only to rank the points) is a floor point ``foot_offset`` above the floor. Points are
    binned in ``cell`` m voxels, and the fit (:meth:`plane`) uses each voxel's median point, so a person
    standing for minutes counts as one spot, not as thousands of points.

    Attributes:
        up: (3,) the expected world up in the camera frame (:func:`up_in_camera`).
        still_speed: m/s, a foot slower than this is in stance (above the frame-to-frame jitter of estimated
            keypoints; the generated people's stance feet slide at ~0.45 m/s, their swinging feet move at
            1-2.5 m/s and more).
        max_gap: s, frames of a person further apart do not tell a speed.
        foot_offset: m, the lowest foot keypoint's height above the floor in stance (2.2-3.1 cm for Anny's
            default body: small toe, heel; a person's keypoints from the mesh fit are Anny's).
        cell: m, the voxel size of the binning.
        min_cells: voxels needed before a plane is fitted.
        min_extent: m, the points' spread (standard deviation along their second principal axis) needed:
            feet along a single line do not determine a plane's tilt.
        threshold: m, the RANSAC inlier distance of the fit.
        max_normal_angle: deg, the fitted plane's normal must be within this of ``up``.
    """

    up: NDArray[np.float64]
    still_speed: float = 0.5
    max_gap: float = 0.5
    foot_offset: float = 0.025
    cell: float = 0.05
    min_cells: int = 20
    min_extent: float = 0.3
    threshold: float = 0.03
    max_normal_angle: float = 20.0
    _last: dict[Hashable, tuple[float, NDArray[np.float64]]] = field(default_factory=dict, repr=False)
    _cells: dict[tuple[int, int, int], list[NDArray[np.float64]]] = field(default_factory=dict, repr=False)
    points_added: int = 0

    def __post_init__(self) -> None:
        u = np.asarray(self.up, dtype=np.float64).reshape(3)
        if not np.linalg.norm(u) > 0:
            raise ValueError("up must be a non-zero vector")
        self.up = u / np.linalg.norm(u)
        for name in ("still_speed", "max_gap", "cell", "min_extent", "threshold"):
            if not getattr(self, name) > 0:
                raise ValueError(f"FeetFloor.{name} must be > 0, got {getattr(self, name)!r}")

    @staticmethod
    def feet_of(keypoints: ArrayLike) -> NDArray[np.float64]:
        """(2, 3, 3) the feet's points (left, right; big toe, small toe, heel; xyz) of (23, 3) keypoints in
        :data:`COCO_KEYPOINTS` order (NaN rows = not measured)."""
        K = np.asarray(keypoints, dtype=np.float64)
        if K.shape != (len(COCO_KEYPOINTS), 3):
            raise ValueError(f"keypoints must be ({len(COCO_KEYPOINTS)}, 3), got {K.shape}")
        return np.stack([K[list(idx)] for idx in FOOT_KEYPOINTS])

    def add(self, stamp: float, people: Mapping[Hashable, ArrayLike]) -> int:
        """Add one frame: ``people`` maps a person's track id to its (23, 3) keypoints (camera frame, m, NaN =
        not measured) at ``stamp`` (s). Returns the floor points taken from this frame (0..2 per person)."""
        taken = 0
        for pid, kp in people.items():
            feet = self.feet_of(kp)
            prev = self._last.get(pid)
            self._last[pid] = (float(stamp), feet)
            if prev is None or not (0.0 < stamp - prev[0] <= self.max_gap):
                continue
            dt = stamp - prev[0]
            for f in range(2):
                now, before = feet[f], prev[1][f]
                ok = np.all(np.isfinite(now), axis=1) & np.all(np.isfinite(before), axis=1)
                if not ok.any():
                    continue
                speed = np.linalg.norm(now[ok] - before[ok], axis=1) / dt
                if speed.max() >= self.still_speed:
                    continue
                pts = now[ok]
                p = pts[int(np.argmin(pts @ self.up))]
                key = tuple(int(v) for v in np.floor(p / self.cell))
                self._cells.setdefault(key, []).append(p)  # type: ignore[arg-type]
                taken += 1
        self.points_added += taken
        return taken

    def cell_points(self) -> NDArray[np.float64]:
        """(C, 3) each voxel's median floor point (camera frame, m; ``foot_offset`` above the floor)."""
        if not self._cells:
            return np.zeros((0, 3))
        return np.array([np.median(np.asarray(v), axis=0) for v in self._cells.values()])

    @property
    def ready(self) -> bool:
        """Enough voxels, spread enough, to fit the floor."""
        return self._ready(self.cell_points())

    def _ready(self, P: NDArray[np.float64]) -> bool:
        if len(P) < max(self.min_cells, 3):
            return False
        s = np.linalg.svd(P - P.mean(axis=0), compute_uv=False)
        return bool(s[1] / math.sqrt(len(P)) >= self.min_extent)

    def plane(self, rng: np.random.Generator | int | None = None) -> Plane | None:
        """The floor (camera frame, oriented to the camera; the feet plane moved ``foot_offset`` down), or None
        while not :attr:`ready` or when no plane within ``max_normal_angle`` of ``up`` fits."""
        P = self.cell_points()  # (once: a median per voxel)
        if not self._ready(P):
            return None
        try:
            pl = ransac_plane(P, self.threshold, 300, rng, axis=self.up, max_angle=self.max_normal_angle)
        except FloorNotFound:
            return None
        if min(pl.angle_to(self.up), pl.angle_to(-self.up)) > self.max_normal_angle:
            return None
        pl = pl.oriented(np.zeros(3))
        return Plane(pl.normal, pl.offset - self.foot_offset, pl.inliers, pl.rms)  # foot_offset farther from the camera


# -------------------------------------------------------------------------------------------- check


def camera_tilt(up_camera: ArrayLike) -> tuple[float, float]:
    """(pitch, roll) deg of a camera seeing world up as ``up_camera`` (3,) in its optical frame.

    pitch: the optical axis's angle below the horizontal (positive looking down); roll: the angle of up in
    the image plane from the image's up (-y), positive when up leans to the image's +x (right).
    """
    u = np.asarray(up_camera, dtype=np.float64)
    u = u / np.linalg.norm(u)
    pitch = math.degrees(math.asin(max(-1.0, min(1.0, -float(u[2])))))
    roll = math.degrees(math.atan2(float(u[0]), -float(u[1])))
    return pitch, roll


def proposed_camera_pose(plane: Plane, T_world_camera: ArrayLike, floor_height: float = 0.0) -> NDArray[np.float64]:
    """(4, 4) the calibration corrected so that the measured floor ``plane`` (camera frame) is
    ``z = floor_height`` in world.

    The rotation is the one whose world up seen from the camera is the plane's normal, with the optical
    axis's heading (azimuth about world z) of ``T_world_camera`` kept (the camera's x axis's, when it looks
    straight down); the camera's x, y are kept and its z is ``floor_height`` plus the measured height.
    Yaw and x, y cannot be seen from a floor.
    """
    T = np.asarray(T_world_camera, dtype=np.float64)
    pl = plane.oriented(np.zeros(3))
    n = pl.normal
    R = T[:3, :3]
    # the camera-frame direction whose heading is kept: the optical axis, else the x axis
    for v in (np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0])):
        a = v - (v @ n) * n
        h_old = (R @ v)[:2]
        if np.linalg.norm(a) > 1e-6 and np.linalg.norm(h_old) > 1e-6:
            break
    else:  # pragma: no cover - both the optical and the x axis vertical cannot happen for a rotation
        raise ValueError("cannot keep the camera's heading")
    a = a / np.linalg.norm(a)
    b = np.cross(n, a)
    hw = np.array([h_old[0], h_old[1], 0.0]) / np.linalg.norm(h_old)
    ez = np.array([0.0, 0.0, 1.0])
    R_new = np.column_stack([hw, np.cross(ez, hw), ez]) @ np.vstack([a, b, n])
    out = np.eye(4)
    out[:3, :3] = R_new
    out[:3, 3] = [T[0, 3], T[1, 3], floor_height - pl.offset]
    return out


@dataclass(frozen=True)
class FloorCheckResult:
    """A measured floor against the calibration (:meth:`FloorCheck.check`). Lengths m, angles deg.

    Attributes:
        plane: the measured floor, camera frame, oriented to the camera.
        T_world_camera: (4, 4) the calibration checked.
        floor_height: world z of the floor the calibration is checked against.
        measured_height / calibrated_height: the camera's height above the floor, measured (``-plane.offset``)
            and as the calibration says (its z minus ``floor_height``).
        height_error: calibrated minus measured height (positive: the calibration puts the camera too high).
        tilt: the angle between the measured floor normal and the calibration's world up, both in the camera
            frame.
        measured_pitch, measured_roll / calibrated_pitch, calibrated_roll: :func:`camera_tilt` of the
            measured normal and of the calibration's up.
        flagged, reasons: whether |height_error| > height_tolerance or tilt > tilt_tolerance, and why.
        proposed_T_world_camera: (4, 4) :func:`proposed_camera_pose`.
        source: what measured the floor (``depth background``, ``feet``).
    """

    plane: Plane
    T_world_camera: NDArray[np.float64]
    floor_height: float
    measured_height: float
    calibrated_height: float
    height_error: float
    tilt: float
    measured_pitch: float
    measured_roll: float
    calibrated_pitch: float
    calibrated_roll: float
    height_tolerance: float
    tilt_tolerance: float
    flagged: bool
    reasons: tuple[str, ...]
    proposed_T_world_camera: NDArray[np.float64]
    source: str = "depth background"


@dataclass(frozen=True)
class FloorCheck:
    """Compare a measured floor plane with a calibration (see the module docstring for the tolerances).

    Attributes:
        floor_height: m, world z of the floor (0 in the generated scenes).
        height_tolerance: m, a larger |calibrated - measured camera height| is flagged.
        tilt_tolerance: deg, a larger angle between the measured and the calibrated up is flagged.
    """

    floor_height: float = 0.0
    height_tolerance: float = 0.05
    tilt_tolerance: float = 2.0

    def __post_init__(self) -> None:
        if not math.isfinite(self.floor_height):
            raise ValueError(f"floor_height must be finite, got {self.floor_height!r}")
        if not (self.height_tolerance > 0 and self.tilt_tolerance > 0):
            raise ValueError("the tolerances must be > 0")

    def check(self, plane: Plane, T_world_camera: ArrayLike, source: str = "depth background") -> FloorCheckResult:
        """The floor ``plane`` (camera frame) against the calibration ``T_world_camera`` (4, 4)."""
        T = np.asarray(T_world_camera, dtype=np.float64)
        pl = plane.oriented(np.zeros(3))
        up = up_in_camera(T)
        measured = -pl.offset
        calibrated = float(T[2, 3]) - self.floor_height
        err = calibrated - measured
        tilt = pl.angle_to(up)
        mp, mr = camera_tilt(pl.normal)
        cp, cr = camera_tilt(up)
        reasons = []
        if abs(err) > self.height_tolerance:
            reasons.append(
                f"camera height: calibration {calibrated:.3f} m, floor measured {measured:.3f} m below the camera "
                f"({err * 100:+.1f} cm, tolerance {self.height_tolerance * 100:.1f} cm)"
            )
        if tilt > self.tilt_tolerance:
            reasons.append(
                f"tilt: the measured floor is {tilt:.2f} deg off the calibration's (pitch {mp:.2f} vs {cp:.2f}, "
                f"roll {mr:.2f} vs {cr:.2f} deg; tolerance {self.tilt_tolerance:.1f} deg)"
            )
        return FloorCheckResult(
            pl, T, self.floor_height, measured, calibrated, err, tilt, mp, mr, cp, cr, self.height_tolerance,
            self.tilt_tolerance, bool(reasons), tuple(reasons), proposed_camera_pose(pl, T, self.floor_height), source,
        )  # fmt: skip


class FloorMonitor:
    """The floor check of a running camera (the ``mesh_recovery`` node's ``/diagnostics``, ``rgbd-ssm
    evaluate``'s report): the floor measured in the depth background once (:func:`floor_from_background`) and
    from the people's feet over time (:class:`FeetFloor`), each compared with the calibration by ``check``.

    ``T_world_camera`` (4, 4): the calibration; ``background``: the empty cell's model, or None (no
    background check). The feet are fitted again only when new feet came in (RANSAC over at most a few hundred
    voxels)."""

    def __init__(
        self,
        T_world_camera: ArrayLike,
        check: FloorCheck | None = None,
        background: BackgroundModel | None = None,
    ) -> None:
        self.check = check or FloorCheck()
        self.T = np.asarray(T_world_camera, dtype=np.float64)
        self.background: FloorCheckResult | None = None
        self.background_error = ""  # why the background gave no floor ("" = it did, or no background)
        if background is not None:
            try:
                plane = floor_from_background(background, self.T)
                self.background = self.check.check(plane, self.T, "depth background")
            except (FloorNotFound, ValueError) as exc:
                self.background_error = str(exc)
        self.feet = FeetFloor(up_in_camera(self.T))
        self._feet_result: FloorCheckResult | None = None
        self._feet_at = -1  # feet points the cached result was fitted on

    def add_people(self, stamp_s: float, people_world: Mapping[Hashable, ArrayLike]) -> int:
        """One frame's people: track id -> (23, 3) keypoints in world (m, NaN = not placed), as published;
        taken into the camera frame with the calibration they were placed with. Returns the feet taken."""
        R, t = self.T[:3, :3], self.T[:3, 3]
        cam = {k: (np.asarray(v, dtype=np.float64) - t) @ R for k, v in people_world.items()}
        return self.feet.add(stamp_s, cam)

    @property
    def feet_result(self) -> FloorCheckResult | None:
        """The check of the feet's floor (None while too few still feet, spread too little, came in)."""
        if self.feet.points_added != self._feet_at:
            self._feet_at = self.feet.points_added
            plane = self.feet.plane(np.random.default_rng(0))
            self._feet_result = None if plane is None else self.check.check(plane, self.T, "feet")
        return self._feet_result

    @property
    def flagged(self) -> list[FloorCheckResult]:
        """The checks that disagree with the calibration."""
        return [r for r in (self.background, self.feet_result) if r is not None and r.flagged]

    def report(self) -> dict[str, Any]:
        """``{"background": floor_report(...), "feet": floor_report(...), "flagged": bool}`` (JSON-able)."""
        bg = floor_report(self.background)
        if self.background_error:
            bg["error"] = self.background_error
        return {"background": bg, "feet": floor_report(self.feet_result), "flagged": bool(self.flagged)}


# ------------------------------------------------------------------------------------------- report


def floor_report(result: FloorCheckResult | None) -> dict[str, Any]:
    """JSON-able dict of a check (lengths m, angles deg; ``None``: ``{"floor_found": False}``) for a report's
    metrics or a ``/diagnostics`` status (its values as strings)."""
    if result is None:
        return {"floor_found": False}
    from .transforms import matrix_to_quat_xyzw

    P = result.proposed_T_world_camera
    return {
        "floor_found": True,
        "source": result.source,
        "flagged": result.flagged,
        "reasons": list(result.reasons),
        "floor_height_m": result.floor_height,
        "camera_height_measured_m": round(result.measured_height, 5),
        "camera_height_calibrated_m": round(result.calibrated_height, 5),
        "height_error_m": round(result.height_error, 5),
        "tilt_deg": round(result.tilt, 4),
        "pitch_measured_deg": round(result.measured_pitch, 4),
        "pitch_calibrated_deg": round(result.calibrated_pitch, 4),
        "roll_measured_deg": round(result.measured_roll, 4),
        "roll_calibrated_deg": round(result.calibrated_roll, 4),
        "height_tolerance_m": result.height_tolerance,
        "tilt_tolerance_deg": result.tilt_tolerance,
        "floor_inliers": result.plane.inliers,
        "floor_rms_m": round(result.plane.rms, 5),
        "floor_normal_camera": [round(float(v), 6) for v in result.plane.normal],
        "proposed_camera_position": [round(float(v), 5) for v in P[:3, 3]],
        "proposed_camera_orientation": [round(float(v), 7) for v in matrix_to_quat_xyzw(P)],
    }


def floor_report_lines(result: FloorCheckResult | None) -> list[str]:
    """Human-readable lines of a check (a report's section, a log)."""
    if result is None:
        return ["floor check: no floor found (nothing to check the calibration against)"]
    r = result
    verdict = "FLAGGED: the calibration disagrees with the floor" if r.flagged else "the calibration agrees"
    lines = [
        f"floor check ({r.source}, {r.plane.inliers} points, RMS {r.plane.rms * 100:.1f} cm): {verdict}",
        f"  camera height above the floor (z = {r.floor_height:g} m): measured {r.measured_height:.3f} m, "
        f"calibration {r.calibrated_height:.3f} m ({r.height_error * 100:+.1f} cm; tolerance "
        f"{r.height_tolerance * 100:.1f} cm)",
        f"  camera pitch (down) measured {r.measured_pitch:.2f} deg, calibration {r.calibrated_pitch:.2f} deg; "
        f"roll measured {r.measured_roll:.2f} deg, calibration {r.calibrated_roll:.2f} deg",
        f"  tilt between the measured and the calibrated floor: {r.tilt:.2f} deg "
        f"(tolerance {r.tilt_tolerance:.1f} deg)",
    ]
    lines += [f"  - {why}" for why in r.reasons]
    p = r.proposed_T_world_camera[:3, 3]
    lines.append(
        f"  proposed camera position [{p[0]:.4f}, {p[1]:.4f}, {p[2]:.4f}] m (x, y and yaw kept from the calibration)"
    )
    return lines
