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

:meth:`RobotGeometry.points_distance` does the same for measured points and the body hidden behind each
(a segment along its camera ray): the points' exact distances by the same compiled broad phase, then only
the segments whose lower bound can still beat the best value, each to within 1e-9 m (closed forms for
spheres and capsules, a certified golden-section search of the convex distance for boxes and cylinders;
fcl for robot meshes). Its result is a lower bound, never above the true distance, with its error bound.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import fcl
import numpy as np
from numba import njit
from numpy.typing import NDArray

from .robot_model import CollisionShape

__all__ = ["DistanceResult", "PointsDistanceResult", "RobotGeometry", "compile_kernels", "point_shape_distance"]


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


#: Meshes whose vertex reach (longest edge) is kept: one per person of a frame, up to this many people.
REACH_CACHE = 8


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
def _vertex_pads(fm, pad_f, vf_ptr, vf_idx, counted, pad_v):  # pragma: no cover - compiled
    """Per vertex: whether a counted triangle (``fm``) is around it, and the largest padding of those (0 if
    none); vertex -> face CSR ``vf_ptr`` / ``vf_idx``."""
    for v in range(len(counted)):
        best = 0.0
        found = False
        for j in range(vf_ptr[v], vf_ptr[v + 1]):
            f = vf_idx[j]
            if fm[f]:
                found = True
                if pad_f[f] > best:
                    best = pad_f[f]
        counted[v] = found
        pad_v[v] = best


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


_GOLD = 0.6180339887498949  # 1 / golden ratio
_SEGMENT_TOL = 1e-9  # m: a box or cylinder segment search stops once its distance is known within this
_THIN = 1e-6  # m: half-width of the thin triangles that stand for segments against robot meshes (fcl)


@njit(cache=True, nogil=True)
def _columns(P, V, normalise, X, Y, Z, UX, UY, UZ):  # pragma: no cover - compiled
    """The columns of the points P (N, 3) and, if ``normalise``, of the unit rays V (N, 3) (else zeros).
    Returns 0, or 1 if a point is not finite, 2 if a ray is not finite or is zero."""
    for i in range(P.shape[0]):
        x, y, z = P[i, 0], P[i, 1], P[i, 2]
        if not (np.isfinite(x) and np.isfinite(y) and np.isfinite(z)):
            return 1
        X[i], Y[i], Z[i] = x, y, z
        if normalise:
            a, b, c = V[i, 0], V[i, 1], V[i, 2]
            n = np.sqrt(a * a + b * b + c * c)
            if not (np.isfinite(n) and n > 1e-12):
                return 2
            UX[i], UY[i], UZ[i] = a / n, b / n, c / n
        else:
            UX[i], UY[i], UZ[i] = 0.0, 0.0, 0.0
    return 0


@njit(cache=True, nogil=True)
def _local_sdf(c, a0, a1, a2, x, y, z):  # pragma: no cover - compiled
    """Signed distance of the shape-frame point (x, y, z) to primitive kind ``c`` with parameters ``a``."""
    if c == 0:
        return np.sqrt(x * x + y * y + z * z) - a0
    if c == 1:
        qx, qy, qz = abs(x) - a0, abs(y) - a1, abs(z) - a2
        ox, oy, oz = max(qx, 0.0), max(qy, 0.0), max(qz, 0.0)
        return np.sqrt(ox * ox + oy * oy + oz * oz) + min(max(qx, max(qy, qz)), 0.0)
    if c == 2:
        qr = np.sqrt(x * x + y * y) - a0
        qa = abs(z) - a1
        orr, oa = max(qr, 0.0), max(qa, 0.0)
        return np.sqrt(orr * orr + oa * oa) + min(max(qr, qa), 0.0)
    dz = z - min(max(z, -a1), a1)
    return np.sqrt(x * x + y * y + dz * dz) - a0


@njit(cache=True, nogil=True)
def _segment_axis(px, py, pz, ux, uy, uz, L, h):  # pragma: no cover - compiled
    """Closest points of the segment p + s u, s in [0, L] (|u| = 1, L > 0) and the axis segment (0, 0, z),
    z in [-h, h] (Ericson, Real-Time Collision Detection, 5.1.9): returns (distance, s)."""
    # segment 1: p + s' d1 with d1 = L u, s' in [0, 1]; segment 2: (0, 0, -h) + t' d2, d2 = (0, 0, 2h)
    rx, ry, rz = px, py, pz + h
    a = L * L
    e = 4.0 * h * h
    f = 2.0 * h * rz
    c = L * (ux * rx + uy * ry + uz * rz)
    if e <= 1e-300:
        s = min(max(-c / a, 0.0), 1.0)
        tt = 0.0
    else:
        b = L * 2.0 * h * uz
        den = a * e - b * b
        s = min(max((b * f - c * e) / den, 0.0), 1.0) if den > 1e-300 else 0.0
        tt = (b * s + f) / e
        if tt < 0.0:
            tt = 0.0
            s = min(max(-c / a, 0.0), 1.0)
        elif tt > 1.0:
            tt = 1.0
            s = min(max((b - c) / a, 0.0), 1.0)
    dx = px + s * L * ux
    dy = py + s * L * uy
    dz = pz + s * L * uz - (-h + 2.0 * h * tt)
    return np.sqrt(dx * dx + dy * dy + dz * dz), s * L


