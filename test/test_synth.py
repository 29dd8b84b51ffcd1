# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Synthetic scenarios: determinism, bag content, ground truth against a brute-force oracle, the pose network
finding the person, the safety scenarios (every entity rendered and in the truth, the warm-up rule, the
seed's variation) and the empty cell."""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh

from rgbd_human_ssm.core.body_model import BODY_PARTS, AnnyBody, Phenotype
from rgbd_human_ssm.core.camera import CameraIntrinsics
from rgbd_human_ssm.core.distance import point_shape_distance
from rgbd_human_ssm.core.kinematics import RobotKinematics
from rgbd_human_ssm.core.robot_model import load_robot_model
from rgbd_human_ssm.core.transforms import pose_to_matrix
from rgbd_human_ssm.ros.conversions import decode_color_msg, decode_depth_msg, points_from_cloud, stamp_to_ns
from rgbd_human_ssm.simulation.synth import (
    BOX_SIZE,
    LABEL_OBJECT,
    LABEL_PERSON,
    LABEL_PERSON1,
    LABEL_PERSON2,
    LABEL_ROBOT,
    LABEL_ROOM,
    SAFETY_SCENARIOS,
    SCENARIOS,
    THREE_PEOPLE_CAMERA,
    WARMUP_SECONDS,
    D455_424x240,
    ScriptMotion,
    SynthConfig,
    _FrameRenderer,
    _Scenario,
    _view_fractions,
    approach_profile,
    camera_from_height_tilt,
    demo_config,
    generate,
    legacy_motion,
    person_label,
    warmup_seconds,
)
from rgbd_human_ssm.tools.bag_io import bag_info, read_bag, read_calibration

pytestmark = pytest.mark.unit

SMALL = CameraIntrinsics(160, 120, 96.25, 96.25, 79.5, 59.5)
#: a scene time (s) of each scenario with someone close to the robot, for the tiny bags
CLOSE = {"head_on": 7.0, "swing_arms": 7.2, "occluded": 8.5, "two_people": 7.5, "carry_box": 8.0, "empty": 3.0}


@pytest.fixture(scope="module")
def body():
    return AnnyBody()


@pytest.fixture(scope="module")
def small_bag(tmp_path_factory, body):
    out = tmp_path_factory.mktemp("synth") / "bag"
    cfg = SynthConfig(duration=0.5, fps=10, camera=SMALL, seed=3)
    generate(cfg, out, body=body)
    return out, cfg


@pytest.fixture(scope="module")
def scenario_bag(tmp_path_factory, body):
    """A tiny bag (424x240, 2 frames at 5 FPS) of a scenario at its CLOSE time, generated once per module."""
    made: dict[str, tuple] = {}

    def get(name: str):
        if name not in made:
            out = tmp_path_factory.mktemp(name) / "bag"
            cfg = SynthConfig(scenario=name, start=CLOSE[name], duration=0.4, fps=5, camera=D455_424x240, seed=1)
            generate(cfg, out, body=body)
            made[name] = (out, cfg)
        return made[name]

    return get


def test_bag_holds_the_contract_and_the_truth(small_bag):
    bag, cfg = small_bag
    info = bag_info(bag)
    for topic in (
        "/camera/color/image_raw",
        "/camera/aligned_depth_to_color/image_raw",
        "/camera/color/camera_info",
        "/ground_truth/human/mesh",
        "/ground_truth/human/keypoints",
        "/ground_truth/separation",
        "/ground_truth/closest_points",
        "/ground_truth/human/pelvis",
    ):
        assert info.counts[topic] == 5, topic
    assert info.counts["/ground_truth/human/faces"] == 1
    assert info.counts["/joint_states"] == 51  # 0.5 s at 100 Hz, both ends
    assert not any(t.startswith(("/ground_truth/entities", "/ground_truth/person1")) for t in info.topics)
    calib = read_calibration(bag)
    assert calib is not None and calib.robot_urdf == cfg.urdf
    depth = next(read_bag(bag, ["/camera/aligned_depth_to_color/image_raw"])).decode()
    assert depth.encoding == "16UC1" and (depth.width, depth.height) == (160, 120)
    d = decode_depth_msg(depth)
    assert np.isfinite(d).mean() > 0.5 and np.nanmax(d) <= 6.0
    vals = {kv.key: kv.value for kv in next(read_bag(bag, ["/ground_truth/separation"])).decode().status[0].values}
    assert vals["entity"] == "person0" and math.isfinite(float(vals["speed_toward"]))


def test_same_seed_same_bag(small_bag, tmp_path, body):
    bag, cfg = small_bag
    generate(cfg, tmp_path / "again", body=body)
    # compare decoded messages: rclpy's CDR serializer leaves alignment padding bytes uninitialised
    a = [(m.topic, m.t_ns, m.decode()) for m in read_bag(bag)]
    b = [(m.topic, m.t_ns, m.decode()) for m in read_bag(tmp_path / "again")]
    assert len(a) == len(b) and all(x == y for x, y in zip(a, b, strict=True))


def _faces(bag) -> np.ndarray:
    return np.array(
        [list(t.vertex_indices) for t in next(read_bag(bag, ["/ground_truth/human/faces"])).decode().triangles]
    )


def _robot_poses(bag, cfg):
    """The robot's shapes posed from the bag's own /joint_states by the DH-verified kinematics: stamp -> (S, 4, 4)."""
    model = load_robot_model(cfg.urdf)
    kin = RobotKinematics(model)
    base = pose_to_matrix(cfg.robot_base, (0, 0, 0, 1))
    joints = {m.t_ns: m.decode() for m in read_bag(bag, ["/joint_states"])}

    def at(stamp: int) -> np.ndarray:
        js = joints[min(joints, key=lambda t: abs(t - stamp))]
        return base @ kin.shape_transforms(np.asarray(js.position))

    return model, at


def _brute(points: np.ndarray, model, T: np.ndarray) -> float:
    """The smallest analytic distance of sampled points to every robot primitive (>= 0)."""
    return max(
        0.0,
        min(
            float(point_shape_distance(s, (points - T[k, :3, 3]) @ T[k, :3, :3]).min())
            for k, s in enumerate(model.collision_shapes)
        ),
    )


H = 0.005  # the oracle's sampling spacing, m


def _body_samples(V: np.ndarray, faces: np.ndarray) -> np.ndarray:
    mesh = trimesh.Trimesh(V, faces, process=False)
    pts, _ = trimesh.sample.sample_surface_even(mesh, int(mesh.area / H**2), seed=0)
    return np.vstack([pts, V])


def _box_samples(marker) -> np.ndarray:
    p, o = marker.pose.position, marker.pose.orientation
    T = pose_to_matrix((p.x, p.y, p.z), (o.x, o.y, o.z, o.w))
    box = trimesh.creation.box(extents=(marker.scale.x, marker.scale.y, marker.scale.z), transform=T)
    pts, _ = trimesh.sample.sample_surface_even(box, int(box.area / H**2), seed=0)
    return np.vstack([pts, box.vertices])


def test_ground_truth_distance_against_brute_force(small_bag):
    """Oracle: dense samples (5 mm apart) of the body mesh's surface against the analytic distance to every
    robot primitive, with the robot posed from the bag's own /joint_states by the DH-verified kinematics.
    The sampled minimum is an upper bound within the sampling spacing of the exact mesh distance."""
    bag, cfg = small_bag
    model, robot_at = _robot_poses(bag, cfg)
    faces = _faces(bag)
    meshes = {stamp_to_ns(m.decode().header.stamp): m.decode() for m in read_bag(bag, ["/ground_truth/human/mesh"])}
    seps = [m.decode() for m in read_bag(bag, ["/ground_truth/separation"])]
    for sep in seps[::2]:
        stamp = stamp_to_ns(sep.header.stamp)
        vals = {kv.key: kv.value for kv in sep.status[0].values}
        best = _brute(_body_samples(points_from_cloud(meshes[stamp]).astype(np.float64), faces), model, robot_at(stamp))
        gt = float(vals["min_distance"])
        assert gt <= best + 1e-4  # the truth is never above an achievable distance (0.1 mm storage rounding)
        assert gt >= best - H  # and within the oracle's sampling spacing
        assert vals["robot_link"] in model.links and vals["body_part"]


@pytest.mark.slow
@pytest.mark.parametrize("name", ["head_on", "swing_arms", "occluded", "two_people", "carry_box"])
def test_safety_scenario_truth_is_the_minimum_over_every_entity(scenario_bag, name):
    """Each entity's surface (the bodies from their mesh topics, the box from its CUBE marker) sampled 5 mm
    apart against the robot posed from /joint_states: /ground_truth/separation is the smallest over all of
    them and names it; /ground_truth/entities/separation holds each one's."""
    bag, cfg = scenario_bag(name)
    model, robot_at = _robot_poses(bag, cfg)
    faces = _faces(bag)
    topics = bag_info(bag).topics
    samples: dict[int, dict[str, np.ndarray]] = {}
    for m in read_bag(bag, [t for t in topics if t.endswith(("/mesh", "/box")) and t.startswith("/ground_truth/")]):
        msg = m.decode()
        ent = "person0" if m.topic == "/ground_truth/human/mesh" else m.topic.split("/")[2]
        pts = _box_samples(msg) if m.topic.endswith("/box") else _body_samples(points_from_cloud(msg), faces)
        samples.setdefault(stamp_to_ns(msg.header.stamp), {})[ent] = pts
    expected = {"two_people": {"person0", "person1"}, "carry_box": {"person0", "object0"}}.get(name, {"person0"})
    per_entity = {}
    for m in read_bag(bag, ["/ground_truth/entities/separation"]):
        per_entity[stamp_to_ns(m.decode().header.stamp)] = m.decode()
    seps = [m.decode() for m in read_bag(bag, ["/ground_truth/separation"])]
    assert len(seps) == 2
    for sep in seps:
        stamp = stamp_to_ns(sep.header.stamp)
        assert set(samples[stamp]) == expected
        T = robot_at(stamp)
        brute = {e: _brute(p, model, T) for e, p in samples[stamp].items()}
        vals = {kv.key: kv.value for kv in sep.status[0].values}
        gt, best = float(vals["min_distance"]), min(brute.values())
        assert best - H <= gt <= best + 1e-4, (gt, brute)
        assert gt < 1.0  # the tiny bag is at a close moment
        ranked = sorted(brute.values())
        if len(ranked) == 1 or ranked[1] - ranked[0] > H:  # the closest entity is unambiguous
            assert vals["entity"] == min(brute, key=brute.get)
        assert vals["body_part"] == "box" if vals["entity"] == "object0" else vals["body_part"] in BODY_PARTS
        if len(expected) > 1:
            status = {s.name: {kv.key: kv.value for kv in s.values} for s in per_entity[stamp].status}
            assert set(status) == expected
            for e, v in status.items():
                assert brute[e] - H <= float(v["min_distance"]) <= brute[e] + 1e-4, (e, v, brute)
            assert min(float(v["min_distance"]) for v in status.values()) == pytest.approx(gt)
        else:
            assert stamp not in per_entity


@pytest.mark.parametrize("name,label", [("two_people", LABEL_PERSON1), ("carry_box", LABEL_OBJECT)])
def test_extra_entities_are_in_the_images_not_in_the_keypoints(scenario_bag, body, name, label):
    """The second body and the box are rendered into colour and depth (the bag's images at their pixels are
    the render's: colour exactly, depth within the noise); the keypoint truth is person0's alone."""
    bag, cfg = scenario_bag(name)
    res, ents, _ = _FrameRenderer(cfg, body).render(cfg.start)  # the bag's first frame, before the depth noise
    mask = res.label == label
    assert mask.sum() > 300, mask.sum()
    rgb = decode_color_msg(next(read_bag(bag, ["/camera/color/image_raw"])).decode())
    depth = decode_depth_msg(next(read_bag(bag, ["/camera/aligned_depth_to_color/image_raw"])).decode())
    assert np.array_equal(rgb[mask], res.color[mask])
    ok = mask & np.isfinite(depth)
    assert ok.sum() > 0.6 * mask.sum()
    assert np.median(np.abs(depth[ok] - res.depth[ok])) < 0.08  # the stereo noise: sigma 4-5 cm at 3.5 m
    kp = points_from_cloud(next(read_bag(bag, ["/ground_truth/human/keypoints"])).decode()).astype(np.float64)
    pelvis = next(read_bag(bag, ["/ground_truth/human/pelvis"])).decode().point
    assert kp.shape == (23, 3)
    assert np.allclose(kp, ents[0].posed["keypoints"], atol=2e-4)  # person0's, as stored (0.1 mm)
    assert np.allclose([pelvis.x, pelvis.y, pelvis.z], ents[0].root, atol=1e-6)
    if name == "two_people":  # nothing of person1 in them
        assert np.linalg.norm(kp[:, :2] - ents[1].root[:2], axis=1).min() > 1.0
    else:
        box = next(read_bag(bag, ["/ground_truth/object0/box"])).decode()
        assert (box.scale.x, box.scale.y, box.scale.z) == pytest.approx(BOX_SIZE)
        # held in front with the hands: the wrists at the box's sides, the box in front of the pelvis
        centre = np.array([box.pose.position.x, box.pose.position.y, box.pose.position.z])
        wrists = kp[[9, 10]]
        assert np.linalg.norm(wrists - centre, axis=1).max() < 0.35
        assert np.linalg.norm(wrists[0] - wrists[1]) > 0.3
        assert 0.85 < centre[2] < 1.3


def test_empty_cell_has_nobody(scenario_bag, body):
    """The empty cell: no body in the render, no human truth, the separation truth +inf with entity none,
    and rgbd-ssm evaluate reads it (it does not crash on the infinite truth)."""
    from rgbd_human_ssm.tools.evaluate import run_bag, safety_metrics

    bag, cfg = scenario_bag("empty")
    info = bag_info(bag)
    assert not any(t.startswith(("/ground_truth/human", "/ground_truth/closest")) for t in info.topics)
    for m in read_bag(bag, ["/ground_truth/separation"]):
        vals = {kv.key: kv.value for kv in m.decode().status[0].values}
        assert vals == {"min_distance": "inf", "entity": "none"}
    res, ents, _ = _FrameRenderer(cfg, body).render(cfg.start)
    assert ents == [] and not np.isin(res.label, [LABEL_PERSON, LABEL_PERSON1, LABEL_OBJECT]).any()
    r = run_bag(bag, body=body)
    assert r.frames == 2 and r.has_truth and all(d == math.inf for d in r.frame_true_distance)
    assert isinstance(safety_metrics(r), dict)  # what it reports without a person is evaluate's business


def test_the_empty_cell_of_a_scenario_keeps_its_camera_and_room():
    """dataclasses.replace(cfg, scenario="empty") (a background model's bag) is the same cell, empty."""
    from dataclasses import replace

    cfg = SynthConfig(scenario="head_on", camera=D455_424x240)
    empty = replace(cfg, scenario="empty", duration=3.0)
    assert (empty.camera_position, empty.camera_target, empty.room) == (cfg.camera_position, cfg.camera_target, 7.0)
    assert SynthConfig(scenario="empty").room == 5.0 and empty.resolved_scene().people == ()


def _default_configs():
    out = [pytest.param(SynthConfig(scenario=s), id=s) for s in SAFETY_SCENARIOS]
    pos, tgt = camera_from_height_tilt(2.2, 35.0, 3.2)  # the reach from above with the Indy RP2 (the README's)
    urdf = "package://rgbd_human_ssm/urdf/indy_rp2.urdf"
    cfg = SynthConfig(scenario="reach", camera_position=pos, camera_target=tgt, urdf=urdf)
    return [*out, pytest.param(cfg, id="reach-above-indy")]


@pytest.mark.slow
@pytest.mark.parametrize("cfg", _default_configs())
def test_warmup_before_the_approach(cfg, body):
    """From the motion, without rendering: everyone in view and more than 1.5 m from the robot for >= 3 s
    before anyone comes within 1.5 m (so a monitor's start-up latch is released), and then someone does."""
    p = approach_profile(cfg, body, rate=4.0)
    warm, t_near = warmup_seconds(p)
    if cfg.scenario == "empty":
        assert set(p.entity) == {"none"} and t_near == math.inf
        return
    assert warm >= WARMUP_SECONDS, (warm, t_near)
    assert t_near < cfg.duration - 3.0 and p.distance.min() < 0.5  # the approach comes, and comes close
    assert p.distance[-1] > 1.0 or cfg.scenario == "walk_past"  # and they leave again (walk_past: out of view)


def test_seed_varies_the_scene_a_little():
    for name in ("walk_past", "reach", "head_on", "swing_arms", "occluded", "two_people", "carry_box"):
        a, b = (SynthConfig(scenario=name, seed=s).resolved_scene() for s in (0, 1))
        assert a == SynthConfig(scenario=name, seed=0).resolved_scene()  # reproducible
        for pa, pb in zip(a.people, b.people, strict=True):
            assert isinstance(pa.motion, ScriptMotion) and isinstance(pb.motion, ScriptMotion)
            moved = [math.dist(x.start, y.start) for x, y in zip(pa.motion.legs, pb.motion.legs, strict=True)]
            timing = [abs(x.duration - y.duration) for x, y in zip(pa.motion.legs, pb.motion.legs, strict=True)]
            assert 0.001 < max(moved) < 0.4 and max(timing) < 0.8, (name, moved, timing)
        assert a.people[-1].motion != b.people[-1].motion
        nominal = SynthConfig(scenario=name, seed=5, variation=0.0).resolved_scene()
        assert nominal == SynthConfig(scenario=name, seed=6, variation=0.0).resolved_scene()
    # not varied: walk_poses, a given motion, and the demo keeps the motion it was generated with
    assert (
        SynthConfig(scenario="walk_poses", seed=0).resolved_motion()
        == SynthConfig(scenario="walk_poses", seed=4).resolved_motion()
    )
    assert demo_config().resolved_motion() == legacy_motion("walk_past", 1.2)


def test_scripted_motions_do_not_jump():
    """Every scripted person moves continuously at 30 FPS: no step above walking speed, no heading jump."""
    for name in SAFETY_SCENARIOS[:-1]:
        cfg = SynthConfig(scenario=name, seed=2)
        for person in cfg.resolved_scene().people:
            states = [person.motion.state(t) for t in np.arange(0.0, cfg.duration, 1 / 30)]
            pos = np.array([s[0] for s in states])
            yaw = np.unwrap([s[1] for s in states])
            assert np.linalg.norm(np.diff(pos, axis=0), axis=1).max() < 1.2 / 30, name
            assert np.degrees(np.abs(np.diff(yaw))).max() < 12.0, name  # < 360 deg/s


def test_cli_lists_the_module_scenarios():
    from rgbd_human_ssm.cli import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command").choices["synth"]
    scen = next(a for a in sub._actions if a.dest == "scenario")
    assert tuple(scen.choices) == SCENARIOS
    args = parser.parse_args(["synth", "-o", "/tmp/x", "--scenario", "carry_box", "--start", "2"])
    assert args.scenario == "carry_box" and args.duration is None and args.start == 2.0
    with pytest.raises(SystemExit):
        parser.parse_args(["synth", "-o", "/tmp/x", "--scenario", "nope"])


def test_phenotype_sets_the_height(body):
    for h in (1.55, 1.90):
        ph = Phenotype(height_m=h, gender=1.0 if h < 1.6 else 0.0)
        out = body.forward(body.aim_pose({}, ph), ph)
        assert np.ptp(out["vertices"][:, 2]) == pytest.approx(h, abs=0.03)  # A-pose: head to heel
    with pytest.raises(ValueError, match="height_m"):
        Phenotype(height_m=1.0)


@pytest.mark.slow
def test_pose_network_finds_the_person(tmp_path, body):
    """BlazePose (full) on a generated scenario finds the person in > 95 % of the frames where the person is in
    view and not occluded beyond half of the body."""
    from ssm_testkit.detection_check import check_bag

    out = tmp_path / "walk"
    generate(SynthConfig(scenario="walk_past", duration=4.0, fps=5, seed=1), out, body=body)
    rep = check_bag(out)
    assert rep.eligible >= 15
    assert rep.rate > 0.95, (rep.found, rep.eligible)
    assert np.median(rep.errors_px) < 10.0


# ------------------------------------------------------------------------------ multi-person scenarios
NEW_SCENES = ("crossing", "three_people", "side_by_side")


def test_new_scenes_are_safety_scenarios_with_defaults():
    assert set(NEW_SCENES) <= set(SAFETY_SCENARIOS) and SCENARIOS[-1] == "empty"
    assert {n: len(SynthConfig(scenario=n).resolved_scene().people) for n in NEW_SCENES} == {
        "crossing": 2,
        "three_people": 3,
        "side_by_side": 2,
    }
    assert SynthConfig(scenario="three_people").camera_position == THREE_PEOPLE_CAMERA[0]
    for name in NEW_SCENES:  # reproducible, varied by the seed, and different people
        a, b = (SynthConfig(scenario=name, seed=s).resolved_scene() for s in (0, 1))
        assert a == SynthConfig(scenario=name, seed=0).resolved_scene() and a != b
        assert len({(p.phenotype, p.shirt) for p in a.people}) == len(a.people)


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 1, 2, 3])
@pytest.mark.parametrize("name", NEW_SCENES)
def test_new_scenes_warm_up_for_every_seed(name, seed, body):
    """The warm-up rule (approach_profile, from the motions): everyone in view and farther than 1.5 m for >= 3 s
    before the first approach, which comes within the first 6 s (the profile stops there: it is what costs)."""
    p = approach_profile(SynthConfig(scenario=name, seed=seed, duration=6.0), body, rate=4.0)
    warm, t_near = warmup_seconds(p)
    assert warm >= WARMUP_SECONDS and t_near < 6.0, (warm, t_near)


