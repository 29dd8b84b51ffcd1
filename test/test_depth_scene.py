# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Depth-verified scene segmentation against independent oracles: closed-form ray casting (ray-sphere,
ray-plane, slab boxes) written here, sphere tracing on distance.point_shape_distance, and the D455 noise model."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from rgbd_human_ssm.core.camera import CameraIntrinsics
from rgbd_human_ssm.core.depth_noise import StereoDepthNoise
from rgbd_human_ssm.core.depth_scene import (
    BACKGROUND,
    NOISE,
    OCCLUDER,
    PERSON,
    ROBOT,
    SOURCE_FLOOR,
    SOURCE_LEARNED,
    SOURCE_UNKNOWN,
    UNKNOWN,
    BackgroundModel,
    DepthScene,
    RobotDepthRenderer,
    SceneConfig,
)
from rgbd_human_ssm.core.distance import point_shape_distance
from rgbd_human_ssm.core.robot_model import CollisionShape
from rgbd_human_ssm.core.transforms import rpy_to_matrix
from rgbd_human_ssm.simulation.render import look_at

pytestmark = pytest.mark.unit

CAM = CameraIntrinsics(640, 480, 385.0, 385.0, 319.5, 239.5)  # a D455 at 640x480
D = 4
T_WC = look_at((3.0, -1.0, 1.6), (0.0, 0.3, 0.7))
NOISE_MODEL = StereoDepthNoise()


def pose(xyz, rpy=(0.0, 0.0, 0.0)):
    T = np.eye(4)
    T[:3, :3] = rpy_to_matrix(rpy)
    T[:3, 3] = xyz
    return T


def sphere(r, k=0):
    return CollisionShape(k, "link", f"s{k}", "sphere", np.eye(4), radius=r)


def box(size, k=0):
    return CollisionShape(k, "link", f"b{k}", "box", np.eye(4), size=np.asarray(size, dtype=np.float64))


# ------------------------------------------------------------------------------------------ oracles