@njit(cache=True, nogil=True)
def _convex_lower(a, fa, x1, f1, x2, f2, b, fb):  # pragma: no cover - compiled
    """A lower bound of min f over [a, b] for a convex, 1-Lipschitz f sampled at a < x1 < x2 < b, given that
    a minimiser lies in [a, b]: the larger of the Lipschitz bound and the secant (convexity) bound."""
    lip = 0.5 * (fa + fb - (b - a))
    m12 = (f2 - f1) / (x2 - x1)
    i1 = min(f1 + m12 * (a - x1), f1)  # on [a, x1]: above the secant through x1, x2 extended left
    i3 = min(f2, f2 + m12 * (b - x2))  # on [x2, b]: ... extended right
    ma = (f1 - fa) / (x1 - a)  # on [x1, x2]: above both outer secants extended inwards
    mb = (fb - f2) / (b - x2)
    i2 = max(f1, f2 + mb * (x1 - x2))
    i2 = min(i2, max(f1 + ma * (x2 - x1), f2))
    if ma < mb:
        xs = (f2 - mb * x2 - f1 + ma * x1) / (ma - mb)
        if x1 < xs < x2:
            i2 = min(i2, f1 + ma * (xs - x1))
    return max(lip, min(i1, min(i2, i3)))


@njit(cache=True, nogil=True)
def _slope(c, a0, a1, a2, x, y, z, ux, uy, uz):  # pragma: no cover - compiled
    """The derivative of the distance to primitive ``c`` at the shape-frame point (x, y, z) in the unit
    direction u (the gradient, the unit vector from the closest point, dotted with u); -1 (the least a
    1-Lipschitz function can have) where the point is not outside."""
    if c == 0:
        gx, gy, gz = x, y, z
    elif c == 1:
        gx = max(abs(x) - a0, 0.0) * (1.0 if x >= 0.0 else -1.0)
        gy = max(abs(y) - a1, 0.0) * (1.0 if y >= 0.0 else -1.0)
        gz = max(abs(z) - a2, 0.0) * (1.0 if z >= 0.0 else -1.0)
    elif c == 2:
        rho = np.sqrt(x * x + y * y)
        orr = max(rho - a0, 0.0) / rho if rho > 0.0 else 0.0
        gx, gy = x * orr, y * orr
        gz = max(abs(z) - a1, 0.0) * (1.0 if z >= 0.0 else -1.0)
    else:
        gx, gy, gz = x, y, z - min(max(z, -a1), a1)
    n = np.sqrt(gx * gx + gy * gy + gz * gz)
    if c == 0 or c == 3:
        if n <= a0:
            return -1.0
    elif n <= 0.0:
        return -1.0
    return (gx * ux + gy * uy + gz * uz) / n


@njit(cache=True, nogil=True)
def _interval_gap(x, u, L, a):  # pragma: no cover - compiled
    """min over s in [0, L] of max(|x + s u| - a, 0)."""
    lo, hi = min(x, x + L * u), max(x, x + L * u)
    m = 0.0 if lo <= 0.0 <= hi else min(abs(lo), abs(hi))
    return max(m - a, 0.0)


@njit(cache=True, nogil=True)
def _segment_bounds(c, a0, a1, a2, x, y, z, ux, uy, uz, L, f0, pad):  # pragma: no cover - compiled
    """Bounds of min over s in [0, L] of the distance of p + s u (shape frame) to a primitive, minus pad:
    returns (lower bound, value attained, its s). Sphere and capsule: exact (closed form). Cylinder: exact
    when the closest point of its enclosing capsule lies on its side (the usual case); else, like the box,
    the best of the bound from the two ends (1-Lipschitz), the per-axis gaps (the minimum of a sum of
    squares is at least the sum of the minima) and, for the cylinder, the enclosing capsule."""
    if c == 0 or c == 3:
        d, s = _segment_axis(x, y, z, ux, uy, uz, L, a1 if c == 3 else 0.0)
        v = d - a0 - pad
        return v, v, s
    fl = _local_sdf(c, a0, a1, a2, x + L * ux, y + L * uy, z + L * uz) - pad
    ub, s = (f0, 0.0) if f0 <= fl else (fl, L)
    lb = 0.5 * (f0 + fl - L)
    if c == 1:
        gx, gy, gz = _interval_gap(x, ux, L, a0), _interval_gap(y, uy, L, a1), _interval_gap(z, uz, L, a2)
        return max(lb, np.sqrt(gx * gx + gy * gy + gz * gz) - pad), ub, s
    d, sc = _segment_axis(x, y, z, ux, uy, uz, L, a1)  # the capsule (a0, a1) encloses the cylinder
    lb = max(lb, d - a0 - pad)
    vc = _local_sdf(c, a0, a1, a2, x + sc * ux, y + sc * uy, z + sc * uz) - pad
    if vc < ub:
        ub, s = vc, sc
    # radial gap: the 2D segment (x, y) + s (ux, uy) to the origin; axial gap along z
    uu = ux * ux + uy * uy
    sr = min(max(-(x * ux + y * uy) / uu, 0.0), L) if uu > 1e-300 else 0.0
    gr = max(np.sqrt((x + sr * ux) ** 2 + (y + sr * uy) ** 2) - a0, 0.0)
    ga = _interval_gap(z, uz, L, a1)
    return max(lb, np.sqrt(gr * gr + ga * ga) - pad), ub, s


