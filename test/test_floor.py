# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""The floor-plane calibration check: plane fits against analytic planes, the floor rule (walls, a table above
the floor), the height and tilt errors of hand-built wrong calibrations, the proposed pose, the floor from
feet, and ``rgbd-ssm calibrate-floor`` on a generated bag."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from rgbd_human_ssm.core.camera import CameraIntrinsics
from rgbd_human_ssm.core.contracts import COCO_KEYPOINTS
from rgbd_human_ssm.core.depth_scene import BackgroundModel
from rgbd_human_ssm.core.floor import (
    FOOT_KEYPOINTS,
    FeetFloor,
    FloorCheck,
    FloorNotFound,
    Plane,
    background_points,
    camera_tilt,
    find_floor,
    fit_plane,
    floor_from_background,
    floor_report,
    floor_report_lines,
    proposed_camera_pose,
    ransac_plane,
    up_in_camera,
)

pytestmark = pytest.mark.unit

EZ = np.array([0.0, 0.0, 1.0])


def look_at(eye, target) -> np.ndarray:
    """T_world_camera of an optical frame (x right, y down, z forward) at ``eye`` looking at ``target``, no roll."""
    eye, target = np.asarray(eye, float), np.asarray(target, float)
    z = target - eye
    z /= np.linalg.norm(z)
    x = np.cross(z, EZ)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    T = np.eye(4)
    T[:3, :3] = np.column_stack([x, y, z])
    T[:3, 3] = eye
    return T


#: the generated scenes' default camera: (3, -1, 1.6) looking at (0, 0.2, 0.9)
T_CAM = look_at((3.0, -1.0, 1.6), (0.0, 0.2, 0.9))


def to_camera(T_world_camera: np.ndarray, P_world: np.ndarray) -> np.ndarray:
    T = np.asarray(T_world_camera)
    return (np.asarray(P_world) - T[:3, 3]) @ T[:3, :3]


def world_floor_in_camera(T_world_camera: np.ndarray, height: float = 0.0) -> Plane:
    """The plane z = height of world in the camera frame (the oracle), oriented to the camera."""
    return Plane(EZ, height).transformed(np.linalg.inv(T_world_camera)).oriented(np.zeros(3))


def rotated_about_world_axis(T: np.ndarray, axis, deg: float) -> np.ndarray:
    """T with the camera rotated by ``deg`` about the world ``axis`` through its own centre (its z unchanged)."""
    out = T.copy()
    R = Rotation.from_rotvec(np.radians(deg) * np.asarray(axis, float) / np.linalg.norm(axis)).as_matrix()
    out[:3, :3] = R @ T[:3, :3]
    return out


def heading(T: np.ndarray) -> float:
    z = T[:3, 2]
    return math.atan2(z[1], z[0])


def angle_deg(a, b) -> float:
    c = abs(float(np.dot(a, b)) / (np.linalg.norm(a) * np.linalg.norm(b)))
    return math.degrees(math.acos(min(1.0, c)))


def random_plane_points(rng, n: int, normal, d: float, extent: float = 2.0) -> np.ndarray:
    """n points uniform on a square of side ``extent`` of the plane normal . x = d."""
    normal = np.asarray(normal, float) / np.linalg.norm(normal)
    u = np.cross(normal, [1.0, 0.0, 0.0] if abs(normal[0]) < 0.9 else [0.0, 1.0, 0.0])
    u /= np.linalg.norm(u)
    v = np.cross(normal, u)
    a, b = (rng.uniform(-extent / 2, extent / 2, n) for _ in range(2))
    return d * normal + a[:, None] * u + b[:, None] * v


# ------------------------------------------------------------------------------------------------ fits


