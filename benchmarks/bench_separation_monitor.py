# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Cost of one separation evaluation with the full human mesh, and the graph's latency.

    python benchmarks/bench_separation_monitor.py [--iters 300] [--dds-seconds 10]

1. The exact distance between the full Anny mesh (13,718 vertices, 27,420 triangles) in a walking pose and
   each shipped robot (UR5e, Indy RP2), with the person 0.05 m (contact), 0.2, 0.5, 1 and 2 m from the
   robot's base, median / p95 in ms. Baselines of the same run: the naive broad phase (every vertex
   against every shape, no clusters) and a python-fcl BVH of the whole mesh built per frame plus its
   distance query (what the issue warns costs ~160 ms).
2. One whole evaluation of the SSM rule (speeds, S_p, solve, state machine) on top.
3. The exact distance from measured points with the body hidden behind each (``points_distance``): 1000,
   3000 and 6000 points of the person's surface that face a camera 2.5 m away behind and beside the person
   (its rays reach toward the robot), each with a 0.3 m segment along its ray, 0.2, 0.5 and 1 m from each
   robot; median / p95 in ms, the distance with and without the hidden body, and the error bound.
4. With --dds-seconds > 0: robot_twin and separation_monitor as processes; joint states at 100 Hz stamped
   with the wall clock, a person mesh at 30 Hz; latency from a joint state's stamp to the ``ssm/status``
   carrying that stamp (published right after ``ssm/speed_scale`` by the same call), median / p95 / p99.
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import time
from pathlib import Path

import fcl
import numpy as np
from timing import measure

from rgbd_human_ssm.core.body_model import AnnyBody, Phenotype
from rgbd_human_ssm.core.distance import RobotGeometry, point_shape_distance
from rgbd_human_ssm.core.kinematics import RobotKinematics
from rgbd_human_ssm.core.robot_model import load_robot_model
from rgbd_human_ssm.core.ssm import SSMMonitor
from rgbd_human_ssm.tools.synth import gait_targets

REPO = Path(__file__).resolve().parents[1]
ROBOTS = {"UR5e": REPO / "urdf" / "ur5e.urdf", "Indy RP2": REPO / "urdf" / "indy_rp2.urdf"}


def fmt(samples_s: np.ndarray, base_s: float | None = None) -> str:
    med, p95 = np.median(samples_s) * 1e3, np.percentile(samples_s, 95) * 1e3
    ratio = f"{np.median(samples_s) / base_s:8.3f}x" if base_s else " " * 9
    return f"{med:9.2f} {p95:9.2f} {ratio}"


