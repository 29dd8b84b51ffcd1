# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Distance from measured points, with the body hidden behind each along its camera ray, to the robot's
shapes: against dense brute force, closed forms, and the same search without pruning."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from rgbd_human_ssm.core.distance import RobotGeometry, point_shape_distance
from rgbd_human_ssm.core.robot_model import CollisionShape
from rgbd_human_ssm.core.transforms import pose_to_matrix

pytestmark = pytest.mark.unit

EYE = np.eye(4)
EXTENT = 0.3
H_COARSE, H_FINE = 1e-3, 1e-6  # the oracle's sampling along a segment: 1 mm, then 1 um where it matters
ORACLE_ERR = H_FINE / 2  # the oracle's own error (it is an attained distance: never below the truth)

PRIMITIVES = {
    "sphere": {"radius": 0.2},
    "box": {"size": np.array([0.3, 0.5, 0.2])},
    "cylinder": {"radius": 0.1, "length": 0.6},
    "capsule": {"radius": 0.08, "length": 0.5},
}


def shape(kind, index=0, **kw):
    return CollisionShape(index, f"l{index}", f"{kind}{index}", kind, EYE, **kw)


def annulus(index=0):
    """A small non-convex robot mesh: a ring (inner radius 5 cm, outer 10 cm, 10 cm high)."""
    m = trimesh.creation.annulus(r_min=0.05, r_max=0.1, height=0.1, sections=24)
    return CollisionShape(
        index, f"l{index}", "ring", "mesh", EYE, vertices=np.asarray(m.vertices), faces=np.asarray(m.faces)
    )


def _unit(rng, n=None):
    v = rng.normal(size=(4,) if n is None else (n, 3))
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _local_distance(s: CollisionShape, q: np.ndarray) -> np.ndarray:
    """Exact distance of shape-frame points q (M, 3) to the shape: the signed one for primitives, the distance
    to the triangle surface for a mesh (trimesh, exact; ``point_shape_distance`` is only a vertex bound)."""
    if s.kind != "mesh":
        return point_shape_distance(s, q)
    _, d, _ = trimesh.proximity.closest_point(trimesh.Trimesh(s.vertices, s.faces, process=False), q)
    return d


def brute_force(shapes, poses, P, U, extent, pad=None):
    """The minimum over shapes and segments of (distance - pad) clamped at 0, by sampling each segment at
    1 mm, then, wherever the 1-Lipschitz bound says the minimum may lie (samples within 0.5 mm of the best),
    at 1 um. The value is attained (never below the truth) and at most 0.5 um above it."""
    pad = np.zeros(len(shapes)) if pad is None else pad
    n = max(2, int(np.ceil(extent / H_COARSE)) + 1)
    ss = np.linspace(0.0, extent, n)
    h = ss[1] - ss[0] if extent > 0 else 0.0

    def values(k, s_vals, idx):
        q = (P[idx, None, :] + s_vals[..., None] * U[idx, None, :]).reshape(-1, 3)
        R, t = poses[k, :3, :3], poses[k, :3, 3]
        return (_local_distance(shapes[k], (q - t) @ R) - pad[k]).reshape(len(idx), -1)

    coarse = [values(k, np.broadcast_to(ss, (len(P), n)), np.arange(len(P))) for k in range(len(shapes))]
    best = min(float(c.min()) for c in coarse)
    if h > 0:
        for k, c in enumerate(coarse):
            for i, j in zip(*np.nonzero(c <= best + h / 2), strict=True):
                fine = np.clip(ss[j] + np.arange(-h / 2, h / 2 + H_FINE, H_FINE), 0.0, extent)
                best = min(best, float(values(k, fine[None], np.array([i])).min()))
    return max(best, 0.0)


def check_bound(res, oracle, exact=1e-9):
    """result <= truth <= oracle, and oracle <= result + bound (+ the oracle's own error)."""
    assert res.distance >= 0.0
    assert res.distance <= oracle + 1e-9
    assert oracle <= res.distance + res.bound + ORACLE_ERR + 1e-9
    assert 0.0 <= res.bound <= exact