@njit(cache=True, nogil=True)
def _segment_convex(c, a0, a1, a2, px, py, pz, ux, uy, uz, L, f0, fL, pad, lb, cutoff, tol):  # pragma: no cover
    """Golden-section search of the convex, 1-Lipschitz f(s) = sdf(p + s u) - pad on [0, L] (box, cylinder;
    shape frame), f(0) = f0 and f(L) = fL known, ``lb`` a lower bound already known. Stops when the minimum
    is known within ``tol`` or its lower bound reaches ``cutoff`` (it cannot win). Returns (lower bound,
    best value found, its s)."""
    a, b, fa, fb = 0.0, L, f0, fL
    ub, s = (fa, 0.0) if fa <= fb else (fb, L)
    if ub - lb <= tol or lb >= cutoff:
        return min(lb, ub), ub, s
    x1 = b - _GOLD * (b - a)
    x2 = a + _GOLD * (b - a)
    f1 = _local_sdf(c, a0, a1, a2, px + x1 * ux, py + x1 * uy, pz + x1 * uz) - pad
    f2 = _local_sdf(c, a0, a1, a2, px + x2 * ux, py + x2 * uy, pz + x2 * uz) - pad
    if f1 < ub:
        ub, s = f1, x1
    if f2 < ub:
        ub, s = f2, x2
    for _ in range(200):
        lb = max(lb, _convex_lower(a, fa, x1, f1, x2, f2, b, fb))
        if ub - lb <= tol or lb >= cutoff or b - a <= 1e-12:
            break
        if f1 < f2:
            b, fb, x2, f2 = x2, f2, x1, f1
            x1 = b - _GOLD * (b - a)
            f1 = _local_sdf(c, a0, a1, a2, px + x1 * ux, py + x1 * uy, pz + x1 * uz) - pad
            if f1 < ub:
                ub, s = f1, x1
        else:
            a, fa, x1, f1 = x1, f1, x2, f2
            x2 = a + _GOLD * (b - a)
            f2 = _local_sdf(c, a0, a1, a2, px + x2 * ux, py + x2 * uy, pz + x2 * uz) - pad
            if f2 < ub:
                ub, s = f2, x2
    return min(lb, ub), ub, s


@njit(cache=True, nogil=True)
def _to_frame(R, t, k, X, Y, Z, UX, UY, UZ, i):  # pragma: no cover - compiled
    """Point i and its ray in the frame of shape k."""
    px, py, pz = X[i] - t[k, 0], Y[i] - t[k, 1], Z[i] - t[k, 2]
    x = px * R[k, 0, 0] + py * R[k, 1, 0] + pz * R[k, 2, 0]
    y = px * R[k, 0, 1] + py * R[k, 1, 1] + pz * R[k, 2, 1]
    z = px * R[k, 0, 2] + py * R[k, 1, 2] + pz * R[k, 2, 2]
    ux = UX[i] * R[k, 0, 0] + UY[i] * R[k, 1, 0] + UZ[i] * R[k, 2, 0]
    uy = UX[i] * R[k, 0, 1] + UY[i] * R[k, 1, 1] + UZ[i] * R[k, 2, 1]
    uz = UX[i] * R[k, 0, 2] + UY[i] * R[k, 1, 2] + UZ[i] * R[k, 2, 2]
    return x, y, z, ux, uy, uz


