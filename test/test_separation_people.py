# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Several people in one evaluation (core/separation.py) on hand-built geometry: a sphere robot of radius 0.1 m
at the origin and each person a 0.2 m cube (an exact 12-triangle mesh, so every distance is known in closed form:
the cube's near face minus the sphere's radius). Each person is its own candidate, with its own velocity,
history and points; the one that allows the least speed acts and is named; one person is evaluated as before."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from rgbd_human_ssm.core.contracts import Support
from rgbd_human_ssm.core.robot_model import CollisionShape
from rgbd_human_ssm.core.separation import HumanMesh, MeshFaces, PointLayer, SeparationEvaluator
from rgbd_human_ssm.core.ssm import SSMMonitor, SSMParams

pytestmark = pytest.mark.unit

S = 1_000_000_000
HALF = 0.1  # the cube's half size, m
R = 0.1  # the robot sphere's radius, m
_CUBE = trimesh.creation.box(extents=[2 * HALF] * 3)
FACES = MeshFaces(np.asarray(_CUBE.faces, dtype=np.int64))
N = len(_CUBE.vertices)  # 8 vertices a person
ROBOT = (10 * S, np.eye(4)[None])


def _evaluator(reuse: float = 0.0) -> SeparationEvaluator:
    sphere = CollisionShape(index=0, link="tool", name="tool/0", kind="sphere", origin=np.eye(4), radius=R)
    return SeparationEvaluator(
        [sphere], SSMMonitor(SSMParams(restart_clear_time=0.0), latched=False), part_padding={}, reuse_tolerance=reuse
    )


def _cube(centre: list[float]) -> np.ndarray:
    return np.asarray(_CUBE.vertices) + centre


def _people(st: int, people: dict[int, list[float]], parts: bool = False) -> HumanMesh:
    """One mesh of cubes at these centres, by person id, in the dict's order."""
    V = np.concatenate([_cube(c) for c in people.values()])
    ids = np.repeat(np.array(list(people), float), N)
    return HumanMesh(st, V, np.zeros(len(V)) if parts else None, person=ids)


def _robot_at(st: int) -> tuple[int, np.ndarray]:
    return (st, np.eye(4)[None])


def test_the_nearer_person_acts_and_is_named():
    """Two people standing still: the nearer one (the second block) acts, with its closed-form distance; each
    person's own distance is in the detail, and a reused evaluation keeps them apart."""
    ev = _evaluator(reuse=0.02)
    mesh = _people(10 * S, {2: [-2.0, 0.0, 0.0], 5: [1.0, 0.0, 0.0]})
    vel = (10 * S, {2: np.zeros(3), 5: np.zeros(3)})
    for _ in range(2):  # the second one reused (the robot did not move)
        e = ev.evaluate(10.0, ROBOT, None, mesh, FACES, vel)
        assert e.person == 5 and e.layer == "mesh"
        assert e.out.distance == pytest.approx(1.0 - HALF - R, abs=1e-9)
        assert e.detail["person_distance_m"] == pytest.approx({5: 0.8, 2: 1.8}, abs=1e-9)
        assert e.detail["layer_distance_m"] == pytest.approx({"mesh": 0.8}, abs=1e-9)
        assert e.out.terms.v_h == pytest.approx(ev.monitor.p.v_h_floor)
    assert ev.reused == 2  # each person's own cached result
    # nobody: no person named
    e = ev.evaluate(10.0, ROBOT, None, HumanMesh.nobody(11 * S), FACES, None)
    assert e.person is None and e.out.reason == "no person in view"