def test_fit_plane_exact_points():
    rng = np.random.default_rng(1)
    n = np.array([0.2, -0.9, -0.4])
    n /= np.linalg.norm(n)
    P = random_plane_points(rng, 50, n, -1.3)
    pl = fit_plane(P)
    assert abs(abs(pl.normal @ n) - 1.0) < 1e-12
    assert np.allclose(pl.distance(P), 0.0, atol=1e-12)
    assert pl.inliers == 50 and pl.rms < 1e-12
    assert abs(abs(pl.offset) - 1.3) < 1e-12


def test_fit_plane_noise_matches_its_analytic_precision():
    rng = np.random.default_rng(2)
    n = np.array([0.0, -0.97, -0.21])
    n /= np.linalg.norm(n)
    sigma, N, extent = 0.01, 4000, 2.0
    P = random_plane_points(rng, N, n, -1.6, extent) + rng.normal(0.0, sigma, (N, 1)) * n
    pl = fit_plane(P).oriented(np.zeros(3))
    # the normal's error ~ sigma / (extent / sqrt(12) sqrt(N)) rad (0.05 deg); the offset's ~ sigma / sqrt(N)
    tilt_sigma = math.degrees(sigma / (extent / math.sqrt(12) * math.sqrt(N)))
    assert angle_deg(pl.normal, n) < 5 * tilt_sigma
    assert abs(-pl.offset - 1.6) < 5 * sigma / math.sqrt(N)  # (the points' centroid is at 1.6 n)
    assert abs(pl.rms - sigma) < 0.05 * sigma


def test_fit_plane_weights_and_degenerate_input():
    with pytest.raises(FloorNotFound):
        fit_plane(np.array([[0.0, 0, 0], [1, 1, 1], [2, 2, 2], [3, 3, 3]]))  # a line
    with pytest.raises(FloorNotFound):
        fit_plane(np.zeros((2, 3)))
    # zero weights drop points: the plane through the weighted ones only
    rng = np.random.default_rng(3)
    good = random_plane_points(rng, 30, EZ, 0.5)
    bad = random_plane_points(rng, 30, [1.0, 0, 0], 3.0)
    pl = fit_plane(np.vstack([good, bad]), np.r_[np.ones(30), np.zeros(30)])
    assert angle_deg(pl.normal, EZ) < 1e-9 and abs(abs(pl.offset) - 0.5) < 1e-12


def test_ransac_plane_with_outliers_matches_brute_force_inliers():
    rng = np.random.default_rng(4)
    n = np.array([0.1, -0.95, -0.3])
    n /= np.linalg.norm(n)
    on = random_plane_points(rng, 1500, n, -1.5, 3.0)
    out = rng.uniform(-3, 3, (1000, 3))  # 40 % outliers anywhere
    P = np.vstack([on, out])
    threshold = 0.02
    pl = ransac_plane(P, threshold, 200, rng=5)
    assert angle_deg(pl.normal, n) < 0.05
    assert abs(abs(pl.offset) - 1.5) < 2e-3
    # the oracle: the true plane's inliers (the exact points and the outliers that fall within the threshold)
    true_inliers = int(np.sum(np.abs(P @ n + 1.5) <= threshold))
    assert abs(pl.inliers - true_inliers) <= 0.01 * true_inliers
    # the least-squares fit alone is pulled away by the outliers: the robust variant is needed
    assert angle_deg(fit_plane(P).normal, n) > 5.0


def test_ransac_plane_axis_window_and_repeatability():
    rng = np.random.default_rng(6)
    wall = random_plane_points(rng, 3000, [1.0, 0.0, 0.0], 2.0, 4.0)
    floor = random_plane_points(rng, 800, EZ, 0.0, 4.0)
    P = np.vstack([wall, floor])
    assert angle_deg(ransac_plane(P, 0.02, 100, rng=1).normal, [1.0, 0, 0]) < 0.01  # the largest: the wall
    pl = ransac_plane(P, 0.02, 100, rng=1, axis=EZ, max_angle=20.0)
    assert angle_deg(pl.normal, EZ) < 0.01 and pl.inliers >= 800
    again = ransac_plane(P, 0.02, 100, rng=1, axis=EZ, max_angle=20.0)
    assert np.array_equal(pl.normal, again.normal) and pl.offset == again.offset
    with pytest.raises(FloorNotFound):
        ransac_plane(wall, 0.02, 50, rng=1, axis=EZ, max_angle=10.0)  # no horizontal plane in a wall