def pixel_rays(T_wc, u, v, cam=CAM):
    """World origin and (N, 3) world directions (optical z component 1, so t = depth) of pixels u, v."""
    d_cam = np.stack([(u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, np.ones_like(u, dtype=np.float64)], -1)
    return T_wc[:3, 3], d_cam @ T_wc[:3, :3].T


def ray_sphere(o, d, c, r):
    """Closed form: the smaller root of |o + t d - c|^2 = r^2 (inf where none or behind)."""
    oc = o - c
    A = np.einsum("ij,ij->i", d, d)
    B = 2.0 * d @ oc
    C = oc @ oc - r * r
    disc = B * B - 4 * A * C
    with np.errstate(invalid="ignore"):
        t = (-B - np.sqrt(disc)) / (2 * A)
    return np.where((disc >= 0) & (t > 0), t, np.inf)


def ray_box(o, d, T_box, size):
    """Slab intersection with an oriented box (inf where none)."""
    R, c = T_box[:3, :3], T_box[:3, 3]
    ob, db = R.T @ (o - c), d @ R
    tmin, tmax = np.full(len(d), -np.inf), np.full(len(d), np.inf)
    for k in range(3):  # one slab per box axis
        half, dk = size[k] / 2.0, db[:, k]
        with np.errstate(divide="ignore", invalid="ignore"):
            t1, t2 = (-half - ob[k]) / dk, (half - ob[k]) / dk
        tmin = np.fmax(tmin, np.fmin(t1, t2))  # (fmax/fmin skip the NaN of a ray on a slab's face)
        tmax = np.fmin(tmax, np.fmax(t1, t2))
    return np.where((tmax >= tmin) & (tmin > 0), tmin, np.inf)


def ray_plane(o, d, n, offset):
    """n . p = offset (inf where none or behind)."""
    n = np.asarray(n, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (offset - o @ n) / (d @ n)
    return np.where(np.isfinite(t) & (t > 0), t, np.inf)


def render_scene(objects, T_wc=T_WC, u=None, v=None):
    """Exact depth (NaN = nothing) and the index of the nearest object per pixel (-1 = none) at full
    resolution (or at pixels u, v). objects: ("plane", n, offset) | ("sphere", c, r) | ("box", T, size)."""
    if u is None:
        v, u = np.mgrid[0 : CAM.height, 0 : CAM.width].astype(np.float64)
    shape = u.shape
    o, d = pixel_rays(T_wc, u.ravel(), v.ravel())
    ts = []
    for kind, a, b in objects:
        if kind == "plane":
            ts.append(ray_plane(o, d, a, b))
        elif kind == "sphere":
            ts.append(ray_sphere(o, d, np.asarray(a, dtype=np.float64), b))
        else:
            ts.append(ray_box(o, d, a, b))
    ts = np.stack(ts)
    idx = np.argmin(ts, axis=0)
    depth = ts[idx, np.arange(ts.shape[1])]
    idx = np.where(np.isfinite(depth), idx, -1)
    return np.where(np.isfinite(depth), depth, np.nan).reshape(shape), idx.reshape(shape)


def heights(exact):
    """(h, w) world height of the exact surface at each grid cell's pixel (NaN = nothing)."""
    u, v = grid_pixels()
    o, d = pixel_rays(T_WC, u.ravel(), v.ravel())
    return (o[2] + d[:, 2] * at_grid(exact).ravel()).reshape(u.shape)


def grid_pixels():
    v, u = np.mgrid[0 : CAM.height // D, 0 : CAM.width // D].astype(np.float64)
    return u * D + D // 2, v * D + D // 2


def at_grid(img):
    return img[D // 2 :: D, D // 2 :: D][: CAM.height // D, : CAM.width // D]


ROOM = [("plane", (0.0, 0.0, 1.0), 0.0), ("plane", (1.0, 0.0, 0.0), -2.5), ("plane", (0.0, 1.0, 0.0), 3.0)]


# --------------------------------------------------------------------------------------------- renderer


def test_renderer_matches_closed_form_sphere_and_box():
    shapes = [sphere(0.25, 0), box((0.5, 0.3, 0.6), 1)]
    T_shapes = np.stack([pose((0.2, 0.1, 0.9)), pose((-0.4, 0.5, 0.9), (0.3, -0.2, 0.7))])
    depth, index = RobotDepthRenderer(shapes, CAM, D).render(T_shapes, T_WC)
    u, v = grid_pixels()
    o, d = pixel_rays(T_WC, u.ravel(), v.ravel())
    t_s = ray_sphere(o, d, T_shapes[0, :3, 3], 0.25)
    t_b = ray_box(o, d, T_shapes[1], (0.5, 0.3, 0.6))
    want = np.minimum(t_s, t_b).reshape(depth.shape)
    hit = np.isfinite(want)
    assert hit.sum() > 250 and (np.isfinite(t_s) & np.isfinite(t_b)).sum() > 50  # both seen, and overlapping
    assert np.array_equal(np.isfinite(depth), hit)
    np.testing.assert_allclose(depth[hit], want[hit], rtol=0, atol=1e-6)
    want_index = np.where(hit, np.where(t_s <= t_b, 0, 1).reshape(depth.shape), -1)
    assert np.array_equal(index, want_index)


@pytest.mark.parametrize(
    "shape",
    [
        CollisionShape(0, "l", "c", "cylinder", np.eye(4), radius=0.12, length=0.5),
        CollisionShape(0, "l", "k", "capsule", np.eye(4), radius=0.1, length=0.4),
        box((0.2, 0.4, 0.3)),
        sphere(0.2),
    ],
    ids=lambda s: s.kind,
)
def test_renderer_matches_sphere_tracing(shape):
    """Every primitive against sphere tracing on distance.point_shape_distance (exact SDFs)."""
    T_shape = pose((0.3, 0.2, 0.8), (0.9, 0.4, -0.3))
    depth, index = RobotDepthRenderer([shape], CAM, D).render(T_shape[None], T_WC)
    u, v = grid_pixels()
    o, d = pixel_rays(T_WC, u.ravel(), v.ravel())
    R, c = T_shape[:3, :3], T_shape[:3, 3]
    norm = np.linalg.norm(d, axis=1)
    # rays farther from the centre than the bounding radius cannot hit; trace the others
    off_axis = np.linalg.norm(np.cross(d / norm[:, None], c - o), axis=1)
    near = off_axis < shape.bounding_radius() + 1e-3
    assert np.isnan(depth.ravel()[~near]).all() and (index.ravel()[~near] == -1).all()
    dn, nn = d[near], norm[near]
    t = np.zeros(len(dn))
    for _ in range(400):
        sd = point_shape_distance(shape, (o + dn * t[:, None] - c) @ R)
        t = np.minimum(t + np.maximum(sd, 0) / nn, 50.0)
    sd = point_shape_distance(shape, (o + dn * t[:, None] - c) @ R)
    traced, missed = np.abs(sd) < 1e-9, t >= 50.0
    assert traced.sum() > 50
    got, idx = depth.ravel()[near], index.ravel()[near]
    np.testing.assert_allclose(got[traced], t[traced], rtol=0, atol=1e-6)
    assert np.isnan(got[missed]).all() and (idx[missed] == -1).all() and (idx[traced] == 0).all()


def test_renderer_mesh_shape_with_embree():
    m = trimesh.creation.box(extents=(0.4, 0.3, 0.5))
    mesh = CollisionShape(0, "l", "m", "mesh", np.eye(4), vertices=np.asarray(m.vertices), faces=np.asarray(m.faces))
    T_shape = pose((0.2, 0.1, 0.8), (0.2, 0.5, 0.1))
    depth, index = RobotDepthRenderer([mesh], CAM, D).render(T_shape[None], T_WC)
    u, v = grid_pixels()
    o, d = pixel_rays(T_WC, u.ravel(), v.ravel())
    want = ray_box(o, d, T_shape, (0.4, 0.3, 0.5)).reshape(depth.shape)
    hit = np.isfinite(want) & np.isfinite(depth)
    assert hit.sum() > 150 and np.count_nonzero(np.isfinite(want) ^ np.isfinite(depth)) <= 2  # (edge rays)
    np.testing.assert_allclose(depth[hit], want[hit], rtol=0, atol=1e-5)  # Embree is float32
    assert (index[hit] == 0).all()


def test_renderer_rejects_wrong_pose_count():
    with pytest.raises(ValueError, match="expected 2 shape poses"):
        RobotDepthRenderer([sphere(0.1), sphere(0.1, 1)], CAM, D).render(np.eye(4)[None], T_WC)


# ---------------------------------------------------------------------------------------- self-filter

ROBOT_SHAPES = [sphere(0.15, 0), box((0.3, 0.2, 0.4), 1)]
ROBOT_POSES = np.stack([pose((0.0, 0.0, 1.0)), pose((0.1, 0.1, 0.55), (0.0, 0.0, 0.4))])
PERSON_BOX = ("box", pose((1.0, 1.1, 0.85), (0.0, 0.0, 0.3)), (0.4, 0.25, 1.7))


def robot_objects(T_shapes=ROBOT_POSES):
    return [("sphere", T_shapes[0, :3, 3], 0.15), ("box", T_shapes[1], (0.3, 0.2, 0.4))]


def empty_background(frames=5, seed=0, extra=()):
    """A background learned from noisy frames of the room (plus static ``extra`` objects)."""
    rng = np.random.default_rng(seed)
    exact, _ = render_scene([*ROOM, *extra])
    return BackgroundModel.learn([NOISE_MODEL.apply(exact, CAM.fx, rng) for _ in range(frames)], CAM, T_WC, D), exact


@pytest.fixture(scope="module")
def room_background():
    return empty_background()[0]


@pytest.mark.parametrize("flying", [0.0, StereoDepthNoise().flying], ids=["no-flying-pixels", "d455-default"])
def test_self_filter_robot_is_robot_and_person_is_person(room_background, flying):
    objects = [*ROOM, *robot_objects(), PERSON_BOX]
    exact, who = render_scene(objects)
    noise = StereoDepthNoise(flying=flying)
    depth = noise.apply(exact, CAM.fx, np.random.default_rng(1))
    person_mask = who == len(objects) - 1
    scene = DepthScene(ROBOT_SHAPES, CAM, T_WC, room_background)
    seg = scene.segment(depth, ROBOT_POSES, person_mask)
    truth = at_grid(who)
    measured = np.isfinite(at_grid(depth))
    is_robot = np.isin(truth, [len(ROOM), len(ROOM) + 1]) & measured
    is_person = (truth == len(objects) - 1) & measured
    assert is_robot.sum() > 150 and is_person.sum() > 150
    lab = seg.labels
    assert np.mean(lab[is_robot] == ROBOT) >= (0.99 if flying == 0 else 0.95)  # (flying robot pixels: NOISE)
    assert not np.isin(lab[is_robot], [PERSON, UNKNOWN, OCCLUDER]).any()  # flying robot pixels are NOISE
    # (the lowest ~10 cm of a person standing on the floor are within the tolerance of the floor behind)
    above = heights(exact) > 0.12
    assert np.mean(lab[is_person & above] == PERSON) >= 0.98 and np.mean(lab[is_person] == PERSON) > 0.9
    assert seg.counts["unknown"] == 0 and seg.counts["occluder"] == 0
    assert len(seg.unknown_points) == 0 and len(seg.person_points) == seg.counts["person"]
    # the person's points lie on the person box, within the noise
    sd = point_shape_distance(box(PERSON_BOX[2]), (seg.person_points - PERSON_BOX[1][:3, 3]) @ PERSON_BOX[1][:3, :3])
    z = (seg.person_points - T_WC[:3, 3]) @ T_WC[:3, 2]
    assert np.mean(np.abs(sd) <= 4 * NOISE_MODEL.sigma_z(z, CAM.fx) + 2e-3) >= 0.98
    rays = seg.person_rays
    np.testing.assert_allclose(np.linalg.norm(rays, axis=1), 1.0, atol=1e-12)
    to_points = seg.person_points - T_WC[:3, 3]
    np.testing.assert_allclose(np.cross(rays, to_points), 0.0, atol=1e-9)
    assert (np.einsum("ij,ij->i", rays, to_points) > 0).all()


def test_occluder_between_camera_and_robot_and_keypoints(room_background):
    cam_pos = T_WC[:3, 3]
    centre = cam_pos + 0.55 * (ROBOT_POSES[0, :3, 3] - cam_pos)  # on the line of sight to the sphere
    occ = ("box", pose(centre, (0.2, 0.1, 0.5)), (0.12, 0.12, 0.12))
    objects = [*ROOM, *robot_objects(), PERSON_BOX, occ]
    exact, who = render_scene(objects)
    depth = StereoDepthNoise(flying=0.0).apply(exact, CAM.fx, np.random.default_rng(2))
    i_robot, i_person, i_occ = (len(ROOM), len(ROOM) + 1), len(ROOM) + 2, len(ROOM) + 3
    scene = DepthScene(ROBOT_SHAPES, CAM, T_WC, room_background)
    seg = scene.segment(depth, ROBOT_POSES, who == i_person)
    truth, measured = at_grid(who), np.isfinite(at_grid(depth))
    is_occ = (truth == i_occ) & measured
    assert is_occ.sum() > 30
    assert np.mean(np.isin(seg.labels[is_occ], [OCCLUDER, UNKNOWN])) >= 0.99
    rendered = np.isfinite(seg.robot_depth)
    assert np.mean(seg.labels[is_occ & rendered] == OCCLUDER) >= 0.99 and (is_occ & rendered).sum() > 10
    # the unknown cloud is the occluding box (within the noise), and its robot distances are the oracle's
    sd = point_shape_distance(box(occ[2]), (seg.unknown_points - occ[1][:3, 3]) @ occ[1][:3, :3])
    assert len(seg.unknown_points) >= is_occ.sum() * 0.95 and np.mean(np.abs(sd) < 0.02) >= 0.98
    d_oracle = np.minimum(
        point_shape_distance(ROBOT_SHAPES[0], seg.unknown_points - ROBOT_POSES[0, :3, 3]),
        point_shape_distance(ROBOT_SHAPES[1], (seg.unknown_points - ROBOT_POSES[1, :3, 3]) @ ROBOT_POSES[1, :3, :3]),
    )
    np.testing.assert_allclose(seg.unknown_distance, d_oracle, atol=1e-9)
    # keypoints: true on robot pixels (also where nothing was measured on the robot), false elsewhere
    u, v = grid_pixels()
    uv = lambda m: np.stack([u[m], v[m]], axis=1)  # noqa: E731
    robot_cells = np.isin(truth, i_robot) & (seg.labels == ROBOT)
    assert seg.keypoint_on_robot(uv(robot_cells)).all()
    hole = np.isin(truth, i_robot) & ~measured
    assert seg.keypoint_on_robot(uv(hole)).all()
    for other in (truth == i_person, is_occ, np.isin(truth, [0, 1, 2]) & ~rendered):
        assert not seg.keypoint_on_robot(uv(other & measured)).any()
    far = np.array([[-5.0, 10.0], [700.0, 10.0], [np.nan, 3.0]])
    assert not seg.keypoint_on_robot(far).any()


def test_a_detection_is_refuted_only_by_the_empty_cell_and_the_robot(room_background):
    """``SceneSegmentation.refutes``: keypoints whose measured cells are all the learned background or the
    rendered robot (at least ``min_measured`` of them), with no foreground around them, refute a detected
    person; one cell on the person (a real body in front of them), too few measured cells, cells without depth
    (no evidence), or the person's foreground inside the keypoints' widened box (a body behind the robot, its
    keypoints on the robot that hides them) do not."""
    objects = [*ROOM, *robot_objects(), PERSON_BOX]
    exact, who = render_scene(objects)
    i_person = len(objects) - 1
    depth = StereoDepthNoise(flying=0.0).apply(exact, CAM.fx, np.random.default_rng(6))
    hole = np.zeros_like(depth, dtype=bool)
    hole[: CAM.height // 2, : CAM.width // 4] = True  # a patch the sensor did not measure
    depth[hole] = np.nan
    seg = DepthScene(ROBOT_SHAPES, CAM, T_WC, room_background).segment(depth, ROBOT_POSES, who == i_person)
    truth, lab = at_grid(who), seg.labels
    u, v = grid_pixels()
    rng = np.random.default_rng(0)

    def pick(cells, n):
        k = rng.choice(np.flatnonzero(cells.ravel()), n, replace=False)
        return np.stack([u.ravel()[k], v.ravel()[k]], axis=1)

    cols = np.broadcast_to(np.arange(lab.shape[1]), lab.shape)
    person_cols = np.flatnonzero((truth == i_person).any(axis=0))
    # left of the person by more than the widened box of any pick there can reach
    away = cols <= (person_cols.min() - 4) * 4 // 5
    on_robot = np.isin(truth, [len(ROOM), len(ROOM) + 1]) & (lab == ROBOT)
    on_wall = (truth == 1) & (lab == BACKGROUND)
    on_person = (truth == i_person) & (lab == PERSON)
    unmeasured = at_grid(hole) & ~np.isfinite(seg.depth)
    assert min(on_robot.sum(), (on_wall & away).sum(), on_person.sum(), unmeasured.sum()) > 20
    robot_and_wall = np.concatenate([pick(on_robot, 4), pick(on_wall & away, 3)])
    assert seg.refutes(robot_and_wall, 6) and seg.refutes(pick(on_robot, 8), 6)
    assert not seg.refutes(np.concatenate([robot_and_wall, pick(on_person, 1)]), 6)  # one cell of a body
    assert not seg.refutes(pick(on_person, 12), 6)
    assert not seg.refutes(pick(on_wall & away, 5), 6)  # too few measured
    assert not seg.refutes(np.concatenate([pick(on_wall & away, 5), pick(unmeasured, 9)]), 6)  # no evidence
    # most keypoints without depth: a body the sensor does not measure (its edge keypoints see the wall beside
    # it), not evidence of nobody; with the measured cells the majority, it is
    assert not seg.refutes(np.concatenate([pick(on_wall & away, 6), pick(unmeasured, 9), [[-50.0, 10.0]]]), 6)
    assert seg.refutes(np.concatenate([pick(on_wall & away, 8), pick(unmeasured, 6), [[-50.0, 10.0]]]), 6)
    assert not seg.refutes(robot_and_wall, 0)  # 0: never
    # keypoints on the robot and the wall up to just short of the person: the widened box takes in the person's
    # foreground (more than min_measured cells of it), so the robot may be hiding a body
    near = on_wall & (cols < person_cols.min()) & (cols >= person_cols.min() - 6)
    beside = np.concatenate([pick(on_robot, 6), pick(near, 1)])
    assert not seg.refutes(beside, 6)


def test_mesh_recovery_takes_a_refuted_new_detection_as_nobody(room_background):
    """The pipeline: a new detection on the robot's pixels (the network saw a person in the robot) is nobody,
    not a person who cannot be placed (that withholds the mesh, and the monitor stops); one on the person is
    a person, and a track in progress is never refuted."""
    from rgbd_human_ssm.core.mesh_recovery import MeshRecovery, MeshRecoveryConfig
    from rgbd_human_ssm.core.pose_network import PoseDetection

    objects = [*ROOM, *robot_objects(), PERSON_BOX]
    exact, who = render_scene(objects)
    depth = StereoDepthNoise(flying=0.0).apply(exact, CAM.fx, np.random.default_rng(7)).astype(np.float32)
    truth = at_grid(who)
    u, v = grid_pixels()

    def detection(cells):
        k = np.flatnonzero(cells.ravel())[np.linspace(0, cells.sum() - 1, 33).astype(int)]
        uv = np.stack([u.ravel()[k], v.ravel()[k]], axis=1)
        return PoseDetection(uv, np.ones(33), np.zeros((33, 3)), None)

    on_robot = detection(np.isin(truth, [len(ROOM), len(ROOM) + 1]))
    on_person = detection(truth == len(objects) - 1)
    scene = DepthScene(ROBOT_SHAPES, CAM, T_WC, room_background)
    rgb = np.zeros((CAM.height, CAM.width, 3), np.uint8)

    def run(det, **cfg):
        mr = MeshRecovery(CAM, T_WC, network=None, body=None, config=MeshRecoveryConfig(mode="skeleton", **cfg),
                          scene=scene)  # fmt: skip
        return mr, mr.process(rgb, depth, 1, det, ROBOT_POSES)

    mr, est = run(on_robot)
    assert est.refuted and est.status == "no_person" and est.withheld == ""
    _, est = run(on_robot, refute_min_keypoints=0)  # never: the keypoints measure the robot, not a body
    assert not est.refuted and est.status != "no_person"
    _, est = run(on_person)
    assert not est.refuted and est.status == "tracked"
    mr.kf_pos.update([0.0, 0.0, 3.0])  # a track in progress
    est = mr.process(rgb, depth, 2, on_robot, ROBOT_POSES)
    assert not est.refuted and est.status == "tracked"


@pytest.mark.parametrize("static_occluders", [True, False])
def test_static_object_in_front_of_the_robot(static_occluders):
    """A board that was there when the background was learned, between the camera and the robot: background
    (static_occluders, the default), or OCCLUDER when everything in front of the robot is to be foreground."""
    cam_pos = T_WC[:3, 3]
    centre = cam_pos + (2.0 / 3.0) * (ROBOT_POSES[0, :3, 3] - cam_pos) + np.array([0.0, 0.08, 0.0])
    board = ("box", pose(centre), (0.03, 0.2, 0.2))
    bg, _ = empty_background(extra=[board])
    exact, who = render_scene([*ROOM, board, *robot_objects()])
    depth = StereoDepthNoise(flying=0.0).apply(exact, CAM.fx, np.random.default_rng(4))
    cfg = SceneConfig(static_occluders=static_occluders)
    seg = DepthScene(ROBOT_SHAPES, CAM, T_WC, bg, cfg).segment(depth, ROBOT_POSES)
    on_board = (at_grid(who) == len(ROOM)) & np.isfinite(at_grid(depth)) & np.isfinite(seg.robot_depth)
    assert on_board.sum() > 20
    want = BACKGROUND if static_occluders else OCCLUDER
    assert np.mean(seg.labels[on_board] == want) >= 0.98
    robot_cells = np.isin(at_grid(who), [len(ROOM) + 1, len(ROOM) + 2]) & np.isfinite(at_grid(depth))
    assert np.mean(seg.labels[robot_cells] == ROBOT) >= 0.99


def test_no_robot_poses_leaves_the_robot_as_unknown(room_background):
    exact, who = render_scene([*ROOM, *robot_objects()])
    seg = DepthScene(ROBOT_SHAPES, CAM, T_WC, room_background).segment(exact, None, None)
    robot_cells = np.isin(at_grid(who), [len(ROOM), len(ROOM) + 1])
    assert np.mean(seg.labels[robot_cells] == UNKNOWN) >= 0.99  # conservative: unexplained depth


# ----------------------------------------------------------------------------------------- background


def test_background_learned_with_a_moving_masked_robot():
    table = ("box", pose((0.0, 0.0, 0.35)), (0.8, 0.8, 0.7))
    rng = np.random.default_rng(3)
    frames, masks = [], []
    for k in range(8):  # a sphere "robot" sweeping over the table, masked in each frame
        c = np.array([0.4 * np.cos(k / 2.0), 0.6 * np.sin(k / 2.0), 1.0 + 0.2 * np.sin(k)])
        exact, who = render_scene([*ROOM, table, ("sphere", c, 0.2)])
        frames.append(NOISE_MODEL.apply(exact, CAM.fx, rng))
        masks.append(who == len(ROOM) + 1)
    bg = BackgroundModel.learn(frames, CAM, T_WC, D, masks)
    empty, _ = render_scene([*ROOM, table])
    truth = at_grid(empty)
    learned = bg.source == SOURCE_LEARNED
    assert learned.mean() > 0.95 and bg.frames == 8
    err = np.abs(bg.depth[learned] - truth[learned])
    assert np.mean(err <= 3 * NOISE_MODEL.sigma_z(truth[learned], CAM.fx) + 2e-3) >= 0.99
    # unmasked, the robot would have become background somewhere
    naive = BackgroundModel.learn(frames, CAM, T_WC, D)
    with np.errstate(invalid="ignore"):
        assert np.count_nonzero(truth - naive.depth > 0.3) > 100 and np.count_nonzero(truth - bg.depth > 0.3) < 10
    scene = DepthScene([], CAM, T_WC, bg)
    # the empty scene: no foreground at all under the D455 noise model (flying pixels included)
    for seed in range(3):
        depth = NOISE_MODEL.apply(empty, CAM.fx, np.random.default_rng(100 + seed))
        seg = scene.segment(depth)
        assert len(seg.unknown_points) == 0 and len(seg.person_points) == 0, seg.counts
    # an added object (a box on the floor) is foreground, with its points on its surface
    obj = ("box", pose((1.2, -0.4, 0.2), (0.0, 0.0, 0.6)), (0.35, 0.3, 0.4))
    exact, who = render_scene([*ROOM, table, obj])
    depth = NOISE_MODEL.apply(exact, CAM.fx, np.random.default_rng(7))
    seg = scene.segment(depth)
    on_obj = (at_grid(who) == len(ROOM) + 1) & np.isfinite(at_grid(depth))
    assert on_obj.sum() > 100
    assert np.mean(seg.labels[on_obj & (heights(exact) > 0.12)] == UNKNOWN) >= 0.98
    assert not np.isin(seg.labels[~on_obj], [UNKNOWN, PERSON, OCCLUDER]).any()
    P = seg.unknown_points
    sd = point_shape_distance(box(obj[2]), (P - obj[1][:3, 3]) @ obj[1][:3, :3])
    z = (P - T_WC[:3, 3]) @ T_WC[:3, 2]
    assert np.mean(np.abs(sd) <= 3 * NOISE_MODEL.sigma_z(z, CAM.fx) + 2e-3) >= 0.98
    assert np.abs(sd).max() < 0.1


def test_background_floor_fallback_and_unknown():
    exact, _ = render_scene(ROOM)
    frames = [np.where(np.arange(CAM.width)[None, :] < 320, exact, np.nan)] * 3  # the right half never seen
    bg = BackgroundModel.learn(frames, CAM, T_WC, D)
    u, v = grid_pixels()
    o, d = pixel_rays(T_WC, u.ravel(), v.ravel())
    floor = ray_plane(o, d, (0, 0, 1), 0.0).reshape(bg.depth.shape)
    right = u >= 320
    assert (bg.source[~right] == SOURCE_LEARNED).all()
    np.testing.assert_allclose(bg.depth[right & np.isfinite(floor)], floor[right & np.isfinite(floor)], atol=1e-9)
    assert (bg.source[right & np.isfinite(floor)] == SOURCE_FLOOR).all()
    none = right & ~np.isfinite(floor)
    assert (bg.source[none] == SOURCE_UNKNOWN).all() and np.isnan(bg.depth[none]).all()
    f = bg.fractions()
    assert f["learned"] == pytest.approx(0.5) and sum(f.values()) == pytest.approx(1.0)
    # unknown background: anything measured there is foreground; the floor-only model likewise above the floor
    scene = DepthScene([], CAM, T_WC, bg)
    seg = scene.segment(exact)
    unk = right & (bg.source == SOURCE_UNKNOWN)
    assert unk.sum() > 0 and (seg.labels[unk & np.isfinite(at_grid(exact))] == UNKNOWN).all()
    only = BackgroundModel.floor_only(CAM, T_WC, D)
    np.testing.assert_allclose(only.depth[np.isfinite(floor)], floor[np.isfinite(floor)], atol=1e-9)


def test_background_save_load_round_trip_and_mismatch(tmp_path, room_background):
    path = room_background.save(tmp_path / "background.npz")
    back = BackgroundModel.load(path, CAM, T_WC, D)
    for name in ("depth", "source", "observations", "T_world_camera"):
        np.testing.assert_array_equal(getattr(back, name), getattr(room_background, name))
    assert (back.camera, back.decimation, back.frames) == (CAM, D, room_background.frames)
    with pytest.raises(ValueError, match="640x480 camera, this camera is 424x240"):
        BackgroundModel.load(path, CameraIntrinsics(424, 240, 213.0, 213.0, 211.5, 119.5))
    with pytest.raises(ValueError, match="decimation 4, the scene uses 2"):
        BackgroundModel.load(path, CAM, T_WC, 2)
    moved = T_WC.copy()
    moved[0, 3] += 0.01
    with pytest.raises(ValueError, match="another pose"):
        BackgroundModel.load(path, CAM, moved)
    with pytest.raises(ValueError, match="fx"):
        DepthScene([], CameraIntrinsics(640, 480, 390.0, 385.0, 319.5, 239.5), T_WC, back)
    (tmp_path / "junk.npz").write_bytes(b"not a zip")
    with pytest.raises(ValueError, match="not a background model"):
        BackgroundModel.load(tmp_path / "junk.npz")


# ------------------------------------------------------------------------------------------ point bound


def test_point_bound_keeps_the_points_nearest_the_robot():
    wall = ("box", pose((1.6, -0.4, 1.0), (0.0, 0.0, 0.3)), (0.1, 2.5, 2.0))  # a big board near the camera
    exact, who = render_scene([*ROOM, wall])
    depth = NOISE_MODEL.apply(exact, CAM.fx, np.random.default_rng(5))
    bg = BackgroundModel.learn([render_scene(ROOM)[0]], CAM, T_WC, D)
    robot = [sphere(0.1)]
    T_robot = pose((1.3, -0.2, 1.1))[None]  # just behind the board
    full = DepthScene(robot, CAM, T_WC, bg, SceneConfig(max_points=100_000, keep_nearest=0)).segment(depth, T_robot)
    assert len(full.unknown_points) > 6000 and full.unknown_stride == 1
    cfg = SceneConfig(max_points=1000, keep_nearest=50)
    seg = DepthScene(robot, CAM, T_WC, bg, cfg).segment(depth, T_robot)
    assert len(seg.unknown_points) <= 1000 and seg.unknown_stride > 1
    assert seg.counts == full.counts  # the labels are not affected, only the cloud
    nearest = np.sort(full.unknown_distance)[:50]
    np.testing.assert_allclose(np.sort(seg.unknown_distance)[:50], nearest)
    # the kept points are a subset of the full cloud
    kept = {tuple(p) for p in np.round(full.unknown_points, 12)}
    assert all(tuple(p) in kept for p in np.round(seg.unknown_points, 12))
    # default bound
    seg = DepthScene(robot, CAM, T_WC, bg).segment(depth, T_robot)
    assert len(seg.unknown_points) <= SceneConfig().max_points


# ---------------------------------------------------------------------------------------------- config


@pytest.mark.parametrize(
    "kw",
    [
        {"decimation": 0},
        {"robot_tolerance": -0.1},
        {"background_tolerance": float("nan")},
        {"depth_range": (2.0, 1.0)},
        {"max_points": 10, "keep_nearest": 10},
        {"min_blob_pixels": 0},
        {"person_mask_dilation": -1},
    ],
)
def test_config_is_validated(kw):
    with pytest.raises(ValueError, match="SceneConfig"):
        SceneConfig(**kw)


def test_blob_filter_drops_small_components(room_background):
    exact, _ = render_scene(ROOM)
    depth = NOISE_MODEL.apply(exact, CAM.fx, np.random.default_rng(11))
    depth[200:204, 300:308] = 1.0  # two grid cells in front of the wall: below min_blob_pixels = 3
    depth[100:112, 100:112] = 1.5  # 3x3 cells: kept
    seg = DepthScene([], CAM, T_WC, room_background).segment(depth)
    assert seg.labels[50, 75] == NOISE and seg.labels[50, 76] == NOISE
    assert (seg.labels[25:28, 25:28] == UNKNOWN).all() and seg.counts["unknown"] == 9
    rest = np.isfinite(at_grid(depth)) & (seg.labels != NOISE) & (seg.labels != UNKNOWN)
    assert (seg.labels[rest] == BACKGROUND).all()


# --------------------------------------------------------------------------------------------- surface support


def test_surface_support_seen_seen_through_and_hidden(room_background):
    """A model's points against the measured depth, by closed-form ray casting: on the measured person surface
    (seen), in the free space the camera measured beyond (seen through), behind the surface (hidden), on the
    robot's pixels (hidden: a robot measurement confirms no body), outside the view (hidden)."""
    from scipy.ndimage import binary_erosion

    from rgbd_human_ssm.core.depth_scene import SUPPORT_FREE, SUPPORT_HIDDEN, SUPPORT_SEEN

    objects = [*ROOM, *robot_objects(), PERSON_BOX]
    exact, who = render_scene(objects)
    scene = DepthScene(ROBOT_SHAPES, CAM, T_WC, room_background)
    seg = scene.segment(exact, ROBOT_POSES, who == len(objects) - 1)
    u, v = grid_pixels()
    person = binary_erosion(at_grid(who) == len(objects) - 1, iterations=2)  # clear of the silhouette's edge
    person &= heights(exact) > 0.12  # (the lowest ~10 cm are within the tolerance of the floor: background)
    robot = binary_erosion(np.isin(at_grid(who), [len(ROOM), len(ROOM) + 1]), iterations=2)
    o, d = pixel_rays(T_WC, u[person], v[person])
    t = at_grid(exact)[person]
    on = o + d * t[:, None]
    assert len(on) > 100
    assert (scene.surface_support(seg, on) == SUPPORT_SEEN).all()
    # 0.3 m in front of the measured surface, along the same rays: the camera saw through these points
    assert (scene.surface_support(seg, o + d * (t - 0.3)[:, None]) == SUPPORT_FREE).all()
    # behind the surface the camera measured: nothing said
    assert (scene.surface_support(seg, o + d * (t + 0.3)[:, None]) == SUPPORT_HIDDEN).all()
    # on the robot's measured surface: not a person measurement, so hidden
    o_r, d_r = pixel_rays(T_WC, u[robot], v[robot])
    on_robot = o_r + d_r * at_grid(exact)[robot][:, None]
    assert len(on_robot) > 20 and (scene.surface_support(seg, on_robot) == SUPPORT_HIDDEN).all()
    # behind the camera and outside the image
    behind = T_WC[:3, 3] - 1.0 * T_WC[:3, 2]
    outside = T_WC[:3, 3] + 2.0 * T_WC[:3, 2] + 10.0 * T_WC[:3, 0]
    assert (scene.surface_support(seg, np.stack([behind, outside])) == SUPPORT_HIDDEN).all()
    assert scene.surface_support(seg, np.zeros((0, 3))).shape == (0,)
    with pytest.raises(ValueError, match="tolerance"):
        scene.surface_support(seg, on, tolerance=-1.0)


def test_surface_support_free_needs_the_whole_neighbourhood(room_background):
    """A point in front of the person's silhouette edge is not seen through: one cell of its 3x3 neighbourhood
    measured the person nearer than it (a cell's width of the true surface may be there)."""
    from rgbd_human_ssm.core.depth_scene import SUPPORT_FREE

    objects = [*ROOM, PERSON_BOX]
    exact, who = render_scene(objects)
    scene = DepthScene([], CAM, T_WC, room_background)
    seg = scene.segment(exact, None, who == len(objects) - 1)
    u, v = grid_pixels()
    g = at_grid(who) == len(objects) - 1
    # background cells right next to the person, each at the depth of the nearest person cell around it
    # (just in front of that measurement): not seen through
    from scipy.ndimage import binary_dilation, minimum_filter

    edge = binary_dilation(g) & ~g & np.isfinite(at_grid(exact))
    near_person = minimum_filter(np.where(g, at_grid(exact), np.inf), size=3)
    o, d = pixel_rays(T_WC, u[edge], v[edge])
    pts = o + d * (near_person[edge] - 0.01)[:, None]
    assert len(pts) > 20
    assert not (scene.surface_support(seg, pts) == SUPPORT_FREE).any()
    t_person = float(np.nanmin(at_grid(exact)[g]))
    # two cells away from the person, the same depth is seen through
    far = binary_dilation(g, iterations=3) & ~binary_dilation(g, iterations=2)
    o, d = pixel_rays(T_WC, u[far], v[far])
    far_pts = o + d * (t_person + 0.05)
    bg = at_grid(exact)[far]
    ok = bg > t_person + 0.05 + 0.5  # the room is well behind there
    assert ok.sum() > 20 and (scene.surface_support(seg, far_pts[ok]) == SUPPORT_FREE).all()


# ------------------------------------------------------------------------------------ unexplained foreground


def projected_box(T_box, size):
    """The full-resolution pixel box (u0, v0, u1, v1) of an oriented box's 8 corners (pinhole, T_WC)."""
    corners = np.array([[sx, sy, sz] for sx in (-0.5, 0.5) for sy in (-0.5, 0.5) for sz in (-0.5, 0.5)]) * size
    world = corners @ T_box[:3, :3].T + T_box[:3, 3]
    cam = (world - T_WC[:3, 3]) @ T_WC[:3, :3]
    u = CAM.fx * cam[:, 0] / cam[:, 2] + CAM.cx
    v = CAM.fy * cam[:, 1] / cam[:, 2] + CAM.cy
    return np.array([u.min(), v.min(), u.max(), v.max()])


def test_foreground_regions_find_an_unexplained_person_sized_object(room_background):
    second = ("box", pose((1.4, -0.2, 0.85), (0.0, 0.0, -0.2)), (0.4, 0.25, 1.7))  # another person, 1.7 m
    short = ("box", pose((1.8, 1.0, 0.2)), (0.4, 0.4, 0.4))  # a 0.4 m crate on the floor
    objects = [*ROOM, PERSON_BOX, second, short]
    exact, who = render_scene(objects)
    depth = NOISE_MODEL.apply(exact, CAM.fx, np.random.default_rng(5))
    scene = DepthScene([], CAM, T_WC, room_background)
    # nobody masked: both people are unknown foreground, the larger (nearer) first; the crate is too low
    seg = scene.segment(depth)
    regions = seg.foreground_regions(T_WC, min_height=0.5)
    oracle = [projected_box(PERSON_BOX[1], PERSON_BOX[2]), projected_box(second[1], second[2])]
    area = [(b[2] - b[0]) * (b[3] - b[1]) for b in oracle]
    assert len(regions) == 2
    for reg, want in zip(regions, [oracle[int(np.argmax(area))], oracle[int(np.argmin(area))]], strict=True):
        got = reg.box
        # the cells' blocks around the visible surface: within two cells of the corners' projection (the feet
        # within the floor's tolerance are background)
        assert np.all(np.abs(got[:2] - want[:2]) <= 2 * D + 1), (got, want)
        assert got[2] == pytest.approx(want[2], abs=2 * D + 1) and want[3] - 40 <= got[3] <= want[3] + 2 * D
    assert len(seg.foreground_regions(T_WC, min_height=0.5, max_regions=1)) == 1
    # the crate is found when the height allows it (it is measured foreground, just short)
    assert len(seg.foreground_regions(T_WC, min_height=0.2, max_regions=3)) == 3
    # the first person (PERSON_BOX) masked: only the second is unexplained
    seg = scene.segment(depth, None, who == len(ROOM))
    (only,) = seg.foreground_regions(T_WC, min_height=0.5)
    assert np.all(np.abs(only.box - oracle[1]) <= np.array([2 * D + 1, 2 * D + 1, 2 * D + 1, 40]))
    # its points: the median on the box's visible faces (within its half extent of the centre), its top at
    # the box's 1.7 m (the 95th percentile, within the noise and a cell)
    assert np.linalg.norm(only.centre[:2] - second[1][:2, 3]) < 0.3 and only.top == pytest.approx(1.7, abs=0.1)
    # both masked: nothing
    assert scene.segment(depth, None, np.isin(who, [len(ROOM), len(ROOM) + 1])).foreground_regions(T_WC) == []


def test_foreground_regions_ignore_a_thin_fringe(room_background):
    exact, _ = render_scene(ROOM)
    depth = NOISE_MODEL.apply(exact, CAM.fx, np.random.default_rng(12))
    depth[40:440, 300:304] = 1.5  # one grid column, 100 cells tall, in front of the wall: a mask's fringe
    seg = DepthScene([], CAM, T_WC, room_background).segment(depth)
    assert seg.counts["unknown"] >= 90
    assert seg.foreground_regions(T_WC, min_height=0.3) == []
