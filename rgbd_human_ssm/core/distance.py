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
from numba import njit
from numpy.typing import NDArray

from .robot_model import CollisionShape

__all__ = ["DistanceResult", "RobotGeometry", "compile_kernels", "point_shape_distance"]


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


_KIND = {"sphere": 0, "box": 1, "cylinder": 2, "capsule": 3}


@njit(cache=True, nogil=True)
def _primitive_distances(X, Y, Z, R, t, kind, par, pad_s, pad_v, out):  # pragma: no cover - compiled
    """out[k, i] = signed distance of vertex i (columns X, Y, Z) to primitive k (in its frame ``R, t``)
    - pad_s[k] - pad_v[i]; shapes with kind < 0 (meshes) are left untouched. Same formulas as
    :func:`point_shape_distance`; one branch-free loop per shape so that it vectorises."""
    n = X.shape[0]
    for k in range(kind.shape[0]):
        c = kind[k]
        r00, r01, r02 = R[k, 0, 0], R[k, 0, 1], R[k, 0, 2]
        r10, r11, r12 = R[k, 1, 0], R[k, 1, 1], R[k, 1, 2]
        r20, r21, r22 = R[k, 2, 0], R[k, 2, 1], R[k, 2, 2]
        tx, ty, tz = t[k, 0], t[k, 1], t[k, 2]
        a0, a1, a2 = par[k, 0], par[k, 1], par[k, 2]
        ps = pad_s[k]
        o = out[k]
        if c == 0:
            for i in range(n):
                px, py, pz = X[i] - tx, Y[i] - ty, Z[i] - tz
                x = px * r00 + py * r10 + pz * r20
                y = px * r01 + py * r11 + pz * r21
                z = px * r02 + py * r12 + pz * r22
                o[i] = np.sqrt(x * x + y * y + z * z) - a0 - ps - pad_v[i]
        elif c == 1:
            for i in range(n):
                px, py, pz = X[i] - tx, Y[i] - ty, Z[i] - tz
                qx = abs(px * r00 + py * r10 + pz * r20) - a0
                qy = abs(px * r01 + py * r11 + pz * r21) - a1
                qz = abs(px * r02 + py * r12 + pz * r22) - a2
                ox, oy, oz = max(qx, 0.0), max(qy, 0.0), max(qz, 0.0)
                o[i] = np.sqrt(ox * ox + oy * oy + oz * oz) + min(max(qx, max(qy, qz)), 0.0) - ps - pad_v[i]
        elif c == 2:
            for i in range(n):
                px, py, pz = X[i] - tx, Y[i] - ty, Z[i] - tz
                x = px * r00 + py * r10 + pz * r20
                y = px * r01 + py * r11 + pz * r21
                z = px * r02 + py * r12 + pz * r22
                qr = np.sqrt(x * x + y * y) - a0
                qa = abs(z) - a1
                orr, oa = max(qr, 0.0), max(qa, 0.0)
                o[i] = np.sqrt(orr * orr + oa * oa) + min(max(qr, qa), 0.0) - ps - pad_v[i]
        elif c == 3:
            for i in range(n):
                px, py, pz = X[i] - tx, Y[i] - ty, Z[i] - tz
                x = px * r00 + py * r10 + pz * r20
                y = px * r01 + py * r11 + pz * r21
                z = px * r02 + py * r12 + pz * r22
                dz = z - min(max(z, -a1), a1)
                o[i] = np.sqrt(x * x + y * y + dz * dz) - a0 - ps - pad_v[i]


@njit(cache=True, nogil=True)
def _vertex_reach(X, Y, Z, E0, E1, ve_ptr, ve_idx):  # pragma: no cover - compiled
    """Each vertex's longest incident edge (edge lengths first, then a max over each vertex's edges)."""
    m = E0.shape[0]
    l2 = np.empty(m)
    for e in range(m):
        a, b = E0[e], E1[e]
        dx, dy, dz = X[a] - X[b], Y[a] - Y[b], Z[a] - Z[b]
        l2[e] = dx * dx + dy * dy + dz * dz
    n = ve_ptr.shape[0] - 1
    r = np.zeros(n)
    for v in range(n):
        best = 0.0
        for j in range(ve_ptr[v], ve_ptr[v + 1]):
            if l2[ve_idx[j]] > best:
                best = l2[ve_idx[j]]
        r[v] = np.sqrt(best)
    return r