def check_point(geo, poses, P, U, extent, res, pad=None):
    """The reported point is on its segment and (padded) as far from its shape as the result says."""
    pad = np.zeros(len(geo.shapes)) if pad is None else pad
    i, k = res.point_index, res.shape_index
    s = float((res.point - P[i]) @ U[i])
    assert -1e-12 <= s <= extent + 1e-12
    assert np.linalg.norm(P[i] + s * U[i] - res.point) < 1e-9
    R, t = poses[k, :3, :3], poses[k, :3, 3]
    own = max(0.0, float(_local_distance(geo.shapes[k], ((res.point - t) @ R)[None])[0]) - pad[k])
    assert res.distance - 1e-9 <= own <= res.distance + res.bound + 1e-9
    if res.distance > 0:
        gap = np.linalg.norm(res.point - res.point_robot)
        assert gap == pytest.approx(own + pad[k], abs=2e-6)
        on = _local_distance(geo.shapes[k], ((res.point_robot - t) @ R)[None])[0]
        assert abs(on) < 2e-6


def scene(rng, n, near=0.55, far=1.1):
    """Points around the origin, ``near`` to ``far`` m from it, rays from a camera 2.5 m away."""
    P = _unit(rng, n) * rng.uniform(near, far, (n, 1))
    U = P - _unit(rng, 1)[0] * 2.5
    return P, U / np.linalg.norm(U, axis=1, keepdims=True)


@pytest.mark.parametrize("kind", list(PRIMITIVES))
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_primitive_against_brute_force(kind, seed):
    rng = np.random.default_rng(seed)
    s = shape(kind, **PRIMITIVES[kind])
    geo = RobotGeometry([s])
    for trial in range(4):
        pose = pose_to_matrix(rng.uniform(-0.1, 0.1, 3), _unit(rng))[None]
        P, U = scene(rng, 40)
        if trial % 2:  # random rays: some point at the shape, some away, some skim it
            U = _unit(rng, len(P))
        res = geo.points_distance(P, pose, rays=U, extent=EXTENT)
        check_bound(res, brute_force([s], pose, P, U, EXTENT))
        check_point(geo, pose, P, U, EXTENT, res)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_several_shapes_with_padding_against_brute_force(seed):
    rng = np.random.default_rng(seed)
    shapes = [shape(kind, k, **kw) for k, (kind, kw) in enumerate(PRIMITIVES.items())]
    geo = RobotGeometry(shapes)
    poses = np.stack([pose_to_matrix(rng.uniform(-0.4, 0.4, 3), _unit(rng)) for _ in shapes])
    pad = rng.uniform(0.0, 0.05, len(shapes))
    P, U = scene(rng, 60, 0.8, 1.6)  # around the shapes
    res = geo.points_distance(P, poses, pad, rays=U, extent=EXTENT)
    check_bound(res, brute_force(shapes, poses, P, U, EXTENT, pad))
    check_point(geo, poses, P, U, EXTENT, res, pad)


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 1])
def test_mesh_shape_against_brute_force(seed):
    """A non-convex robot mesh (alone and next to a primitive): fcl's exact triangle distance to thin
    triangles that contain the segments; never above the exact surface distance, within 1e-6 m of it."""
    rng = np.random.default_rng(seed)
    ring = annulus()
    for shapes in ([ring], [ring, shape("capsule", 1, radius=0.05, length=0.2)]):
        geo = RobotGeometry(shapes)
        for _ in range(2):
            poses = np.stack([pose_to_matrix(rng.uniform(-0.1, 0.1, 3), _unit(rng)) for _ in shapes])
            if len(shapes) > 1:
                poses[1, :3, 3] += [0.0, 0.0, 0.25]
            P, U = scene(rng, 30, 0.2, 0.6)
            res = geo.points_distance(P, poses, rays=U, extent=EXTENT)
            check_bound(res, brute_force(shapes, poses, P, U, EXTENT), exact=2e-6)
            check_point(geo, poses, P, U, EXTENT, res)
            res0 = geo.points_distance(P, poses)
            d0 = min(
                max(0.0, float(_local_distance(s, (P - T[:3, 3]) @ T[:3, :3]).min()))
                for s, T in zip(shapes, poses, strict=True)
            )
            assert res0.distance <= d0 + 1e-9 <= res0.distance + res0.bound + 2e-9


def test_mesh_through_the_hole():
    """A ray through the ring's hole: the segment passes the inner wall; its points alone are far."""
    geo = RobotGeometry([annulus()])
    P = np.array([[0.0, 0.0, 0.4]])
    U = np.array([[0.0, 0.0, -1.0]])
    inner = 0.05 * np.cos(np.pi / 24)  # the 24-gon's inradius
    far = geo.points_distance(P, EYE[None])  # to the inner rim, 0.35 m below
    assert far.distance <= np.hypot(inner, 0.35) + 1e-9 <= far.distance + far.bound + 1e-9
    res = geo.points_distance(P, EYE[None], rays=U, extent=0.5)
    assert res.distance <= inner + 1e-9 <= res.distance + res.bound + 1e-9
    assert res.bound <= 2e-6


