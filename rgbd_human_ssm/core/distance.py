# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Exact minimum distance between a triangle mesh (the person) and a robot's collision shapes.

Method (exact, no per-frame BVH of the whole person):

1. Broad phase: the exact Euclidean distance of every mesh vertex to every primitive (box, sphere,
   cylinder, capsule: analytic, vectorised). A vertex lies on the mesh, so the smallest vertex distance ``U``
   is an upper bound of the mesh distance.
2. Pruning without loss: a distance function is 1-Lipschitz, so every point of a triangle is at least
   ``min(vertex distances) - longest edge`` from a shape. Triangles whose bound exceeds ``U`` cannot hold
   the minimum and are dropped.
3. Narrow phase: python-fcl computes the exact triangle-set-to-shape distance for the few triangles left
   (a small BVH, built in microseconds), for each shape whose bound can still beat the best so far.

The result equals the exact mesh-to-shapes distance up to fcl's numerical tolerance (~1e-9 m; tested
against brute force). Robot mesh shapes use the same scheme with the distance to the robot mesh's vertices
as the (upper-bound) broad phase and fcl for the exact narrow phase against the robot mesh's BVH, which is
built once. Inter-penetration gives distance 0 (contact) with the deepest vertex as the contact point.
Lengths in metres; poses ``T_world_shape`` (S, 4, 4).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import fcl
import numpy as np
from numpy.typing import NDArray

from .robot_model import CollisionShape

__all__ = ["DistanceResult", "RobotGeometry", "point_shape_distance"]


def point_shape_distance(shape: CollisionShape, points_local: NDArray[np.float64]) -> NDArray[np.float64]:
    """Signed Euclidean distance (m; negative inside) of (N, 3) points, in the shape's frame, to a primitive.

    For a mesh shape this is the (unsigned) distance to the nearest mesh vertex: an upper bound.
    """
    p = points_local
    if shape.kind == "sphere":
        return np.linalg.norm(p, axis=1) - shape.radius
    if shape.kind == "box":
        assert shape.size is not None
        q = np.abs(p) - shape.size / 2.0
        outside = np.linalg.norm(np.maximum(q, 0.0), axis=1)
        inside = np.minimum(np.max(q, axis=1), 0.0)
        return outside + inside
    if shape.kind == "cylinder":
        radial = np.hypot(p[:, 0], p[:, 1]) - shape.radius
        axial = np.abs(p[:, 2]) - shape.length / 2.0
        q = np.stack([radial, axial], axis=1)
        return np.linalg.norm(np.maximum(q, 0.0), axis=1) + np.minimum(np.max(q, axis=1), 0.0)
    if shape.kind == "capsule":
        z = np.clip(p[:, 2], -shape.length / 2.0, shape.length / 2.0)
        return np.linalg.norm(p - np.stack([np.zeros_like(z), np.zeros_like(z), z], axis=1), axis=1) - shape.radius
    from scipy.spatial import cKDTree

    assert shape.vertices is not None
    d, _ = cKDTree(shape.vertices).query(p)
    return d


def closest_point_on_shape(shape: CollisionShape, p: NDArray[np.float64]) -> NDArray[np.float64]:
    """Closest point (shape frame) of a primitive to a point ``p`` (3,) outside it, in the shape frame."""
    if shape.kind == "sphere":
        n = np.linalg.norm(p)
        return p * (shape.radius / n) if n > 0 else np.array([0.0, 0.0, shape.radius])
    if shape.kind == "box":
        assert shape.size is not None
        return np.clip(p, -shape.size / 2.0, shape.size / 2.0)
    if shape.kind == "cylinder":
        rho = float(np.hypot(p[0], p[1]))
        scale = min(1.0, shape.radius / rho) if rho > 0 else 0.0
        return np.array([p[0] * scale, p[1] * scale, np.clip(p[2], -shape.length / 2.0, shape.length / 2.0)])
    if shape.kind == "capsule":
        axis = np.array([0.0, 0.0, np.clip(p[2], -shape.length / 2.0, shape.length / 2.0)])
        d = p - axis
        n = np.linalg.norm(d)
        return axis + (d * (shape.radius / n) if n > 0 else np.array([shape.radius, 0.0, 0.0]))
    raise ValueError("closest_point_on_shape is for primitives")


