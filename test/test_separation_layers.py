# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""The separation monitor's layer minimum (core/separation.py) on known geometry: a sphere robot, a mesh far
away, measured points near; the layer that allows the least speed wins, with its own margin and speed."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from rgbd_human_ssm.core.contracts import Support
from rgbd_human_ssm.core.robot_model import CollisionShape
from rgbd_human_ssm.core.separation import HumanMesh, MeshFaces, PointLayer, SeparationEvaluator
from rgbd_human_ssm.core.ssm import SSMMonitor, SSMParams, protective_separation

pytestmark = pytest.mark.unit

S = 1_000_000_000


@pytest.fixture()
def ev():
    sphere = CollisionShape(index=0, link="tool", name="tool/0", kind="sphere", origin=np.eye(4), radius=0.1)
    # not latched: judged from the first evaluation on
    return SeparationEvaluator([sphere], SSMMonitor(SSMParams(restart_clear_time=0.0), latched=False), part_padding={})


def _mesh_at(x: float) -> tuple[np.ndarray, MeshFaces]:
    """An icosphere of radius 0.1 m at (x, 0, 0): its (V, 3) vertices and faces."""
    m = trimesh.creation.icosphere(subdivisions=1, radius=0.1)
    return np.asarray(m.vertices) + [x, 0.0, 0.0], MeshFaces(np.asarray(m.faces, dtype=np.int64))


def _layer(st: int, P: np.ndarray, rays: np.ndarray) -> PointLayer:
    return PointLayer(st, P, rays)


def test_unknown_points_nearer_than_the_mesh_win_with_the_unknown_speed(ev):
    V, F = _mesh_at(3.0)  # the fitted person 2.8 m from the sphere's surface
    robot = (10 * S, np.eye(4)[None])
    pts = np.array([[0.0, 1.0, 0.0], [0.0, 2.0, 0.0]])  # 0.9 m from the sphere's surface
    rays = np.tile([0.0, 1.0, 0.0], (2, 1))  # viewed along +y: the occupied space behind goes away from it
    e = ev.evaluate(
        10.0, robot, None, HumanMesh(10 * S, V), F, None, points={"unknown_points": _layer(10 * S, pts, rays)}
    )
    assert e.layer == "unknown_points" and e.out.distance == pytest.approx(0.9, abs=1e-9)
    t = e.out.terms
    p = ev.monitor.p
    assert t.v_h == pytest.approx(p.v_h_unknown) and t.Z_d == pytest.approx(p.Z_d_unknown)
    assert t.S_p == pytest.approx(protective_separation(p.v_h_unknown, 0.0, p, 0.0, p.Z_d_unknown).S_p)
    assert e.closest_body_part == "unknown"
    # the same points seen from the other side: the body behind them (body_thickness) reaches toward the robot
    e = ev.evaluate(
        10.0, robot, None, HumanMesh(10 * S, V), F, None, points={"unknown_points": _layer(10 * S, pts, -rays)}
    )
    assert e.out.distance == pytest.approx(0.9 - p.body_thickness, abs=1e-9)


def test_the_mesh_wins_when_it_is_nearer_and_nobody_means_safe(ev):
    V, F = _mesh_at(0.5)  # 0.3 m from the sphere's surface
    robot = (10 * S, np.eye(4)[None])
    far = np.array([[0.0, 3.0, 0.0]])
    e = ev.evaluate(
        10.0, robot, None, HumanMesh(10 * S, V), F, None, points={"unknown_points": _layer(10 * S, far, far)}
    )
    assert e.layer == "mesh" and e.out.distance == pytest.approx(0.3, abs=2e-3)
    # no mesh and no points: nobody in view
    e = ev.evaluate(10.0, robot, None, HumanMesh.nobody(10 * S), F, None, points={})
    assert e.result is None and e.out.reason == "no person in view"
    # no mesh but unknown points: not "nobody"
    e = ev.evaluate(10.0, robot, None, None, F, None, points={"unknown_points": _layer(10 * S, far, far)})
    assert e.layer == "unknown_points" and e.out.distance == pytest.approx(2.9, abs=1e-9)


