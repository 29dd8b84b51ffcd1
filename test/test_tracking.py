# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Multi-person tracking: the Hungarian assignment against brute force and hand-built cost matrices, the
cost's gates, and the rules of a track's birth, death and re-identification (core/tracking.py); the
multi-person recovery's tracks on a depth image of two people (core/multi_recovery.py)."""

from __future__ import annotations

import itertools
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import numpy as np
import pytest

from rgbd_human_ssm.core.camera import CameraIntrinsics
from rgbd_human_ssm.core.mesh_recovery import MeshRecoveryConfig
from rgbd_human_ssm.core.multi_recovery import MultiMeshRecovery
from rgbd_human_ssm.core.pose_network import PoseDetection
from rgbd_human_ssm.core.tracking import (
    INFEASIBLE,
    TrackerConfig,
    TrackRegistry,
    assign,
    assignment_cost,
    box_iou,
)

pytestmark = pytest.mark.unit


def brute_force(cost):
    """The minimum total cost over every one-to-one matching of min(R, C) pairs (then the infeasible ones
    dropped), and its pairs."""
    R, C = cost.shape
    best, best_pairs = np.inf, []
    if R <= C:
        for cols in itertools.permutations(range(C), R):
            total = sum(cost[r, c] for r, c in enumerate(cols))
            if total < best:
                best, best_pairs = total, list(enumerate(cols))
    else:
        for rows in itertools.permutations(range(R), C):
            total = sum(cost[r, c] for c, r in enumerate(rows))
            if total < best:
                best, best_pairs = total, [(r, c) for c, r in enumerate(rows)]
    return best, sorted((r, c) for r, c in best_pairs if cost[r, c] < INFEASIBLE)


@pytest.mark.parametrize("shape", [(1, 1), (2, 2), (3, 3), (2, 4), (4, 2), (5, 5)])
def test_assignment_is_the_brute_force_minimum(shape):
    rng = np.random.default_rng(sum(shape))
    for _ in range(30):
        cost = rng.uniform(0, 2, shape)
        cost[rng.uniform(size=shape) < 0.25] = INFEASIBLE
        a = assign(cost)
        best, pairs = brute_force(cost)
        got = sum(cost[r, c] for r, c in a.pairs) + INFEASIBLE * (min(shape) - len(a.pairs))
        assert got == pytest.approx(best)
        assert sorted(a.pairs) == pairs
        assert sorted(a.unmatched_rows + [r for r, _ in a.pairs]) == list(range(shape[0]))
        assert sorted(a.unmatched_cols + [c for _, c in a.pairs]) == list(range(shape[1]))


def test_hand_built_cost_matrices():
    # the greedy choice (row 0 takes its cheapest, 0.1) is not the optimum (0.2 + 0.3 < 0.1 + 5)
    a = assign(np.array([[0.1, 0.2], [0.3, 5.0]]))
    assert sorted(a.pairs) == [(0, 1), (1, 0)]
    # a detection no track may take is left for birth; a track with no feasible detection coasts
    a = assign(np.array([[0.5, INFEASIBLE], [INFEASIBLE, INFEASIBLE]]))
    assert a.pairs == [(0, 0)] and a.unmatched_rows == [1] and a.unmatched_cols == [1]
    a = assign(np.zeros((0, 3)))
    assert a.pairs == [] and a.unmatched_cols == [0, 1, 2]
    a = assign(np.zeros((2, 0)))
    assert a.unmatched_rows == [0, 1]
    with pytest.raises(ValueError, match="finite"):
        assign(np.array([[np.inf]]))


def test_box_iou_analytic():
    a = np.array([0.0, 0.0, 2.0, 2.0])
    assert box_iou(a, a) == pytest.approx(1.0)
    assert box_iou(a, np.array([1.0, 0.0, 3.0, 2.0])) == pytest.approx(2.0 / 6.0)
    assert box_iou(a, np.array([5.0, 5.0, 6.0, 6.0])) == 0.0
    assert box_iou(np.zeros(4), np.zeros(4)) == 0.0