def test_the_farther_persons_velocity_does_not_move_the_nearer():
    """0.2 s after the frame: the far person walks away at 1.5 m/s, the near one stands. Applied to the near one,
    that velocity would read 1.5 m/s toward the robot (the near one is on the other side) and move its mesh
    0.3 m; it does neither, while the far one's mesh moves by its own velocity."""
    ev = _evaluator()
    p = ev.monitor.p
    mesh = _people(10 * S, {7: [-3.0, 0.0, 0.0], 1: [1.0, 0.0, 0.0]})
    vel = (10 * S, {7: np.array([-1.5, 0.0, 0.0]), 1: np.zeros(3)})
    st = 10 * S + S // 5
    e = ev.evaluate(st * 1e-9, _robot_at(st), None, mesh, FACES, vel)
    assert e.person == 1 and e.out.distance == pytest.approx(0.8, abs=1e-9)
    assert e.out.terms.v_h == pytest.approx(p.v_h_floor)
    assert e.detail["person_distance_m"][7] == pytest.approx(2.8 + 1.5 * 0.2, abs=1e-9)
    # a person without a trusted velocity (absent from the velocities) moves at the unknown speed
    e = ev.evaluate(st * 1e-9, _robot_at(st), None, mesh, FACES, (10 * S, {7: np.array([-1.5, 0.0, 0.0])}))
    assert e.person == 1 and e.out.terms.v_h == pytest.approx(p.v_h_unknown)
    # velocities of another frame: none used
    e = ev.evaluate(st * 1e-9, _robot_at(st), None, mesh, FACES, (9 * S, {1: np.array([-5.0, 0.0, 0.0])}))
    assert e.out.terms.v_h == pytest.approx(p.v_h_unknown)
    assert e.detail["person_distance_m"][7] == pytest.approx(2.8, abs=1e-9)  # (not predicted: where measured)


def test_a_farther_person_approaching_fast_acts_when_it_allows_less_speed():
    """The near person (1.0 m, still: S_p 0.54 m, a budget of 0.46 m) against a farther one (1.3 m, 2 m/s
    toward the robot: S_p 1.22 m, a budget of 0.08 m): the farther one acts. The oracle: the same people
    evaluated alone, each by its own evaluator; the combined scale is the smaller, the farther one's."""
    near, far = [1.0 + HALF + R, 0.0, 0.0], [0.0, -(1.3 + HALF + R), 0.0]
    vnear, vfar = np.zeros(3), np.array([0.0, 2.0, 0.0])  # the far one walks up along +y toward the robot
    mesh = _people(10 * S, {3: near, 8: far})
    e = _evaluator().evaluate(10.0, ROBOT, None, mesh, FACES, (10 * S, {3: vnear, 8: vfar}))
    assert e.person == 8 and e.out.distance == pytest.approx(1.3, abs=1e-9)
    assert e.out.terms.v_h == pytest.approx(2.0) and e.out.terms.S_p == pytest.approx(1.22)
    alone = {
        pid: _evaluator().evaluate(10.0, ROBOT, None, _people(10 * S, {pid: c}), FACES, (10 * S, {pid: v}))
        for pid, c, v in ((3, near, vnear), (8, far, vfar))
    }
    assert alone[3].out.raw_scale > alone[8].out.raw_scale > 0.0
    assert e.out.raw_scale == pytest.approx(alone[8].out.raw_scale, abs=1e-12)
    assert e.out.terms.S_p == pytest.approx(alone[8].out.terms.S_p, abs=1e-12)
    # standing still, the farther one no longer acts
    e = _evaluator().evaluate(10.0, ROBOT, None, mesh, FACES, (10 * S, {3: vnear, 8: np.zeros(3)}))
    assert e.person == 3 and e.out.raw_scale == pytest.approx(alone[3].out.raw_scale, abs=1e-12)