# ------------------------------------------------------------------------------------------- the floor


def cell_points(rng, floor_n: int, table_n: int, wall_n: int, table_z: float = 0.75, floor_z: float = 0.0):
    """World points of a cell: the floor (z = floor_z, 5 x 5 m), a table top (0.8 x 0.8 m at table_z) and
    the back wall (x = -2.5), each with 3 mm noise."""
    floor = np.c_[rng.uniform(-2.5, 2.5, floor_n), rng.uniform(-3, 3, floor_n), np.full(floor_n, floor_z)]
    table = np.c_[rng.uniform(-0.4, 0.4, table_n), rng.uniform(-0.4, 0.4, table_n), np.full(table_n, table_z)]
    wall = np.c_[np.full(wall_n, -2.5), rng.uniform(-3, 3, wall_n), rng.uniform(0, 2.5, wall_n)]
    P = np.vstack([floor, table, wall])
    return P + rng.normal(0.0, 0.003, P.shape)


@pytest.mark.parametrize(
    ("floor_n", "table_n", "wall_n"),
    [(3000, 1000, 4000), (1000, 2500, 500)],  # a wall larger than the floor; a table top larger than the floor
)
def test_find_floor_takes_the_floor_not_the_table_or_the_wall(floor_n, table_n, wall_n):
    rng = np.random.default_rng(floor_n)
    P = to_camera(T_CAM, cell_points(rng, floor_n, table_n, wall_n))
    pl = find_floor(P, up_in_camera(T_CAM), rng=0)
    truth = world_floor_in_camera(T_CAM)
    assert angle_deg(pl.normal, truth.normal) < 0.2
    assert abs(pl.offset - truth.offset) < 0.005
    assert pl.offset < 0 and pl.inliers >= 0.95 * floor_n  # oriented to the camera: height = -offset


def test_find_floor_ignores_a_small_patch_below_the_floor_and_needs_a_horizontal_plane():
    rng = np.random.default_rng(7)
    pit = np.c_[rng.uniform(0.5, 0.7, 80), rng.uniform(0.5, 0.7, 80), np.full(80, -0.4)]  # 80 points, 0.4 m down
    P = to_camera(T_CAM, np.vstack([cell_points(rng, 2000, 800, 2000), pit]))
    pl = find_floor(P, up_in_camera(T_CAM), rng=0)
    assert abs(-pl.offset - 1.6) < 0.005  # the floor, not the pit (fewer than min_fraction of the floor's points)
    walls = to_camera(T_CAM, cell_points(rng, 0, 0, 3000))
    with pytest.raises(FloorNotFound):
        find_floor(walls, up_in_camera(T_CAM), rng=0)