def test_cost_gates_and_ranks_by_distance_and_overlap():
    cfg = TrackerConfig(gate=0.8, min_iou=0.3)
    box = np.array([[0.0, 0.0, 10.0, 20.0]])
    tp = np.array([[0.0, 0.0, 3.0]])
    dets = np.array([[0.2, 0.0, 3.0], [2.0, 0.0, 3.0], [2.0, 0.0, 3.0], [np.nan] * 3])
    dboxes = np.array([[50.0, 0, 60, 20], [50.0, 0, 60, 20], [1.0, 0, 11, 20], [0.0, 0, 10, 20]])
    c = assignment_cost(tp, box, dets, dboxes, cfg)
    # near in 3D, no overlap: 0.2/0.8 + 1
    assert c[0, 0] == pytest.approx(0.25 + 1.0)
    # far and no overlap: not allowed
    assert c[0, 1] == INFEASIBLE
    # far but overlapping: allowed at the full distance cost
    assert c[0, 2] == pytest.approx(1.0 + (1 - box_iou(box[0], dboxes[2])))
    # no 3D position (no depth on it): the overlap alone, at the full distance cost
    assert c[0, 3] == pytest.approx(1.0)


def test_two_people_crossing_keep_their_ids_by_position():
    """Two tracks whose boxes swap sides in the image (the people cross) while their 3D positions stay
    apart in depth: the 3D term keeps each id on its person."""
    reg = TrackRegistry[str](TrackerConfig())
    a = reg.birth("a", np.array([0.0, 0.0, 2.0]), np.array([0.0, 0, 10, 20]), 0)
    b = reg.birth("b", np.array([0.3, 0.0, 3.5]), np.array([8.0, 0, 18, 20]), 0)
    assert (a.id, b.id) == (0, 1)
    # next frame: the boxes overlap the other track's more than their own, the depths say who is who
    det_pos = np.array([[0.35, 0.0, 3.5], [0.05, 0.0, 2.0]])
    det_box = np.array([[1.0, 0, 11, 20], [7.0, 0, 17, 20]])
    m = reg.match(np.array([a.position, b.position]), det_pos, det_box)
    assert sorted(m.pairs) == [(0, 1), (1, 0)]


def test_birth_death_and_reidentification_rules():
    cfg = TrackerConfig(reid_window=3.0, reid_gate=1.0, reid_speed=1.6)
    reg = TrackRegistry[str](cfg)
    box = np.array([0.0, 0, 10, 20])
    s = 1_000_000_000
    t0 = reg.birth("p0", np.array([0.0, 0.0, 2.0]), box, 0)
    t1 = reg.birth("p1", np.array([2.0, 0.0, 3.0]), box, 0)
    # death: t0 hidden inside the image (unaccounted), t1 seen leaving (accounted)
    reg.clock(1 * s)
    g0 = reg.kill(t0, unaccounted=True)
    reg.kill(t1, unaccounted=False)
    assert [g.id for g in reg.unaccounted] == [0] and not reg.tracks
    # a detection 3.7 m from the hidden one's last place (3.4 m from the other's), 1 s after both were last
    # seen: beyond 1 + 1.6 * 1 = 2.6 m of either, a new person
    assert reg.reidentify(np.array([0.0, 0.0, 5.7]), box, 1 * s) is None
    born = reg.birth("p2", np.array([0.0, 0.0, 5.7]), box, 1 * s)
    assert born.id == 2  # ids are never reused
    # 2.5 m away 1 s later: feasible; the unaccounted ghost is taken first, though the other is nearer
    back = reg.reidentify(np.array([1.5, 0.0, 2.5]), box, 2 * s)
    assert back is g0
    revived = reg.revive(back, np.array([1.5, 0.0, 2.5]), box, 2 * s)
    assert revived.id == 0 and revived.state == "p0" and not reg.unaccounted
    # the accounted ghost is forgotten after reid_window; an unaccounted one never is
    reg.kill(revived, unaccounted=True)
    reg.clock(int(4.5 * s))
    assert [g.id for g in reg.ghosts] == [0]
    reg.clock(100 * s)
    assert [g.id for g in reg.ghosts] == [0]
    # without a 3D position (no depth on the detection) only an overlapping box re-identifies
    assert reg.reidentify(np.full(3, np.nan), np.array([50.0, 0, 60, 20]), 100 * s) is None
    assert reg.reidentify(np.full(3, np.nan), box, 100 * s) is not None
    # a clock that goes back ends everything
    reg.birth("p3", np.zeros(3), box, 100 * s)
    assert reg.clock(5 * s) and not reg.tracks and not reg.ghosts
    assert reg.next_id == 4