@pytest.mark.parametrize("kind", list(PRIMITIVES))
def test_extent_zero_is_the_exact_point_distance(kind):
    rng = np.random.default_rng(7)
    s = shape(kind, **PRIMITIVES[kind])
    pose = pose_to_matrix(rng.uniform(-0.1, 0.1, 3), _unit(rng))[None]
    P, U = scene(rng, 500, 0.45, 1.0)
    d = point_shape_distance(s, (P - pose[0, :3, 3]) @ pose[0, :3, :3])
    geo = RobotGeometry([s])
    for res in (geo.points_distance(P, pose), geo.points_distance(P, pose, rays=U, extent=0.0)):
        assert res.distance == pytest.approx(max(0.0, d.min()), abs=1e-12)
        assert res.bound == 0.0
        if d.min() > 0:
            assert res.point_index == int(np.argmin(d))
            np.testing.assert_allclose(res.point, P[res.point_index])


@pytest.mark.parametrize("D", [0.5, 0.9, 1.4])
@pytest.mark.parametrize("extent", [0.0, 0.1, 0.3, 0.7])
def test_sphere_analytic(D, extent):
    """A point straight in front of a sphere (r = 0.25 at c): with its ray pointing at the centre the
    distance is |c - p| - r - extent (clamped at 0); pointing away or across it is |c - p| - r."""
    c = np.array([0.1, -0.2, 0.3])
    geo = RobotGeometry([shape("sphere", radius=0.25)])
    pose = EYE.copy()
    pose[:3, 3] = c
    direction = _unit(np.random.default_rng(int(D * 10)), 1)[0]
    p = c + D * direction
    at = geo.points_distance(p[None], pose[None], rays=-direction[None], extent=extent)
    assert at.distance == pytest.approx(max(0.0, D - 0.25 - extent), abs=1e-12)
    assert at.bound <= 1e-12
    away = geo.points_distance(p[None], pose[None], rays=direction[None], extent=extent)
    assert away.distance == pytest.approx(D - 0.25, abs=1e-12)
    side = np.cross(direction, [0.0, 0.0, 1.0])
    across = geo.points_distance(p[None], pose[None], rays=side[None], extent=extent)
    # across: the ray is orthogonal to c - p, so p itself is the segment's point closest to the centre
    assert across.distance == pytest.approx(D - 0.25, abs=1e-12)


def _skimming(rng, s, pose, n):
    """Segments that pass a convex shape at a known gap in their interior: q = c + g n with c on the surface
    and n in its normal cone (c is q's closest point), the segment through q orthogonal to n. The shape lies
    in the half-space behind the tangent plane at c, so every point of the segment is >= g away: the
    minimum is exactly g, attained at q, s* in [0.05, 0.25] m along a 0.3 m segment."""
    x = _unit(rng, n) * rng.uniform(0.3, 0.8, (n, 1))  # shape-frame points outside the shape
    if s.kind == "box":
        c = np.clip(x, -s.size / 2, s.size / 2)
    elif s.kind == "sphere":
        c = x * (s.radius / np.linalg.norm(x, axis=1, keepdims=True))
    else:
        z = np.clip(x[:, 2], -s.length / 2, s.length / 2)
        rho = np.hypot(x[:, 0], x[:, 1])[:, None]
        if s.kind == "cylinder":
            c = np.column_stack([x[:, :2] * np.minimum(1.0, s.radius / rho), z])
        else:
            axis = np.column_stack([np.zeros((n, 2)), z])
            c = axis + (x - axis) * (s.radius / np.linalg.norm(x - axis, axis=1, keepdims=True))
    normal = (x - c) / np.linalg.norm(x - c, axis=1, keepdims=True)
    g = rng.uniform(0.01, 0.2, n)
    q = c + g[:, None] * normal
    assert point_shape_distance(s, q) == pytest.approx(g, abs=1e-12)  # the construction, checked
    u = np.cross(normal, _unit(rng, n))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    p = q - rng.uniform(0.05, 0.25, (n, 1)) * u
    R, t = pose[:3, :3], pose[:3, 3]
    return p @ R.T + t, u @ R.T, g