@njit(cache=True, nogil=True)
def closest_point_on_triangle(p, a, b, c):  # pragma: no cover - compiled
    """The point of triangle (a, b, c) closest to p (all (3,) float64), by Voronoi regions (Ericson,
    Real-Time Collision Detection, 5.1.5)."""
    ab, ac, ap = b - a, c - a, p - a
    d1, d2 = ab @ ap, ac @ ap
    if d1 <= 0.0 and d2 <= 0.0:
        return a.copy()
    bp = p - b
    d3, d4 = ab @ bp, ac @ bp
    if d3 >= 0.0 and d4 <= d3:
        return b.copy()
    vc = d1 * d4 - d3 * d2
    if vc <= 0.0 and d1 >= 0.0 and d3 <= 0.0:
        return a + ab * (d1 / (d1 - d3))
    cp = p - c
    d5, d6 = ab @ cp, ac @ cp
    if d6 >= 0.0 and d5 <= d6:
        return c.copy()
    vb = d5 * d2 - d1 * d6
    if vb <= 0.0 and d2 >= 0.0 and d6 <= 0.0:
        return a + ac * (d2 / (d2 - d6))
    va = d3 * d6 - d5 * d4
    if va <= 0.0 and (d4 - d3) >= 0.0 and (d5 - d6) >= 0.0:
        return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)))
    denom = 1.0 / (va + vb + vc)
    return a + ab * (vb * denom) + ac * (vc * denom)


def compile_kernels() -> None:
    """Compile (or load from numba's cache) the broad phase's kernels, so that the first real evaluation
    does not wait for the JIT (a few seconds without a cache). Call it at start-up."""
    z = np.zeros(1)
    e = np.zeros(1, np.int64)
    _vertex_reach(z, z, z, e, e, np.zeros(2, np.int64), e)
    closest_point_on_triangle(np.zeros(3), np.zeros(3), np.eye(3)[0], np.eye(3)[1])
    _primitive_distances(
        z, z, z, np.eye(3)[None], np.zeros((1, 3)), np.zeros(1, np.int64), np.zeros((1, 3)), z, z, np.zeros((1, 1))
    )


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


@dataclass(frozen=True)
class _Topology:
    """A triangle mesh's connectivity: unique edges (E0, E1), vertex -> edge and vertex -> face CSR."""

    E0: NDArray[np.int64]
    E1: NDArray[np.int64]
    ve_ptr: NDArray[np.int64]
    ve_idx: NDArray[np.int64]
    vf_ptr: NDArray[np.int64]
    vf_idx: NDArray[np.int64]