def _fcl_geometry(shape: CollisionShape) -> fcl.CollisionGeometry:
    if shape.kind == "sphere":
        return fcl.Sphere(shape.radius)
    if shape.kind == "box":
        assert shape.size is not None
        return fcl.Box(*[float(v) for v in shape.size])
    if shape.kind == "cylinder":
        return fcl.Cylinder(shape.radius, shape.length)
    if shape.kind == "capsule":
        return fcl.Capsule(shape.radius, shape.length)
    assert shape.vertices is not None and shape.faces is not None
    m = fcl.BVHModel()
    m.beginModel(len(shape.vertices), len(shape.faces))
    m.addSubModel(shape.vertices, shape.faces)
    m.endModel()
    return m


def _fcl_transform(T: NDArray[np.float64]) -> fcl.Transform:
    return fcl.Transform(np.ascontiguousarray(T[:3, :3]), np.ascontiguousarray(T[:3, 3]))


@dataclass(frozen=True)
class DistanceResult:
    """The closest pair between the person and the robot.

    Attributes:
        distance: m, >= 0 (0 on contact or penetration).
        point_human: (3,) the closest point on the person's mesh, world frame, m.
        point_robot: (3,) the closest point on the robot, world frame, m.
        shape_index: index of the robot collision shape (RobotModel.collision_shapes order).
        face_index: index of the person's triangle that holds ``point_human``.
        candidates: triangles that reached the narrow phase (for cost accounting).
    """

    distance: float
    point_human: NDArray[np.float64]
    point_robot: NDArray[np.float64]
    shape_index: int
    face_index: int
    candidates: int