# ------------------------------------------------------------------------------ the multi-person recovery
CAM = CameraIntrinsics(160, 120, 120.0, 120.0, 79.5, 59.5)


def two_people_depth():
    """A wall at 6 m and two flat people: A at 2 m (u 20..60), B at 3.5 m (u 100..140)."""
    d = np.full((CAM.height, CAM.width), 6.0, np.float32)
    d[10:110, 20:60] = 2.0
    d[10:110, 100:140] = 3.5
    return d


def person_detection(u0, u1):
    """33 landmarks spread over the columns u0..u1, rows 15..105, all visible; no mask."""
    rng = np.random.default_rng(int(u0))
    uv = np.stack([rng.uniform(u0 + 3, u1 - 3, 33), rng.uniform(15, 105, 33)], axis=1)
    return PoseDetection(uv, np.ones(33), np.zeros((33, 3)), None)


def test_multi_recovery_tracks_ids_deaths_and_the_withheld_rule():
    """Skeleton mode (no body model): two people get ids 0 and 1, keep them when the network lists them in
    the other order, the one no longer detected dies after max_gap and, last placed inside the image, holds
    the frame back (naming it) until it is detected again and re-identified with its id."""
    cfg = MeshRecoveryConfig(mode="skeleton", max_gap=0.2)
    mr = MultiMeshRecovery(CAM, np.eye(4), network=None, body=None, config=cfg)  # type: ignore[arg-type]
    rgb = np.zeros((CAM.height, CAM.width, 3), np.uint8)
    depth = two_people_depth()
    a, b = person_detection(20, 60), person_detection(100, 140)
    ms = 1_000_000
    f = mr.process(rgb, depth, 0, [a, b])
    assert f.born == [0, 1] and [i for i, _ in f.people] == [0, 1]
    za = {i: np.nanmedian(e.keypoints[:, 2]) for i, e in f.people}
    assert za[0] == pytest.approx(2.0, abs=0.01) and za[1] == pytest.approx(3.5, abs=0.01)
    f = mr.process(rgb, depth, 33 * ms, [b, a])  # listed the other way round
    zb = {i: np.nanmedian(e.keypoints[:, 2]) for i, e in f.people}
    assert zb == pytest.approx(za, abs=0.01) and not f.born
    # B is no longer detected: skeleton tracks do not coast, it dies at once; it was inside the image
    f = mr.process(rgb, depth, 66 * ms, [a])
    assert f.died == [1] and "person 1 was lost inside the image" in f.withheld
    assert [i for i, _ in f.people] == [0]
    f = mr.process(rgb, depth, 500 * ms, [a])
    assert "person 1 was lost" in f.withheld
    # B detected again 0.43 s later, where it was: re-identified, id 1, the frame accounted for again
    f = mr.process(rgb, depth, 533 * ms, [a, b])
    assert f.reidentified == [1] and not f.born
    assert "lost inside" not in f.withheld
    # a clock reset ends every track; new ones are born with new ids
    f = mr.process(rgb, depth, 1 * ms, [a])
    assert f.born == [2]


# ------------------------------------------------------------------------------------- the layer removal
def segmentation(person_points, unknown_points):
    from rgbd_human_ssm.core.depth_scene import SceneSegmentation

    P, U = np.asarray(person_points, float).reshape(-1, 3), np.asarray(unknown_points, float).reshape(-1, 3)
    ray = np.tile([1.0, 0.0, 0.0], (1, 1))
    z = np.zeros((1, 1))
    return SceneSegmentation(
        np.zeros((1, 1), np.int8), P, np.repeat(ray, len(P), 0), np.full(len(P), np.inf),
        U, np.repeat(ray, len(U), 0), np.full(len(U), np.inf), 1, 1, {}, {}, None, z, z, np.zeros((1, 1), bool),
    )  # fmt: skip