def _image_columns(cfg: SynthConfig, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each person's pelvis (its motion's position at 1 m height) at times t in the camera: (P, T) image column
    px and (P, T) depth m."""
    from rgbd_human_ssm.simulation.render import look_at

    T = look_at(cfg.camera_position, cfg.camera_target)
    cols, depth = [], []
    for person in cfg.resolved_scene().people:
        xyz = np.array([[*person.motion.state(float(x))[0], 1.0] for x in t])
        pc = (xyz - T[:3, 3]) @ T[:3, :3]
        cols.append(cfg.camera.project(pc)[:, 0])
        depth.append(pc[:, 2])
    return np.array(cols), np.array(depth)


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_crossing_people_cross_each_other_in_the_image(seed):
    """From the motions: the two walk in opposite directions roughly parallel to the image plane, their pelvises
    swap sides in the image exactly once, while both walk, with person1 nearer the camera; there both are
    0.8-1.5 m from the robot base and inside the image."""
    cfg = SynthConfig(scenario="crossing", seed=seed)
    t = np.arange(0.0, cfg.duration, 0.02)
    cols, depth = _image_columns(cfg, t)
    du = cols[0] - cols[1]
    flips = np.flatnonzero(np.diff(np.sign(du)) != 0)
    assert len(flips) == 1, t[flips]
    k = int(flips[0])
    assert 5.0 < t[k] < 10.0
    assert 0.3 < depth[0, k] - depth[1, k] < 1.0  # person1 passes in front of person0
    assert np.all((cols[:, k] > 0) & (cols[:, k] < cfg.camera.width))
    people = cfg.resolved_scene().people
    states = [p.motion.state(float(t[k])) for p in people]
    assert all(0.8 < np.linalg.norm(s[0]) < 1.5 for s in states), [s[0] for s in states]
    v = [_velocity_xy(p.motion, float(t[k])) for p in people]
    assert all(0.8 < np.linalg.norm(x) < 1.2 for x in v)
    assert v[0] @ v[1] < -0.9 * np.linalg.norm(v[0]) * np.linalg.norm(v[1])  # opposite directions
    from rgbd_human_ssm.simulation.render import look_at

    axis = look_at(cfg.camera_position, cfg.camera_target)[:3, 2][:2]
    axis /= np.linalg.norm(axis)
    assert all(abs(x @ axis) < 0.3 * np.linalg.norm(x) for x in v)  # across the view, not along it


def _velocity_xy(motion, t: float, h: float = 0.02) -> np.ndarray:
    return (np.asarray(motion.state(t + h)[0]) - np.asarray(motion.state(t - h)[0])) / (2 * h)


def _fractions(fr, res, ents) -> dict[str, tuple[float, float]]:
    """(visible, in_view) of each entity in a render, by its own label."""
    return {
        e.name: _view_fractions(res.label, fr._view_points(e), fr.T_world_cam, fr.cfg.camera, e.label) for e in ents
    }


@pytest.mark.slow
def test_crossing_hides_part_of_the_far_person_briefly(body):
    """Rendered (424x240) at the moment the pelvises share an image column, and 0.5 s before: person1 hides most
    of person0 then, and neither hides the other before."""
    cfg = SynthConfig(scenario="crossing", seed=0, camera=D455_424x240)
    t = np.arange(5.0, 10.0, 0.02)
    cols, _ = _image_columns(cfg, t)
    k = int(np.flatnonzero(np.diff(np.sign(cols[0] - cols[1])) != 0)[0])
    fr = _FrameRenderer(cfg, body)
    at = _fractions(fr, *fr.render(float(t[k]))[:2])
    before = _fractions(fr, *fr.render(float(t[k]) - 0.5)[:2])
    assert at["person0"][0] < 0.6 and at["person1"][0] > 0.85, at
    assert min(v[0] for v in before.values()) > 0.85, before


@pytest.mark.slow
def test_three_people_one_is_hidden_behind_the_robot_for_about_a_second(body):
    """Rendered at 10 Hz (424x240) over person2's walk behind the robot: its visible fraction is below 0.2 for
    0.7-1.5 s in one stretch, and what hides it then is the robot and the table (not a person); the other two
    stay in view and visible all the while."""
    cfg = SynthConfig(scenario="three_people", seed=0, camera=D455_424x240)
    fr = _FrameRenderer(cfg, body)
    legs = fr.scene.people[2].motion.legs
    times = np.arange(legs[0].duration, legs[0].duration + legs[1].duration, 0.1)
    vis, cover = [], []
    for t in times:
        res, ents, _ = fr.render(float(t))
        f = _fractions(fr, res, ents)
        vis.append(f["person2"][0])
        for name in ("person0", "person1"):
            assert f[name][0] > 0.7 and f[name][1] > 0.95, (t, name, f[name])
        e = ents[2]
        Vc = (e.vertices - fr.T_world_cam[:3, 3]) @ fr.T_world_cam[:3, :3]
        px = np.unique(np.rint(cfg.camera.project(Vc)).astype(int) @ [1, cfg.camera.width])
        cover.append(np.bincount(res.label.ravel()[px] + 1, minlength=8)[1:] / len(px))
    vis = np.array(vis)
    hidden = np.flatnonzero(vis < 0.2)
    assert len(hidden) and np.all(np.diff(hidden) == 1), vis  # one stretch
    assert 0.7 <= len(hidden) * 0.1 <= 1.5, (len(hidden), vis)
    assert vis[0] > 0.8 and vis[-1] > 0.5  # seen before and after
    deepest = cover[int(vis.argmin())]
    assert deepest[[LABEL_ROBOT, LABEL_ROOM]].sum() > 0.85 and deepest[[LABEL_PERSON, LABEL_PERSON1]].sum() < 0.02


def test_side_by_side_one_reaches_the_other_stands(body):
    """From the posed bodies in the middle of the stay: 0.6 m apart, both about 1 m from the robot base and facing
    it; person0's right wrist reaches toward the robot, person1's hang by its sides."""
    cfg = SynthConfig(scenario="side_by_side", seed=0)
    sc = _Scenario(cfg, body)
    legs = sc.scene.people[0].motion.legs
    t = legs[0].duration + legs[1].duration + legs[2].duration / 2
    assert [leg.duration for leg in legs] == pytest.approx([leg.duration for leg in sc.scene.people[1].motion.legs])
    ents = sc.entities(t)
    pelvis = [e.root for e in ents]
    assert 0.5 < np.linalg.norm(pelvis[0][:2] - pelvis[1][:2]) < 0.7
    for p, person in zip(pelvis, sc.scene.people, strict=True):
        assert 0.85 < np.linalg.norm(p[:2]) < 1.15
        _, yaw, _, speed = person.motion.state(t)
        assert speed == 0.0
        to_robot = math.atan2(-p[1], -p[0])
        assert abs(math.remainder(yaw - to_robot, 2 * math.pi)) < math.radians(15)
    # how much nearer the robot base each wrist (COCO: left, right) is than the pelvis, m
    ahead = {
        e.name: np.linalg.norm(e.root[:2]) - np.linalg.norm(e.posed["keypoints"][[9, 10], :2], axis=1) for e in ents
    }
    assert ahead["person0"][1] > 0.4 and ahead["person0"][0] < 0.25  # the right hand reaches out
    assert np.all(np.abs(ahead["person1"]) < 0.25)  # both hands by the sides


def test_person_labels_are_distinct_and_kept():
    labels = [person_label(i) for i in range(5)]
    assert labels[:3] == [LABEL_PERSON, LABEL_PERSON1, LABEL_PERSON2]
    assert len(set(labels) | {LABEL_ROOM, LABEL_ROBOT, LABEL_OBJECT}) == 8
    with pytest.raises(ValueError):
        person_label(-1)


def test_people_selection_keeps_names_motions_and_checks_indices():
    full = SynthConfig(scenario="three_people", seed=2).resolved_scene()
    kept = SynthConfig(scenario="three_people", seed=2, people=(2, 1)).resolved_scene()
    assert kept.entities() == ["person1", "person2"] and kept.people == full.people[1:]  # the scene's order
    assert SynthConfig(scenario="three_people", people=(0, 2)).resolved_scene().entities() == ["person0", "person2"]
    assert SynthConfig(scenario="carry_box", people=(0,)).resolved_scene().entities() == ["person0", "object0"]
    for bad in ((), (1, 1), (-1,)):
        with pytest.raises(ValueError, match="people"):
            SynthConfig(scenario="three_people", people=bad)
    with pytest.raises(ValueError, match="no person"):
        SynthConfig(scenario="two_people", people=(2,)).resolved_scene()
    with pytest.raises(ValueError):
        SynthConfig(scenario="empty", people=(0,))
    with pytest.raises(ValueError, match="motion"):
        SynthConfig(scenario="two_people", people=(1,), motion=legacy_motion("reach")).resolved_scene()


def test_cli_people_flag():
    from rgbd_human_ssm.cli import build_parser

    parser = build_parser()
    args = parser.parse_args(["synth", "-o", "/tmp/x", "--scenario", "three_people", "--people", "1,2"])
    assert args.people == (1, 2)
    assert parser.parse_args(["synth", "-o", "/tmp/x"]).people is None
    for bad in ("1,a", "1,1", "-1"):
        with pytest.raises(SystemExit):
            parser.parse_args(["synth", "-o", "/tmp/x", "--people", bad])


@pytest.fixture(scope="module")
def three_people_bags(tmp_path_factory, body):
    """Two tiny bags (160x120, 2 frames) of three_people while person1 reaches: all three people, and without
    person0 (``people=(1, 2)``)."""
    out = {}
    for key, keep in (("all", None), ("without0", (1, 2))):
        path = tmp_path_factory.mktemp(f"three_{key}") / "bag"
        cfg = SynthConfig(scenario="three_people", start=7.5, duration=0.4, fps=5, camera=SMALL, seed=1, people=keep)
        generate(cfg, path, body=body)
        out[key] = (path, cfg)
    return out


def _statuses(bag) -> dict[int, dict[str, dict[str, str]]]:
    return {
        stamp_to_ns(m.decode().header.stamp): {s.name: {kv.key: kv.value for kv in s.values} for s in m.decode().status}
        for m in read_bag(bag, ["/ground_truth/entities/separation"])
    }


@pytest.mark.slow
def test_three_people_truth_for_every_person_against_brute_force(three_people_bags):
    """Each body (person0 from /ground_truth/human, the others from their own topics) sampled 5 mm apart against
    the robot posed from /joint_states: every entity's status and the overall minimum agree with the oracle."""
    bag, cfg = three_people_bags["all"]
    topics = bag_info(bag).topics
    for name in ("person1", "person2"):
        assert {f"/ground_truth/{name}/{k}" for k in ("mesh", "keypoints", "pelvis")} <= set(topics)
    model, robot_at = _robot_poses(bag, cfg)
    faces = _faces(bag)
    meshes: dict[int, dict[str, np.ndarray]] = {}
    for m in read_bag(bag, [t for t in topics if t.endswith("/mesh")]):
        ent = "person0" if m.topic == "/ground_truth/human/mesh" else m.topic.split("/")[2]
        meshes.setdefault(stamp_to_ns(m.decode().header.stamp), {})[ent] = points_from_cloud(m.decode())
    status = _statuses(bag)
    seps = [m.decode() for m in read_bag(bag, ["/ground_truth/separation"])]
    assert len(seps) == 2
    for sep in seps:
        stamp = stamp_to_ns(sep.header.stamp)
        assert set(status[stamp]) == set(meshes[stamp]) == {"person0", "person1", "person2"}
        brute = {
            e: _brute(_body_samples(v.astype(np.float64), faces), model, robot_at(stamp))
            for e, v in meshes[stamp].items()
        }
        for e, v in status[stamp].items():
            assert brute[e] - H <= float(v["min_distance"]) <= brute[e] + 1e-4, (e, v["min_distance"], brute)
        vals = {kv.key: kv.value for kv in sep.status[0].values}
        assert float(vals["min_distance"]) == pytest.approx(
            min(float(v["min_distance"]) for v in status[stamp].values())
        )