class RobotGeometry:
    """A robot's collision shapes as fcl objects (built once; only poses change per call)."""

    def __init__(self, shapes: Sequence[CollisionShape]) -> None:
        if not shapes:
            raise ValueError("the robot has no collision shapes")
        self.shapes = list(shapes)
        self._objects = [fcl.CollisionObject(_fcl_geometry(s), fcl.Transform()) for s in self.shapes]
        self._req = fcl.DistanceRequest(enable_nearest_points=True, enable_signed_distance=False)

    def distance(
        self,
        vertices: NDArray[np.float64],
        faces: NDArray[np.int64],
        T_world_shapes: NDArray[np.float64],
        shape_padding: NDArray[np.float64] | None = None,
        face_padding: NDArray[np.float64] | None = None,
    ) -> DistanceResult:
        """Exact minimum distance between the mesh (vertices (V, 3) world, faces (F, 3)) and the shapes.

        ``shape_padding`` (S,) and ``face_padding`` (F,) (m, >= 0) inflate shapes and triangles: the result is
        the smallest ``d(triangle, shape) - pad_shape - pad_triangle`` (clamped at 0), with its points on the
        unpadded geometry. Pruning is lossless with paddings too (each padded distance is 1-Lipschitz)."""
        V = np.asarray(vertices, dtype=np.float64)
        F = np.asarray(faces, dtype=np.int64)
        T = np.asarray(T_world_shapes, dtype=np.float64)
        S = len(self.shapes)
        if T.shape != (S, 4, 4):
            raise ValueError(f"expected {S} shape poses, got {T.shape}")
        pad_s = np.zeros(S) if shape_padding is None else np.asarray(shape_padding, dtype=np.float64)
        pad_f = None if face_padding is None else np.asarray(face_padding, dtype=np.float64)
        # a vertex's padding: the largest of its triangles' (an upper bound for the triangles around it)
        if pad_f is not None and pad_f.any():
            pad_v = np.zeros(len(V))
            np.maximum.at(pad_v, F.ravel(), np.repeat(pad_f, 3))
        else:
            pad_v, pad_f = None, None
        # 1. broad phase, hierarchical: bounding spheres of vertex clusters (fixed membership, radii measured
        # on this mesh, so the bounds hold for any pose) against every shape; exact vertex distances only in
        # clusters that can still hold the minimum
        E = self._edges(F)
        V32 = V.astype(np.float32)
        L = float(np.sqrt(np.max(np.sum((V32[E[:, 0]] - V32[E[:, 1]]) ** 2, axis=1)))) * (1 + 1e-6) if len(E) else 0.0
        spread = 0.0 if pad_f is None else float(pad_f.max() - pad_f.min())
        perm, starts, cid = self._clusters(V, F)
        Vp = V[perm]
        counts = np.diff(np.append(starts, len(V)))
        centers = np.add.reduceat(Vp, starts, axis=0) / counts[:, None]
        radii = np.maximum.reduceat(np.linalg.norm(Vp - centers[cid], axis=1), starts)
        pad_vp = None if pad_v is None else pad_v[perm]
        cpad = np.zeros(len(starts)) if pad_vp is None else np.maximum.reduceat(pad_vp, starts)
        lb = np.empty((len(starts), S))
        for k, shape in enumerate(self.shapes):
            R, t = T[k, :3, :3], T[k, :3, 3]
            lb[:, k] = point_shape_distance(shape, (centers - t) @ R) - radii - pad_s[k] - cpad
        vd = np.full((len(V), S), np.inf)  # exact padded vertex distances where evaluated (perm order)
        upper = np.inf
        for _ in range(2):  # pass 1: the most promising cluster per shape gives a bound; pass 2: all that can beat it
            for k, shape in enumerate(self.shapes):
                sel = (
                    np.flatnonzero(lb[:, k] < upper + L + spread) if np.isfinite(upper) else [int(np.argmin(lb[:, k]))]
                )
                for c in sel:
                    a, b = starts[c], starts[c] + counts[c]
                    if np.isfinite(vd[a, k]):
                        continue
                    R, t = T[k, :3, :3], T[k, :3, 3]
                    d = point_shape_distance(shape, (Vp[a:b] - t) @ R) - pad_s[k]
                    vd[a:b, k] = d if pad_vp is None else d - pad_vp[a:b]
            upper = float(vd.min())
        # back to vertex order
        vd_full = np.full((len(V), S), np.inf)
        vd_full[perm] = vd
        vd = vd_full
        best_v, best_k = np.unravel_index(int(np.argmin(vd)), vd.shape)
        upper = float(vd[best_v, best_k])
        if upper <= 0.0:  # a vertex inside a (padded) shape: contact
            face = int(self._vertex_faces(F, len(V))[best_v][0]) if len(F) else -1
            return DistanceResult(0.0, V[best_v].copy(), V[best_v].copy(), int(best_k), face, 0)
        # 2. prune: every point of a triangle is within the longest edge L of each of its vertices, so only
        # triangles with a vertex closer than (best + L + the padding spread) can beat the best so far (vertices
        # not evaluated above are in clusters bounded farther than that)
        vf = self._vertex_faces(F, len(V))
        best = (upper, V[best_v].copy(), None, int(best_k), -1)
        candidates = 0
        col_min = vd.min(axis=0)
        for k in np.argsort(col_min):
            if col_min[k] - L - spread >= best[0]:
                break  # sorted: no later shape can do better
            near = np.flatnonzero(vd[:, k] < best[0] + L + spread)
            cand = np.unique(np.concatenate([vf[i] for i in near])) if len(near) else near
            if len(cand) == 0:
                continue
            # the same bound per triangle with its own longest edge (unevaluated vertices count as infinitely
            # far: they lie in clusters bounded beyond best + L)
            tri = V[F[cand]]
            own = np.sqrt(np.max(np.sum((tri - np.roll(tri, 1, axis=1)) ** 2, axis=2), axis=1))
            # (vd holds each vertex's largest padding; the triangle's own padding replaces it)
            vt = vd[F[cand], k] if pad_f is None else vd[F[cand], k] + pad_v[F[cand]] - pad_f[cand][:, None]
            cand = cand[vt.min(axis=1) - own < best[0]]
            if len(cand) == 0:
                continue
            groups = [cand] if pad_f is None else [cand[pad_f[cand] == g] for g in np.unique(pad_f[cand])]
            for grp in groups:
                candidates += len(grp)
                g_pad = 0.0 if pad_f is None else float(pad_f[grp[0]])
                sub_v, inverse = np.unique(F[grp].ravel(), return_inverse=True)
                model = fcl.BVHModel()
                model.beginModel(len(sub_v), len(grp))
                model.addSubModel(V[sub_v], inverse.reshape(-1, 3))
                model.endModel()
                human = fcl.CollisionObject(model, fcl.Transform())
                self._objects[k].setTransform(_fcl_transform(T[k]))
                res = fcl.DistanceResult()
                d = max(0.0, fcl.distance(human, self._objects[k], self._req, res)) - pad_s[k] - g_pad
                d = max(d, 0.0)
                if d < best[0]:
                    p0, p1 = (np.asarray(p, dtype=np.float64) for p in res.nearest_points)
                    # fcl may return the pair in either order: the human point lies on the candidate triangles
                    face_local = res.b1 if res.b1 >= 0 else res.b2
                    best = (float(d), p0, p1, int(k), int(grp[face_local]) if 0 <= face_local < len(grp) else -1)
        d, ph, pr, k, face = best
        if pr is None:  # the vertex bound was already optimal: the robot point is the vertex's projection
            face = int(vf[best_v][0]) if len(F) else -1
            pr = self._refine(k, T[k], V[F[face]], ph)[1] if face >= 0 else ph
        else:
            ph, pr = self._order_points(ph, pr, V, F, face)
            raw = d + pad_s[k] + (0.0 if pad_f is None or face < 0 else pad_f[face])
            if abs(np.linalg.norm(ph - pr) - raw) > 1e-6 and face >= 0 and d > 0:
                # fcl's nearest points are unreliable for some shape pairs: recover them on the known triangle
                ph, pr = self._refine(k, T[k], V[F[face]], ph)
        return DistanceResult(d, ph, pr, k, face, candidates)

    def _edges(self, F: NDArray[np.int64]) -> NDArray[np.int64]:
        """The mesh's unique edges (E, 2), cached per faces array (a body model's faces never change)."""
        key = (F.shape, F.ctypes.data, int(F[:3].sum()) if len(F) else 0)
        if getattr(self, "_edge_key", None) != key:
            e = np.sort(np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1)
            self._edge_cache = np.unique(e, axis=0)
            self._edge_key = key
        return self._edge_cache

    def _clusters(
        self, V: NDArray[np.float64], F: NDArray[np.int64], cell: float = 0.08
    ) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64]]:
        """Vertex clusters (a grid of ``cell`` m on the first mesh seen with these faces; membership fixed):
        a permutation that groups them, each cluster's start in it, and each permuted vertex's cluster."""
        key = (F.shape, F.ctypes.data, int(F[:3].sum()) if len(F) else 0, len(V))
        if getattr(self, "_cl_key", None) != key:
            g = np.floor((V - V.min(axis=0)) / cell).astype(np.int64)
            _, label = np.unique(g, axis=0, return_inverse=True)
            label = label.ravel()
            perm = np.argsort(label, kind="stable")
            counts = np.bincount(label)
            starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
            self._cl_cache = (perm, starts, np.repeat(np.arange(len(counts)), counts))
            self._cl_key = key
        return self._cl_cache

    def _vertex_faces(self, F: NDArray[np.int64], n_vertices: int) -> list[NDArray[np.int64]]:
        """For each vertex, the triangles that use it (cached per faces array)."""
        key = (F.shape, F.ctypes.data, int(F[:3].sum()) if len(F) else 0, n_vertices)
        if getattr(self, "_vf_key", None) != key:
            flat = F.ravel()
            order = np.argsort(flat, kind="stable")
            counts = np.bincount(flat, minlength=n_vertices)
            self._vf_cache = np.split(order // 3, np.cumsum(counts)[:-1])
            self._vf_key = key
        return self._vf_cache

    def _refine(
        self,
        k: int,
        T: NDArray[np.float64],
        triangle: NDArray[np.float64],
        start: NDArray[np.float64],
        iters: int = 200,
        tol: float = 1e-12,
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Closest points of one triangle and shape k by alternating projections (both are convex)."""
        import trimesh

        shape = self.shapes[k]
        R, t = T[:3, :3], T[:3, 3]
        ph = np.asarray(start, dtype=np.float64)
        if shape.kind == "mesh":
            return ph, ph
        prev = np.inf
        for _ in range(iters):
            pr = closest_point_on_shape(shape, (ph - t) @ R) @ R.T + t
            ph = trimesh.triangles.closest_point(triangle[None], pr[None])[0]
            gap = float(np.linalg.norm(ph - pr))
            if prev - gap < tol:
                break
            prev = gap
        return ph, pr

    def _order_points(self, p0, p1, V, F, face):
        """Return (human point, robot point): the human point is the one on the person's triangle."""
        import trimesh

        if face < 0:
            return p0, p1
        tri = V[F[face]][None]
        c0 = trimesh.triangles.closest_point(tri, p0[None])[0]
        c1 = trimesh.triangles.closest_point(tri, p1[None])[0]
        return (p0, p1) if np.linalg.norm(c0 - p0) <= np.linalg.norm(c1 - p1) else (p1, p0)