def ball(centre, r=0.2, n=400, seed=0):
    """n points on a sphere of radius r about centre (a stand-in body surface, 4x denser than the KD-tree's
    every-fourth-vertex subsample needs)."""
    v = np.random.default_rng(seed).normal(size=(n, 3))
    return np.asarray(centre) + r * v / np.linalg.norm(v, axis=1, keepdims=True)


def test_people_with_a_mesh_leave_the_unknown_layer():
    """Unknown foreground within mesh_explains of a person's mesh becomes that person's points (with its id);
    unknown far from every mesh stays unknown; every person point is attributed to the nearest mesh within
    mesh_gate, else -1; without a learned background the unattributed person points are dropped."""
    from rgbd_human_ssm.core.mesh_recovery import explain_by_meshes

    A, B = np.array([0.0, 0.0, 2.0]), np.array([1.5, 0.0, 3.0])
    meshes = [(3, ball(A)), (7, ball(B, seed=1))]
    # unknown: 5 cm outside A's surface, 5 cm outside B's, and one 1 m from both
    unknown = [A + [0.25, 0, 0], B + [0, 0.25, 0], [0.7, 2.0, 2.5]]
    person = [A + [0, 0, -0.22], B + [0.21, 0, 0], [-2.0, 0.0, 2.0]]
    seg = segmentation(person, unknown)
    out = explain_by_meshes(seg, meshes, learned=True, mesh_explains=0.1, mesh_gate=0.3)
    assert out.unknown_points.tolist() == [[0.7, 2.0, 2.5]]
    assert out.person_track.tolist() == [3, 7, -1, 3, 7]
    assert len(out.person_points) == len(out.person_rays) == len(out.person_distance) == 5
    # without a learned background: the person point far from every mesh is dropped (it may be the cell)
    out = explain_by_meshes(seg, meshes, learned=False, mesh_explains=0.1, mesh_gate=0.3)
    assert out.person_track.tolist() == [3, 7, 3, 7] and len(out.person_points) == 4
    # nobody meshed: nothing changes, no attribution
    assert explain_by_meshes(seg, [], True, 0.1, 0.3) is seg


def test_a_track_born_within_walking_reach_accounts_for_a_vanished_one():
    """A person who vanished inside the image (unaccounted) while a new track was born elsewhere: once the new
    track is within the vanished one's walking reach (1 m + 1.6 m/s x the time since last seen), the vanished
    person may be it, and the ghost no longer withholds; a track detected in a frame with it never does, however
    long it waits (it is someone else)."""
    reg = TrackRegistry[str](TrackerConfig(reid_gate=1.0, reid_speed=1.6))
    box = np.array([0.0, 0, 10, 20])
    s = 1_000_000_000
    old = reg.birth("old", np.array([5.0, 0.0, 2.0]), box, 0)
    gone = reg.birth("gone", np.array([0.0, 0.0, 2.0]), box, 0)
    reg.seen(gone, np.array([0.0, 0.0, 2.0]), box, 1 * s)
    reg.detected_together([old, gone])  # two people
    new = reg.birth("new", np.array([2.0, 0.0, 2.0]), box, int(1.1 * s))  # 2 m away, 0.1 s after
    reg.kill(gone, unaccounted=True)
    assert reg.account_for_ghosts(int(1.2 * s)) == [] and reg.unaccounted  # reach 1.32 m < 2 m
    assert reg.account_for_ghosts(int(1.7 * s)) == [(1, new.id)] and not reg.unaccounted  # reach 2.12 m
    assert old.id == 0 and [g.id for g in reg.ghosts] == [1]  # kept for re-identification
    # without the new track: the old one (5 m away, reach 5 m after 2.5 s) was seen with it, so never
    reg = TrackRegistry[str](TrackerConfig(reid_gate=1.0, reid_speed=1.6))
    old = reg.birth("old", np.array([5.0, 0.0, 2.0]), box, 0)
    gone = reg.birth("gone", np.array([0.0, 0.0, 2.0]), box, 0)
    reg.detected_together([old, gone])
    reg.kill(gone, unaccounted=True)
    for t in (3, 10, 100):
        reg.clock(t * s)
        assert reg.account_for_ghosts(t * s) == [] and [g.id for g in reg.unaccounted] == [1]