class RobotGeometry:
    """A robot's collision shapes as fcl objects (built once; only poses change per call)."""

    def __init__(self, shapes: Sequence[CollisionShape]) -> None:
        if not shapes:
            raise ValueError("the robot has no collision shapes")
        self.shapes = list(shapes)
        self._objects = [fcl.CollisionObject(_fcl_geometry(s), fcl.Transform()) for s in self.shapes]
        self._req = fcl.DistanceRequest(enable_nearest_points=True, enable_signed_distance=False)
        # primitive parameters for the compiled broad phase: sphere (r), box (half sizes), cylinder and
        # capsule (r, half length); meshes (kind -1) use the numpy path
        self._kind = np.array([_KIND.get(sh.kind, -1) for sh in self.shapes], dtype=np.int64)
        self._par = np.zeros((len(self.shapes), 3))
        for k, sh in enumerate(self.shapes):
            if sh.kind == "box":
                assert sh.size is not None
                self._par[k] = np.asarray(sh.size) / 2.0
            elif sh.kind in ("sphere", "cylinder", "capsule"):
                self._par[k, :2] = (sh.radius, sh.length / 2.0)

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
        if len(V) == 0 or len(F) == 0:
            raise ValueError("the mesh is empty")
        pad_s = np.zeros(S) if shape_padding is None else np.asarray(shape_padding, dtype=np.float64)
        pad_f = None if face_padding is None else np.asarray(face_padding, dtype=np.float64)
        if pad_f is not None and not pad_f.any():
            pad_f = None
        topo = self._topology(F, len(V))
        indptr, vf_faces = topo.vf_ptr, topo.vf_idx
        # a vertex's padding: the largest of its triangles' (so vertex bounds hold for every triangle around it)
        pad_v = None
        if pad_f is not None:
            last = getattr(self, "_pad_v_of", None)
            if last is not None and last[0] is pad_f and last[1] == len(V):
                pad_v = last[2]  # the same padding array as last time (callers keep it; it is not modified)
            else:
                pad_v = np.zeros(len(V))
                used = indptr[1:] > indptr[:-1]
                pad_v[used] = np.maximum.reduceat(pad_f[vf_faces], indptr[:-1][used])
                self._pad_v_of = (pad_f, len(V), pad_v)
        # the longest edge: every point of a triangle lies within it of each of the triangle's vertices
        # 1. broad phase: every vertex against every shape (compiled), and each vertex's reach, its longest
        # edge. Every point p of a triangle with corner c has d(p) >= d(c) - reach(c) (a triangle's farthest
        # point from a corner is another corner); with paddings the vertex's padding (the largest of its
        # triangles') keeps the bound.
        E0, E1 = topo.E0, topo.E1
        X, Y, Z = (np.ascontiguousarray(V[:, i]) for i in range(3))
        ve_ptr, ve_idx = topo.ve_ptr, topo.ve_idx
        reach = _vertex_reach(X, Y, Z, E0, E1, ve_ptr, ve_idx) * (1 + 1e-9) + 1e-12
        vdT = np.empty((S, len(V)))  # shape-major: each shape's column is contiguous
        _primitive_distances(
            X, Y, Z, T[:, :3, :3].copy(), T[:, :3, 3].copy(), self._kind, self._par, pad_s,
            np.zeros(len(V)) if pad_v is None else pad_v, vdT,
        )  # fmt: skip
        vd = vdT.T
        for k in np.flatnonzero(self._kind < 0):  # robot meshes: the distance to their nearest vertex
            R, t = T[k, :3, :3], T[k, :3, 3]
            vd[:, k] = point_shape_distance(self.shapes[k], (V - t) @ R) - pad_s[k]
            if pad_v is not None:
                vd[:, k] -= pad_v
        flat = int(np.argmin(vdT))
        best_vd, best_vk = float(vdT.flat[flat]), (flat % len(V), flat // len(V))
        best_v, best_k = best_vk
        if best_vd <= 0.0:  # a vertex inside a (padded) shape: contact
            face = int(vf_faces[indptr[best_v]]) if indptr[best_v + 1] > indptr[best_v] else -1
            return DistanceResult(0.0, V[best_v].copy(), V[best_v].copy(), int(best_k), face, 0)
        # 2. prune: only triangles with a corner c where d(c) - reach(c) < best can beat the best; then, per
        # triangle, every point p satisfies d(p) >= d(c) - (the longer of the two edges at c) for each corner
        lower_k = vdT - reach[None, :]  # (S, V)
        best = (best_vd, V[best_v].copy(), None, int(best_k), -1)
        candidates = 0
        for k in np.argsort(lower_k.min(axis=1)):
            near = np.flatnonzero(lower_k[k] < best[0])
            if len(near) == 0:
                continue
            lens = indptr[near + 1] - indptr[near]
            pos = np.repeat(indptr[near] - np.concatenate([[0], np.cumsum(lens)[:-1]]), lens) + np.arange(lens.sum())
            cand = np.unique(vf_faces[pos])
            if len(cand) == 0:
                continue
            vd_k = vdT[k] if pad_v is None else vdT[k] + pad_v  # shape-padded only
            fc = F[cand]
            dcorner = vd_k[fc]
            tri = V[fc]
            e = np.sqrt(np.sum((tri - np.roll(tri, -1, axis=1)) ** 2, axis=2))  # e[:, i]: corner i to i+1
            corner_reach = np.maximum(e, np.roll(e, 1, axis=1))  # corner i: the longer of its two edges
            t_pad = 0.0 if pad_f is None else pad_f[cand]
            cand = cand[np.max(dcorner - corner_reach, axis=1) - t_pad < best[0]]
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
                dd = max(0.0, max(0.0, fcl.distance(human, self._objects[k], self._req, res)) - pad_s[k] - g_pad)
                if dd < best[0]:
                    p0, p1 = (np.asarray(q, dtype=np.float64) for q in res.nearest_points)
                    # fcl may return the pair in either order: the human point lies on the candidate triangles
                    face_local = res.b1 if res.b1 >= 0 else res.b2
                    best = (float(dd), p0, p1, int(k), int(grp[face_local]) if 0 <= face_local < len(grp) else -1)
        dist, ph, pr, k, face = best
        if pr is None:  # the vertex bound was already optimal: the robot point is the vertex's projection
            face = int(vf_faces[indptr[best_v]])
            pr = self._refine(k, T[k], V[F[face]], ph)[1]
        else:
            ph, pr = self._order_points(ph, pr, V, F, face)
            raw = dist + pad_s[k] + (0.0 if pad_f is None or face < 0 else pad_f[face])
            if abs(np.linalg.norm(ph - pr) - raw) > 1e-6 and face >= 0 and dist > 0:
                # fcl's nearest points are unreliable for some shape pairs: recover them on the known triangle
                ph, pr = self._refine(k, T[k], V[F[face]], ph)
        return DistanceResult(dist, ph, pr, k, face, candidates)

    def prepare(self, F: NDArray[np.int64], n_vertices: int) -> None:
        """Build the mesh topology of faces ``F`` (T, 3) over ``n_vertices`` now (~80 ms for the body model),
        so the first :meth:`distance` with them does not pay it."""
        self._topology(F, n_vertices)

    def _topology(self, F: NDArray[np.int64], n_vertices: int) -> _Topology:
        """The mesh's unique edges and its vertex -> edges / vertex -> faces adjacency (CSR), built once per
        faces array (a body model's faces never change; callers pass the same array, hashed once per object)."""
        last = getattr(self, "_topo", None)
        if last is not None and last[0] is F and last[1] == (F.shape, n_vertices):
            return last[2]
        key = (F.shape, n_vertices, hash(F.tobytes()))
        if last is None or last[3] != key:
            e = np.unique(np.sort(np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1), axis=0)
            E0, E1 = np.ascontiguousarray(e[:, 0]), np.ascontiguousarray(e[:, 1])
            ends = np.concatenate([E0, E1])
            ve_ptr = np.concatenate([[0], np.cumsum(np.bincount(ends, minlength=n_vertices))])
            flat = F.ravel()
            vf_ptr = np.concatenate([[0], np.cumsum(np.bincount(flat, minlength=n_vertices))])
            topo = _Topology(
                E0, E1, ve_ptr, np.argsort(ends, kind="stable") % len(E0), vf_ptr, np.argsort(flat, kind="stable") // 3
            )
        else:
            topo = last[2]
        self._topo = (F, (F.shape, n_vertices), topo, key)
        return topo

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
        shape = self.shapes[k]
        R, t = T[:3, :3], T[:3, 3]
        ph = np.asarray(start, dtype=np.float64)
        if shape.kind == "mesh":
            return ph, ph
        prev = np.inf
        for _ in range(iters):
            pr = closest_point_on_shape(shape, (ph - t) @ R) @ R.T + t
            ph = closest_point_on_triangle(pr, triangle[0], triangle[1], triangle[2])
            gap = float(np.linalg.norm(ph - pr))
            if prev - gap < tol:
                break
            prev = gap
        return ph, pr

    def _order_points(self, p0, p1, V, F, face):
        """Return (human point, robot point): the human point is the one on the person's triangle."""
        if face < 0:
            return p0, p1
        a, b, c = V[F[face]]
        c0 = closest_point_on_triangle(p0, a, b, c)
        c1 = closest_point_on_triangle(p1, a, b, c)
        return (p0, p1) if np.linalg.norm(c0 - p0) <= np.linalg.norm(c1 - p1) else (p1, p0)