@pytest.mark.parametrize("kind", list(PRIMITIVES))
def test_skimming_segments_are_exact(kind):
    """The minimum inside the segment (not at an end): each segment alone, then all together."""
    rng = np.random.default_rng(11)
    s = shape(kind, **PRIMITIVES[kind])
    geo = RobotGeometry([s])
    pose = pose_to_matrix(rng.uniform(-0.2, 0.2, 3), _unit(rng))
    P, U, g = _skimming(rng, s, pose, 60)
    for i in range(len(P)):
        res = geo.points_distance(P[i : i + 1], pose[None], rays=U[i : i + 1], extent=EXTENT)
        assert res.distance == pytest.approx(g[i], abs=1e-9)
        assert res.bound <= 1e-9
    # all together: the smallest gap wins, with and without padding
    res = geo.points_distance(P, pose[None], rays=U, extent=EXTENT)
    assert res.distance == pytest.approx(g.min(), abs=1e-9)
    assert res.point_index == int(np.argmin(g))
    for pad in (0.005, 0.05):
        assert geo.points_distance(P, pose[None], np.array([pad]), rays=U, extent=EXTENT).distance == pytest.approx(
            max(0.0, g.min() - pad), abs=1e-9
        )


def _segment_minima(s, P, U, extent):
    """Per segment (shape frame): the brute-force minimum of the signed distance, clamped at 0 (as
    :func:`brute_force`, one segment at a time)."""
    return np.array([brute_force([s], EYE[None], P[i : i + 1], U[i : i + 1], extent) for i in range(len(P))])


