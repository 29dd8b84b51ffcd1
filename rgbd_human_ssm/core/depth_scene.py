# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Depth-verified scene segmentation (ROS-free): what every measured depth pixel is.

Depth is the measurement. A measured pixel must be explained as the **robot** (the digital twin says the
robot's collision geometry is there), the **static background** (the learned empty cell, or the floor
plane), the **person** (inside the pose network's person mask), or else it is **unknown occupancy** (a
second person, a carried box, a missed detection), which the monitor treats as a person.

Everything works on an *analysis grid*: every ``decimation``-th pixel of the image (:class:`AnalysisGrid`).
Grid cell ``(i, j)`` covers the full-resolution block of rows ``[d i, d i + d)`` and columns
``[d j, d j + d)`` and is represented by that block's pixel ``(u, v) = (d j + d // 2, d i + d // 2)``; a
partial block at the right or bottom border (when the image size is not a multiple of ``d``) is left out.
A cell's depth is its own pixel's value, not a mean (which would put points in the free space between the
two sides of a depth edge) nor a block minimum (which would pick up every flying pixel of the block).

Classification of a valid sample at depth ``z`` (m along the optical axis), back-projected to ``p`` (world):

* ROBOT: ``p`` within ``robot_tolerance`` of a robot collision shape (signed distance, 3D; the real robot
  surface lies inside its conservative collision geometry, so its measurements are at or inside it), or
  the robot is rendered at the pixel and ``|z - z_robot| <= robot_tolerance + noise_sigmas sigma(z_robot)``
  (the depth noise along the ray, which at 4 m is ~35 mm a sigma and would otherwise push robot points out
  of the 3D tolerance). Robot samples never count as a person or unknown.
* OCCLUDER: the robot is rendered at the pixel and the measurement is more than that band in front of it:
  something between the camera and the robot. Foreground whatever the background says, with one exception
  (``static_occluders``, on by default): a measurement at the depth of a *learned* static background (one
  observed while the robot was elsewhere: the table the robot stands on, a fence in front of it, where the
  conservative collision geometry reaches behind or into them) is that background.
* BACKGROUND: ``z >= z_bg - (background_tolerance + noise_sigmas sigma(z_bg))``, farther is background too.
  At a depth edge of the background (grid neighbours more than ``background_edge_jump`` apart) the nearer
  side's depth is used, so flying pixels and a one-pixel jitter along static edges are not foreground.
  Where the background is unknown (NaN) every measurement is foreground (conservative).
* Foreground (not robot and not background) is cleaned: a sample no full-resolution 4-neighbour agrees with
  (within ``background_tolerance + noise_sigmas sqrt(2) sigma(z)``) is a flying pixel, and connected
  (8-neighbour) foreground components of fewer than ``min_blob_pixels`` cells are noise: both become NOISE.
  What is left is PERSON inside the (dilated) person mask, else OCCLUDER (in front of the robot) or UNKNOWN.

``sigma(z)`` is the stereo noise model's depth standard deviation (:class:`StereoDepthNoise`, z^2 growth).
Frames: ``world`` (z up, floor at ``floor_height``), camera optical frame (x right, y down, z forward),
``T_world_camera`` (4, 4); robot shape poses ``T_world_shape`` (S, 4, 4) in ``RobotModel.collision_shapes``
order (primitives centred in their own frame, cylinders and capsules along z).
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

import numpy as np
from numba import njit
from numpy.typing import NDArray

from .camera import CameraIntrinsics
from .contracts import SUPPORT_FREE, SUPPORT_HIDDEN, SUPPORT_SEEN
from .depth_noise import StereoDepthNoise
from .distance import _KIND, _primitive_distances
from .robot_model import CollisionShape

__all__ = [
    "BACKGROUND",
    "LABEL_NAMES",
    "NOISE",
    "NO_DEPTH",
    "OCCLUDER",
    "PERSON",
    "ROBOT",
    "UNKNOWN",
    "AnalysisGrid",
    "BackgroundModel",
    "DepthScene",
    "ForegroundRegion",
    "SOURCE_FLOOR",
    "SUPPORT_FREE",
    "SUPPORT_HIDDEN",
    "SUPPORT_SEEN",
    "SOURCE_LEARNED",
    "SOURCE_UNKNOWN",
    "RobotDepthRenderer",
    "SceneConfig",
    "SceneSegmentation",
    "compile_kernels",
    "floor_depth",
]

#: Labels of the analysis grid (int8).
NO_DEPTH = 0  # no valid measurement (NaN, 0, or outside depth_range)
BACKGROUND = 1  # at or behind the static background (learned empty cell or floor)
ROBOT = 2  # on the robot's collision geometry (within the tolerances)
PERSON = 3  # foreground inside the (dilated) person mask
UNKNOWN = 4  # foreground outside the person mask: unknown occupancy, to be treated as a person
OCCLUDER = 5  # unknown foreground in front of the rendered robot (its points are in the unknown cloud)
NOISE = 6  # foreground rejected as noise: a flying pixel, or a component smaller than min_blob_pixels
# What the depth says of a model surface point (:meth:`DepthScene.surface_support`), SUPPORT_* (imported
# from core.contracts: human/mesh's support field): nothing (hidden behind something nearer, no measurement,
# outside the view), measured there (on the person's or unknown foreground, within the tolerance along the
# ray), or seen through (the camera measured free space beyond it).
LABEL_NAMES = {
    NO_DEPTH: "no_depth",
    BACKGROUND: "background",
    ROBOT: "robot",
    PERSON: "person",
    UNKNOWN: "unknown",
    OCCLUDER: "occluder",
    NOISE: "noise",
}

#: Background model sources per grid cell.
SOURCE_UNKNOWN, SOURCE_LEARNED, SOURCE_FLOOR = 0, 1, 2


# ------------------------------------------------------------------------------------------------ config


