# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""The girth estimator (core/shape_estimation.py) against bodies of known phenotype: the measured surface of a
heavier body than the model's asks for a heavier candidate, the model's own surface for none; vertex normals
against trimesh's."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from rgbd_human_ssm.core.body_model import AnnyBody, Phenotype
from rgbd_human_ssm.core.shape_estimation import GirthConfig, GirthEstimator, vertex_normals

pytestmark = pytest.mark.unit


@pytest.fixture(scope="module")
def body():
    return AnnyBody()


def test_vertex_normals_are_trimeshs(body):
    V = body.forward(body.aim_pose({}, Phenotype()), Phenotype())["vertices"]
    ours = vertex_normals(V, body.faces)
    theirs = trimesh.Trimesh(V, body.faces, process=False).vertex_normals
    assert np.median(np.einsum("ij,ij->i", ours, theirs)) > 0.999
    # outward: the torso's normals point away from its vertical axis (body frame: Z up)
    from rgbd_human_ssm.core.body_model import BODY_PARTS

    torso = body.part_of_vertex == BODY_PARTS.index("torso")
    radial = V[torso] - V[torso].mean(axis=0)
    radial[:, 2] = 0.0
    assert np.mean(np.einsum("ij,ij->i", ours[torso], radial) > 0) > 0.9


def _seen(V, faces, cam):
    """The vertices a camera at ``cam`` sees face-on (its rays, unit)."""
    n = vertex_normals(V, faces)
    rays = V - cam
    rays /= np.linalg.norm(rays, axis=1, keepdims=True)
    front = -np.einsum("ij,ij->i", n, rays) > 0.7
    return V[front], rays[front]


@pytest.mark.parametrize("scale", [1.0, 0.93])
def test_a_heavier_surface_asks_for_a_heavier_body_and_the_models_own_for_none(body, scale):
    base = Phenotype()
    cam = np.array([0.0, -3.0, 1.0])  # in front of the body (body frame: Y is back)

    def posed(ph):
        return scale * body.forward(body.aim_pose({}, ph), ph)["vertices"]

    model = posed(base)
    est = GirthEstimator(body, base, GirthConfig(min_frames=5, every=1))
    P, R = _seen(model, body.faces, cam)
    for _ in range(5):
        assert est.observe(model, P, R) == pytest.approx(0.0, abs=1e-3)
    assert est.update(scale) is None and est.current == base
    heavy = Phenotype(build=1.0, muscle=0.0)
    est.reset()
    P, R = _seen(posed(heavy), body.faces, cam)
    got = [est.observe(model, P, R) for _ in range(5)]
    assert all(g is not None and g > 0.01 for g in got)  # the measured surface lies outside the model's
    ph = est.update(scale)
    assert ph is not None and ph.build >= 0.7 and est.changes == 1
    assert est.update(scale) is None  # the observations start over after a change
    est.reset()
    assert est.current == base and est.changes == 0
