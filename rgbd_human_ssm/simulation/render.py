# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""A ray-casting RGB-D renderer for synthetic work cells (CPU, trimesh + Embree): what ``rgbd-ssm synth`` draws.

Exact depth: every pixel's ray (through the pixel centre) is intersected with analytic planes (floor,
walls) and with triangle meshes (person, robot) by Embree; the nearest hit wins. Depth is along the camera's
optical z axis, metres; NaN where nothing is hit. Colour is Lambert shading of per-face (or smoothly
interpolated) colours under one directional light plus ambient. Also returned: the object label and the
triangle hit at each pixel, and |cos| of the incidence angle (for the depth noise model).

Frames: ``T_world_camera`` (4, 4) places the REP 103 optical frame (x right, y down, z forward) in world.
The collision primitives' meshes come from :func:`rgbd_human_ssm.core.geometry.primitive_mesh`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ..core.camera import CameraIntrinsics

__all__ = ["MeshObject", "Plane", "RenderResult", "Renderer", "look_at"]

LABEL_NONE = -1


def look_at(eye: Sequence[float], target: Sequence[float], up: Sequence[float] = (0.0, 0.0, 1.0)) -> NDArray:
    """``T_world_camera`` of an optical frame at ``eye`` looking at ``target`` (image up ~ ``up``)."""
    eye_v, tgt = np.asarray(eye, dtype=np.float64), np.asarray(target, dtype=np.float64)
    z = tgt - eye_v
    z /= np.linalg.norm(z)
    x = np.cross(z, np.asarray(up, dtype=np.float64))
    if np.linalg.norm(x) < 1e-9:
        raise ValueError("look_at: the view direction is parallel to up")
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3] = x, y, z, eye_v
    return T


@dataclass(frozen=True)
class Plane:
    """An infinite plane ``n . p = offset`` (n unit, world frame) with a two-tone checker of ``tile`` m."""

    normal: tuple[float, float, float]
    offset: float
    color: tuple[float, float, float]
    color2: tuple[float, float, float] | None = None
    tile: float = 0.5
    label: int = 0


@dataclass
class MeshObject:
    """A triangle mesh in world coordinates with per-face colours (F, 3) in [0, 1], and an object label.

    ``smooth``: interpolate vertex normals (for a body), else flat shading (for machined parts).
    """

    vertices: NDArray[np.float64]
    faces: NDArray[np.int64]
    face_colors: NDArray[np.float64]
    label: int
    smooth: bool = False


@dataclass
class RenderResult:
    """color (H, W, 3) uint8 RGB; depth (H, W) float64 m (NaN: nothing); label (H, W) int16 (-1: nothing);
    face (H, W) int64 triangle index within its mesh object (-1 elsewhere); cos_incidence (H, W)."""

    color: NDArray[np.uint8]
    depth: NDArray[np.float64]
    label: NDArray[np.int16]
    face: NDArray[np.int64]
    cos_incidence: NDArray[np.float64]
    timings_ms: dict[str, float] = field(default_factory=dict)


