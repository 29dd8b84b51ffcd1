# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Per-frame cost of DepthScene.segment at 640x480 (decimation 4) with the 9-shape UR5e in view.

    python benchmarks/bench_depth_scene.py [--iters 200] [--decimation 4]

The frame is rendered like ``rgbd-ssm synth`` renders one (room planes, a table, the UR5e's collision
geometry, a person-sized box; D455 noise), seen from the demo bag's camera pose; the background is learned
from noisy frames of the empty room. Prints median and p95 of ``segment()`` (wall clock, whole call) and of
its stages, with and without a person mask.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from timing import measure

from rgbd_human_ssm.core.depth_noise import StereoDepthNoise
from rgbd_human_ssm.core.depth_scene import BackgroundModel, DepthScene, SceneConfig, compile_kernels
from rgbd_human_ssm.core.geometry import primitive_mesh
from rgbd_human_ssm.core.kinematics import RobotKinematics
from rgbd_human_ssm.core.robot_model import load_robot_model
from rgbd_human_ssm.core.transforms import pose_to_matrix, transform_points
from rgbd_human_ssm.simulation.render import MeshObject, Plane, Renderer
from rgbd_human_ssm.simulation.synth import D455_640x480
from rgbd_human_ssm.tools.bag_io import read_calibration

REPO = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--iters", type=int, default=200)
    ap.add_argument("--decimation", type=int, default=4)
    args = ap.parse_args()

    cam = D455_640x480
    calib = read_calibration(REPO / "bags" / "demo_walk_past")
    assert calib is not None
    T_wc = calib.T_world_camera
    model = load_robot_model(str(REPO / "urdf" / "ur5e.urdf"))
    shapes = model.collision_shapes
    q = np.array([0.3, -1.2, 1.4, -1.0, -1.5, 0.2])
    T_shapes = calib.T_world_robot @ RobotKinematics(model).shape_transforms(q)
    room = [
        Plane((0.0, 0.0, 1.0), 0.0, (0.5, 0.5, 0.5)),
        Plane((1.0, 0.0, 0.0), -2.5, (0.7, 0.7, 0.7)),
        Plane((0.0, 1.0, 0.0), 3.0, (0.7, 0.7, 0.7)),
        Plane((0.0, 1.0, 0.0), -3.0, (0.7, 0.7, 0.7)),
    ]
    tv, tf = primitive_mesh("box", size=np.array([0.8, 0.8, 0.75]))
    table = MeshObject(tv + [0.0, 0.0, 0.375], tf, np.full((len(tf), 3), 0.4), 0)
    robot = []
    for k, sh in enumerate(shapes):
        v, f = primitive_mesh(sh.kind, sh.size, sh.radius, sh.length, sh.vertices, sh.faces)
        robot.append(MeshObject(transform_points(T_shapes[k], v), f, np.full((len(f), 3), 0.8), 2))
    pv, pf = primitive_mesh("box", size=np.array([0.45, 0.3, 1.75]))
    person = MeshObject(transform_points(pose_to_matrix([1.4, 0.6, 0.875], [0, 0, 0, 1]), pv), pf, np.ones((12, 3)), 1)
    renderer = Renderer(cam)
    noise = StereoDepthNoise()
    rng = np.random.default_rng(0)
    empty = renderer.render(T_wc, room, [table])
    frames = [noise.apply(empty.depth, cam.fx, rng, empty.cos_incidence) for _ in range(10)]
    bg = BackgroundModel.learn(frames, cam, T_wc, args.decimation)
    full = renderer.render(T_wc, room, [table, *robot, person])
    depth = noise.apply(full.depth, cam.fx, rng, full.cos_incidence)
    mask = full.label == 1

    compile_kernels()
    scene = DepthScene(shapes, cam, T_wc, bg, SceneConfig(decimation=args.decimation))
    seg = scene.segment(depth, T_shapes, mask)
    print(f"DepthScene.segment, {cam.width}x{cam.height}, decimation {args.decimation}, {len(shapes)} shapes")
    print(f"  labels: {seg.counts}")
    print(f"  {'case':<34} {'median ms':>10} {'p95 ms':>10}")
    for label, m in (("robot + person mask", mask), ("robot, no person mask", None)):
        stages: dict[str, list[float]] = {}

        def run(m=m, stages=stages) -> None:
            s = scene.segment(depth, T_shapes, m)
            for k, v in s.timings_ms.items():
                stages.setdefault(k, []).append(v)

        t = measure(run, args.iters, warmup=20) * 1e3
        print(f"  {label:<34} {np.median(t):10.3f} {np.percentile(t, 95):10.3f}")
        for k, v in stages.items():
            if k != "total":
                a = np.asarray(v[-args.iters :])
                print(f"    {k:<32} {np.median(a):10.3f} {np.percentile(a, 95):10.3f}")


if __name__ == "__main__":
    main()