def test_person_points_are_split_by_id_and_moved_by_their_own_velocities():
    """``human/points`` with its ``person`` field, 0.1 s after the frame: person 1 (cube at x = 1, moving +x at
    0.5 m/s) and person 2 (cube at y = 2, moving -y at 1 m/s) each have a measured point 0.15 m in front of
    their cube (within points_explained); each point is moved by its own person's velocity. A point of person 2
    next to person 1's cube is not explained by its own mesh (no velocity), and an unattributed point (-1) is
    not predicted: the unknown speed and the age in its margin."""
    ev = _evaluator()
    p = ev.monitor.p
    age = 0.1
    st = 10 * S + S // 10
    mesh = _people(10 * S, {1: [1.0, 0.0, 0.0], 2: [0.0, 2.0, 0.0]})
    vel = (10 * S, {1: np.array([0.5, 0.0, 0.0]), 2: np.array([0.0, -1.0, 0.0])})
    P = np.array([[0.75, 0.0, 0.0], [0.0, 1.75, 0.0], [0.0, -3.0, 0.0]])
    rays = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, -1.0, 0.0]])  # the hidden body away from the robot
    layer = PointLayer(10 * S, P, rays, np.array([1, 2, -1]))
    e = ev.evaluate(st * 1e-9, _robot_at(st), None, mesh, FACES, vel, points={"person_points": layer})
    d1, d2 = 0.75 + 0.5 * age - R, 1.75 - 1.0 * age - R  # the points moved by their own people
    assert e.detail["person_distance_m"] == pytest.approx({1: d1, 2: d2}, abs=1e-9)
    assert e.detail["layer_distance_m"] == pytest.approx(
        {"mesh": 1.0 - HALF + 0.5 * age - R, "person_points": d1}, abs=1e-9
    )
    # person 1's mesh acts (0.85 m with its margin Z_d = 0.3 m allows less than its points at 0.70 m with 0.05 m)
    assert e.layer == "mesh" and e.person == 1 and e.out.distance == pytest.approx(0.85, abs=1e-9)
    assert e.out.terms.v_h == pytest.approx(p.v_h_floor)  # its own velocity: 0.5 m/s away, floored
    # the unattributed point nearest: not moved, no person, the unknown speed and the age in its margin
    P2 = np.array([[0.75, 0.0, 0.0], [0.0, 1.75, 0.0], [0.0, -0.6, 0.0]])
    layer = PointLayer(10 * S, P2, rays, np.array([1, 2, -1]))
    e = ev.evaluate(st * 1e-9, _robot_at(st), None, mesh, FACES, vel, points={"person_points": layer})
    assert e.layer == "person_points" and e.person is None and e.out.distance == pytest.approx(0.5, abs=1e-9)
    assert e.out.terms.v_h == pytest.approx(p.v_h_unknown)
    want_zd = p.Z_d_points + p.v_h_unknown * age + 0.5 * p.a_h * age**2
    assert e.out.terms.Z_d == pytest.approx(want_zd, abs=1e-9)
    # a point of person 2 beside person 1's cube: moved by person 2's velocity (as a person's points are), but
    # person 2's mesh does not explain it, so it is judged at the unknown speed with the age in its margin
    layer = PointLayer(10 * S, P[:1], rays[:1], np.array([2]))
    e = ev.evaluate(st * 1e-9, _robot_at(st), None, mesh, FACES, vel, points={"person_points": layer})
    assert e.layer == "person_points" and e.person == 2
    assert e.out.distance == pytest.approx(np.hypot(0.75, 1.0 * age) - R, abs=1e-9)
    assert e.out.terms.v_h == pytest.approx(p.v_h_unknown) and e.out.terms.Z_d == pytest.approx(want_zd, abs=1e-9)


def test_a_person_who_leaves_the_mesh_takes_its_history():
    """The closest body part's velocity comes from the person's own meshes: a person approaching at 1.2 m/s
    (10 FPS, 0.12 m a frame) reads 1.2 m/s; another id in its place, or the same id after a frame without it,
    has no history (no part velocity across people or a gap), so the still velocity reads the floor. With two
    people at once, the still nearer one keeps the floor while the far one approaches."""
    p = _evaluator().monitor.p
    still = np.zeros(3)

    def frame(ev: SeparationEvaluator, k: int, people: dict[int, list[float]]):
        st = 10 * S + k * S // 10
        vel = (st, dict.fromkeys(people, still))
        return ev.evaluate(st * 1e-9, _robot_at(st), None, _people(st, people), FACES, vel)

    for change in ("another id", "a gap"):
        ev = _evaluator()
        for k in range(5):
            e = frame(ev, k, {4: [2.0 - 0.12 * k, 0.0, 0.0]})
        assert e.person == 4 and e.out.terms.v_h == pytest.approx(1.2, rel=1e-6)
        if change == "another id":  # the same place, going on: another track
            e = frame(ev, 5, {6: [2.0 - 0.12 * 5, 0.0, 0.0]})
            assert e.person == 6
        else:  # a frame without person 4 (someone else far), then 4 again 0.24 m nearer: within the 0.3 s window
            frame(ev, 5, {9: [0.0, 5.0, 0.0]})
            e = frame(ev, 6, {4: [2.0 - 0.12 * 6, 0.0, 0.0]})
            assert e.person == 4
        assert e.out.terms.v_h == pytest.approx(p.v_h_floor), change
    # two at once: 1 approaches far away (3 m), 2 stands near (0.8 m): 2 acts with its own (still) history
    ev = _evaluator()
    for k in range(5):
        e = frame(ev, k, {1: [3.2 - 0.12 * k, 0.0, 0.0], 2: [0.0, 1.0, 0.0]})
    assert e.person == 2 and e.out.terms.v_h == pytest.approx(p.v_h_floor)
    assert e.detail["person_distance_m"][1] == pytest.approx(3.2 - 0.48 - HALF - R, abs=1e-9)