def test_two_tracks_never_detected_together_may_be_one_person():
    """One person, two tracks: the person jumped from A's place to B's (A coasted, B was born), and back (A
    detected again while B coasted). B then dies inside the image: A may be B's person (never detected in one
    frame with it), so once A is within B's walking reach B is accounted for (before, only a track born after
    B was last seen could account for it, and the frames were withheld for good: the fault rig's person who
    leaves, comes back and jumps near the robot and away). A track detected with the ghost before it died is
    someone else, unless re-identified since."""
    reg = TrackRegistry[str](TrackerConfig(reid_gate=1.0, reid_speed=1.6))
    box = np.array([0.0, 0, 10, 20])
    s = 1_000_000_000
    a = reg.birth("a", np.array([1.2, 0.3, 1.9]), box, 0)
    reg.detected_together([a])
    b = reg.birth("b", np.array([0.0, 0.2, 2.3]), box, int(0.5 * s))  # the jump: a coasts, b is detected
    reg.detected_together([b])
    reg.seen(a, np.array([1.2, 0.3, 1.9]), box, int(1.0 * s))  # and back: a detected, b coasts
    reg.detected_together([a])
    reg.clock(int(1.5 * s))
    reg.kill(b, unaccounted=True)  # b last seen at 0.9 s, say
    # 1.29 m apart: beyond reach 1 + 1.6 * dt until dt > 0.18 s after b was last seen (0.5 s)
    reg.ghosts[0].last_seen_ns = int(1.4 * s)
    assert reg.account_for_ghosts(int(1.45 * s)) == [] and reg.unaccounted
    assert reg.account_for_ghosts(int(1.6 * s)) == [(b.id, a.id)] and not reg.unaccounted
    # detected together once (two people), then b died: a never accounts for it, until a leaves and is
    # re-identified after b was last seen (then it may be b's person, as a new track would be)
    reg = TrackRegistry[str](TrackerConfig(reid_gate=1.0, reid_speed=1.6))
    a = reg.birth("a", np.array([1.2, 0.3, 1.9]), box, 0)
    b = reg.birth("b", np.array([0.0, 0.2, 2.3]), box, 0)
    reg.detected_together([a, b])
    reg.kill(b, unaccounted=True)
    for t in (6, 50):
        reg.clock(t * s)
        assert reg.account_for_ghosts(t * s) == [] and [g.id for g in reg.unaccounted] == [1]
    ga = reg.kill(a, unaccounted=False)  # a left the view
    a = reg.revive(ga, np.array([1.2, 0.3, 1.9]), box, 51 * s)
    assert a.id == 0 and a.born_ns == 51 * s and a.seen_with == {1}
    assert reg.account_for_ghosts(51 * s) == [(1, 0)] and not reg.unaccounted
    # the record is bounded by the tracks and ghosts that exist: a forgotten ghost's id is dropped
    reg = TrackRegistry[str](TrackerConfig(reid_window=3.0))
    a = reg.birth("a", np.zeros(3), box, 0)
    c = reg.birth("c", np.ones(3), box, 0)
    reg.detected_together([a, c])
    reg.kill(c, unaccounted=False)
    reg.clock(1 * s)
    assert a.seen_with == {c.id}
    reg.clock(10 * s)
    assert not reg.ghosts and a.seen_with == set()


@contextmanager
def _fault_rig_recovery(views: Any) -> Iterator[tuple[MultiMeshRecovery, Callable[[Any], Any]]]:
    """The fault rig's rendered ``views`` through MultiMeshRecovery with the real network and the robot's depth
    scene (no background): (the recovery, ``frame(view)``, which runs one noisy frame 100 ms after the last)."""
    from rgbd_human_ssm.core.depth_scene import DepthScene
    from rgbd_human_ssm.core.multi_pose import BlazePoseMulti

    rng = np.random.default_rng(0)
    scene = DepthScene(views.r.model.collision_shapes, views.camera, views.T_world_camera)
    with BlazePoseMulti() as net:
        mr = MultiMeshRecovery(views.camera, views.T_world_camera, net, config=MeshRecoveryConfig(), scene=scene)
        t = [0]

        def frame(view: Any) -> Any:
            t[0] += 100_000_000
            return mr.process(view.rgb, views.noisy_depth(view, rng), t[0], robot_poses=views.T_shapes)

        yield mr, frame