@pytest.mark.slow
def test_people_selection_keeps_the_names_and_truth_topics(three_people_bags, body):
    """Without person0 the bag is the same scene minus one body: person1 and person2 keep their topics and truth
    (keypoints, pelvis, distance); /ground_truth/human/* is the first kept person (person1), and
    /ground_truth/separation the minimum over the kept entities; person0's pixels are gone from the render."""
    (full, _), (part, cfg_part) = three_people_bags["all"], three_people_bags["without0"]
    topics = bag_info(part).topics
    assert {
        "/ground_truth/person1/keypoints",
        "/ground_truth/person2/keypoints",
        "/ground_truth/human/keypoints",
    } <= set(topics)
    for topic in ("/ground_truth/person1/keypoints", "/ground_truth/person2/keypoints", "/ground_truth/person2/pelvis"):
        a = [
            points_from_cloud(m.decode()) if "keypoints" in topic else m.decode().point for m in read_bag(full, [topic])
        ]
        b = [
            points_from_cloud(m.decode()) if "keypoints" in topic else m.decode().point for m in read_bag(part, [topic])
        ]
        assert len(a) == len(b) == 2 and all(
            np.array_equal(x, y) if "keypoints" in topic else x == y for x, y in zip(a, b, strict=True)
        )
    human = [points_from_cloud(m.decode()) for m in read_bag(part, ["/ground_truth/human/keypoints"])]
    own = [points_from_cloud(m.decode()) for m in read_bag(part, ["/ground_truth/person1/keypoints"])]
    assert all(np.array_equal(x, y) for x, y in zip(human, own, strict=True))  # human/* is person1 now
    s_full, s_part = _statuses(full), _statuses(part)
    for stamp, st in s_part.items():
        assert set(st) == {"person1", "person2"}
        for e in st:
            assert st[e]["min_distance"] == s_full[stamp][e]["min_distance"]
    for m in read_bag(part, ["/ground_truth/separation"]):
        vals = {kv.key: kv.value for kv in m.decode().status[0].values}
        st = s_part[stamp_to_ns(m.decode().header.stamp)]
        assert float(vals["min_distance"]) == min(float(v["min_distance"]) for v in st.values())
        assert vals["entity"] in st and vals["visible_fraction"] == st["person1"]["visible_fraction"]
    res, ents, _ = _FrameRenderer(cfg_part, body).render(cfg_part.start)
    assert [e.name for e in ents] == ["person1", "person2"] and [e.label for e in ents] == [
        LABEL_PERSON1,
        LABEL_PERSON2,
    ]
    assert not (res.label == LABEL_PERSON).any() and (res.label == LABEL_PERSON2).any()