def test_an_old_layer_without_velocity_grows_by_the_unknown_speed(ev):
    """Points 0.2 s old with no velocity to predict them: the margin grows by v_h * age."""
    robot = (10 * S, np.eye(4)[None])
    pts = np.array([[0.0, 2.0, 0.0]])
    e = ev.evaluate(10.0, robot, None, None, None, None, points={"unknown_points": _layer(10 * S - S // 5, pts, pts)})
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
        e = ev.evaluate(st * 1e-9, (st, np.eye(4)[None]), None, HumanMesh(st, V), F, (st, still))
    assert e.out.terms.v_h == pytest.approx(1.2, rel=1e-6)
    assert e.out.terms.S_h == pytest.approx(1.2 * (p.T_r + p.T_s))
    # the same still mesh at the same place: the floor
    for k in range(5, 10):
        st = 10 * S + k * S // 10
        V, F = _mesh_at(2.0 - 0.12 * 4)
        e = ev.evaluate(st * 1e-9, (st, np.eye(4)[None]), None, HumanMesh(st, V), F, (st, still))
    assert e.out.terms.v_h == pytest.approx(p.v_h_floor)


def test_the_mesh_triangles_the_depth_judged(ev):
    """Per-vertex support (contracts.Support): triangles the camera saw through are left out, measured
    ones have Z_d_seen, hidden ones the mesh's Z_d; the layer acts on the smallest d - margin."""
    p = ev.monitor.p
    assert p.Z_d_seen < p.Z_d
    near_V, near_F = _mesh_at(0.5)  # 0.3 m from the sphere's surface
    far_V, far_F = _mesh_at(0.9)  # 0.7 m
    V = np.concatenate([near_V, far_V])
    F = MeshFaces(np.concatenate([near_F.faces, far_F.faces + len(near_V)]))
    robot = (10 * S, np.eye(4)[None])
    n = len(near_V)

    def run(near: int, far: int):
        sup = np.concatenate([np.full(n, near, np.int8), np.full(len(far_V), far, np.int8)])
        return ev.evaluate(10.0, robot, None, HumanMesh(10 * S, V, support=sup), F, None)

    e = run(Support.HIDDEN, Support.HIDDEN)  # nothing measured: as without support
    assert e.out.distance == pytest.approx(0.3, abs=2e-3) and e.out.terms.Z_d == pytest.approx(p.Z_d)
    e = run(Support.SEEN, Support.HIDDEN)  # the near part measured: its distance, the measured margin
    assert e.out.distance == pytest.approx(0.3, abs=2e-3) and e.out.terms.Z_d == pytest.approx(p.Z_d_seen)
    e = run(Support.FREE, Support.HIDDEN)  # the camera saw through the near part: the far one counts
    assert e.out.distance == pytest.approx(0.7, abs=2e-3) and e.out.terms.Z_d == pytest.approx(p.Z_d)
    e = run(Support.FREE, Support.FREE)  # all of it seen through: the mesh is kept whole (not "nobody")
    assert e.out.distance == pytest.approx(0.3, abs=2e-3) and e.out.terms.Z_d == pytest.approx(p.Z_d)
    # a hidden part farther than a seen one by less than the margin difference is the one acted on, with its
    # own distance and margin (not the seen one's distance)
    shift = (p.Z_d - p.Z_d_seen) / 2
    V2 = np.concatenate([near_V, near_V + [shift, 0.0, 0.0]])
    F2 = MeshFaces(np.concatenate([near_F.faces, near_F.faces + n]))
    sup = np.concatenate([np.full(n, Support.SEEN, np.int8), np.full(n, Support.HIDDEN, np.int8)])
    e = ev.evaluate(10.0, robot, None, HumanMesh(11 * S, V2, support=sup), F2, None)
    assert e.out.distance == pytest.approx(0.3 + shift, abs=2e-3) and e.out.terms.Z_d == pytest.approx(p.Z_d)
    # a support array of another mesh size, or with a value that is no Support, is no mesh
    with pytest.raises(ValueError, match="support"):
        HumanMesh(12 * S, V, support=np.zeros(3, np.int8))
    with pytest.raises(ValueError, match="support"):
        HumanMesh(12 * S, V, support=np.full(len(V), 3, np.int8))


def test_a_reused_distance_is_never_above_the_exact_one():
    """With ``reuse_tolerance`` the layers' last exact distances are reused between new data, lowered by the
    bound on the robot's (and the predicted person's) motion: never above the exact distance of the same
    evaluation (oracle: an evaluator that computes every one), never more than twice the tolerance below it, and
    recomputed once the motion bound passes the tolerance or new data arrives."""
    box = CollisionShape(
        index=0, link="tool", name="tool/0", kind="box", origin=np.eye(4), size=np.array([0.3, 0.1, 0.2])
    )
    params = SSMParams(restart_clear_time=0.0)
    reuse = SeparationEvaluator([box], SSMMonitor(params), part_padding={}, reuse_tolerance=0.02)
    exact = SeparationEvaluator([box], SSMMonitor(params), part_padding={})
    V, F = _mesh_at(0.8)
    pts = np.array([[0.0, 0.6, 0.0], [0.1, 0.7, 0.1]])
    rays = np.tile([0.0, 1.0, 0.0], (2, 1))
    rng = np.random.default_rng(3)
    T = np.eye(4)[None].copy()
    mesh = layers = None
    for i in range(200):
        step = np.eye(4)
        step[:3, 3] = rng.normal(0.0, 0.002, 3)  # 2 mm steps, and small turns
        c, s_ = np.cos(rng.normal(0, 0.01)), np.sin(rng.normal(0, 0.01))
        step[:2, :2] = [[c, -s_], [s_, c]]
        T = step @ T
        stamp = 10 * S + i * 2_000_000
        data_stamp = 10 * S + (i // 25) * 50_000_000  # new data every 25 robot states
        if i % 25 == 0:  # (one HumanMesh / PointLayer per message, as the node builds them)
            mesh = HumanMesh(data_stamp, V + (i // 25) * np.array([0.01, 0.0, 0.0]))
            layers = {"person_points": PointLayer(data_stamp, pts, rays)}
        a = reuse.evaluate(stamp * 1e-9, (stamp, T.copy()), None, mesh, F, None, points=layers)
        b = exact.evaluate(stamp * 1e-9, (stamp, T.copy()), None, mesh, F, None, points=layers)
        for name in ("mesh", "person_points"):
            da, db = a.detail["layer_distance_m"][name], b.detail["layer_distance_m"][name]
            # (the bound lowers it by at most the tolerance, and the exact one can have risen as much)
            assert da <= db + 1e-9 and da >= db - 2 * 0.02 - 1e-9, (i, name, da, db)
        assert a.out.speed_scale <= b.out.speed_scale + 1e-9
        if i % 25 == 0:  # new data: computed exactly
            assert a.detail["layer_distance_m"] == pytest.approx(b.detail["layer_distance_m"], abs=1e-12)
    assert 100 < reuse.reused < 400  # most evaluations reused, some recomputed as the robot wandered
    with pytest.raises(ValueError, match="reuse_tolerance"):
        SeparationEvaluator([box], SSMMonitor(params), reuse_tolerance=-1.0)


def test_a_measured_point_the_mesh_does_not_explain_moves_at_the_unknown_speed(ev):
    """The person's points take the mesh's velocity only near the mesh: a closest point farther than
    ``points_explained`` from it (a hand the fit missed) is judged at the unknown speed while the layer has
    no earlier cloud to measure its own approach from."""
    p = ev.monitor.p
    V, F = _mesh_at(1.5)  # the fitted body 1.3 m from the sphere's surface
    robot = (10 * S, np.eye(4)[None])
    vel = (10 * S, np.array([0.0, 0.0, 0.0]))
    near_mesh = np.array([[1.2, 0.0, 0.0]])  # 0.2 m from the mesh: inside the gate
    far_from_mesh = np.array([[0.6, 0.0, 0.0]])  # 0.8 m from the mesh
    rays = np.array([[-1.0, 0.0, 0.0]])  # seen from beyond the robot: the body behind reaches toward it
    e = ev.evaluate(
        10.0, robot, None, HumanMesh(10 * S, V), F, vel, points={"person_points": _layer(10 * S, near_mesh, rays)}
    )
    assert e.layer == "person_points" and e.out.terms.v_h == pytest.approx(p.v_h_floor)
    e = ev.evaluate(
        10.0, robot, None, HumanMesh(10 * S, V), F, vel, points={"person_points": _layer(10 * S, far_from_mesh, rays)}
    )
    assert e.layer == "person_points" and e.out.terms.v_h == pytest.approx(p.v_h_unknown)


def test_a_measured_point_the_mesh_does_not_explain_moves_at_its_measured_approach(ev):
    """Once the points layer has clouds of the last 0.3 s, a person's point the mesh does not explain (a hand
    the fit missed, or no trusted velocity) moves at the layer's measured approach (here 0.45 m/s), not the
    unknown speed; unknown occupancy on the same clouds keeps at least the unknown speed."""
    p = ev.monitor.p
    V, F = _mesh_at(1.5)
    rays = np.array([[-1.0, 0.0, 0.0]])
    for layer, want in (("person_points", 0.45), ("unknown_points", p.v_h_unknown)):
        ev._clouds.clear()
        for i in range(6):  # 15 FPS, 0.03 m closer each frame, 0.8 m from the mesh
            st = 10 * S + i * (S // 15)
            pts = np.array([[0.7 - 0.03 * i, 0.0, 0.0]])
            e = ev.evaluate(
                st * 1e-9, (st, np.eye(4)[None]), None, HumanMesh(st, V), F, (st, np.zeros(3)),
                points={layer: _layer(st, pts, rays)},
            )  # fmt: skip
        assert e.layer == layer and e.out.terms.v_h == pytest.approx(want, abs=1e-3)


def test_the_measured_surface_approach_sets_the_speed_when_faster(ev):
    """A measured cloud near a still mesh comes 0.45 m/s closer (a hand the fit does not follow): the points
    layer is judged at the measured approach (the distance of each new cloud to the robot pose of the oldest
    cloud in the window, per second), not at the mesh's velocity (0, floored to v_h_floor)."""
    p = ev.monitor.p
    V, F = _mesh_at(1.5)  # still, its surface 1.3 m from the sphere's
    rays = np.array([[-1.0, 0.0, 0.0]])  # seen from beyond the robot: the body behind reaches toward it
    still = np.zeros(3)
    for i in range(6):  # 15 FPS, 0.03 m closer each frame, within points_explained of the mesh
        st = 10 * S + i * (S // 15)
        pts = np.array([[1.3 - 0.03 * i, 0.0, 0.0]])
        e = ev.evaluate(
            st * 1e-9, (st, np.eye(4)[None]), None, HumanMesh(st, V), F, (st, still),
            points={"person_points": _layer(st, pts, rays)},
        )  # fmt: skip
    assert e.layer == "person_points"
    assert e.out.terms.v_h == pytest.approx(0.45, abs=1e-3)
    assert p.v_h_floor < 0.45 < p.v_h_unknown


def test_the_kept_results_follow_the_inputs_versions():
    """A layer's exact distance is reused for the same inputs (their versions) while the robot stays within
    the tolerance, and never for another message: a new HumanMesh of the same stamp and the same faces, or a
    new PointLayer, is computed again (its content is what counts, not where its array lives)."""
    sphere = CollisionShape(index=0, link="tool", name="tool/0", kind="sphere", origin=np.eye(4), radius=0.1)
    ev = SeparationEvaluator([sphere], SSMMonitor(SSMParams(), latched=False), part_padding={}, reuse_tolerance=0.02)
    V, F = _mesh_at(1.0)  # 0.8 m from the sphere's surface
    robot = (10 * S, np.eye(4)[None])
    mesh = HumanMesh(10 * S, V)
    a = ev.evaluate(10.0, robot, None, mesh, F)
    b = ev.evaluate(10.01, robot, None, mesh, F)
    assert ev.reused == 1 and b.out.distance == a.out.distance == pytest.approx(0.8, abs=2e-3)
    V[:] -= [0.5, 0.0, 0.0]  # the caller's array changes in place: the mesh it built holds its own copy
    assert ev.evaluate(10.02, robot, None, mesh, F).out.distance == a.out.distance and ev.reused == 2
    c = ev.evaluate(10.03, robot, None, HumanMesh(10 * S, V), F)  # a new message, the same stamp: exact
    assert ev.reused == 2 and c.out.distance == pytest.approx(0.3, abs=2e-3)
    pts, rays = np.array([[0.0, 0.5, 0.0]]), np.array([[0.0, 1.0, 0.0]])
    layer = {"unknown_points": PointLayer(10 * S, pts, rays)}
    ev.evaluate(10.04, robot, None, None, None, points=layer)
    ev.evaluate(10.05, robot, None, None, None, points=layer)
    assert ev.reused == 3
    near = {"unknown_points": PointLayer(10 * S, pts * 0.5, rays)}
    assert ev.evaluate(10.06, robot, None, None, None, points=near).out.distance == pytest.approx(0.15, abs=1e-9)
    assert ev.reused == 3