@dataclass(frozen=True)
class SceneConfig:
    """Parameters of :class:`DepthScene` (lengths m; pixel counts on the analysis grid).

    Attributes:
        decimation: px step of the analysis grid (1 = every pixel).
        robot_tolerance: a measured point within this of the robot's collision geometry is robot (3D); where
            the robot is rendered, also one within this plus ``noise_sigmas`` sigma(z) of it along the ray.
        background_tolerance: a measurement more than this (plus ``noise_sigmas`` sigma of the depth noise at
            the background's depth) in front of the background is foreground.
        floor_height: world z of the floor plane (the background where nothing was learned).
        min_blob_pixels: connected foreground components of fewer grid cells are noise (flying pixels).
        depth_range: (near, far) valid measured depth, m; outside is no measurement.
        max_points: bound on each output cloud (person, unknown). Beyond it the cloud is taken on a coarser
            grid stride ``s`` (every ``s``-th cell in both directions, the smallest ``s`` that fits), and the
            ``keep_nearest`` points nearest the robot are always kept; the stride is reported
            (``SceneSegmentation.*_stride``) and the labels are not affected. Cost: the cloud's point spacing
            grows from ``decimation`` to ``s * decimation`` px (``s d z / fx`` m at depth z: 3.1 cm at 3 m for
            d = 4, s = 1; 6.2 cm for s = 2), so a surface part narrower than that can fall between the points;
            the minimum distance to the robot is unchanged (its point is among the kept nearest).
        keep_nearest: points nearest the robot kept whatever the stride (< ``max_points``).
        person_mask_dilation: grid cells the person mask is dilated by (its edges, a mask lagging the depth).
        noise_sigmas: how many sigma of the depth noise the tolerances add.
        noise: the depth noise model (sigma(z) = z^2 sigma_disparity / (fx baseline)).
        background_edge_jump: background grid neighbours more than this apart mark a depth edge, where the
            nearer side is used as the background depth.
        flying_pixel_filter: reject foreground samples that no full-resolution 4-neighbour agrees with.
        static_occluders: a measurement in front of the rendered robot at the depth of the learned (observed,
            not floor-fallback) background is BACKGROUND (a static object in front of the robot's collision
            geometry); False: everything in front of the robot is foreground, whatever the background.
        robot_max_speed: m/s, the robot's top speed anywhere on its surface: with a robot state ``robot_dt``
            s away from the frame's stamp, ``robot_tolerance`` grows by this times ``robot_dt``.
    """

    decimation: int = 4
    robot_tolerance: float = 0.03
    background_tolerance: float = 0.05
    floor_height: float = 0.0
    min_blob_pixels: int = 3
    depth_range: tuple[float, float] = (0.3, 8.0)
    max_points: int = 6000
    keep_nearest: int = 256
    person_mask_dilation: int = 1
    noise_sigmas: float = 3.0
    noise: StereoDepthNoise = field(default_factory=StereoDepthNoise)
    background_edge_jump: float = 0.10
    flying_pixel_filter: bool = True
    static_occluders: bool = True
    robot_max_speed: float = 2.0

    def __post_init__(self) -> None:
        def nonneg(name: str) -> None:
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ValueError(f"SceneConfig.{name} must be a finite number >= 0, got {v!r}")

        for name in (
            "robot_tolerance", "background_tolerance", "noise_sigmas", "background_edge_jump", "robot_max_speed",
        ):  # fmt: skip
            nonneg(name)
        if not (isinstance(self.floor_height, (int, float)) and math.isfinite(self.floor_height)):
            raise ValueError(f"SceneConfig.floor_height must be finite, got {self.floor_height!r}")
        for name, lo in (("decimation", 1), ("min_blob_pixels", 1), ("max_points", 1), ("keep_nearest", 0)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < lo:
                raise ValueError(f"SceneConfig.{name} must be an integer >= {lo}, got {v!r}")
        v = self.person_mask_dilation
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 0:
            raise ValueError(f"SceneConfig.person_mask_dilation must be an integer >= 0, got {v!r}")
        if self.keep_nearest >= self.max_points:
            raise ValueError(
                f"SceneConfig.keep_nearest ({self.keep_nearest}) must be less than max_points ({self.max_points})"
            )
        try:
            near, far = (float(x) for x in self.depth_range)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"SceneConfig.depth_range must be (near, far) in m, got {self.depth_range!r}") from exc
        if not (math.isfinite(near) and math.isfinite(far) and 0 < near < far):
            raise ValueError(f"SceneConfig.depth_range must satisfy 0 < near < far, got {self.depth_range!r}")
        if not isinstance(self.noise, StereoDepthNoise):
            raise ValueError(f"SceneConfig.noise must be a StereoDepthNoise, got {type(self.noise).__name__}")


# -------------------------------------------------------------------------------------------------- grid


@dataclass(frozen=True)
class AnalysisGrid:
    """The decimated pixel grid (see the module docstring): ``h = H // d`` rows, ``w = W // d`` columns."""

    camera: CameraIntrinsics
    decimation: int

    def __post_init__(self) -> None:
        d = self.decimation
        if isinstance(d, bool) or not isinstance(d, (int, np.integer)) or d < 1:
            raise ValueError(f"decimation must be an integer >= 1, got {d!r}")
        if d > min(self.camera.width, self.camera.height):
            raise ValueError(f"decimation {d} exceeds the image ({self.camera.width}x{self.camera.height})")

    @property
    def h(self) -> int:
        return self.camera.height // self.decimation

    @property
    def w(self) -> int:
        return self.camera.width // self.decimation

    @property
    def offset(self) -> int:
        """Offset (px) of a cell's own pixel within its block."""
        return self.decimation // 2

    @property
    def u(self) -> NDArray[np.int64]:
        """(w,) full-resolution column of each grid column's pixel."""
        return np.arange(self.w, dtype=np.int64) * self.decimation + self.offset

    @property
    def v(self) -> NDArray[np.int64]:
        """(h,) full-resolution row of each grid row's pixel."""
        return np.arange(self.h, dtype=np.int64) * self.decimation + self.offset

    def rays_camera(self) -> NDArray[np.float64]:
        """(h, w, 3) ray directions of the cells' pixels in the optical frame, with z = 1 (so t = depth)."""
        cam = self.camera
        uu, vv = np.meshgrid(self.u.astype(np.float64), self.v.astype(np.float64))
        return np.ascontiguousarray(np.stack([(uu - cam.cx) / cam.fx, (vv - cam.cy) / cam.fy, np.ones_like(uu)], -1))

    def sample(self, image: NDArray) -> NDArray:
        """(h, w) strided view of a full-resolution (H, W[, C]) image at the cells' pixels."""
        o, d = self.offset, self.decimation
        return image[o : o + d * self.h : d, o : o + d * self.w : d]

    def reduce_any(self, mask: NDArray[np.bool_]) -> NDArray[np.bool_]:
        """(h, w): a full-resolution (H, W) mask, true where any pixel of the cell's block is."""
        d, h, w = self.decimation, self.h, self.w
        m = np.asarray(mask, dtype=bool)[: h * d, : w * d]
        rows = m[0::d].copy()  # (h, W'): OR over the block's rows, then its columns (strided views)
        for k in range(1, d):
            rows |= m[k::d]
        out = rows[:, 0::d].copy()
        for k in range(1, d):
            out |= rows[:, k::d]
        return out

    def to_grid_mask(self, mask: NDArray[np.bool_], what: str) -> NDArray[np.bool_]:
        """A (H, W) full-resolution or (h, w) grid mask as an (h, w) grid mask (ValueError otherwise)."""
        m = np.asarray(mask)
        if m.dtype != np.bool_:
            m = m.astype(bool)
        if m.shape == (self.h, self.w):
            return m
        if m.shape == (self.camera.height, self.camera.width):
            return self.reduce_any(m)
        raise ValueError(
            f"{what} is {m.shape}, expected the image ({self.camera.height}, {self.camera.width}) "
            f"or the grid ({self.h}, {self.w})"
        )

    def cells(self, uv: NDArray[np.float64]) -> tuple[NDArray[np.int64], NDArray[np.bool_]]:
        """Flat cell index (K,) of full-resolution pixels ``uv`` (K, 2) (u, v), and whether each is on the grid."""
        uv = np.asarray(uv, dtype=np.float64).reshape(-1, 2)
        d = self.decimation
        with np.errstate(invalid="ignore"):
            j = np.floor((uv[:, 0] + 0.5) / d)
            i = np.floor((uv[:, 1] + 0.5) / d)
            inside = np.isfinite(i) & np.isfinite(j) & (j >= 0) & (j < self.w) & (i >= 0) & (i < self.h)
        flat = np.where(inside, np.nan_to_num(i) * self.w + np.nan_to_num(j), 0).astype(np.int64)
        return flat, inside


def floor_depth(grid: AnalysisGrid, T_world_camera: NDArray[np.float64], floor_height: float) -> NDArray[np.float64]:
    """(h, w) depth (m along optical z) at which each cell's ray meets the floor plane ``z = floor_height``
    (world), NaN where it does not (rays level or pointing up, or a camera below the floor)."""
    T = np.asarray(T_world_camera, dtype=np.float64)
    dz = grid.rays_camera() @ T[2, :3]  # world z component of each ray (z_cam = 1)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (floor_height - T[2, 3]) / dz
    return np.where((dz < -1e-12) & (t > 0), t, np.nan)


# --------------------------------------------------------------------------------------- robot rendering


@njit(cache=True, nogil=True)
def _quad(a, b, c):  # pragma: no cover - compiled
    """Interval of t where a t^2 + 2 b t + c <= 0 (a >= 0), (inf, -inf) when empty. Numerically stable roots."""
    if a <= 1e-300:
        if c <= 0.0:
            return -np.inf, np.inf
        return np.inf, -np.inf
    disc = b * b - a * c
    if disc < 0.0:
        return np.inf, -np.inf
    s = np.sqrt(disc)
    q = -b + s if b <= 0.0 else -b - s
    if q == 0.0:
        return 0.0, 0.0
    r1, r2 = q / a, c / q
    return min(r1, r2), max(r1, r2)


@njit(cache=True, nogil=True)
def _slab(o, d, lo, hi):  # pragma: no cover - compiled
    """Interval of t where lo <= o + t d <= hi."""
    if d == 0.0:
        if lo <= o <= hi:
            return -np.inf, np.inf
        return np.inf, -np.inf
    ta, tb = (lo - o) / d, (hi - o) / d
    return min(ta, tb), max(ta, tb)


