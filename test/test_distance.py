# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Mesh-to-robot minimum distance against analytic cases and brute-force oracles."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from rgbd_human_ssm.core.distance import RobotGeometry, point_shape_distance
from rgbd_human_ssm.core.robot_model import CollisionShape
from rgbd_human_ssm.core.transforms import pose_to_matrix

pytestmark = pytest.mark.unit

EYE = np.eye(4)


def shape(kind, **kw):
    return CollisionShape(0, "link", kind, kind, EYE, **kw)


def test_point_distances_analytic():
    p = np.array([[2.0, 0, 0], [0, 0, 0], [0.3, 0.4, 0.0]])
    assert point_shape_distance(shape("sphere", radius=1.0), p) == pytest.approx([1.0, -1.0, -0.5])
    box = shape("box", size=np.array([2.0, 2.0, 2.0]))
    assert point_shape_distance(box, np.array([[2.0, 2.0, 0.0], [0.5, 0, 0]])) == pytest.approx([np.sqrt(2), -0.5])
    cyl = shape("cylinder", radius=0.5, length=2.0)
    assert point_shape_distance(cyl, np.array([[1.5, 0, 0], [0, 0, 2.0], [1.5, 0, 2.0]])) == pytest.approx(
        [1.0, 1.0, np.sqrt(2)]
    )
    cap = shape("capsule", radius=0.5, length=2.0)
    assert point_shape_distance(cap, np.array([[0, 0, 3.0], [1.5, 0, 0.5]])) == pytest.approx([1.5, 1.0])


def _human(offset, subdivisions=4):
    m = trimesh.creation.icosphere(subdivisions=subdivisions, radius=0.4)
    m.apply_scale([1.0, 0.6, 2.0])  # an elongated, person-sized ellipsoid
    m.apply_translation(offset)
    return np.asarray(m.vertices), np.asarray(m.faces)


def _surface_samples(s: CollisionShape, h: float) -> np.ndarray:
    """Points on the primitive's surface, no farther than ~h apart."""
    if s.kind == "box":
        mesh = trimesh.creation.box(extents=s.size)
    elif s.kind == "cylinder":
        mesh = trimesh.creation.cylinder(radius=s.radius, height=s.length, sections=256)
    elif s.kind == "capsule":
        mesh = trimesh.creation.capsule(height=s.length, radius=s.radius, count=[128, 128])
    else:
        mesh = trimesh.creation.icosphere(subdivisions=6, radius=s.radius)
    n = int(2 * mesh.area / (h * h)) + 200
    pts, _ = trimesh.sample.sample_surface_even(mesh, n, seed=0)
    return np.vstack([pts, mesh.vertices])


@pytest.mark.slow
@pytest.mark.parametrize(
    "s",
    [
        shape("sphere", radius=0.25),
        shape("box", size=np.array([0.3, 0.5, 0.2])),
        shape("cylinder", radius=0.1, length=0.6),
        shape("capsule", radius=0.08, length=0.5),
    ],
    ids=["sphere", "box", "cylinder", "capsule"],
)
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_against_brute_force(s, seed):
    """Oracle: the exact point-to-mesh distance (trimesh) of dense samples of the primitive's surface; its
    minimum is an upper bound within the sampling spacing of the true mesh-to-primitive distance."""
    rng = np.random.default_rng(seed)
    V, F = _human(rng.uniform([0.7, -0.3, -0.3], [1.0, 0.3, 0.3]), subdivisions=3)
    pose = pose_to_matrix(rng.uniform(-0.1, 0.1, 3), _unit(rng))
    geo = RobotGeometry([s])
    res = geo.distance(V, F, pose[None])
    h = 0.01
    pts = _surface_samples(s, h) @ pose[:3, :3].T + pose[:3, 3]
    mesh = trimesh.Trimesh(V, F, process=False)
    _, d, _ = trimesh.proximity.closest_point(mesh, pts)
    oracle = float(d.min())
    # never above an achievable distance (the sampled cylinder/capsule meshes are inscribed polygons, up to
    # r (1 - cos(pi / 256)) < 1e-5 m inside the true surface; fcl's GJK stops at ~1e-6 m)
    assert res.distance <= oracle + 1e-5
    assert res.distance >= oracle - h  # within the oracle's sampling error
    # the reported points are on their objects and as far apart as reported
    assert np.linalg.norm(res.point_human - res.point_robot) == pytest.approx(res.distance, abs=1e-6)
    _, dh, _ = trimesh.proximity.closest_point(mesh, res.point_human[None])
    assert dh[0] < 1e-6
    local = (res.point_robot - pose[:3, 3]) @ pose[:3, :3]
    assert abs(point_shape_distance(s, local[None])[0]) < 1e-6
    assert 0 <= res.face_index < len(F)