@pytest.mark.slow
def test_a_person_who_jumps_away_and_back_is_not_withheld_for_good():
    """Rendered views (the fault rig's), the real network: the person jumps from the far spot to the one near
    the robot (0.9 m within a frame, too far for the far track, which coasts; a near track is born), and back
    before the far track's max_gap ends (the far track is detected again, the near one coasts and dies inside
    the image). The two tracks were never detected in one frame, so the far one may be the near one's person:
    the near ghost is accounted for and the frames go out again within a second, with that one person."""
    from ssm_testkit.faults import Views

    views = Views()
    far, near = views.render("far", (1.7, 0.9)), views.render("near", (0.9, -0.2))
    with _fault_rig_recovery(views) as (mr, frame):
        out = [frame(far) for _ in range(5)] + [frame(near) for _ in range(5)]
        assert len(out[-1].placed) == 2 and not out[-1].withheld  # the far track coasting, the near one born
        out = [frame(far) for _ in range(15)]
    died = [(i, f) for i, f in enumerate(out) if f.died]
    assert died, "the near track never died"
    k, f = died[0]
    assert f.accounted == [(f.died[0], out[-1].people[0][0])], f.accounted
    assert not any(g.withheld for g in out[k:]), [g.withheld for g in out[k:]]
    assert len(out[-1].people) == 1 and not mr.registry.unaccounted


@pytest.mark.slow
def test_depth_dropout_is_bridged_but_a_revived_person_without_depth_is_not_placed():
    """Rendered views (the fault rig's): a person tracked with depth whose body loses its depth for a frame is
    placed from 2D keypoints and the tracked scale (tracked_2d); the same person gone (lost inside the image)
    and then detected again near the robot with no depth on the body is re-identified (its shape kept) but not
    placed: a position never measured since the gap is not guessed from the 2D keypoints, the frame is withheld
    ("cannot be placed"), and once the person is gone again nothing is held back (before, the revived track was
    placed from 2D and a remembered scale, then lost inside the image: withheld for good, the fault rig's
    no-depth fault never recovered)."""
    from ssm_testkit.faults import Views

    views = Views()
    far = views.render("far", (1.7, 0.9))
    far_dropout = views.render("far_dropout", (1.7, 0.9), person_depth=False)
    empty = views.render("empty", None)
    near_no_depth = views.render("near_no_depth", (0.9, -0.2), person_depth=False)
    with _fault_rig_recovery(views) as (mr, frame):
        for _ in range(6):
            f = frame(far)
        assert [e.status for _, e in f.people] == ["tracked"] and not f.withheld
        f = frame(far_dropout)
        ((pid, e),) = f.people
        assert e.status == "tracked_2d" and e.vertices is not None and not f.withheld
        for _ in range(15):
            f = frame(empty)
        assert f.people == [] and f.died == [] and mr.registry.ghosts  # gone (seen leaving: the far spot is
        # at the image's side), kept for re-identification
        for _ in range(5):
            f = frame(near_no_depth)
            assert all(e.vertices is None for _, e in f.people), [e.status for _, e in f.people]
            assert "cannot be placed" in f.withheld
        assert [i for i, _ in f.people] == [pid]  # re-identified (within walking reach), not a new person
        for _ in range(15):
            f = frame(empty)
        assert f.people == [] and f.withheld == ""