@njit(cache=True, nogil=True)
def _segments_min(
    X, Y, Z, UX, UY, UZ, L, R, t, kind, par, pad_s, d0, rowmin, tol, prune, out_i, out_f
):  # pragma: no cover
    """Minimum over primitives k (kind >= 0) and points i of the distance of the segment
    p_i + s u_i, s in [0, L], to shape k minus pad_s[k]; ``d0[k, i]`` is the point's own (s = 0) value,
    ``rowmin[k]`` the smallest of shape k's (inf for a mesh).

    Lossless pruning (``prune``): the points give an upper bound (the best value); a segment whose lower
    bound (d0 - L, then :func:`_segment_bounds`) is not below the best value cannot hold the minimum; the
    rest are searched (:func:`_segment_convex`) in the order of their lower bounds, each search stopping
    once it cannot win. On entry out_i[:2] and out_f[1] hold the points' own minimum (its shape and point,
    shape -1 if there is no primitive, and value); on return out_i = (shape, point, segments bounded),
    out_f = (lower bound of the minimum, best value attained, its s). Lower bounds are of the unsigned
    distance minus pad, values are signed (inside < 0): either way the clamped result is the same."""
    S, N = d0.shape
    bk, bi, best, bs = out_i[0], out_i[1], out_f[1], 0.0
    low = best  # the points alone are exact: lower bound = value
    nb = 0
    if L > 0.0 and bk >= 0 and (best > 0.0 or not prune):
        # pass 1: bound every segment that its point's distance does not rule out, the shapes nearest first
        # (the best value comes down early); a shape whose nearest point is L or more beyond it is skipped
        cap = 256
        ck = np.empty(cap, np.int64)
        ci = np.empty(cap, np.int64)
        clb = np.empty(cap)
        m = 0
        for k in np.argsort(rowmin):
            c = kind[k]
            if c < 0 or (prune and (rowmin[k] - L >= best or best <= 0.0)):
                continue
            row = d0[k]
            for i in range(N):
                if prune and row[i] - L >= best:
                    continue
                x, y, z, ux, uy, uz = _to_frame(R, t, k, X, Y, Z, UX, UY, UZ, i)
                # a convex function lies above its tangent: f(s) >= f(0) + s f'(0) (a ray that leaves the
                # shape behind cannot come closer)
                if prune and row[i] + L * min(_slope(c, par[k, 0], par[k, 1], par[k, 2], x, y, z, ux, uy, uz),
                                              0.0) >= best:  # fmt: skip
                    continue
                lb, ub, s = _segment_bounds(c, par[k, 0], par[k, 1], par[k, 2], x, y, z, ux, uy, uz, L, row[i],
                                            pad_s[k])  # fmt: skip
                nb += 1
                if ub < best:
                    best, bk, bi, bs = ub, k, i, s
                if ub - lb <= tol:  # exact
                    low = min(low, lb)
                elif lb < best or not prune:
                    if m == cap:
                        cap *= 2
                        ck2, ci2, clb2 = np.empty(cap, np.int64), np.empty(cap, np.int64), np.empty(cap)
                        ck2[:m], ci2[:m], clb2[:m] = ck, ci, clb
                        ck, ci, clb = ck2, ci2, clb2
                    ck[m], ci[m], clb[m] = k, i, lb
                    m += 1
        if prune and best <= 0.0:
            m = 0
        # pass 2: search the segments that can still win, the most promising first
        if prune:
            keep = np.flatnonzero(clb[:m] < best)
            order = keep[np.argsort(clb[keep])]
        else:
            order = np.arange(m)
        for j in order:
            if prune and (clb[j] >= best or best <= 0.0):
                break  # sorted: no later segment can win either
            k, i = ck[j], ci[j]
            x, y, z, ux, uy, uz = _to_frame(R, t, k, X, Y, Z, UX, UY, UZ, i)
            a0, a1, a2, pad = par[k, 0], par[k, 1], par[k, 2], pad_s[k]
            fl = _local_sdf(kind[k], a0, a1, a2, x + L * ux, y + L * uy, z + L * uz) - pad
            lb, ub, s = _segment_convex(kind[k], a0, a1, a2, x, y, z, ux, uy, uz, L, d0[k, i], fl, pad, clb[j],
                                        best if prune else np.inf, tol)  # fmt: skip
            low = min(low, lb)
            if ub < best:
                best, bk, bi, bs = ub, k, i, s
    out_i[0], out_i[1], out_i[2] = bk, bi, nb
    out_f[0], out_f[1], out_f[2] = min(low, best), best, bs


def compile_kernels() -> None:
    """Compile (or load from numba's cache) the broad phase's kernels, so that the first real evaluation
    does not wait for the JIT (a few seconds without a cache). Call it at start-up."""
    z = np.zeros(1)
    e = np.zeros(1, np.int64)
    _vertex_reach(z, z, z, e, e, np.zeros(2, np.int64), e)
    _vertex_pads(np.ones(1, np.bool_), z, np.array([0, 1], np.int64), e, np.empty(1, np.bool_), np.empty(1))
    closest_point_on_triangle(np.zeros(3), np.zeros(3), np.eye(3)[0], np.eye(3)[1])
    _primitive_distances(
        z, z, z, np.eye(3)[None], np.zeros((1, 3)), np.zeros(1, np.int64), np.zeros((1, 3)), z, z, np.zeros((1, 1))
    )
    u = np.ones(1)
    _columns(np.zeros((1, 3)), np.ones((1, 3)), True, *np.empty((6, 1)))
    _segments_min(
        z, z, z, u, z, z, 0.1, np.eye(3)[None], np.zeros((1, 3)), np.zeros(1, np.int64), np.zeros((1, 3)), z,
        np.ones((1, 1)), np.ones(1), _SEGMENT_TOL, True, np.zeros(3, np.int64), np.array([0.0, 1.0, 0.0]),
    )  # fmt: skip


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