def _unit(rng):
    q = rng.normal(size=4)
    return q / np.linalg.norm(q)


def test_sphere_is_exact():
    V, F = _human([1.0, 0.2, 0.1])
    geo = RobotGeometry([shape("sphere", radius=0.3)])
    res = geo.distance(V, F, EYE[None])
    _, d, _ = trimesh.proximity.closest_point(trimesh.Trimesh(V, F, process=False), [[0.0, 0.0, 0.0]])
    assert res.distance == pytest.approx(d[0] - 0.3, abs=1e-9)


def test_several_shapes_pick_the_closest_and_contact_is_zero():
    V, F = _human([1.0, 0.0, 0.0])
    shapes = [CollisionShape(i, f"l{i}", "s", "sphere", EYE, radius=0.1) for i in range(3)]
    geo = RobotGeometry(shapes)
    T = np.stack([EYE] * 3)
    T[0, :3, 3] = [-1.0, 0, 0]
    T[1, :3, 3] = [1.0, 1.0, 0]  # the closest
    T[2, :3, 3] = [1.0, -2.0, 0]
    res = geo.distance(V, F, T)
    assert res.shape_index == 1
    T[2, :3, 3] = V[np.argmax(V[:, 1])]  # centred on the person's surface: contact
    res = geo.distance(V, F, T)
    assert res.distance == 0.0 and res.shape_index == 2


def test_mesh_robot_shape():
    V, F = _human([1.0, 0.0, 0.0])
    box = trimesh.creation.box(extents=[0.2, 0.2, 0.2])
    s = CollisionShape(0, "l", "m", "mesh", EYE, vertices=np.asarray(box.vertices), faces=np.asarray(box.faces))
    res = RobotGeometry([s]).distance(V, F, EYE[None])
    ref = RobotGeometry([shape("box", size=np.array([0.2, 0.2, 0.2]))]).distance(V, F, EYE[None])
    assert res.distance == pytest.approx(ref.distance, abs=1e-7)


@pytest.mark.parametrize("masked", [False, True], ids=["all-triangles", "face-mask"])
@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_paddings_against_per_triangle_brute_force(seed, masked):
    """Oracle: every (counted) triangle against every shape on its own (no pruning), minus the shape's and
    the triangle's padding. The pruned, padded search returns the same minimum and the same pair; with a
    face mask (the triangles the camera saw through left out) likewise over the counted triangles only."""
    import fcl

    rng = np.random.default_rng(seed)
    V, F = _human(rng.uniform([0.7, -0.3, -0.3], [0.9, 0.3, 0.3]), subdivisions=2)
    shapes = [
        shape("sphere", radius=0.15),
        shape("box", size=np.array([0.3, 0.2, 0.2])),
        shape("capsule", radius=0.05, length=0.4),
    ]
    poses = np.stack([pose_to_matrix(rng.uniform(-0.3, 0.3, 3), _unit(rng)) for _ in shapes])
    pad_s = rng.uniform(0.0, 0.05, len(shapes))
    pad_f = np.where(rng.uniform(size=len(F)) < 0.3, 0.08, 0.0)  # some triangles ("hands") padded more
    # the mask drops the half of the triangles nearest the shapes' centre (so that it changes the answer)
    centre = V[F].mean(axis=1) @ np.array([1.0, 0.0, 0.0])
    mask = centre > np.median(centre) if masked else np.ones(len(F), bool)
    res = RobotGeometry(shapes).distance(V, F, poses, pad_s, pad_f, mask if masked else None)
    geo = RobotGeometry(shapes)
    best = (np.inf, -1, -1)
    req = fcl.DistanceRequest()
    for f in np.flatnonzero(mask):
        m = fcl.BVHModel()
        m.beginModel(3, 1)
        m.addSubModel(V[F[f]], np.array([[0, 1, 2]]))
        m.endModel()
        tri = fcl.CollisionObject(m, fcl.Transform())
        for k in range(len(shapes)):
            geo._objects[k].setTransform(fcl.Transform(poses[k, :3, :3], poses[k, :3, 3]))
            d = max(0.0, fcl.distance(tri, geo._objects[k], req, fcl.DistanceResult())) - pad_s[k] - pad_f[f]
            if d < best[0]:
                best = (d, f, k)
    assert res.distance == pytest.approx(max(0.0, best[0]), abs=1e-6)
    if best[0] > 1e-6:
        assert res.shape_index == best[2]
        assert pad_f[res.face_index] == pad_f[best[1]] and mask[res.face_index]
    if masked:
        with pytest.raises(ValueError, match="no triangle"):
            RobotGeometry(shapes).distance(V, F, poses, pad_s, pad_f, np.zeros(len(F), bool))