def test_one_person_with_a_person_field_is_evaluated_as_without_it():
    """A mesh of one person with ``person`` = 7 (and its points all 7, its velocity as {7: v}) gives exactly the
    evaluations of the same data without the fields (id 0, a (3,) velocity), over frames with support, body
    parts, measured points, distance reuse and a moving robot."""
    rng = np.random.default_rng(5)
    a, b = _evaluator(reuse=0.02), _evaluator(reuse=0.02)
    T = np.eye(4)[None].copy()
    prev = None
    for i in range(40):
        step = np.eye(4)
        step[:3, 3] = rng.normal(0.0, 0.003, 3)
        T = step @ T
        st = 10 * S + i * 10_000_000
        f_st = 10 * S + (i // 4) * 40_000_000  # new human data every 4 robot states
        x = 0.8 - 0.01 * (i // 4)
        V = _cube([x, 0.05, 0.0])
        sup = rng.integers(0, 3, N)
        parts = rng.integers(0, 14, N)
        v = np.array([-0.25, 0.0, 0.0])
        P, rays = V[:3] - [0.05, 0.0, 0.0], np.tile([1.0, 0.0, 0.0], (3, 1))
        if i % 4 == 0:
            m0, l0 = HumanMesh(f_st, V, parts, sup), PointLayer(f_st, P, rays)
            m7, l7 = HumanMesh(f_st, V, parts, sup, np.full(N, 7.0)), PointLayer(f_st, P, rays, np.full(3, 7))
        e0 = a.evaluate(st * 1e-9, (st, T.copy()), prev, m0, FACES, (f_st, v), points={"person_points": l0})
        e7 = b.evaluate(st * 1e-9, (st, T.copy()), prev, m7, FACES, (f_st, {7: v}), points={"person_points": l7})
        prev = (st, T.copy())
        assert (e0.person, e7.person) == (0, 7)
        assert e0.out == e7.out and e0.layer == e7.layer and e0.closest_body_part == e7.closest_body_part
        assert e0.detail["layer_distance_m"] == e7.detail["layer_distance_m"]
        assert e0.detail.get("mesh_seen") == e7.detail.get("mesh_seen")
        assert e0.detail["person_distance_m"][0] == e7.detail["person_distance_m"][7]
    assert a.reused == b.reused > 0


def test_malformed_people_are_refused():
    """A person's block shorter than the faces index, and one velocity for two people: ValueError (the node's
    malformed-input / internal-error stop)."""
    ev = _evaluator()
    short = HumanMesh(10 * S, np.concatenate([_cube([1.0, 0, 0]), _cube([2.0, 0, 0])[:5]]), person=[1] * 8 + [2] * 5)
    with pytest.raises(ValueError, match="person 2 has 5 vertices, the faces index 8"):
        ev.evaluate(10.0, ROBOT, None, short, FACES)
    two = _people(10 * S, {1: [1.0, 0, 0], 2: [2.0, 0, 0]})
    with pytest.raises(ValueError, match="one velocity for a mesh of 2 people"):
        ev.evaluate(10.0, ROBOT, None, two, FACES, (10 * S, np.zeros(3)))
    # support per person: person 2's cube seen through entirely is kept whole (its own "all of them" rule)
    sup = np.concatenate([np.full(N, Support.SEEN), np.full(N, Support.FREE)])
    m = HumanMesh(10 * S, two.vertices, support=sup, person=two.person)
    e = ev.evaluate(10.0, ROBOT, None, m, FACES)
    assert e.person == 1 and e.out.terms.Z_d == pytest.approx(ev.monitor.p.Z_d_seen)
    assert e.detail["person_distance_m"] == pytest.approx({1: 0.8, 2: 1.8}, abs=1e-9)