def _segment_triangle(p, u, L, tri, iters: int = 100):
    """The points of the segment p + s u, s in [0, L], and of the triangle (3, 3) closest to each other (the
    distance to a triangle is convex along the segment: golden-section search)."""
    a, b = 0.0, L

    def gap(s):
        q = p + s * u
        return float(np.linalg.norm(closest_point_on_triangle(q, tri[0], tri[1], tri[2]) - q))

    for _ in range(iters if L > 0 else 0):
        x1, x2 = b - _GOLD * (b - a), a + _GOLD * (b - a)
        if gap(x1) < gap(x2):
            b = x2
        else:
            a = x1
        if b - a < 1e-13:
            break
    q = p + 0.5 * (a + b) * u
    return q, closest_point_on_triangle(q, tri[0], tri[1], tri[2])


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
class PointsDistanceResult:
    """The closest occupied point to the robot, for measured points and the body hidden behind each.

    Attributes:
        distance: m, >= 0 (0 on contact or penetration): a lower bound of the true minimum distance
            between the (padded) shapes and the occupied segments, never more than it and at most ``bound``
            less.
        point: (3,) world, m: the occupied point found closest, ``points[point_index] + s * ray`` for some
            s in [0, extent]; its own (padded) distance to shape ``shape_index`` is at most
            ``distance + bound``.
        point_robot: (3,) world, m: the point of the (unpadded) shape closest to ``point`` (``point`` itself
            on penetration).
        shape_index: index of the robot collision shape (RobotModel.collision_shapes order).
        point_index: index of the measured point whose segment holds ``point``.
        bound: m, >= 0: the true minimum lies in [distance, distance + bound].
    """

    distance: float
    point: NDArray[np.float64]
    point_robot: NDArray[np.float64]
    shape_index: int
    point_index: int
    bound: float