def test_standing_box_is_the_projected_upright_body_joined_with_the_region():
    """A camera 1 m above the floor looking along world x: the prism 0.7 m wide from the floor to 1.9 m about a
    region 3 m ahead projects (pinhole, by hand) to its near face's top and bottom and its far face's sides,
    joined with the region's own box; a region behind the camera has none."""
    from rgbd_human_ssm.core.depth_scene import ForegroundRegion
    from rgbd_human_ssm.core.multi_recovery import STANDING_HEIGHT, STANDING_WIDTH, standing_box

    T = np.eye(4)
    T[:3, :3] = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])  # optical z = world x
    T[:3, 3] = [0.0, 0.0, 1.0]
    cam = CameraIntrinsics(640, 480, 400.0, 400.0, 320.0, 240.0)
    small = np.array([300.0, 200.0, 330.0, 260.0])  # a torso's cells
    box = standing_box(ForegroundRegion(small, np.array([3.0, 0.0, 1.2]), 1.4, 50), cam, T)
    w = STANDING_WIDTH / 2
    near = 3.0 - w
    want = [
        320.0 - 400.0 * w / near,  # the near face's sides are the widest
        240.0 - 400.0 * (STANDING_HEIGHT - 1.0) / near,
        320.0 + 400.0 * w / near,
        240.0 + 400.0 * 1.0 / near,
    ]
    np.testing.assert_allclose(box, want, atol=1e-9)
    # a region wider than the prism's image keeps its own box; one that reaches higher raises the top
    wide = np.array([100.0, 230.0, 600.0, 250.0])
    tall = standing_box(ForegroundRegion(wide, np.array([3.0, 0.0, 1.2]), 2.3, 50), cam, T)
    assert tall[0] == 100.0 and tall[2] == 600.0 and tall[1] == pytest.approx(240.0 - 400.0 * 1.3 / near)
    assert standing_box(ForegroundRegion(small, np.array([-3.0, 0.0, 1.0]), 1.4, 50), cam, T) is None


@pytest.mark.slow
def test_a_track_the_detector_loses_is_looked_for_where_it_is_predicted():
    """Rendered views (the fault rig's) with the real landmark model: a person tracked for a while, then not
    detected (the detector's result is passed in as nobody, as when it merges them with a neighbour) is looked
    for in the upright box at the track's predicted place and found there: still tracked, same id, not
    coasting. With the search off the track coasts on its prediction. A person who is 1 m farther along the same
    line of sight (in the track's box, beyond the 0.8 m gate) is not taken for the track: it coasts."""
    from rgbd_human_ssm.core.depth_scene import DepthScene
    from rgbd_human_ssm.core.multi_pose import BlazePoseMulti
    from ssm_testkit.faults import Views

    views = Views()
    far = views.render("far", (1.7, 0.9))
    cam_xy = views.T_world_camera[:2, 3]
    ray = (np.array([1.7, 0.9]) - cam_xy) / np.linalg.norm(np.array([1.7, 0.9]) - cam_xy)
    moved = views.render("moved", tuple(np.array([1.7, 0.9]) + 1.0 * ray))
    rng = np.random.default_rng(0)
    with BlazePoseMulti() as net:
        for search in (True, False):
            scene = DepthScene(views.r.model.collision_shapes, views.camera, views.T_world_camera)
            tracker = TrackerConfig(search_tracks=search)
            mr = MultiMeshRecovery(views.camera, views.T_world_camera, net, scene=scene, tracker=tracker)
            net.reset()
            t = [0]

            def frame(view, dets=False, mr=mr, t=t):
                t[0] += 66_000_000
                return mr.process(view.rgb, views.noisy_depth(view, rng), t[0], dets, robot_poses=views.T_shapes)

            for _ in range(6):
                f = frame(far)
            ((pid, e),) = f.people
            assert e.status == "tracked" and f.found_at_tracks == 0
            before = e.keypoints.copy()
            f = frame(far, [])  # the detector found nobody
            ((i, e),) = f.people
            assert i == pid
            if not search:
                assert f.found_at_tracks == 0 and e.status == "predicted", e.status
                continue
            assert f.found_at_tracks == 1 and e.status == "tracked", e.status
            assert np.nanmean(np.linalg.norm(e.keypoints - before, axis=1)) < 0.1  # the same person, in place
            # the person is elsewhere now: whoever the track's box holds is not the track's (the gate, 0.8 m)
            from rgbd_human_ssm.core.multi_recovery import STANDING_HEIGHT, TRACK_ROI_SCALE, upright_box

            box = upright_box(1.7, 0.9, STANDING_HEIGHT, views.camera, views.T_world_camera)
            assert net.detect_in(moved.rgb, [box], 0.3, TRACK_ROI_SCALE)  # someone is in the box
            f = frame(moved, [])
            assert f.found_at_tracks == 0 and [e.status for _, e in f.people] == ["predicted"]