class Renderer:
    """Renders planes and meshes seen by one pinhole camera (no distortion)."""

    def __init__(
        self,
        camera: CameraIntrinsics,
        light_dir_world: Sequence[float] = (0.4, 0.3, -1.0),
        ambient: float = 0.35,
        background: Sequence[float] = (0.05, 0.05, 0.06),
    ) -> None:
        self.camera = camera
        d = np.asarray(light_dir_world, dtype=np.float64)
        self.light = d / np.linalg.norm(d)  # direction the light travels
        self.ambient = ambient
        self.background_color = np.asarray(background, dtype=np.float64)
        self._rays_cam = camera.rays().reshape(-1, 3)  # z = 1

    def background(
        self, T_world_camera: NDArray[np.float64], planes: Sequence[Plane], meshes: Sequence[MeshObject] = ()
    ) -> RenderResult:
        """Render the static part of a scene once (then pass it to :meth:`render` for every frame)."""
        return self.render(T_world_camera, planes, meshes, full_frame=True)

    def render(
        self,
        T_world_camera: NDArray[np.float64],
        planes: Sequence[Plane],
        meshes: Sequence[MeshObject],
        background: RenderResult | None = None,
        full_frame: bool = False,
    ) -> RenderResult:
        """Render ``planes`` and ``meshes`` (or ``meshes`` over a :meth:`background` of the same camera pose)."""
        import time

        import trimesh
        from trimesh.ray.ray_pyembree import RayMeshIntersector

        t0 = time.perf_counter()
        cam = self.camera
        n = cam.width * cam.height
        R, origin = T_world_camera[:3, :3], T_world_camera[:3, 3]
        key = T_world_camera.tobytes()
        if getattr(self, "_dirs_key", None) != key:
            self._dirs_key = key
            self._dirs = self._rays_cam @ R.T  # world directions with unit optical-z component
            self._unit = self._dirs / np.linalg.norm(self._dirs, axis=1, keepdims=True)
        dirs, unit = self._dirs, self._unit
        if background is not None:
            depth = np.where(np.isnan(background.depth.ravel()), np.inf, background.depth.ravel())
            color = background.color.reshape(-1, 3).astype(np.float64) / 255.0
            label = background.label.ravel().copy()
            face = background.face.ravel().copy()
            cosi = background.cos_incidence.ravel().copy()
            planes = ()
        else:
            depth = np.full(n, np.inf)
            color = np.tile(self.background_color, (n, 1))
            label = np.full(n, LABEL_NONE, dtype=np.int16)
            face = np.full(n, -1, dtype=np.int64)
            cosi = np.zeros(n)
        for pl in planes:
            nrm = np.asarray(pl.normal, dtype=np.float64)
            denom = dirs @ nrm
            with np.errstate(divide="ignore", invalid="ignore"):
                t = (pl.offset - origin @ nrm) / denom
            hit = np.isfinite(t) & (t > 1e-6) & (t < depth)
            if not hit.any():
                continue
            p = origin + dirs[hit] * t[hit, None]
            c = np.asarray(pl.color, dtype=np.float64)
            if pl.color2 is not None:
                a = np.argsort(np.abs(nrm))[:2]  # the two in-plane axes
                chk = (np.floor(p[:, a[0]] / pl.tile) + np.floor(p[:, a[1]] / pl.tile)).astype(np.int64) % 2 == 1
                cols = np.where(chk[:, None], np.asarray(pl.color2, dtype=np.float64), c)
            else:
                cols = np.tile(c, (int(hit.sum()), 1))
            facing = nrm if np.dot(nrm, -unit[hit][0]) >= 0 else -nrm
            shade = self.ambient + (1 - self.ambient) * np.clip(-(self.light @ facing), 0.0, 1.0)
            depth[hit] = t[hit]
            color[hit] = cols * shade
            label[hit] = pl.label
            face[hit] = -1
            cosi[hit] = np.abs(unit[hit] @ nrm)
        t1 = time.perf_counter()
        if meshes:
            offsets = np.cumsum([0] + [len(m.vertices) for m in meshes])
            foffsets = np.cumsum([0] + [len(m.faces) for m in meshes])
            V = np.vstack([m.vertices for m in meshes])
            F = np.vstack([m.faces + o for m, o in zip(meshes, offsets[:-1], strict=True)])
            mesh = trimesh.Trimesh(V, F, process=False)
            # only the rays inside the meshes' projected bounding box (in front of the camera)
            Vc = (V - origin) @ R
            front = Vc[:, 2] > 1e-3
            if front.any():
                uv = cam.project(Vc[front])
                u0, v0 = np.floor(uv.min(0)).astype(int) - 1
                u1, v1 = np.ceil(uv.max(0)).astype(int) + 1
                u0, v0 = max(u0, 0), max(v0, 0)
                u1, v1 = min(u1, cam.width - 1), min(v1, cam.height - 1)
                if full_frame or (Vc[:, 2] <= 1e-3).any():  # behind the camera too: cast every ray
                    u0, v0, u1, v1 = 0, 0, cam.width - 1, cam.height - 1
                if u1 >= u0 and v1 >= v0:
                    uu, vv = np.meshgrid(np.arange(u0, u1 + 1), np.arange(v0, v1 + 1))
                    idx = (vv * cam.width + uu).ravel()
                    caster = RayMeshIntersector(mesh)
                    tri, ray, loc = caster.intersects_id(
                        np.tile(origin, (len(idx), 1)), dirs[idx], multiple_hits=False, return_locations=True
                    )
                    pix = idx[ray]
                    z = (loc - origin) @ R[:, 2]
                    closer = z < depth[pix]
                    pix, tri, loc, z = pix[closer], tri[closer], loc[closer], z[closer]
                    obj = np.searchsorted(foffsets, tri, side="right") - 1
                    fn = mesh.face_normals[tri]
                    normals = fn
                    smooth_objs = [i for i, m in enumerate(meshes) if m.smooth]
                    if smooth_objs:
                        sm = np.isin(obj, smooth_objs)
                        if sm.any():
                            bary = trimesh.triangles.points_to_barycentric(mesh.triangles[tri[sm]], loc[sm])
                            vn = mesh.vertex_normals[F[tri[sm]]]  # (k, 3, 3)
                            nn = np.einsum("kj,kjd->kd", bary, vn)
                            normals = fn.copy()
                            normals[sm] = nn / np.linalg.norm(nn, axis=1, keepdims=True)
                    facing = np.where((normals * unit[pix]).sum(1, keepdims=True) > 0, -normals, normals)
                    shade = self.ambient + (1 - self.ambient) * np.clip(-(facing @ self.light), 0.0, 1.0)
                    base = np.vstack([m.face_colors for m in meshes])[tri]
                    depth[pix] = z
                    color[pix] = base * shade[:, None]
                    label[pix] = np.asarray([m.label for m in meshes], dtype=np.int16)[obj]
                    face[pix] = tri - foffsets[obj]
                    cosi[pix] = np.abs((unit[pix] * fn).sum(1))
        t2 = time.perf_counter()
        depth[~np.isfinite(depth)] = np.nan
        H, W = cam.height, cam.width
        rgb = np.clip(np.rint(color * 255.0), 0, 255).astype(np.uint8).reshape(H, W, 3)
        return RenderResult(
            rgb,
            depth.reshape(H, W),
            label.reshape(H, W),
            face.reshape(H, W),
            cosi.reshape(H, W),
            {"planes": (t1 - t0) * 1e3, "meshes": (t2 - t1) * 1e3},
        )