def test_closest_point_on_triangle_against_trimesh():
    """The compiled Voronoi-region closest point agrees with trimesh's for random points and triangles."""
    from rgbd_human_ssm.core.distance import closest_point_on_triangle

    rng = np.random.default_rng(5)
    for _ in range(300):
        tri = rng.normal(size=(3, 3))
        p = rng.normal(size=3) * 2.0
        ours = closest_point_on_triangle(p, tri[0], tri[1], tri[2])
        ref = trimesh.triangles.closest_point(tri[None], p[None])[0]
        assert np.linalg.norm(ours - p) == pytest.approx(np.linalg.norm(ref - p), abs=1e-9)


def test_translation_and_the_per_mesh_caches_against_a_fresh_geometry():
    """``translation`` equals moving the vertices; what is kept between calls (edge reach, vertex paddings)
    never makes a call differ from the same call on a fresh RobotGeometry, also when the caller modifies
    its arrays in place between calls."""
    rng = np.random.default_rng(5)
    V, F = _human(np.array([0.8, 0.0, 0.0]), subdivisions=2)
    shapes = [shape("sphere", radius=0.15), shape("box", size=np.array([0.3, 0.2, 0.2]))]
    poses = np.stack([pose_to_matrix(rng.uniform(-0.2, 0.2, 3), _unit(rng)) for _ in shapes])
    geo = RobotGeometry(shapes)
    pad_f = np.where(rng.uniform(size=len(F)) < 0.3, 0.05, 0.0)
    mask = np.ones(len(F), bool)
    for step in range(6):
        t = rng.uniform(-0.3, 0.1, 3)
        got = geo.distance(V, F, poses, None, pad_f, mask, t)
        ref = RobotGeometry(shapes).distance(V + t, F, poses, None, pad_f.copy(), mask.copy())
        assert got.distance == pytest.approx(ref.distance, abs=1e-9)
        np.testing.assert_allclose(got.point_human, ref.point_human, atol=1e-7)
        # the caller's arrays change in place: the next call must see it
        V[: len(V) // 2] *= 1.0 + 0.2 * rng.uniform()
        pad_f[rng.uniform(size=len(F)) < 0.2] = 0.1 * step
        mask[:] = rng.uniform(size=len(F)) < 0.8


def test_the_topology_cache_follows_the_faces_content_not_the_array():
    """The mesh topology is kept between calls keyed on the faces' content: faces changed in place (the
    triangles reordered, the same array object) or a new array of equal faces give what a fresh
    RobotGeometry gives, the closest triangle's index in the new order included."""
    rng = np.random.default_rng(11)
    V, F = _human(np.array([0.7, 0.1, 0.0]), subdivisions=2)
    shapes = [shape("sphere", radius=0.15), shape("box", size=np.array([0.3, 0.2, 0.2]))]
    poses = np.stack([pose_to_matrix(rng.uniform(-0.2, 0.2, 3), _unit(rng)) for _ in shapes])
    geo = RobotGeometry(shapes)
    for _ in range(3):
        got = geo.distance(V, F, poses)
        ref = RobotGeometry(shapes).distance(V, F.copy(), poses)
        assert got.distance == pytest.approx(ref.distance, abs=1e-12) and got.face_index == ref.face_index
        np.testing.assert_allclose(got.point_human, ref.point_human, atol=1e-12)
        F[:] = F[rng.permutation(len(F))]  # in place: the same object, other triangles at each index
    same = geo.distance(V, F.copy(), poses)  # equal content in a new array: the kept topology, the same answer
    assert same.face_index == geo.distance(V, F, poses).face_index