@njit(cache=True, nogil=True)
def _entry(t0, t1):  # pragma: no cover - compiled
    """First t >= 0 of the interval [t0, t1] (0 when the ray starts inside), inf when it has none."""
    if t0 <= t1 and t1 >= 0.0:
        return max(t0, 0.0)
    return np.inf


@njit(cache=True, nogil=True)
def _sphere_entry(ox, oy, oz, dx, dy, dz, zc, r):  # pragma: no cover - compiled
    qz = oz - zc
    t0, t1 = _quad(dx * dx + dy * dy + dz * dz, ox * dx + oy * dy + qz * dz, ox * ox + oy * oy + qz * qz - r * r)
    return _entry(t0, t1)


@njit(cache=True, nogil=True)
def _cylinder_entry(ox, oy, oz, dx, dy, dz, r, hl):  # pragma: no cover - compiled
    t0, t1 = _quad(dx * dx + dy * dy, ox * dx + oy * dy, ox * ox + oy * oy - r * r)
    s0, s1 = _slab(oz, dz, -hl, hl)
    return _entry(max(t0, s0), min(t1, s1))


@njit(cache=True, nogil=True)
def _primitive_entry(kind, ox, oy, oz, dx, dy, dz, a0, a1, a2):  # pragma: no cover - compiled
    """Ray parameter of the first point of primitive ``kind`` (distance._KIND codes) on o + t d, t >= 0."""
    if kind == 0:
        return _sphere_entry(ox, oy, oz, dx, dy, dz, 0.0, a0)
    if kind == 1:
        x0, x1 = _slab(ox, dx, -a0, a0)
        y0, y1 = _slab(oy, dy, -a1, a1)
        z0, z1 = _slab(oz, dz, -a2, a2)
        return _entry(max(x0, max(y0, z0)), min(x1, min(y1, z1)))
    if kind == 2:
        return _cylinder_entry(ox, oy, oz, dx, dy, dz, a0, a1)
    # capsule: the union of its cylindrical part and the two cap spheres (the union's first point is the
    # earliest of the parts' first points)
    t = _cylinder_entry(ox, oy, oz, dx, dy, dz, a0, a1)
    t = min(t, _sphere_entry(ox, oy, oz, dx, dy, dz, a1, a0))
    return min(t, _sphere_entry(ox, oy, oz, dx, dy, dz, -a1, a0))


@njit(cache=True, nogil=True)
def _sphere_rect(ccx, ccy, ccz, r, gx0, gdx, gy0, gdy, h, w):  # pragma: no cover - compiled
    """Grid rows i0..i1 and columns j0..j1 (inclusive) that can see a sphere of radius r centred at
    (ccx, ccy, ccz) in the optical frame; the whole grid when it reaches the camera plane, empty behind it."""
    if ccz + r <= 0.0:
        return 0, -1, 0, -1
    if ccz - r <= 1e-9:
        return 0, h - 1, 0, w - 1
    near, far = ccz - r, ccz + r
    xlo = (ccx - r) / near if ccx - r < 0.0 else (ccx - r) / far
    xhi = (ccx + r) / near if ccx + r > 0.0 else (ccx + r) / far
    ylo = (ccy - r) / near if ccy - r < 0.0 else (ccy - r) / far
    yhi = (ccy + r) / near if ccy + r > 0.0 else (ccy + r) / far
    j0 = int(np.floor(min(max((xlo - gx0) / gdx, -2.0), w + 2.0))) - 1
    j1 = int(np.ceil(min(max((xhi - gx0) / gdx, -2.0), w + 2.0))) + 1
    i0 = int(np.floor(min(max((ylo - gy0) / gdy, -2.0), h + 2.0))) - 1
    i1 = int(np.ceil(min(max((yhi - gy0) / gdy, -2.0), h + 2.0))) + 1
    return max(i0, 0), min(i1, h - 1), max(j0, 0), min(j1, w - 1)


@njit(cache=True, nogil=True)
def _render_primitives(rays, R_wc, o_w, R_s, t_s, kind, par, brad, g, depth, index):  # pragma: no cover
    """Nearest primitive entry depth per grid cell: ``depth`` (h, w) (inf = none) and ``index`` (h, w)
    are updated in place. ``rays`` (h, w, 3) optical-frame rays with z = 1; ``R_wc``, ``o_w`` the camera
    pose; shapes k with ``kind[k] < 0`` (meshes) are skipped; ``g`` = (gx0, gdx, gy0, gdy): ray x of grid
    column j is gx0 + j gdx, ray y of row i is gy0 + i gdy (for the shapes' screen rectangles)."""
    h, w = depth.shape
    for k in range(kind.shape[0]):
        c = kind[k]
        if c < 0:
            continue
        ex, ey, ez = t_s[k, 0] - o_w[0], t_s[k, 1] - o_w[1], t_s[k, 2] - o_w[2]
        ccx = R_wc[0, 0] * ex + R_wc[1, 0] * ey + R_wc[2, 0] * ez
        ccy = R_wc[0, 1] * ex + R_wc[1, 1] * ey + R_wc[2, 1] * ez
        ccz = R_wc[0, 2] * ex + R_wc[1, 2] * ey + R_wc[2, 2] * ez
        i0, i1, j0, j1 = _sphere_rect(ccx, ccy, ccz, brad[k], g[0], g[1], g[2], g[3], h, w)
        if i0 > i1 or j0 > j1:
            continue
        # the camera origin and the rays in the shape frame: o_l = R_s^T (o_w - t_s), d_l = R_s^T R_wc d_cam
        ox = -(R_s[k, 0, 0] * ex + R_s[k, 1, 0] * ey + R_s[k, 2, 0] * ez)
        oy = -(R_s[k, 0, 1] * ex + R_s[k, 1, 1] * ey + R_s[k, 2, 1] * ez)
        oz = -(R_s[k, 0, 2] * ex + R_s[k, 1, 2] * ey + R_s[k, 2, 2] * ez)
        M = np.empty((3, 3))
        for a in range(3):
            for b in range(3):
                M[a, b] = R_s[k, 0, a] * R_wc[0, b] + R_s[k, 1, a] * R_wc[1, b] + R_s[k, 2, a] * R_wc[2, b]
        a0, a1, a2 = par[k, 0], par[k, 1], par[k, 2]
        for i in range(i0, i1 + 1):
            for j in range(j0, j1 + 1):
                rx, ry, rz = rays[i, j, 0], rays[i, j, 1], rays[i, j, 2]
                dx = M[0, 0] * rx + M[0, 1] * ry + M[0, 2] * rz
                dy = M[1, 0] * rx + M[1, 1] * ry + M[1, 2] * rz
                dz = M[2, 0] * rx + M[2, 1] * ry + M[2, 2] * rz
                t = _primitive_entry(c, ox, oy, oz, dx, dy, dz, a0, a1, a2)
                if t < depth[i, j]:
                    depth[i, j] = t
                    index[i, j] = k


def _shape_parameters(shapes: Sequence[CollisionShape]) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """distance._KIND codes (-1 for meshes) and (S, 3) parameters: sphere (r), box (half sizes), cylinder
    and capsule (r, half length), as :class:`~rgbd_human_ssm.core.distance.RobotGeometry` builds them."""
    kind = np.array([_KIND.get(sh.kind, -1) for sh in shapes], dtype=np.int64)
    par = np.zeros((len(shapes), 3))
    for k, sh in enumerate(shapes):
        if sh.kind == "box":
            assert sh.size is not None
            par[k] = np.asarray(sh.size, dtype=np.float64) / 2.0
        elif sh.kind in ("sphere", "cylinder", "capsule"):
            par[k, :2] = (sh.radius, sh.length / 2.0)
    return kind, par


