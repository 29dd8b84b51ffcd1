# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""The renderer against analytic truth, and the depth noise model against its specification."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from rgbd_human_ssm.core.camera import CameraIntrinsics
from rgbd_human_ssm.core.depth_noise import StereoDepthNoise
from rgbd_human_ssm.simulation.render import MeshObject, Plane, Renderer, look_at

pytestmark = pytest.mark.unit

CAM = CameraIntrinsics(160, 120, 100.0, 100.0, 79.5, 59.5)


def test_look_at_builds_an_optical_frame():
    T = look_at([2.0, 0.0, 1.0], [0.0, 0.0, 1.0])
    assert T[:3, 2] == pytest.approx([-1, 0, 0])  # z forward
    assert T[:3, 1] == pytest.approx([0, 0, -1])  # y down
    assert T[:3, 0] == pytest.approx([0, 1, 0])  # x right (facing -x with z up, the right hand is +y)


def test_plane_depth_is_exact():
    """A fronto-parallel wall 3 m ahead: depth 3 m at every pixel; a tilted floor: analytic per row."""
    r = Renderer(CAM)
    T = look_at([0.0, 0.0, 1.0], [5.0, 0.0, 1.0])
    res = r.render(T, [Plane((1.0, 0.0, 0.0), 3.0, (0.5, 0.5, 0.5))], [])
    assert np.allclose(res.depth, 3.0, atol=1e-9)
    floor = r.render(T, [Plane((0.0, 0.0, 1.0), 0.0, (0.5, 0.5, 0.5))], [])
    v = np.arange(CAM.height)
    below = v > CAM.cy
    expected = 1.0 * CAM.fy / (v[below] - CAM.cy)  # camera 1 m above the floor, looking level
    assert np.allclose(floor.depth[below, 80], expected, rtol=1e-9)
    assert np.isnan(floor.depth[~below, 80]).all()


def test_sphere_depth_and_projection():
    r = Renderer(CAM)
    T = np.eye(4)  # the camera at the origin, optical axes = world axes
    centre, radius = np.array([0.2, -0.1, 2.0]), 0.3
    sphere = trimesh.creation.icosphere(subdivisions=6, radius=radius)
    mesh = MeshObject(
        np.asarray(sphere.vertices) + centre, np.asarray(sphere.faces), np.full((len(sphere.faces), 3), 0.8), 7
    )
    res = r.render(T, [], [mesh])
    # the centre's pixel sees the sphere's near pole along that ray
    u, v = CAM.project(centre[None])[0]
    ray = np.array([(round(u) - CAM.cx) / CAM.fx, (round(v) - CAM.cy) / CAM.fy, 1.0])
    d = ray / np.linalg.norm(ray)
    b = d @ centre
    t_hit = b - np.sqrt(b * b - (centre @ centre - radius**2))  # ray-sphere intersection
    assert res.depth[round(v), round(u)] == pytest.approx((t_hit * d)[2], abs=2e-4)  # icosphere facets
    assert res.label[round(v), round(u)] == 7
    # silhouette radius in pixels ~ f * r / sqrt(z^2 - r^2) for the centre's line of sight
    mask = res.label == 7
    area = mask.sum()
    dist = np.linalg.norm(centre)
    r_px = CAM.fx * radius / np.sqrt(dist**2 - radius**2)
    assert area == pytest.approx(np.pi * r_px**2, rel=0.1)


def test_projection_of_known_points_matches_the_image():
    """Small boxes at known 3D points appear at their projected pixels."""
    r = Renderer(CAM)
    pts = np.array([[0.0, 0.0, 2.0], [0.5, 0.2, 3.0], [-0.4, -0.3, 2.5]])
    meshes = []
    for i, p in enumerate(pts):
        b = trimesh.creation.box(extents=[0.04, 0.04, 0.04])
        meshes.append(MeshObject(np.asarray(b.vertices) + p, np.asarray(b.faces), np.ones((12, 3)), 10 + i))
    res = r.render(np.eye(4), [], meshes)
    for i, p in enumerate(pts):
        vs, us = np.nonzero(res.label == 10 + i)
        assert np.mean(us) == pytest.approx(CAM.project(p[None])[0, 0], abs=0.75)
        assert np.mean(vs) == pytest.approx(CAM.project(p[None])[0, 1], abs=0.75)


