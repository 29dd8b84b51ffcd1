# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""The separation monitor's layer minimum (core/separation.py) on known geometry: a sphere robot, a mesh far
away, measured points near; the layer that allows the least speed wins, with its own margin and speed."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from rgbd_human_ssm.core.robot_model import CollisionShape
from rgbd_human_ssm.core.separation import SeparationEvaluator
from rgbd_human_ssm.core.ssm import SSMParams, protective_separation

S = 1_000_000_000


@pytest.fixture()
def ev():
    sphere = CollisionShape(index=0, link="tool", name="tool/0", kind="sphere", origin=np.eye(4), radius=0.1)
    e = SeparationEvaluator([sphere], SSMParams(restart_clear_time=0.0), part_padding={})
    e.monitor.latched = False  # judged from the first evaluation on
    return e


def _mesh_at(x: float):
    m = trimesh.creation.icosphere(subdivisions=1, radius=0.1)
    return np.asarray(m.vertices) + [x, 0.0, 0.0], np.asarray(m.faces, dtype=np.int64)


def test_unknown_points_nearer_than_the_mesh_win_with_the_unknown_speed(ev):
    V, F = _mesh_at(3.0)  # the fitted person 2.8 m from the sphere's surface
    robot = (10 * S, np.eye(4)[None])
    pts = np.array([[0.0, 1.0, 0.0], [0.0, 2.0, 0.0]])  # 0.9 m from the sphere's surface
    rays = np.tile([0.0, 1.0, 0.0], (2, 1))  # viewed along +y: the occupied space behind goes away from it
    e = ev.evaluate(10.0, robot, None, (10 * S, V, None), F, None, points={"unknown_points": (10 * S, pts, rays)})
    assert e.layer == "unknown_points" and e.out.distance == pytest.approx(0.9, abs=1e-9)
    t = e.out.terms
    p = ev.monitor.p
    assert t.v_h == pytest.approx(p.v_h_unknown) and t.Z_d == pytest.approx(p.Z_d_unknown)
    assert t.S_p == pytest.approx(protective_separation(p.v_h_unknown, 0.0, p, 0.0, p.Z_d_unknown).S_p)
    assert e.closest_body_part == "unknown"
    # the same points seen from the other side: the body behind them (body_thickness) reaches toward the robot
    e = ev.evaluate(10.0, robot, None, (10 * S, V, None), F, None, points={"unknown_points": (10 * S, pts, -rays)})
    assert e.out.distance == pytest.approx(0.9 - p.body_thickness, abs=1e-9)


def test_the_mesh_wins_when_it_is_nearer_and_nobody_means_safe(ev):
    V, F = _mesh_at(0.5)  # 0.3 m from the sphere's surface
    robot = (10 * S, np.eye(4)[None])
    far = np.array([[0.0, 3.0, 0.0]])
    e = ev.evaluate(10.0, robot, None, (10 * S, V, None), F, None, points={"unknown_points": (10 * S, far, far)})
    assert e.layer == "mesh" and e.out.distance == pytest.approx(0.3, abs=2e-3)
    # no mesh and no points: nobody in view
    e = ev.evaluate(10.0, robot, None, (10 * S, np.zeros((0, 3)), None), F, None, points={})
    assert e.result is None and e.out.reason == "no person in view"
    # no mesh but unknown points: not "nobody"
    e = ev.evaluate(10.0, robot, None, None, F, None, points={"unknown_points": (10 * S, far, far)})
    assert e.layer == "unknown_points" and e.out.distance == pytest.approx(2.9, abs=1e-9)


def test_an_old_layer_without_velocity_grows_by_the_unknown_speed(ev):
    """Points 0.2 s old with no velocity to predict them: the margin grows by v_h * age."""
    robot = (10 * S, np.eye(4)[None])
    pts = np.array([[0.0, 2.0, 0.0]])
    e = ev.evaluate(10.0, robot, None, None, None, None, points={"unknown_points": (10 * S - S // 5, pts, pts)})
    p = ev.monitor.p
    assert e.out.terms.Z_d == pytest.approx(p.Z_d_unknown + p.v_h_unknown * 0.2 + 0.5 * p.a_h * 0.2**2)


def test_a_body_part_faster_than_the_body_sets_the_human_speed(ev):
    """The person's velocity says still, but the closest part (here the whole small mesh) approaches at 1.2
    m/s over the last frames: S_h uses the part's speed, measured over the kept meshes (not one frame)."""
    p = ev.monitor.p
    still = np.zeros(3)
    for k in range(5):  # 10 FPS, 0.12 m a frame toward the sphere along -x
        st = 10 * S + k * S // 10
        V, F = _mesh_at(2.0 - 0.12 * k)
        e = ev.evaluate(st * 1e-9, (st, np.eye(4)[None]), None, (st, V, None), F, (st, still))
    assert e.out.terms.v_h == pytest.approx(1.2, rel=1e-6)
    assert e.out.terms.S_h == pytest.approx(1.2 * (p.T_r + p.T_s))
    # the same still mesh at the same place: the floor
    for k in range(5, 10):
        st = 10 * S + k * S // 10
        V, F = _mesh_at(2.0 - 0.12 * 4)
        e = ev.evaluate(st * 1e-9, (st, np.eye(4)[None]), None, (st, V, None), F, (st, still))
    assert e.out.terms.v_h == pytest.approx(p.v_h_floor)