def test_upright_box_is_the_projected_prism():
    """The prism 0.7 m wide about (3, 0) from the floor to 1.9 m, seen by a camera 1 m up looking along world x,
    projects (pinhole, by hand) to its near face's sides, top and bottom; behind the camera: none."""
    from rgbd_human_ssm.core.multi_recovery import STANDING_HEIGHT, STANDING_WIDTH, upright_box

    T = np.eye(4)
    T[:3, :3] = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
    T[:3, 3] = [0.0, 0.0, 1.0]
    cam = CameraIntrinsics(640, 480, 400.0, 400.0, 320.0, 240.0)
    near = 3.0 - STANDING_WIDTH / 2
    w = STANDING_WIDTH / 2
    want = [320 - 400 * w / near, 240 - 400 * (STANDING_HEIGHT - 1) / near, 320 + 400 * w / near, 240 + 400 / near]
    np.testing.assert_allclose(upright_box(3.0, 0.0, STANDING_HEIGHT, cam, T), want, atol=1e-9)
    assert upright_box(-3.0, 0.0, STANDING_HEIGHT, cam, T) is None
    with pytest.raises(ValueError, match="search_tracks_presence"):
        TrackerConfig(search_tracks_presence=1.5)
    with pytest.raises(ValueError, match="search_max_tracks"):
        TrackerConfig(search_max_tracks=-1)


def test_a_person_found_at_a_track_is_its_own_only_when_measured_there_and_not_detected_already():
    """track_owns against hand-placed positions (camera frame, m): within the gate of the track and nearer to it
    than to any other track, measured, not seen through (farther from the camera than the prediction by more
    than SEEN_THROUGH), and not where a person was detected this frame (which would give one person two tracks:
    the second dies inside the image and withholds every frame, as the fault rig found)."""
    from rgbd_human_ssm.core.multi_recovery import SAME_PLACE, SEEN_THROUGH, track_owns

    pred = np.array([[0.0, 0.0, 3.0], [1.0, 0.0, 3.0]])
    none = np.zeros((0, 3))
    assert track_owns(np.array([0.1, 0.0, 3.1]), 0, pred, none, 0.8)
    assert not track_owns(np.array([0.9, 0.0, 3.0]), 0, pred, none, 0.8)  # nearer to track 1
    assert not track_owns(np.array([0.0, 0.0, 3.9]), 0, pred, none, 0.8)  # beyond the gate
    assert not track_owns(np.array([np.nan, 0.0, 3.0]), 0, pred, none, 0.8)  # not measured
    # along the ray (track 0 is on the optical axis): behind the prediction by more than SEEN_THROUGH, the depth
    # sees through where the track should stand (the background behind an empty box); in front is an occluder
    assert not track_owns(np.array([0.0, 0.0, 3.0 + SEEN_THROUGH * 1.1]), 0, pred, none, 0.8)
    assert track_owns(np.array([0.0, 0.0, 3.0 + SEEN_THROUGH * 0.9]), 0, pred, none, 0.8)
    assert track_owns(np.array([0.0, 0.0, 3.0 - 0.7]), 0, pred, none, 0.8)
    # off the axis the range counts, not z: 0.6 m aside at the same range is not behind
    assert track_owns(np.array([-0.6, 0.0, np.sqrt(9.0 - 0.36)]), 0, pred, none, 0.8)
    # a person detected this frame where the track's search found someone: already someone's detection
    at = np.array([0.1, 0.0, 3.1])
    assert not track_owns(at, 0, pred, at[None] + [0.0, 0.0, SAME_PLACE * 0.9], 0.8)
    assert track_owns(at, 0, pred, at[None] + [0.0, 0.0, SAME_PLACE * 1.1], 0.8)
    assert track_owns(at, 0, pred[:1], np.array([[np.nan, np.nan, np.nan]]), 0.8)  # an unmeasured detection