def test_background_reuse_equals_a_full_render():
    r = Renderer(CAM)
    T = look_at([3.0, 0.0, 1.5], [0.0, 0.0, 0.8])
    planes = [Plane((0.0, 0.0, 1.0), 0.0, (0.5, 0.5, 0.5), (0.4, 0.4, 0.4)), Plane((1.0, 0.0, 0.0), -2.0, (0.7,) * 3)]
    s = trimesh.creation.icosphere(subdivisions=3, radius=0.3)
    obj = MeshObject(np.asarray(s.vertices) + [0.0, 0.0, 1.0], np.asarray(s.faces), np.full((len(s.faces), 3), 0.9), 1)
    full = r.render(T, planes, [obj])
    bg = r.background(T, planes)
    fast = r.render(T, (), [obj], background=bg)
    assert np.allclose(full.depth, fast.depth, equal_nan=True)
    assert np.array_equal(full.label, fast.label)
    assert np.abs(full.color.astype(int) - fast.color.astype(int)).max() <= 1


@pytest.mark.parametrize("z", [1.0, 2.0, 3.0, 4.0])
def test_noise_statistics_follow_the_specification(z):
    noise = StereoDepthNoise(dropout=0.0, edge_hole=0.0, flying=0.0)
    rng = np.random.default_rng(0)
    f = 385.0
    out = noise.apply(np.full((200, 200), z), f, rng)
    d = out[np.isfinite(out)]
    assert len(d) == 200 * 200
    expected = noise.sigma_z(z, f)
    assert np.std(d) == pytest.approx(np.hypot(expected, 0.001 / np.sqrt(12)), rel=0.1)
    assert (
        abs(np.mean(d) - z) < max(3 * expected / 200, 0.0005) + 2 * z * (noise.sigma_disparity * z / (f * 0.095)) ** 2
    )
    assert np.allclose(d * 1000, np.round(d * 1000), atol=1e-3)  # millimetre quantisation


def test_noise_invalid_pixels():
    noise = StereoDepthNoise()
    rng = np.random.default_rng(1)
    depth = np.full((100, 100), 2.0)
    depth[:, 50:] = 7.0  # beyond max range
    depth[:10, :10] = 0.2  # too close
    depth[20:30, 20:30] = np.nan  # nothing hit
    cosi = np.ones((100, 100))
    cosi[60:70, 0:40] = 0.01  # grazing
    out = noise.apply(depth, 385.0, rng, cosi)
    # (the border pixels of each region may be flying pixels: check the interiors)
    assert np.isnan(out[:, 51:]).all() and np.isnan(out[:9, :9]).all() and np.isnan(out[20:30, 20:30]).all()
    assert np.isnan(out[60:70, 0:40]).mean() > 0.9
    valid = out[40:50, 10:40]
    assert np.isfinite(valid).mean() > 0.98  # only ~0.3 % random dropouts inside a flat region
    # the edge between 2 m and 7 m holds holes and flying pixels (between the two depths) on the near side
    edge = out[35:55, 49]
    assert np.isnan(edge).any() or ((edge > 2.1) & (edge < 6.9)).any()


def test_noise_of_a_pixel_does_not_depend_on_the_rest_of_the_scene():
    """The same generator state gives the same noise wherever two scenes agree: a scene with a second person (an
    object with edges, flying pixels and pixels that hit nothing) and without it differ only near that object."""
    noise = StereoDepthNoise()
    base = np.full((120, 160), 3.0)
    base[:, 100:] = 4.0  # a depth edge in both scenes
    other = base.copy()
    other[30:90, 20:50] = 2.0  # the second person: edges of its own
    other[40:50, 60:70] = np.nan  # and pixels that hit nothing
    cosi = np.ones_like(base)
    a = noise.apply(base, 385.0, np.random.default_rng(7), cosi)
    b = noise.apply(other, 385.0, np.random.default_rng(7), cosi)
    changed = np.zeros(base.shape, bool)
    changed[29:91, 19:51] = True  # the object and the pixels next to its edges
    changed[39:51, 59:71] = True
    assert np.array_equal(a[~changed], b[~changed], equal_nan=True)
    assert not np.array_equal(a[changed], b[changed], equal_nan=True)