@dataclass(frozen=True)
class _Topology:
    """A triangle mesh's connectivity: unique edges (E0, E1), vertex -> edge and vertex -> face CSR, of the
    triangles ``faces`` (F, 3) over ``n_vertices`` (a read-only copy: what the cache compares against) and
    ``key``, a number unique to this topology in the geometry (what caches derived from it compare)."""

    faces: NDArray[np.int64]
    n_vertices: int
    key: int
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
        # for points_distance: a robot mesh is stood for by its bounding box (shape frame, centre _box_c)
        # in the compiled broad phase, a lower bound of the distance to the mesh
        self._box_kind = np.where(self._kind < 0, 1, self._kind)
        self._box_par = self._par.copy()
        self._box_c = np.zeros((len(self.shapes), 3))
        for k in np.flatnonzero(self._kind < 0):
            v = self.shapes[k].vertices
            assert v is not None
            lo, hi = v.min(axis=0), v.max(axis=0)
            self._box_c[k], self._box_par[k] = (lo + hi) / 2.0, (hi - lo) / 2.0
        self._mesh_shapes = np.flatnonzero(self._kind < 0)
        # caches keyed on content (see distance): the last topology, and (topology key, vertices, reach)
        self._topo: _Topology | None = None
        self._topo_count = 0
        # (one per person of the frame: the monitor evaluates every person's mesh at each robot state)
        self._reach_of: list[tuple[int, NDArray[np.float64], NDArray[np.float64]]] = []

    def distance(
        self,
        vertices: NDArray[np.float64],
        faces: NDArray[np.int64],
        T_world_shapes: NDArray[np.float64],
        shape_padding: NDArray[np.float64] | None = None,
        face_padding: NDArray[np.float64] | None = None,
        face_mask: NDArray[np.bool_] | None = None,
        translation: NDArray[np.float64] | None = None,
    ) -> DistanceResult:
        """Exact minimum distance between the mesh (vertices (V, 3) world, faces (F, 3)) and the shapes.

        ``shape_padding`` (S,) and ``face_padding`` (F,) (m, >= 0) inflate shapes and triangles: the result is
        the smallest ``d(triangle, shape) - pad_shape - pad_triangle`` (clamped at 0), with its points on the
        unpadded geometry. Pruning is lossless with paddings too (each padded distance is 1-Lipschitz).
        ``face_mask`` (F,) bool: only these triangles count (ValueError if none does); the topology stays the
        one of ``faces``, so a mask that changes per call costs no rebuild. ``translation`` (3,) m: the mesh
        is ``vertices + translation`` (moved rigidly, e.g. predicted by the person's velocity). What depends
        only on the mesh is kept between calls, keyed on content (compared in full with a kept copy: a few
        tens of microseconds for the body model, against a distance of milliseconds): the topology for equal
        ``faces``, each vertex's longest edge for equal faces and ``vertices`` (translated or not; of the last
        :data:`REACH_CACHE` meshes: one per person)."""
        V0 = np.asarray(vertices, dtype=np.float64)
        V = V0 if translation is None else V0 + np.asarray(translation, dtype=np.float64).reshape(1, 3)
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
        fm = np.ones(len(F), bool) if face_mask is None else np.asarray(face_mask, dtype=bool)
        if fm.shape != (len(F),):
            raise ValueError(f"face_mask must be ({len(F)},), got {fm.shape}")
        if not fm.any():
            raise ValueError("face_mask leaves no triangle")
        masked = face_mask is not None and not fm.all()
        # a vertex's padding: the largest of its counted triangles' (so vertex bounds hold for every triangle
        # around it, and stay attained by one of them); one compiled pass gives it and the mask's vertices
        vmask = pad_v = None  # the vertices of the counted triangles (None: all), their paddings (None: 0)
        if pad_f is not None or masked:
            pads, counted = np.empty(len(V)), np.empty(len(V), bool)
            _vertex_pads(fm, np.zeros(len(F)) if pad_f is None else pad_f, indptr, vf_faces, counted, pads)
            vmask = counted if masked else None
            pad_v = pads if pad_f is not None else None
        # the longest edge: every point of a triangle lies within it of each of the triangle's vertices
        # 1. broad phase: every vertex against every shape (compiled), and each vertex's reach, its longest
        # edge. Every point p of a triangle with corner c has d(p) >= d(c) - reach(c) (a triangle's farthest
        # point from a corner is another corner); with paddings the vertex's padding (the largest of its
        # triangles') keeps the bound.
        E0, E1 = topo.E0, topo.E1
        X, Y, Z = (np.ascontiguousarray(V[:, i]) for i in range(3))
        ve_ptr, ve_idx = topo.ve_ptr, topo.ve_idx
        hit = next((r for r in self._reach_of if r[0] == topo.key and np.array_equal(r[1], V0)), None)
        if hit is not None:
            reach = hit[2]  # the same mesh (translated or not): its edge lengths are the same
        else:
            X0, Y0, Z0 = (np.ascontiguousarray(V0[:, i]) for i in range(3))
            reach = _vertex_reach(X0, Y0, Z0, E0, E1, ve_ptr, ve_idx) * (1 + 1e-9) + 1e-12
            self._reach_of = [*self._reach_of[-(REACH_CACHE - 1) :], (topo.key, V0.copy(), reach)]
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
        if vmask is not None:  # a vertex of no counted triangle bounds nothing
            vdT[:, ~vmask] = np.inf
        flat = int(np.argmin(vdT))
        best_vd, best_vk = float(vdT.flat[flat]), (flat % len(V), flat // len(V))
        best_v, best_k = best_vk
        if best_vd <= 0.0:  # a vertex inside a (padded) shape: contact
            face = self._vertex_face(best_v, indptr, vf_faces, fm if vmask is not None else None, pad_f)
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
            if vmask is not None:
                cand = cand[fm[cand]]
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
            face = self._vertex_face(best_v, indptr, vf_faces, fm if vmask is not None else None, pad_f)
            pr = self._refine(k, T[k], V[F[face]], ph)[1]
        else:
            ph, pr = self._order_points(ph, pr, V, F, face)
            raw = dist + pad_s[k] + (0.0 if pad_f is None or face < 0 else pad_f[face])
            if abs(np.linalg.norm(ph - pr) - raw) > 1e-6 and face >= 0 and dist > 0:
                # fcl's nearest points are unreliable for some shape pairs: recover them on the known triangle
                ph, pr = self._refine(k, T[k], V[F[face]], ph)
        return DistanceResult(dist, ph, pr, k, face, candidates)

    def points_distance(
        self,
        points: NDArray[np.float64],
        T_world_shapes: NDArray[np.float64],
        shape_padding: NDArray[np.float64] | None = None,
        rays: NDArray[np.float64] | None = None,
        extent: float = 0.0,
        step: float = 0.05,
        *,
        prune: bool = True,
    ) -> PointsDistanceResult:
        """Minimum distance between the shapes and measured points with the body hidden behind each.

        The occupied set is the union of the segments ``points[i] + s * rays[i]``, s in [0, extent]
        (``rays`` (N, 3): the viewing directions camera -> point, normalised here; ``extent`` m, the body's
        thickness behind its visible surface; ``extent = 0``: the points alone, ``rays`` not needed).
        ``points`` (N, 3) world, m; ``shape_padding`` (S,) m inflates the shapes (the result is the smallest
        ``d(segment, shape) - pad``, clamped at 0).

        Guarantee: ``distance <= true minimum <= distance + bound``. Primitives are exact: the points' own
        distances by the compiled broad phase; sphere and capsule segments in closed form (bound 0);
        box and cylinder segments by a golden-section search of their convex distance along the segment,
        certified by the secant and Lipschitz lower bounds and stopped within 1e-9 m. Robot mesh shapes:
        fcl's exact triangle distance to thin triangles (width 1e-6 m) that contain the segments, a lower
        bound within 1e-6 m; a mesh is its triangle surface, as in :meth:`distance` (a segment wholly inside a
        closed robot mesh reports the distance to its surface, not 0). So ``bound`` <= 1e-9 m with
        primitives only, <= 1e-6 m with meshes. ``step`` (m, > 0) is the resolution a sampling search would
        use (it would give ``bound = step / 2``); it is only checked here: no search samples at it.

        Pruning is lossless: a segment whose lower bound (its point's distance minus ``extent``, then the
        bound from both its ends) is not below the best value found cannot hold the minimum; ``prune=False``
        evaluates every segment against every shape (for tests; results agree within 1e-9 m).
        """
        P = np.ascontiguousarray(points, dtype=np.float64)
        T = np.asarray(T_world_shapes, dtype=np.float64)
        S = len(self.shapes)
        if T.shape != (S, 4, 4):
            raise ValueError(f"expected {S} shape poses, got {T.shape}")
        if P.ndim != 2 or P.shape[1] != 3:
            raise ValueError(f"points must be (N, 3), got {P.shape}")
        if len(P) == 0:
            raise ValueError("no points")
        L = float(extent)
        if not (np.isfinite(L) and L >= 0.0):
            raise ValueError(f"extent must be finite and >= 0, got {extent}")
        if not (np.isfinite(step) and step > 0.0):
            raise ValueError(f"step must be finite and > 0, got {step}")
        pad_s = np.zeros(S) if shape_padding is None else np.asarray(shape_padding, dtype=np.float64)
        if pad_s.shape != (S,):
            raise ValueError(f"expected {S} shape paddings, got {pad_s.shape}")
        Vr = P
        if L > 0.0:
            if rays is None:
                raise ValueError("extent > 0 needs the rays")
            Vr = np.ascontiguousarray(rays, dtype=np.float64)
            if Vr.shape != P.shape:
                raise ValueError(f"rays must be {P.shape}, got {Vr.shape}")
        X, Y, Z, UX, UY, UZ = np.empty((6, len(P)))
        bad = _columns(P, Vr, L > 0.0, X, Y, Z, UX, UY, UZ)
        if bad:
            raise ValueError("points must be finite" if bad == 1 else "rays must be finite and non-zero")
        R = np.ascontiguousarray(T[:, :3, :3])
        t = T[:, :3, 3].copy()
        meshes = self._mesh_shapes
        if len(meshes):  # the bounding box of a robot mesh, in the broad phase
            t[meshes] += np.einsum("kij,kj->ki", R[meshes], self._box_c[meshes])
        d0 = np.empty((S, len(P)))
        _primitive_distances(X, Y, Z, R, t, self._box_kind, self._box_par, pad_s, np.zeros(len(P)), d0)
        # the points' own minimum over the primitives
        rowmin = d0.min(axis=1)
        rowmin[meshes] = np.inf
        k0 = int(np.argmin(rowmin))
        out_i = np.array([k0, int(np.argmin(d0[k0])), 0] if np.isfinite(rowmin[k0]) else [-1, -1, 0], np.int64)
        out_f = np.array([0.0, rowmin[k0], 0.0])
        _segments_min(X, Y, Z, UX, UY, UZ, L, R, t, self._kind, self._par, pad_s, d0, rowmin, _SEGMENT_TOL,
                      bool(prune), out_i, out_f)  # fmt: skip
        k, i = int(out_i[0]), int(out_i[1])
        low, best, s = float(out_f[0]), float(out_f[1]), float(out_f[2])
        robot_pt = None
        Ur = np.stack([UX, UY, UZ], axis=1) if len(meshes) else None
        for km in meshes[np.argsort(d0[meshes].min(axis=1))] if len(meshes) else ():
            found = self._mesh_segments(int(km), T[km], P, Ur, L, d0[km] - L, pad_s[km], best, prune)
            if found is None:
                continue
            lb, ub, im, pt, rp = found
            low = min(low, lb)
            if ub < best:
                best, k, i, robot_pt = ub, int(km), im, (pt, rp)
        if k < 0:  # pragma: no cover - every shape contributes a finite value
            raise RuntimeError("no distance found")
        dist = float(max(0.0, min(low, best)))
        bound = float(max(0.0, best) - dist)
        if robot_pt is not None:
            point, point_robot = robot_pt
        else:
            point = P[i] + s * np.array([UX[i], UY[i], UZ[i]])
            if best <= 0.0:
                point_robot = point.copy()
            else:
                Rk, tk = T[k, :3, :3], T[k, :3, 3]
                point_robot = closest_point_on_shape(self.shapes[k], (point - tk) @ Rk) @ Rk.T + tk
        return PointsDistanceResult(dist, point, point_robot, k, i, bound)

    def _mesh_segments(self, k, T, P, U, L, lower, pad, best, prune, chunk: int = 256):
        """The segments against robot mesh k (fcl, exact triangle distances): the segments in the order of
        their lower bounds ``lower`` (distance to the mesh's bounding box minus pad and L), ``chunk`` at a
        time, each chunk one BVH of thin triangles containing its segments, until no lower bound is below
        ``best``. Returns (lower bound, best value, point index, point, robot point), or None if no chunk ran."""
        cand = np.flatnonzero(lower < best) if prune else np.arange(len(P))
        if len(cand) == 0:
            return None
        cand = cand[np.argsort(lower[cand], kind="stable")]
        # unit vectors across each segment: w1 (and w2 for a point alone) orthogonal to the ray
        axis = np.zeros_like(P)
        if L > 0.0:
            axis[np.arange(len(P)), np.argmin(np.abs(U), axis=1)] = 1.0
        else:
            axis[:, 0] = 1.0
        w1 = np.cross(U, axis) if L > 0.0 else np.tile([0.0, 1.0, 0.0], (len(P), 1))
        w1 /= np.linalg.norm(w1, axis=1)[:, None]
        low, top, found = np.inf, np.inf, None
        self._objects[k].setTransform(_fcl_transform(T))
        for start in range(0, len(cand), chunk):
            c = cand[start : start + chunk]
            if prune and lower[c[0]] >= min(best, top):
                break
            p = P[c]
            if L > 0.0:  # (p, p + L u, p + L u + eps w1) contains the segment and lies within eps of it
                tri = np.stack([p, p + L * U[c], p + L * U[c] + _THIN * w1[c]], axis=1)
            else:  # (p, p + eps x, p + eps y) contains the point and lies within eps of it
                tri = np.stack([p, p + _THIN * axis[c], p + _THIN * w1[c]], axis=1)
            model = fcl.BVHModel()
            model.beginModel(3 * len(c), len(c))
            model.addSubModel(tri.reshape(-1, 3), np.arange(3 * len(c)).reshape(-1, 3))
            model.endModel()
            res = fcl.DistanceResult()
            d = max(0.0, fcl.distance(fcl.CollisionObject(model, fcl.Transform()), self._objects[k], self._req, res))
            low = min(low, d - pad)
            if d + _THIN - pad < top:
                j = res.b1 if 0 <= res.b1 < len(c) else res.b2
                q0, q1 = (np.asarray(q, dtype=np.float64) for q in res.nearest_points)
                i = int(c[j])
                # the human point: the one on (within eps of) point i's segment; project it onto the segment
                seg = [np.clip((q - P[i]) @ U[i], 0.0, L) for q in (q0, q1)]
                off = [np.linalg.norm(P[i] + sq * U[i] - q) for sq, q in zip(seg, (q0, q1), strict=True)]
                h = 0 if off[0] <= off[1] else 1
                point = P[i] + seg[h] * U[i]
                rp = (q1, q0)[h]
                top = d + _THIN - pad
                rt = res.b2 if j == res.b1 else res.b1
                faces = self.shapes[k].faces
                assert faces is not None
                if d <= 0.0 and 0 <= rt < len(faces):
                    # on contact fcl's nearest points are not meaningful: the crossing on the robot triangle
                    point, rp = _segment_triangle(
                        P[i], U[i], L, self.shapes[k].vertices[faces[rt]] @ T[:3, :3].T + T[:3, 3]
                    )
                found = (i, point, rp)
        if found is None:
            return None
        return low, top, found[0], found[1], found[2]

    def prepare(self, F: NDArray[np.int64], n_vertices: int) -> None:
        """Build the mesh topology of faces ``F`` (T, 3) over ``n_vertices`` now (~80 ms for the body model),
        so the first :meth:`distance` with them does not pay it."""
        self._topology(F, n_vertices)

    @staticmethod
    def _vertex_face(
        v: int,
        indptr: NDArray[np.int64],
        vf_faces: NDArray[np.int64],
        mask: NDArray[np.bool_] | None,
        pad: NDArray[np.float64] | None,
    ) -> int:
        """The triangle around vertex ``v`` whose padding the vertex's bound used (the largest; counted, with
        ``mask``); -1 if it has none."""
        around = vf_faces[indptr[v] : indptr[v + 1]]
        if mask is not None:
            around = around[mask[around]]
        if len(around) == 0:
            return -1
        return int(around[np.argmax(pad[around])]) if pad is not None else int(around[0])

    def _topology(self, F: NDArray[np.int64], n_vertices: int) -> _Topology:
        """The mesh's unique edges and its vertex -> edges / vertex -> faces adjacency (CSR), built once per
        faces: the last one is kept, keyed on the faces' content (a body model's faces never change). A
        read-only array that owns its data (``MeshFaces.faces``: nobody can change it) is kept itself, and the
        same object hits at once; any other input is compared by content (~40 us for the body model's 27,420
        triangles), so an array changed in place cannot hit (the kept reference keeps its address from being
        reused)."""
        last = self._topo
        if last is not None and last.n_vertices == n_vertices and (last.faces is F or np.array_equal(last.faces, F)):
            return last
        e = np.unique(np.sort(np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1), axis=0)
        E0, E1 = np.ascontiguousarray(e[:, 0]), np.ascontiguousarray(e[:, 1])
        ends = np.concatenate([E0, E1])
        ve_ptr = np.concatenate([[0], np.cumsum(np.bincount(ends, minlength=n_vertices))])
        flat = F.ravel()
        vf_ptr = np.concatenate([[0], np.cumsum(np.bincount(flat, minlength=n_vertices))])
        if F.flags.writeable or not F.flags.owndata:
            kept = F.copy()
            kept.flags.writeable = False
        else:
            kept = F
        self._topo_count += 1
        topo = self._topo = _Topology(
            kept, n_vertices, self._topo_count,
            E0, E1, ve_ptr, np.argsort(ends, kind="stable") % len(E0), vf_ptr, np.argsort(flat, kind="stable") // 3,
        )  # fmt: skip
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