def ray_cast_cell(camera: CameraIntrinsics, T: np.ndarray, decimation: int) -> np.ndarray:
    """(h, w) exact depth (optical z) of the analysis grid's cells in a cell of floor z = 0 and a table top
    (0.8 x 0.8 m at z = 0.75, centred at the origin), by ray-plane intersection (NaN: nothing hit)."""
    d = decimation
    u = np.arange(camera.width // d) * d + d // 2
    v = np.arange(camera.height // d) * d + d // 2
    uu, vv = np.meshgrid(u.astype(float), v.astype(float))
    rays = np.stack([(uu - camera.cx) / camera.fx, (vv - camera.cy) / camera.fy, np.ones_like(uu)], -1)
    rw = rays @ T[:3, :3].T  # world direction of each ray (z_cam = 1)
    o = T[:3, 3]
    depth = np.full(uu.shape, np.nan)
    for z, bounds in ((0.0, None), (0.75, 0.4)):
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (z - o[2]) / rw[..., 2]
        hit = np.isfinite(t) & (t > 0)
        if bounds is not None:
            x, y = o[0] + t * rw[..., 0], o[1] + t * rw[..., 1]
            hit &= (np.abs(x) <= bounds) & (np.abs(y) <= bounds)
        depth = np.where(hit & ~(depth <= t), t, depth)  # the nearest hit (t = depth, since z_cam = 1)
    return depth


def test_floor_from_background_of_noisy_frames_and_never_the_calibrations_own_floor():
    cam = CameraIntrinsics(320, 240, 192.5, 192.5, 159.5, 119.5)
    T = look_at((3.0, -1.0, 1.6), (0.0, 0.2, 0.9))
    exact = ray_cast_cell(cam, T, 4)
    exact[exact > 6.0] = np.nan  # the sensor's range
    rng = np.random.default_rng(8)
    # sigma(z) = 5 mm z^2 / m^2: the D455's at this focal length (StereoDepthNoise: 4.4 mm z^2)
    frames = [(exact + rng.normal(0, 0.005 * exact**2)).astype(np.float32) for _ in range(15)]
    bg = BackgroundModel.learn(frames, cam, T, 4)
    pl = floor_from_background(bg)
    assert abs(-pl.offset - 1.6) < 0.01
    assert angle_deg(pl.normal, up_in_camera(T)) < 0.3
    # background_points are the measured cells (to 5 m: the median's noise there is ~4 cm): on the floor or table
    P = background_points(bg, max_depth=5.0)
    assert len(P) == np.count_nonzero(np.isfinite(exact) & (bg.depth <= 5.0))  # every measured cell, only those
    Pw = P @ T[:3, :3].T + T[:3, 3]
    assert np.all((np.abs(Pw[:, 2]) < 0.25) | (np.abs(Pw[:, 2] - 0.75) < 0.25))
    # a background that is only the calibration's floor fallback has nothing measured to check against
    with pytest.raises(FloorNotFound):
        floor_from_background(BackgroundModel.floor_only(cam, T, 4))


# ----------------------------------------------------------------------------------------------- check


def test_correct_calibration_is_not_flagged():
    r = FloorCheck().check(world_floor_in_camera(T_CAM), T_CAM)
    assert not r.flagged and r.reasons == ()
    assert abs(r.height_error) < 1e-12 and r.tilt < 1e-6
    assert abs(r.measured_height - 1.6) < 1e-12 and abs(r.calibrated_height - 1.6) < 1e-12
    pitch = math.degrees(math.atan2(0.7, math.hypot(3.0, 1.2)))  # the optical axis's angle below horizontal
    assert abs(r.measured_pitch - pitch) < 1e-9 and abs(r.calibrated_pitch - pitch) < 1e-9
    assert abs(r.measured_roll) < 1e-9


@pytest.mark.parametrize("dz", [0.1, -0.1])
def test_camera_height_off_by_10_cm_is_measured_and_flagged(dz):
    wrong = T_CAM.copy()
    wrong[2, 3] += dz
    r = FloorCheck().check(world_floor_in_camera(T_CAM), wrong)
    assert abs(r.height_error - dz) < 1e-12 and r.tilt < 1e-6
    assert r.flagged and len(r.reasons) == 1 and r.reasons[0].startswith("camera height")


@pytest.mark.parametrize("axis", ["camera_x", "optical_heading", "world_x"])
def test_tilt_off_by_5_deg_is_measured_and_flagged(axis):
    ax = {"camera_x": T_CAM[:3, 0], "optical_heading": np.r_[T_CAM[:2, 2], 0.0], "world_x": [1.0, 0, 0]}[axis]
    wrong = rotated_about_world_axis(T_CAM, ax, 5.0)
    r = FloorCheck().check(world_floor_in_camera(T_CAM), wrong)
    assert abs(r.tilt - 5.0) < 1e-9  # a rotation about a horizontal axis tilts world up by exactly its angle
    assert abs(r.height_error) < 1e-12  # (about the camera's centre: its z is unchanged)
    assert r.flagged and r.reasons[0].startswith("tilt")
    if axis == "camera_x":  # a pure pitch
        assert abs(abs(r.calibrated_pitch - r.measured_pitch) - 5.0) < 1e-9 and abs(r.calibrated_roll) < 1e-9


def test_yaw_and_xy_cannot_be_seen_and_tolerance_edges():
    moved = rotated_about_world_axis(T_CAM, EZ, 30.0)
    moved[:2, 3] += [0.5, -0.7]
    r = FloorCheck().check(world_floor_in_camera(T_CAM), moved)
    assert not r.flagged and abs(r.height_error) < 1e-12 and r.tilt < 1e-6
    for dz, flagged in ((0.04, False), (0.06, True)):
        wrong = T_CAM.copy()
        wrong[2, 3] += dz
        assert FloorCheck().check(world_floor_in_camera(T_CAM), wrong).flagged is flagged
    for deg, flagged in ((1.5, False), (2.5, True)):
        wrong = rotated_about_world_axis(T_CAM, T_CAM[:3, 0], deg)
        assert FloorCheck().check(world_floor_in_camera(T_CAM), wrong).flagged is flagged


def test_floor_height_parameter():
    T = T_CAM.copy()
    T[2, 3] = 1.9  # the camera 1.6 m above a floor at z = 0.3
    plane = world_floor_in_camera(T, 0.3)
    assert not FloorCheck(floor_height=0.3).check(plane, T).flagged
    r = FloorCheck().check(plane, T)  # against a floor at z = 0 it is 30 cm off
    assert r.flagged and abs(r.height_error - 0.3) < 1e-12


def test_proposed_camera_pose_puts_the_floor_at_floor_height_and_keeps_yaw_and_xy():
    rng = np.random.default_rng(9)
    for k in range(20):
        axis = rng.normal(size=3)
        wrong = rotated_about_world_axis(T_CAM, axis, rng.uniform(0.5, 10.0))
        wrong[:3, 3] += rng.uniform(-0.15, 0.15, 3)
        floor_height = 0.3 * (k % 2)
        T_true = T_CAM.copy()
        T_true[2, 3] += floor_height
        measured = world_floor_in_camera(T_true, floor_height)
        P = proposed_camera_pose(measured, wrong, floor_height)
        assert np.allclose(P[:3, :3] @ P[:3, :3].T, np.eye(3), atol=1e-12) and np.linalg.det(P[:3, :3]) > 0
        world = measured.transformed(P)  # the measured floor under the proposed calibration
        assert angle_deg(world.normal, EZ) < 1e-9 and abs(world.offset * np.sign(world.normal[2]) - floor_height) < 1e-9
        assert np.allclose(P[:2, 3], wrong[:2, 3], atol=1e-12)
        assert abs(heading(P) - heading(wrong)) < 1e-9
        assert not FloorCheck(floor_height=floor_height).check(measured, P).flagged
    # a pure pitch and height error are undone exactly: the true pose back
    wrong = rotated_about_world_axis(T_CAM, T_CAM[:3, 0], 5.0)
    wrong[2, 3] += 0.1
    assert np.allclose(proposed_camera_pose(world_floor_in_camera(T_CAM), wrong), T_CAM, atol=1e-12)


def test_camera_tilt_of_hand_built_cameras():
    level = look_at((0, 0, 1.0), (1.0, 0, 1.0))
    assert np.allclose(camera_tilt(up_in_camera(level)), (0.0, 0.0), atol=1e-9)
    down = look_at((0, 0, 1.0), (1.0, 0, 1.0 - math.tan(math.radians(30))))
    assert np.allclose(camera_tilt(up_in_camera(down)), (30.0, 0.0), atol=1e-9)
    rolled = level.copy()
    rolled[:3, :3] = level[:3, :3] @ Rotation.from_euler("z", 10, degrees=True).as_matrix()  # about the optical axis
    assert abs(abs(camera_tilt(up_in_camera(rolled))[1]) - 10.0) < 1e-9


# ------------------------------------------------------------------------------------------------ feet

FOOT = {"big_toe": (0.20, 0.0, 0.035), "small_toe": (0.18, 0.05, 0.025), "heel": (-0.05, 0.02, 0.031)}  # m


def foot_track(start_xy, direction, t: np.ndarray, step: float = 0.7) -> np.ndarray:
    """(T, 23, 3) world keypoints of a walking person's feet (the rest NaN): each foot alternates 0.5 s of
    stance (still, its lowest point 2.5 cm above the floor) and 0.5 s of swing (moving ``step`` m forward at
    up to ~2.5 m/s, lifted up to 15 cm)."""
    d = np.asarray(direction, float) / np.linalg.norm(direction)
    side = np.array([-d[1], d[0]])
    K = np.full((len(t), len(COCO_KEYPOINTS), 3), np.nan)
    for f, idx in enumerate(FOOT_KEYPOINTS):
        phase0 = 0.5 * f  # the feet alternate
        for i, ti in enumerate(t):
            cycles, ph = divmod(ti + phase0, 1.0)
            base = cycles * step + (0.0 if ph < 0.5 else step * (0.5 - 0.5 * math.cos(math.pi * (ph - 0.5) / 0.5)))
            lift = 0.0 if ph < 0.5 else 0.15 * math.sin(math.pi * (ph - 0.5) / 0.5)
            centre = np.asarray(start_xy, float) + d * (base - f * step / 2) + side * (0.1 if f else -0.1)
            for name, k in zip(("big_toe", "small_toe", "heel"), idx, strict=True):
                fx, fy, fz = FOOT[name]
                xy = centre + d * fx + side * fy
                K[i, k] = [xy[0], xy[1], fz + lift]
    return K


def test_feet_floor_from_still_feet_of_two_walkers():
    t = np.arange(0, 10.0, 1 / 15)
    tracks = {1: foot_track((-1.5, -1.0), (1.0, 0.4), t), 7: foot_track((0.5, 1.5), (0.2, -1.0), t)}
    ff = FeetFloor(up_in_camera(T_CAM))
    for i, ti in enumerate(t):
        ff.add(float(ti), {pid: to_camera(T_CAM, K[i]) for pid, K in tracks.items()})
        if i == 3:
            assert not ff.ready and ff.plane() is None  # not enough yet
    # the oracle, brute force on the world tracks: a foot counts in a frame where none of its points moved
    still = sum(
        int(np.max(np.linalg.norm(K[i, list(idx)] - K[i - 1, list(idx)], axis=1)) * 15 < ff.still_speed)
        for K in tracks.values()
        for i in range(1, len(t))
        for idx in FOOT_KEYPOINTS
    )
    assert ff.ready and ff.points_added == still and 0.3 * 4 * len(t) < still < 0.6 * 4 * len(t)  # ~ the stance
    pl = ff.plane()
    truth = world_floor_in_camera(T_CAM)
    assert pl is not None and abs(pl.offset - truth.offset) < 0.005 and angle_deg(pl.normal, truth.normal) < 1.0
    r = FloorCheck().check(pl, T_CAM, source="feet")
    assert not r.flagged and r.source == "feet"
    # the stillness rule is what keeps the swinging feet out: without it the floor comes out too high
    loose = FeetFloor(up_in_camera(T_CAM), still_speed=100.0)
    for i, ti in enumerate(t):
        loose.add(float(ti), {pid: to_camera(T_CAM, K[i]) for pid, K in tracks.items()})
    lp = loose.plane()
    assert lp is not None and abs(lp.offset - truth.offset) > 0.05  # (on the swing arcs, ~13 cm up)


def test_feet_floor_needs_spread_and_ignores_gaps():
    ff = FeetFloor(up_in_camera(T_CAM))
    t = np.arange(0, 10.0, 1 / 15)
    K = foot_track((0.0, 0.0), (1.0, 0.0), np.zeros(1))[0]  # standing on one spot for 10 s
    for ti in t:
        ff.add(float(ti), {0: to_camera(T_CAM, K)})
    assert ff.points_added > 100 and not ff.ready and ff.plane() is None
    gaps = FeetFloor(up_in_camera(T_CAM), max_gap=0.5)
    for ti in np.arange(0, 10.0, 1.0):  # frames 1 s apart: no speed, nothing taken
        assert gaps.add(float(ti), {0: to_camera(T_CAM, K)}) == 0


# ----------------------------------------------------------------------------------------------- report


def test_floor_report_is_json_and_says_flagged():
    wrong = T_CAM.copy()
    wrong[2, 3] += 0.1
    r = FloorCheck().check(world_floor_in_camera(T_CAM), wrong)
    rep = json.loads(json.dumps(floor_report(r)))
    assert rep["flagged"] is True and abs(rep["height_error_m"] - 0.1) < 1e-4 and rep["floor_found"] is True
    assert np.allclose(rep["proposed_camera_position"], T_CAM[:3, 3], atol=1e-4)
    lines = floor_report_lines(r)
    assert "FLAGGED" in lines[0] and any("camera height" in line for line in lines)
    assert floor_report(None) == {"floor_found": False} and "no floor" in floor_report_lines(None)[0]
    ok = floor_report_lines(FloorCheck().check(world_floor_in_camera(T_CAM), T_CAM))
    assert "agrees" in ok[0]


# ------------------------------------------------------------------------------------------------- bag


@pytest.fixture(scope="module")
def walk_bag(tmp_path_factory):
    from rgbd_human_ssm.simulation.synth import D455_424x240, SynthConfig, generate

    out = tmp_path_factory.mktemp("floor") / "bag"
    cfg = SynthConfig(duration=1.0, fps=5, camera=D455_424x240, seed=2)  # walk_past, 6 frames, ~5 s
    generate(cfg, out)
    return out, cfg


@pytest.mark.slow
def test_calibrate_floor_on_a_generated_bag(walk_bag, tmp_path, capsys):
    from rgbd_human_ssm.cli import main
    from rgbd_human_ssm.tools.bag_io import copy_bag, read_calibration, read_calibration_file, write_calibration

    bag, cfg = walk_bag
    assert main(["calibrate-floor", str(bag), "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert abs(rep["camera_height_measured_m"] - cfg.camera_position[2]) < 0.03
    assert rep["flagged"] is False and rep["tilt_deg"] < 1.0
    # the calibration's camera 10 cm too high: flagged (exit 0), and --write corrects it
    calib = read_calibration(bag)
    pos = list(calib.camera_position)
    pos[2] += 0.10
    from dataclasses import replace

    wrong_dir = tmp_path / "wrong"
    wrong_dir.mkdir()
    write_calibration(wrong_dir, replace(calib, camera_position=tuple(pos)))
    fixed = tmp_path / "fixed.yaml"
    code = main(["calibrate-floor", str(bag), "--calibration", str(wrong_dir), "--write", str(fixed)])
    out = capsys.readouterr().out
    assert code == 0 and "FLAGGED" in out and "camera height" in out
    new = read_calibration_file(fixed)
    assert abs(new.camera_position[2] - cfg.camera_position[2]) < 0.03 and new.robot_urdf == calib.robot_urdf
    # a bag without depth: one line, exit 2
    nodepth = tmp_path / "nodepth"
    copy_bag(bag, nodepth, exclude=["/camera/aligned_depth_to_color/image_raw"])
    write_calibration(nodepth, calib)
    assert main(["calibrate-floor", str(nodepth)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error:") and "depth" in err[0]


def test_calibrate_floor_without_a_floor_in_view_is_one_line_and_exit_2(tmp_path, capsys):
    """A level camera facing a wall (every depth 3 m: a fronto-parallel plane, its normal 90 deg from up)."""
    from std_msgs.msg import Header

    from rgbd_human_ssm.cli import main
    from rgbd_human_ssm.core.transforms import matrix_to_quat_xyzw
    from rgbd_human_ssm.ros.conversions import camera_info_msg, depth_msg, ns_to_stamp
    from rgbd_human_ssm.tools.bag_io import BagWriter, Calibration, write_calibration

    cam = CameraIntrinsics(160, 120, 96.25, 96.25, 79.5, 59.5)
    bag = tmp_path / "wall"
    with BagWriter(bag) as w:
        for k in range(3):
            h = Header(stamp=ns_to_stamp(k * 100_000_000), frame_id="camera_color_optical_frame")
            w.write("/camera/color/camera_info", k * 100_000_000, camera_info_msg(cam, h))
            w.write("/camera/aligned_depth_to_color/image_raw", k * 100_000_000, depth_msg(np.full((120, 160), 3.0), h))
    T = look_at((0.0, 0.0, 1.5), (1.0, 0.0, 1.5))
    q = tuple(float(v) for v in matrix_to_quat_xyzw(T))
    write_calibration(bag, Calibration(camera_position=(0.0, 0.0, 1.5), camera_orientation=q))
    assert main(["calibrate-floor", str(bag)]) == 2
    err = [line for line in capsys.readouterr().err.strip().splitlines() if not line.startswith("calibrate-floor:")]
    assert len(err) == 1 and err[0].startswith("error:") and "no floor found" in err[0]  # (after the progress bar)


def test_floor_monitor_checks_the_background_and_the_feet_against_the_calibration():
    """The node's and evaluate's floor check: the background's floor and the people's feet (given in world,
    as human/joints publishes them) against the calibration; a calibration 10 cm too high is flagged by both,
    the true one by neither; a background without a floor says why."""
    from rgbd_human_ssm.core.floor import FloorMonitor

    cam = CameraIntrinsics(320, 240, 192.5, 192.5, 159.5, 119.5)
    T = look_at((3.0, -1.0, 1.6), (0.0, 0.2, 0.9))
    exact = ray_cast_cell(cam, T, 4)
    exact[exact > 6.0] = np.nan
    bg = BackgroundModel.learn([exact.astype(np.float32)] * 3, cam, T, 4)
    t = np.arange(0, 10.0, 1 / 15)
    walk = foot_track((-1.5, -1.0), (1.0, 0.4), t)
    walk2 = foot_track((0.5, 1.5), (0.2, -1.0), t)
    high = T.copy()
    high[2, 3] += 0.10  # the calibration says 1.70 m; the camera is at 1.60 m
    for calib, flagged in ((T, False), (high, True)):
        mon = FloorMonitor(calib, background=bg)
        # what the pipeline publishes: the keypoints placed from the depth (camera frame), mapped to world by
        # the calibration it was given
        for i, ti in enumerate(t):
            world = {p: to_camera(T, K[i]) @ calib[:3, :3].T + calib[:3, 3] for p, K in ((0, walk), (1, walk2))}
            mon.add_people(float(ti), world)
        assert mon.background is not None and mon.feet_result is not None
        assert mon.background.flagged is flagged and mon.feet_result.flagged is flagged
        assert abs(mon.background.measured_height - 1.6) < 0.01 and abs(mon.feet_result.measured_height - 1.6) < 0.01
        rep = mon.report()
        assert rep["flagged"] is flagged and json.loads(json.dumps(rep)) == rep
    no_floor = FloorMonitor(T, background=BackgroundModel.floor_only(cam, T, 4))
    assert no_floor.background is None and no_floor.background_error and not no_floor.flagged
    assert no_floor.report()["background"]["error"]