class RobotDepthRenderer:
    """The robot's collision geometry rendered into depth on the analysis grid (exact ray casting).

    Primitives (box, sphere, cylinder, capsule) are intersected analytically with each cell's ray (a
    compiled kernel, only over the cells inside the shape's projected bounding sphere): the exact depth of
    the geometry the distance code uses, not of a tessellation (an icosphere or 32-gon lies inside the
    primitive by up to millimetres, i.e. on the non-conservative side). Mesh shapes are cast with Embree
    (trimesh, as :class:`~rgbd_human_ssm.simulation.render.Renderer`); their intersectors are built once, in the
    mesh's own frame, and the rays are moved into that frame per call (float32 inside Embree: ~1e-6
    relative). Everything that depends only on the shapes and the camera is built once.

    Args:
        shapes: the robot's collision shapes (``RobotModel.collision_shapes`` order).
        camera: the depth image's pinhole camera (distortion ignored).
        decimation: the analysis grid's px step.
    """

    def __init__(self, shapes: Sequence[CollisionShape], camera: CameraIntrinsics, decimation: int = 4) -> None:
        self.shapes = list(shapes)
        self.grid = AnalysisGrid(camera, decimation)
        self._rays = self.grid.rays_camera()
        self._kind, self._par = _shape_parameters(self.shapes)
        self._brad = np.array([sh.bounding_radius() for sh in self.shapes], dtype=np.float64) * (1 + 1e-9) + 1e-9
        g = self.grid
        self._g = np.array(
            [(g.offset - camera.cx) / camera.fx, g.decimation / camera.fx, (g.offset - camera.cy) / camera.fy,
             g.decimation / camera.fy]
        )  # fmt: skip
        self._meshes: dict[int, object] = {}
        for k in np.flatnonzero(self._kind < 0):
            import trimesh
            from trimesh.ray.ray_pyembree import RayMeshIntersector

            from .geometry import primitive_mesh

            sh = self.shapes[k]
            V, F = primitive_mesh(sh.kind, sh.size, sh.radius, sh.length, sh.vertices, sh.faces)
            self._meshes[int(k)] = RayMeshIntersector(trimesh.Trimesh(V, F, process=False))

    def render(
        self, T_world_shapes: NDArray[np.float64], T_world_camera: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
        """Render the shapes at poses ``T_world_shapes`` (S, 4, 4) seen from ``T_world_camera`` (4, 4).

        Returns:
            depth: (h, w) float64, m along the optical z axis of the nearest robot surface (0 where the
                camera is inside a primitive), NaN where no shape is on the cell's ray.
            shape_index: (h, w) int64, the shape seen (collision_shapes order), -1 where none.
        """
        T = np.asarray(T_world_shapes, dtype=np.float64)
        S = len(self.shapes)
        if T.shape != (S, 4, 4):
            raise ValueError(f"expected {S} shape poses (S, 4, 4), got {T.shape}")
        Tc = np.asarray(T_world_camera, dtype=np.float64)
        if Tc.shape != (4, 4):
            raise ValueError(f"T_world_camera must be (4, 4), got {Tc.shape}")
        h, w = self.grid.h, self.grid.w
        depth = np.full((h, w), np.inf)
        index = np.full((h, w), -1, dtype=np.int64)
        R_wc, o_w = np.ascontiguousarray(Tc[:3, :3]), np.ascontiguousarray(Tc[:3, 3])
        _render_primitives(
            self._rays, R_wc, o_w, np.ascontiguousarray(T[:, :3, :3]), np.ascontiguousarray(T[:, :3, 3]),
            self._kind, self._par, self._brad, self._g, depth, index,
        )  # fmt: skip
        for k, caster in self._meshes.items():
            self._render_mesh(k, caster, T[k], R_wc, o_w, depth, index)
        depth[~np.isfinite(depth)] = np.nan
        return depth, index

    def _render_mesh(self, k, caster, T_k, R_wc, o_w, depth, index) -> None:  # type: ignore[no-untyped-def]
        e = T_k[:3, 3] - o_w
        c = R_wc.T @ e
        g = self._g
        i0, i1, j0, j1 = _sphere_rect(c[0], c[1], c[2], self._brad[k], g[0], g[1], g[2], g[3], *depth.shape)
        if i0 > i1 or j0 > j1:
            return
        rays = self._rays[i0 : i1 + 1, j0 : j1 + 1].reshape(-1, 3)
        R_s = T_k[:3, :3]
        d_local = rays @ (R_s.T @ R_wc).T
        o_local = R_s.T @ (o_w - T_k[:3, 3])
        loc, ray, _ = caster.intersects_location(np.tile(o_local, (len(rays), 1)), d_local, multiple_hits=False)
        if len(ray) == 0:
            return
        t = np.linalg.norm(loc - o_local, axis=1) / np.linalg.norm(d_local[ray], axis=1)
        wsub = j1 - j0 + 1
        ii, jj = i0 + ray // wsub, j0 + ray % wsub
        closer = t < depth[ii, jj]
        depth[ii[closer], jj[closer]] = t[closer]
        index[ii[closer], jj[closer]] = k


# ---------------------------------------------------------------------------------------- background


@dataclass
class BackgroundModel:
    """The static depth of the empty cell on the analysis grid.

    Attributes:
        depth: (h, w) float64, m along optical z, NaN = unknown (anything measured there is foreground).
        source: (h, w) int8: SOURCE_LEARNED (median of the observations), SOURCE_FLOOR (never observed:
            the floor plane along the ray), SOURCE_UNKNOWN (neither).
        observations: (h, w) int32, frames in which the cell had a valid, non-robot measurement.
        camera: the camera it was learned with (full resolution).
        T_world_camera: (4, 4) the camera pose it was learned with.
        decimation: the analysis grid's px step.
        floor_height: world z of the floor used for the fallback, m.
        frames: frames learned from.
    """

    depth: NDArray[np.float64]
    source: NDArray[np.int8]
    observations: NDArray[np.int32]
    camera: CameraIntrinsics
    T_world_camera: NDArray[np.float64]
    decimation: int
    floor_height: float = 0.0
    frames: int = 0

    def __post_init__(self) -> None:
        grid = self.grid
        self.T_world_camera = np.asarray(self.T_world_camera, dtype=np.float64)
        if self.T_world_camera.shape != (4, 4):
            raise ValueError(f"T_world_camera must be (4, 4), got {self.T_world_camera.shape}")
        for name in ("depth", "source", "observations"):
            a = getattr(self, name)
            if np.shape(a) != (grid.h, grid.w):
                raise ValueError(f"background {name} is {np.shape(a)}, expected the grid ({grid.h}, {grid.w})")

    @property
    def grid(self) -> AnalysisGrid:
        return AnalysisGrid(self.camera, self.decimation)

    @property
    def learned(self) -> bool:
        """Learned from depth frames of the empty cell (not :meth:`floor_only`): the static scene is known, so
        foreground is what is not it."""
        return self.frames > 0

    @classmethod
    def learn(
        cls,
        depth_frames: Iterable[NDArray[np.floating]],
        camera: CameraIntrinsics,
        T_world_camera: NDArray[np.float64],
        decimation: int = 4,
        robot_masks: Iterable[NDArray[np.bool_] | None] | None = None,
        *,
        floor_height: float = 0.0,
        depth_range: tuple[float, float] = (0.3, 8.0),
        min_observations: int = 1,
    ) -> BackgroundModel:
        """Learn from frames of the empty cell (a person passing briefly is removed by the median).

        Args:
            depth_frames: (H, W) full-resolution or (h, w) grid depth images, m, NaN or 0 = none.
            robot_masks: per frame, (H, W) or (h, w) bool where the robot was (excluded from that frame, so
                a moving robot does not become background), or None.
            min_observations: cells observed in fewer frames are treated as never observed.

        A cell's depth is the median of its valid, non-robot samples over the frames; a cell observed fewer
        than ``min_observations`` times falls back to the floor plane's depth along its ray (from the
        calibration) where the ray meets the floor, else NaN = unknown background.
        """
        grid = AnalysisGrid(camera, decimation)
        near, far = depth_range
        stack: list[NDArray[np.float32]] = []
        masks = iter(robot_masks) if robot_masks is not None else None
        for n, frame in enumerate(depth_frames):
            f = np.asarray(frame)
            if f.shape == (camera.height, camera.width):
                f = grid.sample(f)
            elif f.shape != (grid.h, grid.w):
                raise ValueError(
                    f"depth frame {n} is {f.shape}, expected ({camera.height}, {camera.width}) or the grid "
                    f"({grid.h}, {grid.w})"
                )
            z = f.astype(np.float32)  # (a copy)
            with np.errstate(invalid="ignore"):
                z[~((z >= near) & (z <= far))] = np.nan
            if masks is not None:
                m = next(masks, None)
                if m is not None:
                    z[grid.to_grid_mask(m, f"robot mask {n}")] = np.nan
            stack.append(z)
        if not stack:
            raise ValueError("no depth frames to learn the background from")
        S = np.stack(stack)
        obs = np.isfinite(S).sum(axis=0).astype(np.int32)
        learned = obs >= max(1, int(min_observations))
        med = np.full((grid.h, grid.w), np.nan)
        if learned.any():
            med[learned] = np.nanmedian(S[:, learned], axis=0)
        floor = floor_depth(grid, T_world_camera, floor_height)
        use_floor = ~learned & np.isfinite(floor)
        depth = np.where(learned, med, np.where(use_floor, floor, np.nan))
        source = np.where(learned, SOURCE_LEARNED, np.where(use_floor, SOURCE_FLOOR, SOURCE_UNKNOWN)).astype(np.int8)
        return cls(depth, source, obs, camera, np.asarray(T_world_camera, dtype=np.float64), decimation,
                   float(floor_height), len(stack))  # fmt: skip

    @classmethod
    def floor_only(
        cls,
        camera: CameraIntrinsics,
        T_world_camera: NDArray[np.float64],
        decimation: int = 4,
        floor_height: float = 0.0,
    ) -> BackgroundModel:
        """A background of the floor plane alone (NaN = unknown where a ray does not meet the floor)."""
        grid = AnalysisGrid(camera, decimation)
        floor = floor_depth(grid, T_world_camera, floor_height)
        source = np.where(np.isfinite(floor), SOURCE_FLOOR, SOURCE_UNKNOWN).astype(np.int8)
        obs = np.zeros((grid.h, grid.w), np.int32)
        return cls(floor, source, obs, camera, np.asarray(T_world_camera, dtype=np.float64), decimation,
                   float(floor_height), 0)  # fmt: skip

    def fractions(self) -> dict[str, float]:
        """Fractions of the grid cells that are learned, floor and unknown."""
        n = self.source.size
        return {
            "learned": float(np.count_nonzero(self.source == SOURCE_LEARNED)) / n,
            "floor": float(np.count_nonzero(self.source == SOURCE_FLOOR)) / n,
            "unknown": float(np.count_nonzero(self.source == SOURCE_UNKNOWN)) / n,
        }

    def check(
        self,
        camera: CameraIntrinsics,
        T_world_camera: NDArray[np.float64] | None = None,
        decimation: int | None = None,
        position_tolerance: float = 1e-3,
        angle_tolerance: float = 1e-3,
    ) -> None:
        """Raise ValueError naming the mismatch if this model was not learned with this camera (size,
        intrinsics to 0.01 px), grid (decimation) and pose (within ``position_tolerance`` m and
        ``angle_tolerance`` rad): a background from another view explains nothing."""
        c = self.camera
        if (camera.width, camera.height) != (c.width, c.height):
            raise ValueError(
                f"background was learned with a {c.width}x{c.height} camera, this camera is "
                f"{camera.width}x{camera.height}"
            )
        for name in ("fx", "fy", "cx", "cy"):
            a, b = getattr(c, name), getattr(camera, name)
            if abs(a - b) > 1e-2:
                raise ValueError(f"background was learned with {name} = {a:g} px, this camera has {name} = {b:g} px")
        if decimation is not None and int(decimation) != self.decimation:
            raise ValueError(f"background was learned with decimation {self.decimation}, the scene uses {decimation}")
        if T_world_camera is not None:
            T = np.asarray(T_world_camera, dtype=np.float64)
            dp = float(np.linalg.norm(T[:3, 3] - self.T_world_camera[:3, 3]))
            cos = (np.trace(self.T_world_camera[:3, :3].T @ T[:3, :3]) - 1.0) / 2.0
            ang = float(np.arccos(np.clip(cos, -1.0, 1.0)))
            if dp > position_tolerance or ang > angle_tolerance:
                raise ValueError(
                    f"background was learned with the camera at another pose ({dp * 1e3:.1f} mm and "
                    f"{math.degrees(ang):.3f} deg away; allowed {position_tolerance * 1e3:g} mm, "
                    f"{math.degrees(angle_tolerance):.3f} deg): learn it again"
                )

    def save(self, path: str | Path) -> Path:
        """Write an ``.npz`` (depth, source, observations, camera, decimation, camera pose, floor height)."""
        path = Path(path)
        if path.suffix != ".npz":
            path = path.with_name(path.name + ".npz")  # (numpy would append it anyway)
        c = self.camera
        np.savez_compressed(
            path,
            depth=self.depth.astype(np.float64),
            source=self.source.astype(np.int8),
            observations=self.observations.astype(np.int32),
            camera_size=np.array([c.width, c.height], np.int64),
            camera_k=np.array([c.fx, c.fy, c.cx, c.cy]),
            decimation=np.int64(self.decimation),
            T_world_camera=self.T_world_camera,
            floor_height=np.float64(self.floor_height),
            frames=np.int64(self.frames),
        )
        return path

    @classmethod
    def load(
        cls,
        path: str | Path,
        camera: CameraIntrinsics | None = None,
        T_world_camera: NDArray[np.float64] | None = None,
        decimation: int | None = None,
    ) -> BackgroundModel:
        """Read a model written by :meth:`save`; with ``camera`` (and ``T_world_camera``, ``decimation``)
        it is checked (:meth:`check`) against the camera it is to be used with (ValueError naming the
        mismatch). A file that is not such a model is a ValueError too."""
        path = Path(path)
        try:
            with np.load(path, allow_pickle=False) as f:
                w, h = (int(v) for v in f["camera_size"])
                fx, fy, cx, cy = (float(v) for v in f["camera_k"])
                model = cls(
                    np.asarray(f["depth"], dtype=np.float64),
                    np.asarray(f["source"], dtype=np.int8),
                    np.asarray(f["observations"], dtype=np.int32),
                    CameraIntrinsics(w, h, fx, fy, cx, cy),
                    np.asarray(f["T_world_camera"], dtype=np.float64),
                    int(f["decimation"]),
                    float(f["floor_height"]),
                    int(f["frames"]),
                )
        except (OSError, KeyError, ValueError, TypeError) as exc:
            raise ValueError(f"{path}: not a background model: {exc}") from exc
        if camera is not None:
            try:
                model.check(camera, T_world_camera, decimation)
            except ValueError as exc:
                raise ValueError(f"{path}: {exc}") from exc
        return model


# -------------------------------------------------------------------------------------- segmentation


class ForegroundRegion(NamedTuple):
    """Unexplained foreground (``SceneSegmentation.foreground_regions``): its cells' box ``(u0, v0, u1, v1)``
    in full-resolution pixels, the median of its points (3,) in world (m), the height its points reach (95th
    percentile of world z, m) and its size in cells."""

    box: NDArray[np.float64]
    centre: NDArray[np.float64]
    top: float
    cells: int


@dataclass
class SceneSegmentation:
    """One depth frame explained (grid (h, w); clouds in world, m).

    Attributes:
        labels: (h, w) int8 labels (NO_DEPTH, BACKGROUND, ROBOT, PERSON, UNKNOWN, OCCLUDER, NOISE).
        person_points: (N, 3) world points of the PERSON cells.
        person_rays: (N, 3) unit viewing directions in world (camera -> point).
        person_distance: (N,) signed distance of each point to the nearest robot shape, m (inf: no robot).
        unknown_points, unknown_rays, unknown_distance: the same for the UNKNOWN and OCCLUDER cells.
        person_stride, unknown_stride: the grid stride the cloud was taken at (1 = every cell; more when
            the cloud would exceed ``max_points``).
        counts: cells per label name (LABEL_NAMES).
        timings_ms: per stage and ``total``.
        grid: the analysis grid (camera, decimation).
        robot_depth: (h, w) the rendered robot depth, m (NaN = no robot on the ray, or no robot poses).
        depth: (h, w) the sampled measurement, m (NaN = none or outside depth_range).
        robot_cover: (h, w) bool, what :meth:`keypoint_on_robot` looks up.
        person_track: (N,) int32, the track id of the person whose fitted mesh explains each person point (-1:
            none), or None before mesh recovery attributes them (``core.mesh_recovery.explain_by_meshes``).
    """

    labels: NDArray[np.int8]
    person_points: NDArray[np.float64]
    person_rays: NDArray[np.float64]
    person_distance: NDArray[np.float64]
    unknown_points: NDArray[np.float64]
    unknown_rays: NDArray[np.float64]
    unknown_distance: NDArray[np.float64]
    person_stride: int
    unknown_stride: int
    counts: dict[str, int]
    timings_ms: dict[str, float]
    grid: AnalysisGrid
    robot_depth: NDArray[np.float64]
    depth: NDArray[np.float64]
    robot_cover: NDArray[np.bool_]
    person_track: NDArray[np.int32] | None = None

    def refutes(self, uv: NDArray[np.float64], min_measured: int) -> bool:
        """Whether the depth refutes a detected person whose visible keypoints are at full-resolution pixels
        ``uv`` (K, 2): at least ``min_measured`` of their cells measured, every measured one the static
        background or the robot (BACKGROUND, ROBOT: the camera saw the empty cell or the twin where the network
        puts a body; a real person there would be foreground in front of them), and fewer than
        ``min_measured`` foreground cells (PERSON, UNKNOWN, OCCLUDER) in the keypoints' box, widened by a
        quarter of its size each way (a person behind the robot, keypoints on the robot that hides them, still
        shows foreground around it: their head, legs or an arm). A cell without depth, noise or outside the
        image is no evidence either way; one foreground keypoint cell keeps the detection, and so do keypoints
        most of whose cells have no depth (a body the sensor does not measure)."""
        flat, inside = self.grid.cells(uv)
        lab = self.labels.ravel()[flat[inside]]
        measured = np.isin(lab, (BACKGROUND, ROBOT, PERSON, UNKNOWN, OCCLUDER))
        seen_through = np.isin(lab, (BACKGROUND, ROBOT))
        if not (min_measured > 0 and measured.sum() >= min_measured and seen_through.sum() == measured.sum()):
            return False
        if measured.sum() < 0.5 * len(lab):
            # most keypoints have no depth: a body the sensor does not measure (black clothes in IR stereo),
            # whose edge keypoints see the background beside it; not evidence that nobody is there
            return False
        cells = np.stack(np.unravel_index(flat[inside], self.labels.shape), axis=1)  # (k, 2) row, column
        lo, hi = cells.min(axis=0), cells.max(axis=0)
        pad = (hi - lo) // 4 + 1
        lo, hi = np.maximum(lo - pad, 0), np.minimum(hi + pad + 1, self.labels.shape)
        box = self.labels[lo[0] : hi[0], lo[1] : hi[1]]
        return int(np.isin(box, (PERSON, UNKNOWN, OCCLUDER)).sum()) < min_measured

    def foreground_regions(
        self,
        T_world_camera: NDArray[np.float64],
        min_height: float = 0.5,
        min_cells: int = 12,
        max_regions: int = 2,
    ) -> list[ForegroundRegion]:
        """Where the camera measured something that no person mask explains and that is tall enough to be a
        person, or the visible part of one: the connected components (8-neighbour) of UNKNOWN and OCCLUDER cells,
        after an opening by one cell (a mask's fringe, one or two cells wide, goes), of at least ``min_cells``
        cells whose measured points reach ``min_height`` m above the floor (world z = 0; their 95th percentile,
        ``T_world_camera`` (4, 4) the camera's optical frame in world): a person standing, crouching or with the
        legs hidden does, a crate or a cart's deck does not. Each a :class:`ForegroundRegion`, the largest first,
        at most ``max_regions``."""
        from scipy.ndimage import binary_opening, find_objects, label

        fg = np.isin(self.labels, (UNKNOWN, OCCLUDER))
        if not fg.any() or max_regions < 1:
            return []
        fg = binary_opening(fg, structure=np.ones((3, 3), bool))
        comp, n = label(fg, structure=np.ones((3, 3), bool))
        if n == 0:
            return []
        sizes = np.bincount(comp.ravel(), minlength=n + 1)
        d = self.grid.decimation
        T = np.asarray(T_world_camera, dtype=np.float64)
        found = []
        for k, sl in enumerate(find_objects(comp), start=1):
            if sl is None or sizes[k] < min_cells:
                continue
            rows, cols = np.nonzero(comp[sl] == k)
            rows, cols = rows + sl[0].start, cols + sl[1].start
            z = self.depth[rows, cols]
            ok = np.isfinite(z)
            if not ok.any():
                continue
            uv = np.stack([self.grid.u[cols[ok]], self.grid.v[rows[ok]]], axis=1).astype(np.float64)
            pw = self.grid.camera.back_project(uv, z[ok]) @ T[:3, :3].T + T[:3, 3]
            top = float(np.percentile(pw[:, 2], 95))
            if top < min_height:
                continue
            box = np.array([sl[1].start * d, sl[0].start * d, sl[1].stop * d, sl[0].stop * d], dtype=np.float64)
            found.append(ForegroundRegion(box, np.median(pw, axis=0), top, int(sizes[k])))
        found.sort(key=lambda r: -r.cells)
        return found[:max_regions]

    def keypoint_on_robot(self, uv: NDArray[np.float64]) -> NDArray[np.bool_]:
        """(K,) bool for full-resolution pixels ``uv`` (K, 2) (u, v): true where the cell is ROBOT, or where
        the robot is rendered and nothing was measured in front of it (the keypoint is on, or occluded by,
        the robot, so its depth is not the person's). False outside the image."""
        flat, inside = self.grid.cells(uv)
        return inside & self.robot_cover.ravel()[flat]


class DepthScene:
    """Segments depth frames of one fixed camera into robot, background, person and unknown occupancy.

    Args:
        shapes: the robot's collision shapes (``RobotModel.collision_shapes``), may be empty.
        camera: the depth image's camera (depth registered to it, e.g. aligned to colour).
        T_world_camera: (4, 4) the camera's optical frame in world.
        background: the learned empty cell (checked against the camera, pose and decimation), or None for
            the floor plane alone (:meth:`BackgroundModel.floor_only`).
        config: :class:`SceneConfig`.
    """

    def __init__(
        self,
        shapes: Sequence[CollisionShape],
        camera: CameraIntrinsics,
        T_world_camera: NDArray[np.float64],
        background: BackgroundModel | None = None,
        config: SceneConfig | None = None,
    ) -> None:
        from scipy.ndimage import maximum_filter, minimum_filter

        self.config = cfg = config or SceneConfig()
        self.camera = camera
        self.shapes = list(shapes)
        self.grid = grid = AnalysisGrid(camera, cfg.decimation)
        T = np.asarray(T_world_camera, dtype=np.float64)
        if T.shape != (4, 4) or not np.all(np.isfinite(T)):
            raise ValueError("T_world_camera must be a finite (4, 4) transform")
        self.T_world_camera = T
        if background is None:
            background = BackgroundModel.floor_only(camera, T, cfg.decimation, cfg.floor_height)
        else:
            background.check(camera, T, cfg.decimation)
        self.background = background
        self.renderer = RobotDepthRenderer(self.shapes, camera, cfg.decimation) if self.shapes else None
        self._kind, self._par = _shape_parameters(self.shapes)
        self._mesh_trees: dict[int, object] = {}
        if (self._kind < 0).any():
            from scipy.spatial import cKDTree

            for k in np.flatnonzero(self._kind < 0):
                self._mesh_trees[int(k)] = cKDTree(np.asarray(self.shapes[k].vertices, dtype=np.float64))
        R, o = T[:3, :3], T[:3, 3]
        rays = grid.rays_camera().reshape(-1, 3)
        self._origin = o.copy()
        rays_world = rays @ R.T  # (n, 3) with unit optical-z component: p = o + ray z
        self._rx, self._ry, self._rz = (np.ascontiguousarray(rays_world[:, i]) for i in range(3))
        self._unit_world = rays_world / np.linalg.norm(rays_world, axis=1, keepdims=True)
        # sigma(z) = k z^2 (depth_noise.StereoDepthNoise.sigma_z at the full-resolution focal length)
        self._k_sigma = float(cfg.noise.sigma_z(1.0, camera.fx))
        # background threshold per cell: foreground where z < limit (inf where the background is unknown)
        bg = background.depth
        finite = np.isfinite(bg)
        lo = minimum_filter(np.where(finite, bg, np.inf), size=3, mode="nearest")
        hi = maximum_filter(np.where(finite, bg, -np.inf), size=3, mode="nearest")
        edge = finite & np.isfinite(lo) & np.isfinite(hi) & (hi - lo > cfg.background_edge_jump)
        self.background_depth = np.where(edge, lo, bg)  # (h, w) m, the depth compared with
        ref = self.background_depth.ravel()
        with np.errstate(invalid="ignore"):
            limit = ref - (cfg.background_tolerance + cfg.noise_sigmas * self._k_sigma * ref**2)
        self._bg_limit = np.where(np.isfinite(limit), limit, np.inf)
        self._bg_learned = (background.source == SOURCE_LEARNED).ravel()
        # full-resolution 4-neighbours of each cell's pixel (flat indices), for the flying-pixel test
        W, H = camera.width, camera.height
        vv, uu = np.meshgrid(grid.v, grid.u, indexing="ij")
        nb = [
            (np.clip(vv + dv, 0, H - 1) * W + np.clip(uu + du, 0, W - 1)).ravel()
            for dv, du in ((-1, 0), (1, 0), (0, -1), (0, 1))
        ]
        self._neighbours = np.stack(nb)  # (4, n)
        self._dilate = (
            np.ones((2 * cfg.person_mask_dilation + 1,) * 2, np.uint8) if cfg.person_mask_dilation > 0 else None
        )

    def warmup(self) -> None:
        """Run the compiled kernels once (numba compiles or loads its cache on the first call)."""
        compile_kernels()

    def _points(self, cells: NDArray[np.int64], z: NDArray[np.float64]) -> tuple[NDArray, NDArray, NDArray]:
        """World coordinates X, Y, Z (each (N,), m) of the cells ``cells`` (flat) at depths ``z`` (n,)."""
        zc = z[cells]
        o = self._origin
        return (self._rx[cells] * zc + o[0], self._ry[cells] * zc + o[1], self._rz[cells] * zc + o[2])

    def _robot_distance(self, X: NDArray, Y: NDArray, Z: NDArray, T_shapes: NDArray[np.float64]) -> NDArray:
        """(N,) signed distance (m) of world points (X, Y, Z) to the nearest shape (distance.py's compiled
        primitive kernel; meshes: the distance to the nearest mesh vertex, an upper bound)."""
        S, N = len(self.shapes), len(X)
        if N == 0:
            return np.zeros(0)
        out = np.empty((S, N))
        _primitive_distances(
            X, Y, Z, np.ascontiguousarray(T_shapes[:, :3, :3]), np.ascontiguousarray(T_shapes[:, :3, 3]),
            self._kind, self._par, np.zeros(S), np.zeros(N), out,
        )  # fmt: skip
        for k, tree in self._mesh_trees.items():
            R, t = T_shapes[k, :3, :3], T_shapes[k, :3, 3]
            out[k] = tree.query((np.stack([X, Y, Z], axis=1) - t) @ R)[0]  # type: ignore[attr-defined]
        return out.min(axis=0)

    def _near_robot(self, zg: NDArray[np.float64], T_shapes: NDArray[np.float64], tol: float) -> NDArray[np.bool_]:
        """(h, w) cells whose measured point can be within ``tol`` of a shape: inside the shape's bounding
        sphere (inflated by the tolerance) on screen and in depth. Only these get the 3D test."""
        assert self.renderer is not None
        g, brad = self.renderer._g, self.renderer._brad
        R, o = self.T_world_camera[:3, :3], self._origin
        centres = (T_shapes[:, :3, 3] - o) @ R  # (S, 3) in the optical frame
        near = np.zeros(zg.shape, bool)
        h, w = zg.shape
        with np.errstate(invalid="ignore"):
            for k in range(len(self.shapes)):
                cx, cy, cz = (float(v) for v in centres[k])
                r = float(brad[k]) + tol
                i0, i1, j0, j1 = _sphere_rect(cx, cy, cz, r, g[0], g[1], g[2], g[3], h, w)
                if i0 > i1 or j0 > j1:
                    continue
                sub = zg[i0 : i1 + 1, j0 : j1 + 1]
                near[i0 : i1 + 1, j0 : j1 + 1] |= (sub >= cz - r) & (sub <= cz + r)
        return near

    def segment(
        self,
        depth: NDArray[np.floating],
        shape_poses: NDArray[np.float64] | None = None,
        person_mask: NDArray[np.bool_] | None = None,
        robot_dt: float = 0.0,
    ) -> SceneSegmentation:
        """Explain one depth frame (see the module docstring for the rules). ``robot_dt`` (s): the stamp
        difference between ``shape_poses`` and the frame; the robot's tolerance grows by how far it can have
        moved in it (``robot_max_speed`` times ``robot_dt``).

        Args:
            depth: (H, W) float m along optical z, NaN or 0 = no measurement (the camera's size).
            shape_poses: (S, 4, 4) ``T_world_shape`` of the robot at the frame's stamp, or None (no robot
                information: the robot is then foreground like anything else, conservative).
            person_mask: (H, W) (or grid (h, w)) bool, the pose network's person mask, or None.

        Returns:
            :class:`SceneSegmentation`.
        """
        cfg, grid = self.config, self.grid
        t0 = time.perf_counter()
        D = np.asarray(depth)
        if D.shape != (self.camera.height, self.camera.width):
            raise ValueError(f"depth is {D.shape}, the camera is ({self.camera.height}, {self.camera.width})")
        h, w = grid.h, grid.w
        n = h * w
        zg = grid.sample(D).astype(np.float64)
        near_lim, far_lim = cfg.depth_range
        with np.errstate(invalid="ignore"):
            valid_g = (zg >= near_lim) & (zg <= far_lim)
        zg[~valid_g] = np.nan
        z, valid = zg.ravel(), valid_g.ravel()
        t1 = time.perf_counter()

        # robot: the rendered depth (the noise band along the ray) and the 3D distance of the points near it
        has_robot = shape_poses is not None and self.renderer is not None
        if not (np.isfinite(robot_dt) and robot_dt >= 0):
            raise ValueError(f"robot_dt must be finite and >= 0, got {robot_dt}")
        robot_tol = cfg.robot_tolerance + cfg.robot_max_speed * robot_dt
        robot_depth = np.full(n, np.nan)
        dist = np.full(n, np.inf)
        robot = np.zeros(n, bool)
        front = np.zeros(n, bool)  # measured more than the robot band in front of the rendered robot
        T_shapes = np.zeros((0, 4, 4))
        t2 = t1
        if has_robot:
            T_shapes = np.asarray(shape_poses, dtype=np.float64)
            if T_shapes.shape != (len(self.shapes), 4, 4):
                raise ValueError(f"expected {len(self.shapes)} shape poses (S, 4, 4), got {T_shapes.shape}")
            assert self.renderer is not None
            robot_depth = self.renderer.render(T_shapes, self.T_world_camera)[0].ravel()
            t2 = time.perf_counter()
            with np.errstate(invalid="ignore"):
                band = robot_tol + cfg.noise_sigmas * self._k_sigma * robot_depth**2
                robot = np.abs(z - robot_depth) <= band
                front = z < robot_depth - band
            ci = np.flatnonzero(self._near_robot(zg, T_shapes, robot_tol).ravel())
            if len(ci):
                dist[ci] = self._robot_distance(*self._points(ci, z), T_shapes)
                robot[ci] |= dist[ci] <= robot_tol
        rendered = np.isfinite(robot_depth)
        occluder = front & ~robot
        if cfg.static_occluders and occluder.any():
            with np.errstate(invalid="ignore"):
                occluder &= ~(self._bg_learned & (z >= self._bg_limit))  # a static object in front of the robot
        t3 = time.perf_counter()

        # background and foreground, flying pixels
        with np.errstate(invalid="ignore"):
            fore = ((z < self._bg_limit) | occluder) & ~robot  # (NaN z: False)
        labels = np.where(valid, np.int8(BACKGROUND), np.int8(NO_DEPTH)).astype(np.int8)
        labels[robot] = ROBOT
        noise = np.zeros(n, bool)
        if cfg.flying_pixel_filter:
            fi = np.flatnonzero(fore)
            if len(fi):
                zf = z[fi]
                nbz = D.ravel()[self._neighbours[:, fi]].astype(np.float64)
                tol = cfg.background_tolerance + cfg.noise_sigmas * math.sqrt(2.0) * self._k_sigma * zf**2
                with np.errstate(invalid="ignore"):
                    supported = (np.abs(nbz - zf) <= tol).any(axis=0)
                noise[fi[~supported]] = True
                fore[fi[~supported]] = False
        t4 = time.perf_counter()
        # connected components of the foreground: the small ones are noise
        if cfg.min_blob_pixels > 1 and fore.any():
            import cv2

            _, comp, stats, _ = cv2.connectedComponentsWithStats(fore.reshape(h, w).view(np.uint8), connectivity=8)
            small = stats[:, cv2.CC_STAT_AREA] < cfg.min_blob_pixels
            small[0] = False  # (the background component)
            if small.any():
                drop = small[comp.ravel()]
                noise |= drop
                fore &= ~drop
        labels[noise] = NOISE
        t5 = time.perf_counter()

        # person / unknown, and their clouds
        if person_mask is not None and fore.any():
            pm = grid.to_grid_mask(person_mask, "person_mask")
            if self._dilate is not None:
                import cv2

                pm = cv2.dilate(pm.view(np.uint8), self._dilate).view(bool)
            person = fore & pm.ravel()
        else:
            if person_mask is not None:
                grid.to_grid_mask(person_mask, "person_mask")  # (checked all the same)
            person = np.zeros(n, bool)
        unknown = fore & ~person
        labels[person] = PERSON
        labels[unknown & ~occluder] = UNKNOWN
        labels[unknown & occluder] = OCCLUDER
        if has_robot:  # the robot distance of the foreground points not tested yet
            todo = np.flatnonzero(fore & np.isinf(dist))
            if len(todo):
                dist[todo] = self._robot_distance(*self._points(todo, z), T_shapes)
        pc, prays, pdist, ps = self._cloud(np.flatnonzero(person), z, dist, has_robot)
        uc, urays, udist, us = self._cloud(np.flatnonzero(unknown), z, dist, has_robot)
        # robot cover for keypoints: ROBOT, or the robot rendered with nothing measured in front of it
        cover = (labels == ROBOT) | (rendered & ~front)
        t6 = time.perf_counter()
        counts = {name: int(c) for name, c in zip(LABEL_NAMES.values(), np.bincount(labels, minlength=7), strict=True)}
        timings = {
            "sample": (t1 - t0) * 1e3,
            "render": (t2 - t1) * 1e3,
            "robot": (t3 - t2) * 1e3,
            "background": (t4 - t3) * 1e3,
            "blobs": (t5 - t4) * 1e3,
            "clouds": (t6 - t5) * 1e3,
            "total": (time.perf_counter() - t0) * 1e3,
        }
        return SceneSegmentation(
            labels.reshape(h, w), pc, prays, pdist, uc, urays, udist, ps, us, counts, timings, grid,
            robot_depth.reshape(h, w), zg, cover.reshape(h, w),
        )  # fmt: skip

    def surface_support(
        self, seg: SceneSegmentation, points_world: NDArray[np.float64], tolerance: float = 0.03
    ) -> NDArray[np.int8]:
        """(N,) int8, what this frame's depth says of each model surface point ``points_world`` (N, 3) (a fitted
        body mesh's vertices, world m): :data:`SUPPORT_SEEN` where the cell it projects to measured the
        person's (or unknown) foreground within ``tolerance + noise_sigmas sigma(z)`` of it along the ray;
        :data:`SUPPORT_FREE` where every cell of its 3x3 neighbourhood measured more than that beyond it
        (the camera saw through the point: nothing is there, whatever the model says); else
        :data:`SUPPORT_HIDDEN` (behind something nearer, e.g. the body's own front or the robot; no
        measurement; outside the view or behind the camera). The neighbourhood keeps a point on the
        silhouette's edge (a cell's width of the true surface) from being seen through."""
        from scipy.ndimage import minimum_filter

        if not (math.isfinite(tolerance) and tolerance >= 0):
            raise ValueError(f"tolerance must be finite and >= 0, got {tolerance}")
        P = np.asarray(points_world, dtype=np.float64).reshape(-1, 3)
        out = np.full(len(P), SUPPORT_HIDDEN, np.int8)
        if len(P) == 0:
            return out
        T = self.T_world_camera
        Pc = (P - T[:3, 3]) @ T[:3, :3]
        z = Pc[:, 2]
        ahead = z > 0.05
        uv = np.full((len(P), 2), np.nan)
        uv[ahead] = self.camera.project(Pc[ahead])
        flat, inside = self.grid.cells(uv)
        inside &= ahead
        D = seg.depth.ravel()
        with np.errstate(invalid="ignore"):
            nearest = minimum_filter(np.where(np.isfinite(seg.depth), seg.depth, -np.inf), size=3, mode="nearest")
            tol = tolerance + self.config.noise_sigmas * self._k_sigma * z**2
            lab = seg.labels.ravel()[flat]
            on_fore = (lab == PERSON) | (lab == UNKNOWN) | (lab == OCCLUDER)
            seen = inside & on_fore & (np.abs(D[flat] - z) <= tol)
            free = inside & (nearest.ravel()[flat] > z + tol)
        out[seen] = SUPPORT_SEEN
        out[free & ~seen] = SUPPORT_FREE
        return out

    def _cloud(
        self, cells: NDArray[np.int64], z: NDArray[np.float64], dist: NDArray[np.float64], has_robot: bool
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], int]:
        """Points (N, 3), unit rays (N, 3), robot distances (N,) and the stride of the cells ``cells`` (flat
        grid indices), bounded by ``max_points``: beyond it, every ``stride``-th cell in both grid directions
        (the smallest stride that fits) plus the ``keep_nearest`` cells nearest the robot."""
        cfg = self.config
        stride = 1
        if len(cells) > cfg.max_points:
            w = self.grid.w
            i, j = cells // w, cells % w
            keep = np.zeros(len(cells), bool)
            k = min(cfg.keep_nearest, len(cells)) if has_robot else 0
            if k > 0:
                keep[np.argpartition(dist[cells], k - 1)[:k]] = True
            stride = max(2, math.ceil(math.sqrt(len(cells) / cfg.max_points)))
            while True:
                sel = keep | ((i % stride == 0) & (j % stride == 0))
                if np.count_nonzero(sel) <= cfg.max_points:
                    break
                stride += 1
            cells = cells[sel]
        X, Y, Z = self._points(cells, z)
        return np.stack([X, Y, Z], axis=1), self._unit_world[cells], dist[cells], stride


def compile_kernels() -> None:
    """Compile (or load from numba's cache) the renderer's kernel and the distance kernel it uses."""
    from .distance import compile_kernels as distance_kernels

    distance_kernels()
    depth = np.full((1, 1), np.inf)
    index = np.full((1, 1), -1, np.int64)
    _render_primitives(
        np.array([[[0.0, 0.0, 1.0]]]), np.eye(3), np.zeros(3), np.eye(3)[None].copy(), np.array([[0.0, 0.0, 2.0]]),
        np.array([0], np.int64), np.array([[0.5, 0.0, 0.0]]), np.array([0.5]), np.array([0.0, 1.0, 0.0, 1.0]),
        depth, index,
    )  # fmt: skip