def bench_distance(iters: int) -> None:
    body = AnnyBody()
    ph = Phenotype()
    posed = body.forward(body.aim_pose(gait_targets(0.7), ph), ph)
    F = body.faces
    print(f"exact distance, full Anny mesh ({len(posed['vertices'])} vertices, {len(F)} triangles), ms")
    print(f"  {'robot / person from the base':<34} {'median':>9} {'p95':>9} {'vs naive':>9}")
    for name, urdf in ROBOTS.items():
        model = load_robot_model(urdf)
        kin = RobotKinematics(model)
        q = np.zeros(len(model.actuated_joint_names))
        T = np.asarray(kin.shape_transforms(q)).reshape(-1, 4, 4)
        geo = RobotGeometry(model.collision_shapes)
        # the nearest point of the robot to the body's axis decides the offsets below
        for gap in (0.05, 0.2, 0.5, 1.0, 2.0):
            V = _placed(body, posed, geo, T, gap)
            naive = measure(lambda V=V, geo=geo, T=T: _naive_broad_phase(geo, V, T), max(20, iters // 5), warmup=3)
            ours = measure(lambda V=V, geo=geo, T=T: geo.distance(V, F, T), iters, warmup=5)
            d = geo.distance(V, F, T).distance
            print(f"  {name + f', {gap:g} m (d = {d:.3f} m)':<34} {fmt(ours, float(np.median(naive)))}")
            if gap == 0.5:
                print(f"  {'  naive broad phase alone':<34} {fmt(naive)}")
                bvh = measure(lambda V=V, geo=geo, T=T: _fcl_whole_mesh(geo, V, F, T), 5, warmup=1)
                print(f"  {'  fcl BVH of the whole mesh + query':<34} {fmt(bvh)}")
    mon = SSMMonitor()
    t = [0.0]

    def ssm_step() -> None:
        t[0] += 0.01
        mon.step(t[0], distance=1.2, v_h_toward=0.8, v_r_toward=0.3, age=0.02)

    print(f"  {'SSM rule alone (S_p, solve, states)':<34} {fmt(measure(ssm_step, iters))}")


def bench_points(iters: int, extent: float = 0.3) -> None:
    """Measured points (the person's camera-facing vertices) with a segment of ``extent`` behind each."""
    import trimesh

    from rgbd_human_ssm.core.distance import compile_kernels

    compile_kernels()
    body = AnnyBody()
    ph = Phenotype()
    posed = body.forward(body.aim_pose(gait_targets(0.7), ph), ph)
    rng = np.random.default_rng(0)
    print(f"exact distance, points + the hidden body ({extent:g} m along each camera ray), ms")
    print(f"  {'robot / person from the base / points':<40} {'median':>9} {'p95':>9}   d points / + body / bound")
    for name, urdf in ROBOTS.items():
        model = load_robot_model(urdf)
        kin = RobotKinematics(model)
        T = np.asarray(kin.shape_transforms(np.zeros(len(model.actuated_joint_names)))).reshape(-1, 4, 4)
        geo = RobotGeometry(model.collision_shapes)
        for gap in (0.2, 0.5, 1.0):
            V = _placed(body, posed, geo, T, gap)
            centre = V.mean(axis=0)
            cam = np.array([centre[0] + 1.8, centre[1] - 1.7, 1.6])  # behind and beside the person
            normals = trimesh.Trimesh(V, body.faces, process=False).vertex_normals
            visible = np.flatnonzero(np.einsum("ij,ij->i", normals, cam - V) > 0)
            for n in (1000, 3000, 6000):
                P = V[rng.choice(visible, n, replace=n > len(visible))]
                rays = P - cam
                call = lambda P=P, rays=rays, geo=geo, T=T: geo.points_distance(P, T, rays=rays, extent=extent)  # noqa: E731
                ours = measure(call, iters, warmup=5)
                r, r0 = call(), geo.points_distance(P, T)
                label = f"{name}, {gap:g} m, {n} points"
                print(f"  {label:<40} {fmt(ours)}  {r0.distance:.3f} / {r.distance:.3f} / {r.bound:.0e}")


def _placed(body: AnnyBody, posed: dict, geo: RobotGeometry, T: np.ndarray, gap: float) -> np.ndarray:
    """The body moved along +x until its distance to the robot is about ``gap``."""
    x = 0.3
    for _ in range(40):
        V = body.place(posed, (x, 0.0), np.pi)["vertices"]
        d = geo.distance(V, body.faces, T).distance
        if abs(d - gap) < 0.01 or (gap <= 0.05 and d == 0.0):
            return V
        x += (gap - d) if d > 0 else 0.05
    return V


def _naive_broad_phase(geo: RobotGeometry, V: np.ndarray, T: np.ndarray) -> float:
    best = np.inf
    for k, s in enumerate(geo.shapes):
        best = min(best, float(point_shape_distance(s, (V - T[k, :3, 3]) @ T[k, :3, :3]).min()))
    return best


def _fcl_whole_mesh(geo: RobotGeometry, V: np.ndarray, F: np.ndarray, T: np.ndarray) -> float:
    m = fcl.BVHModel()
    m.beginModel(len(V), len(F))
    m.addSubModel(V, F)
    m.endModel()
    human = fcl.CollisionObject(m, fcl.Transform())
    req = fcl.DistanceRequest()
    best = np.inf
    for k, obj in enumerate(geo._objects):
        obj.setTransform(fcl.Transform(T[k, :3, :3], T[k, :3, 3]))
        best = min(best, fcl.distance(human, obj, req, fcl.DistanceResult()))
    return best


def bench_dds(seconds: float) -> None:
    from rgbd_human_ssm.tools.graph_env import isolated_ros_env

    isolated_ros_env()
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.executors import SingleThreadedExecutor
    from sensor_msgs.msg import JointState, PointCloud2
    from shape_msgs.msg import Mesh, MeshTriangle
    from std_msgs.msg import Header

    from rgbd_human_ssm.ros.conversions import ns_to_stamp, point_cloud, stamp_to_ns
    from rgbd_human_ssm.ros.qos import JOINT_STATES_QOS, LATCHED_QOS, ROBOT_STATE_QOS

    body = AnnyBody()
    ph = Phenotype()
    V = body.place(body.forward(body.aim_pose(gait_targets(0.7), ph), ph), (1.2, 0.0), np.pi)["vertices"]
    from rgbd_human_ssm.tools.graph_run import console_script

    procs = [
        subprocess.Popen(
            [
                *console_script("robot_twin"),
                "--ros-args",
                "-p",
                f"urdf_path:={ROBOTS['UR5e']}",
                "-p",
                "marker_rate:=0.0",
            ],
            env=dict(os.environ),
            stderr=subprocess.DEVNULL,
        ),
        subprocess.Popen(console_script("separation_monitor"), env=dict(os.environ), stderr=subprocess.DEVNULL),
    ]
    rclpy.init()
    node = rclpy.create_node("bench_ssm_peer")
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    lat: list[float] = []
    sent: set[int] = set()

    def on_status(m: DiagnosticArray) -> None:
        st = stamp_to_ns(m.header.stamp)
        if st in sent:
            lat.append((time.time_ns() - st) * 1e-6)
            sent.discard(st)

    node.create_subscription(DiagnosticArray, "ssm/status", on_status, ROBOT_STATE_QOS)
    pub_js = node.create_publisher(JointState, "joint_states", JOINT_STATES_QOS)
    pub_mesh = node.create_publisher(PointCloud2, "human/mesh", ROBOT_STATE_QOS)
    pub_faces = node.create_publisher(Mesh, "human/faces", LATCHED_QOS)
    pub_faces.publish(Mesh(triangles=[MeshTriangle(vertex_indices=[int(a) for a in f]) for f in body.faces]))
    names = list(load_robot_model(ROBOTS["UR5e"]).actuated_joint_names)
    try:
        deadline = time.monotonic() + 60
        while pub_js.get_subscription_count() == 0 or pub_mesh.get_subscription_count() == 0:
            ex.spin_once(timeout_sec=0.05)
            if time.monotonic() > deadline:
                raise RuntimeError("the nodes did not start")
        t0 = time.monotonic()
        i = 0
        warm = 2.0
        while time.monotonic() - t0 < seconds + warm:
            now = time.time_ns()
            js = JointState(name=names, position=[0.3 * np.sin(i * 0.01)] + [-1.57, 1.57, 0.0, 0.0, 0.0])
            js.header.stamp = ns_to_stamp(now)
            if time.monotonic() - t0 > warm:
                sent.add(now)
            pub_js.publish(js)
            if i % 3 == 0:
                pub_mesh.publish(point_cloud(V, Header(stamp=ns_to_stamp(now), frame_id="world")))
            i += 1
            end = time.monotonic() + 0.01
            while time.monotonic() < end:
                ex.spin_once(timeout_sec=max(0.0, end - time.monotonic()))
        end = time.monotonic() + 1.0
        while time.monotonic() < end:
            ex.spin_once(timeout_sec=0.05)
    finally:
        for p in procs:
            p.send_signal(signal.SIGINT)
        for p in procs:
            p.wait(timeout=15)
        node.destroy_node()
        rclpy.shutdown()
    a = np.asarray(lat)
    n_sent = len(a) + len(sent)
    print(f"over DDS, {seconds:g} s, joint states at 100 Hz, full mesh at 33 Hz: {len(a)} of {n_sent} joint states")
    print("  answered by a status carrying their stamp (others were merged into a newer one by robot_twin)")
    if len(a):
        print(
            f"  latency joint_states -> ssm/status (= ssm/speed_scale): median {np.median(a):.2f} ms, "
            f"p95 {np.percentile(a, 95):.2f} ms, p99 {np.percentile(a, 99):.2f} ms"
        )


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--iters", type=int, default=300)
    ap.add_argument("--dds-seconds", type=float, default=10.0)
    ap.add_argument("--points-only", action="store_true", help="only the points + hidden body case")
    args = ap.parse_args()
    if args.points_only:
        bench_points(args.iters)
        return
    bench_distance(args.iters)
    bench_points(args.iters)
    if args.dds_seconds > 0:
        bench_dds(args.dds_seconds)


if __name__ == "__main__":
    main()