@pytest.mark.parametrize("kind", list(PRIMITIVES))
def test_each_segment_bound_is_valid(kind):
    """The certified pieces one segment at a time, against brute force: the first bounds (closed forms, the
    two ends, the per-axis gaps, the enclosing capsule) and the golden-section search never claim more
    than the true minimum, and the search ends within 1e-9 m of it. Segments pointing at the shape, past it
    and away from it, some touching it."""
    from rgbd_human_ssm.core.distance import _KIND, _segment_bounds, _segment_convex

    rng = np.random.default_rng(21)
    s = shape(kind, **PRIMITIVES[kind])
    geo = RobotGeometry([s])
    n = 150
    P = _unit(rng, n) * rng.uniform(0.25, 0.8, (n, 1))
    U = _unit(rng, n)
    U[: n // 3] = -P[: n // 3] / np.linalg.norm(P[: n // 3], axis=1, keepdims=True)  # at the centre
    U[: n // 3] += rng.normal(scale=0.2, size=(n // 3, 3))
    U /= np.linalg.norm(U, axis=1, keepdims=True)
    truth = _segment_minima(s, P, U, EXTENT)
    c, a = _KIND[kind], geo._par[0]
    d0 = point_shape_distance(s, P)
    for i in range(n):
        lb, ub, at = _segment_bounds(c, a[0], a[1], a[2], *P[i], *U[i], EXTENT, d0[i], 0.0)
        assert max(lb, 0.0) <= truth[i] + 1e-12
        assert max(ub, 0.0) >= truth[i] - ORACLE_ERR
        assert 0.0 <= at <= EXTENT
        if kind in ("box", "cylinder") and ub - lb > 1e-9:
            q = P[i] + EXTENT * U[i]
            fl = float(point_shape_distance(s, q[None])[0])
            lb2, ub2, _ = _segment_convex(c, a[0], a[1], a[2], *P[i], *U[i], EXTENT, d0[i], fl, 0.0, lb, np.inf, 1e-9)
            assert max(lb2, 0.0) <= truth[i] + 1e-12
            assert max(ub2, 0.0) <= truth[i] + 1e-9 + 1e-12  # the search found the minimum...
            assert ub2 - lb2 <= 1e-9 or ub2 <= 0.0  # ...and certified it


@pytest.mark.parametrize("kind", ["box", "cylinder"])
def test_box_and_cylinder_analytic(kind):
    """Rays pointing straight at a face: the face gap minus the extent; a ray along the face: the gap."""
    s = shape(kind, size=np.array([0.4, 0.4, 0.4])) if kind == "box" else shape(kind, radius=0.2, length=0.4)
    geo = RobotGeometry([s])
    for gap in (0.05, 0.25, 0.6):
        p = np.array([[0.2 + gap, 0.05, -0.03]])
        at = geo.points_distance(p, EYE[None], rays=np.array([[-1.0, 0.0, 0.0]]), extent=EXTENT)
        expected = max(0.0, gap - EXTENT) if kind == "box" else max(0.0, np.hypot(0.2 + gap - EXTENT, 0.05) - 0.2)
        assert at.distance == pytest.approx(expected, abs=1e-9)
        along = geo.points_distance(p, EYE[None], rays=np.array([[0.0, 0.0, 1.0]]), extent=EXTENT)
        expected = gap if kind == "box" else np.hypot(0.2 + gap, 0.05) - 0.2
        assert along.distance == pytest.approx(expected, abs=1e-9)
        assert at.bound <= 1e-9 and along.bound <= 1e-9


@pytest.mark.parametrize("kind", ["capsule", "cylinder"])
def test_rays_at_the_ends(kind):
    """Points beyond either end of the axis, rays along it: the gap to the cap (capsule: its pole) minus the
    extent; rays across the axis, off its end: the distance from the point."""
    rng = np.random.default_rng(4)
    s = shape(kind, radius=0.1, length=0.4)
    pose = pose_to_matrix(rng.uniform(-0.2, 0.2, 3), _unit(rng))
    geo = RobotGeometry([s])
    top = 0.2 + (0.1 if kind == "capsule" else 0.0)
    for sign in (1.0, -1.0):
        for gap in (0.1, 0.29, 0.5):
            p = pose[:3, :3] @ [0.0, 0.0, sign * (top + gap)] + pose[:3, 3]
            u = pose[:3, :3] @ [0.0, 0.0, -sign]
            res = geo.points_distance(p[None], pose[None], rays=u[None], extent=EXTENT)
            assert res.distance == pytest.approx(max(0.0, gap - EXTENT), abs=1e-9)
            across = pose[:3, :3] @ [1.0, 0.0, 0.0]
            res = geo.points_distance(p[None], pose[None], rays=across[None], extent=EXTENT)
            assert res.distance == pytest.approx(gap, abs=1e-9)


def test_padding_subtracts():
    rng = np.random.default_rng(3)
    shapes = [shape(kind, k, **kw) for k, (kind, kw) in enumerate(PRIMITIVES.items())]
    geo = RobotGeometry(shapes)
    for s in shapes:
        one = RobotGeometry([s])
        pose = pose_to_matrix(rng.uniform(-0.1, 0.1, 3), _unit(rng))[None]
        P, U = scene(rng, 100)
        base = one.points_distance(P, pose, rays=U, extent=EXTENT)
        for pad in (0.01, 0.1, base.distance + 0.05):
            res = one.points_distance(P, pose, np.array([pad]), rays=U, extent=EXTENT)
            assert res.distance == pytest.approx(max(0.0, base.distance - pad), abs=2e-9)
    # with several shapes the padding decides which one is closest
    poses = np.stack([EYE] * len(shapes))
    poses[:, :3, 3] = [[0.0, 0.0, 0.0], [0.0, 1.5, 0.0], [0.0, -1.5, 0.0], [0.0, 0.0, 1.5]]
    P = np.array([[1.0, 0.0, 0.0], [1.0, 1.5, 0.0], [1.0, -1.5, 0.0], [1.0, 0.0, 1.5]])
    U = np.tile([-1.0, 0.0, 0.0], (4, 1))
    base = [geo.points_distance(P[k : k + 1], poses, rays=U[:1], extent=0.1) for k in range(4)]
    for k in range(4):
        pad = np.zeros(4)
        pad[k] = 0.5
        res = geo.points_distance(P, poses, pad, rays=U, extent=0.1)
        assert res.shape_index == k and res.point_index == k
        assert res.distance == pytest.approx(max(0.0, base[k].distance - 0.5), abs=1e-9)


@pytest.mark.parametrize("seed", range(6))
def test_pruning_changes_nothing(seed):
    """The pruned search returns what evaluating every segment against every shape returns."""
    rng = np.random.default_rng(seed)
    shapes = [shape(kind, k, **kw) for k, (kind, kw) in enumerate(PRIMITIVES.items())]
    if seed % 2:
        shapes.append(annulus(len(shapes)))
    geo = RobotGeometry(shapes)
    poses = np.stack([pose_to_matrix(rng.uniform(-0.5, 0.5, 3), _unit(rng)) for _ in shapes])
    pad = rng.uniform(0.0, 0.03, len(shapes)) if seed % 3 else None
    for near, far, extent in ((1.3, 2.0, EXTENT), (1.2, 1.8, 0.6), (1.1, 1.8, 0.0), (0.6, 1.2, EXTENT)):
        P, U = scene(rng, 400, near, far)
        a = geo.points_distance(P, poses, pad, rays=U, extent=extent)
        b = geo.points_distance(P, poses, pad, rays=U, extent=extent, prune=False)
        assert a.distance == pytest.approx(b.distance, abs=1e-9)
        assert a.distance + a.bound == pytest.approx(b.distance + b.bound, abs=1e-9)
        if a.distance > 0:
            assert (a.point_index, a.shape_index) == (b.point_index, b.shape_index)
            np.testing.assert_allclose(a.point, b.point, atol=1e-6)


def _wall(rng, n=30):
    """A person-like dense surface: an n x n grid (3.4 cm apart) on a plane in front of the shapes, seen
    obliquely by a camera behind it, so that the hidden segments run toward the shapes at a slant and many
    of them come within millimetres of the minimum."""
    y, z = np.meshgrid(np.linspace(-0.5, 0.5, n), np.linspace(-0.5, 0.5, n))
    P = np.column_stack([np.full(n * n, 0.75), y.ravel(), z.ravel()]) + rng.normal(scale=0.005, size=(n * n, 3))
    U = P - np.array([2.5, 1.2, 0.6])
    return P, U / np.linalg.norm(U, axis=1, keepdims=True)


@pytest.mark.parametrize("seed", range(4))
def test_dense_surface_against_brute_force_and_without_pruning(seed):
    rng = np.random.default_rng(seed)
    shapes = [shape(kind, k, **kw) for k, (kind, kw) in enumerate(PRIMITIVES.items())]
    geo = RobotGeometry(shapes)
    poses = np.stack([pose_to_matrix(rng.uniform(-0.3, 0.3, 3) - [0.2, 0, 0], _unit(rng)) for _ in shapes])
    P, U = _wall(rng)
    res = geo.points_distance(P, poses, rays=U, extent=EXTENT)
    assert res.distance > 0.0
    check_bound(res, brute_force(shapes, poses, P, U, EXTENT))
    check_point(geo, poses, P, U, EXTENT, res)
    full = geo.points_distance(P, poses, rays=U, extent=EXTENT, prune=False)
    assert res.distance == pytest.approx(full.distance, abs=1e-9)
    assert (res.point_index, res.shape_index) == (full.point_index, full.shape_index)


def test_contact_gives_zero():
    geo = RobotGeometry([shape("box", size=np.array([0.2, 0.2, 0.2])), shape("sphere", 1, radius=0.1)])
    poses = np.stack([EYE, EYE])
    poses[1, :3, 3] = [2.0, 0.0, 0.0]
    P = np.array([[0.0, 0.5, 0.0], [0.05, 0.0, 0.0]])  # the second is inside the box
    res = geo.points_distance(P, poses)
    assert (res.distance, res.bound, res.shape_index, res.point_index) == (0.0, 0.0, 0, 1)
    np.testing.assert_allclose(res.point_robot, res.point)
    # only the hidden body reaches the sphere
    P = np.array([[0.0, 0.5, 0.0], [2.15, 0.0, 0.0]])
    res = geo.points_distance(P, poses, rays=np.array([[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]]), extent=0.3)
    assert (res.distance, res.shape_index, res.point_index) == (0.0, 1, 1)


def test_bad_input():
    geo = RobotGeometry([shape("sphere", radius=0.1)])
    with pytest.raises(ValueError, match="no points"):
        geo.points_distance(np.zeros((0, 3)), EYE[None])
    with pytest.raises(ValueError, match="rays"):
        geo.points_distance(np.ones((2, 3)), EYE[None], extent=0.3)
    with pytest.raises(ValueError, match="rays"):
        geo.points_distance(np.ones((2, 3)), EYE[None], rays=np.zeros((2, 3)), extent=0.3)
    with pytest.raises(ValueError, match="poses"):
        geo.points_distance(np.ones((2, 3)), np.stack([EYE, EYE]))
    with pytest.raises(ValueError, match="finite"):
        geo.points_distance(np.array([[np.nan, 0.0, 0.0]]), EYE[None])
    with pytest.raises(ValueError, match="extent"):
        geo.points_distance(np.ones((2, 3)), EYE[None], rays=np.ones((2, 3)), extent=-0.1)
    with pytest.raises(ValueError, match="padding"):
        geo.points_distance(np.ones((2, 3)), EYE[None], np.zeros(2))
