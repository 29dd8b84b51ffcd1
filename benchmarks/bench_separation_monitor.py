# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Cost of one separation evaluation with the full human mesh, and the graph's latency.

    python benchmarks/bench_separation_monitor.py [--iters 300] [--dds-seconds 10] [--results separation_monitor]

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
4. The broad phase's numba compile (``compile_kernels()``, what the node runs at its start) in fresh
   processes: with an empty numba cache (the first start on a machine) and from the cache, s.
5. One person against two (``--people-only`` runs this part alone): ``SeparationEvaluator.evaluate`` with the
   full Anny mesh and 1,500 measured points a person, one person 0.5 m from the UR5e (no ``person`` field, as
   before), the second person alone (the body turned 180 degrees about the robot's base, ~1.8 m away), and both
   in one mesh (``person`` fields, a velocity each, the points split between them), the robot sweeping slowly;
   median / p95 ms per evaluation: every distance exact (``distance_reuse_tolerance`` 0), and as the node runs
   (0.05 m reuse, a new mesh and points every third evaluation: 100 Hz robot, 33 Hz camera); beside the wall
   clock, the thread's CPU time (what is left when other processes share the machine).
6. With --dds-seconds > 0: robot_twin and separation_monitor as processes; joint states at 100 Hz stamped
   with the wall clock, a person mesh at 33 Hz; latency from a joint state's stamp to the ``ssm/status``
   carrying that stamp (published right after ``ssm/speed_scale`` by the same call), median / p95 / p99.

With --results NAME the figures go to ``benchmarks/results/NAME.json`` (with the machine, date and commit;
``readme_tables.py`` renders the README's table from it); --results-out PATH writes them to PATH instead.
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from results import add_results_arguments, write_requested
from timing import figure, measure, summary

if TYPE_CHECKING:  # (imported where used: readme_tables imports this module for format_table)
    from rgbd_human_ssm.core.body_model import AnnyBody
    from rgbd_human_ssm.core.distance import RobotGeometry

REPO = Path(__file__).resolve().parents[1]
ROBOTS = {"UR5e": REPO / "urdf" / "ur5e.urdf", "Indy RP2": REPO / "urdf" / "indy_rp2.urdf"}
GAPS_M = (0.05, 0.2, 0.5, 1.0, 2.0)
POINTS_GAPS_M = (0.2, 0.5, 1.0)
POINTS_COUNTS = (1000, 3000, 6000)
DDS_JOINT_RATE_HZ = 100.0
DDS_MESH_EVERY = 3  # a mesh with every third joint state: 33 Hz


def _fmt(s: dict[str, float], ratio: float | None = None) -> str:
    r = f"{ratio:8.3f}x" if ratio is not None else " " * 9
    return f"{s['median_ms']:9.2f} {s['p95_ms']:9.2f} {r}"


def _walking_body() -> tuple[AnnyBody, dict[str, Any]]:
    """The Anny body and its mesh in a walking pose."""
    from rgbd_human_ssm.core.body_model import AnnyBody, Phenotype
    from rgbd_human_ssm.simulation.synth import gait_targets

    body = AnnyBody()
    ph = Phenotype()
    return body, body.forward(body.aim_pose(gait_targets(0.7), ph), ph)


def _robot(urdf: Path) -> tuple[RobotGeometry, np.ndarray]:
    """A robot's collision geometry and its shapes' poses with every joint at 0."""
    from rgbd_human_ssm.core.distance import RobotGeometry
    from rgbd_human_ssm.core.kinematics import RobotKinematics
    from rgbd_human_ssm.core.robot_model import load_robot_model

    model = load_robot_model(urdf)
    kin = RobotKinematics(model)
    T = np.asarray(kin.shape_transforms(np.zeros(len(model.actuated_joint_names)))).reshape(-1, 4, 4)
    return RobotGeometry(model.collision_shapes), T


def bench_distance(iters: int) -> dict[str, Any]:
    """Per robot and separation: our distance (median / p95 ms), the naive broad phase of the same run and
    the ratio of the medians; at 0.5 m the fcl BVH of the whole mesh; and the SSM rule alone."""
    from rgbd_human_ssm.core.ssm import SSMMonitor

    body, posed = _walking_body()
    F = body.faces
    naive_iters, fcl_iters = max(20, iters // 5), 5
    out: dict[str, Any] = {
        "iters": iters, "naive_iters": naive_iters, "fcl_iters": fcl_iters,
        "mesh": {"vertices": len(posed["vertices"]), "triangles": len(F)}, "robots": {},
    }  # fmt: skip
    for name, urdf in ROBOTS.items():
        geo, T = _robot(urdf)
        robot: dict[str, Any] = {"shapes": len(geo.shapes), "gaps": {}}
        # the nearest point of the robot to the body's axis decides the offsets below
        for gap in GAPS_M:
            V = _placed(body, posed, geo, T, gap)
            naive = measure(lambda V=V, geo=geo, T=T: _naive_broad_phase(geo, V, T), naive_iters, warmup=3)
            ours = measure(lambda V=V, geo=geo, T=T: geo.distance(V, F, T), iters, warmup=5)
            robot["gaps"][f"{gap:g}"] = {
                "gap_m": gap, "distance_m": float(geo.distance(V, F, T).distance), **summary(ours),
                "naive": summary(naive), "vs_naive": float(np.median(ours) / np.median(naive)),
            }  # fmt: skip
            if gap == 0.5:
                robot["fcl_whole_mesh_0.5_m"] = summary(
                    measure(lambda V=V, geo=geo, T=T: _fcl_whole_mesh(geo, V, F, T), fcl_iters, warmup=1)
                )
        out["robots"][name] = robot
    mon = SSMMonitor()
    t = [0.0]

    def ssm_step() -> None:
        t[0] += 0.01
        mon.step(t[0], distance=1.2, v_h_toward=0.8, v_r_toward=0.3, age=0.02)

    out["ssm_rule"] = summary(measure(ssm_step, iters))
    return out


def print_distance(res: dict[str, Any]) -> None:
    m = res["mesh"]
    print(f"exact distance, full Anny mesh ({m['vertices']} vertices, {m['triangles']} triangles), ms")
    print(f"  {'robot / person from the base':<34} {'median':>9} {'p95':>9} {'vs naive':>9}")
    for name, robot in res["robots"].items():
        for g in robot["gaps"].values():
            label = f"{name}, {g['gap_m']:g} m (d = {g['distance_m']:.3f} m)"
            print(f"  {label:<34} {_fmt(g, g['vs_naive'])}")
            if g["gap_m"] == 0.5:
                print(f"  {'  naive broad phase alone':<34} {_fmt(g['naive'])}")
                print(f"  {'  fcl BVH of the whole mesh + query':<34} {_fmt(robot['fcl_whole_mesh_0.5_m'])}")
    print(f"  {'SSM rule alone (S_p, solve, states)':<34} {_fmt(res['ssm_rule'])}")


def bench_points(iters: int, extent: float = 0.3) -> dict[str, Any]:
    """Measured points (the person's camera-facing vertices) with a segment of ``extent`` behind each."""
    import trimesh

    from rgbd_human_ssm.core.distance import compile_kernels

    compile_kernels()
    body, posed = _walking_body()
    rng = np.random.default_rng(0)
    runs = []
    for name, urdf in ROBOTS.items():
        geo, T = _robot(urdf)
        for gap in POINTS_GAPS_M:
            V = _placed(body, posed, geo, T, gap)
            centre = V.mean(axis=0)
            cam = np.array([centre[0] + 1.8, centre[1] - 1.7, 1.6])  # behind and beside the person
            normals = trimesh.Trimesh(V, body.faces, process=False).vertex_normals
            visible = np.flatnonzero(np.einsum("ij,ij->i", normals, cam - V) > 0)
            for n in POINTS_COUNTS:
                P = V[rng.choice(visible, n, replace=n > len(visible))]
                rays = P - cam
                call = lambda P=P, rays=rays, geo=geo, T=T: geo.points_distance(P, T, rays=rays, extent=extent)  # noqa: E731
                ours = measure(call, iters, warmup=5)
                r, r0 = call(), geo.points_distance(P, T)
                runs.append({
                    "robot": name, "gap_m": gap, "points": n, **summary(ours),
                    "distance_points_m": float(r0.distance), "distance_with_body_m": float(r.distance),
                    "bound_m": float(r.bound),
                })  # fmt: skip
    return {"iters": iters, "extent_m": extent, "runs": runs}


def print_points(res: dict[str, Any]) -> None:
    print(f"exact distance, points + the hidden body ({res['extent_m']:g} m along each camera ray), ms")
    print(f"  {'robot / person from the base / points':<40} {'median':>9} {'p95':>9}   d points / + body / bound")
    for r in res["runs"]:
        label = f"{r['robot']}, {r['gap_m']:g} m, {r['points']} points"
        print(
            f"  {label:<40} {_fmt(r)}  {r['distance_points_m']:.3f} / {r['distance_with_body_m']:.3f} / "
            f"{r['bound_m']:.0e}"
        )


_COMPILE = (
    "import time\nfrom rgbd_human_ssm.core.distance import compile_kernels\n"
    "t = time.perf_counter()\ncompile_kernels()\nprint(time.perf_counter() - t)"
)


def bench_compile(runs: int = 3) -> dict[str, Any]:
    """``compile_kernels()`` in a fresh process: with an empty numba cache (a new one each run: the first
    start on a machine) and from a cache it filled; s, the median and the slowest of ``runs``."""
    import numba

    def once(cache: str) -> float:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        p = subprocess.run([sys.executable, "-c", _COMPILE], env=env, capture_output=True, text=True, check=True)
        return float(p.stdout.split()[-1])

    first, cached = [], []
    for _ in range(runs):
        with tempfile.TemporaryDirectory(prefix="numba-cache-") as cache:
            first.append(once(cache))
            cached.append(once(cache))
    return {
        "numba": numba.__version__, "runs": runs,
        "first_median_s": float(np.median(first)), "first_max_s": max(first), "first_s": first,
        "cached_median_s": float(np.median(cached)), "cached_max_s": max(cached), "cached_s": cached,
    }  # fmt: skip


def print_compile(res: dict[str, Any]) -> None:
    print(
        f"compile_kernels() in a fresh process (numba {res['numba']}, {res['runs']} runs): empty cache median "
        f"{res['first_median_s']:.2f} s (max {res['first_max_s']:.2f}), from the cache median "
        f"{res['cached_median_s']:.2f} s (max {res['cached_max_s']:.2f})"
    )


PEOPLE_EVALS = 3  # evaluations per camera frame in the node-like case (100 Hz robot, 33 Hz camera)


def bench_people(iters: int) -> dict[str, Any]:
    """``SeparationEvaluator.evaluate`` for one and two people (module docstring, 5.), ms per evaluation."""
    from rgbd_human_ssm.core.distance import compile_kernels
    from rgbd_human_ssm.core.kinematics import RobotKinematics
    from rgbd_human_ssm.core.robot_model import load_robot_model
    from rgbd_human_ssm.core.separation import HumanMesh, MeshFaces, PointLayer, SeparationEvaluator
    from rgbd_human_ssm.core.ssm import SSMMonitor, SSMParams

    compile_kernels()
    body, posed = _walking_body()
    model = load_robot_model(ROBOTS["UR5e"])
    kin = RobotKinematics(model)
    geo, T0 = _robot(ROBOTS["UR5e"])
    near = _placed(body, posed, geo, T0, 0.5)
    far = _placed(body, posed, geo, T0, 1.0) * [-1.0, -1.0, 1.0]  # turned about the base: the robot's other side
    parts = body.part_of_vertex.astype(np.float64)
    faces = MeshFaces(body.faces)
    n_joints = len(model.actuated_joint_names)
    # the robot's poses of a slow sweep (0.3 rad/s on the base at 100 Hz), computed up front
    n_states = iters + 20
    q = np.zeros((n_states, n_joints))
    q[:, 0] = 0.003 * np.arange(n_states)
    Ts = np.asarray(kin.shape_transforms(q)).reshape(n_states, -1, 4, 4)
    rng = np.random.default_rng(1)

    def points_of(V: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
        P = V[rng.choice(len(V), n, replace=False)]
        rays = P - [P[:, 0].mean() + 2.0, P[:, 1].mean(), 1.6]
        return P, rays / np.linalg.norm(rays, axis=1, keepdims=True)

    v_near, v_far = np.array([0.033, 0.0, 0.0]), np.array([0.033, 0.2, 0.0])  # m/s (the near one's: its drift)
    people = {"1": [(near, v_near)], "the second alone": [(far, v_far)], "2": [(near, v_near), (far, v_far)]}
    out: dict[str, Any] = {"iters": iters, "evals_per_frame": PEOPLE_EVALS, "vertices": len(near), "cases": {}}
    for reuse in (0.0, 0.05):
        for n_people, bodies in people.items():
            Vs = [V for V, _ in bodies]
            ev = SeparationEvaluator(
                model.collision_shapes, SSMMonitor(SSMParams(), latched=False), part_padding={"hand_left": 0.05},
                reuse_tolerance=reuse,
            )  # fmt: skip
            clouds = [points_of(V, 1500) for V in Vs]
            frames: list[tuple[HumanMesh, dict[str, PointLayer], tuple[int, Any]]] = []
            for f in range(n_states // PEOPLE_EVALS + 1):  # the camera frames, built like the node does per message
                st = 10**9 + f * 30_000_000
                drift = np.array([0.001 * f, 0.0, 0.0])
                V = np.concatenate([V + drift for V in Vs])
                P = np.concatenate([c[0] + drift for c in clouds])
                R = np.concatenate([c[1] for c in clouds])
                if len(Vs) == 1:  # as before the people: no person fields, one (3,) velocity
                    mesh, who, vel = HumanMesh(st, V, parts), None, (st, bodies[0][1])
                else:
                    ids = np.repeat([4.0, 9.0], len(near))
                    mesh = HumanMesh(st, V, np.tile(parts, 2), person=ids)
                    who = np.repeat([4.0, 9.0], [len(clouds[0][0]), len(clouds[1][0])])
                    vel = (st, {4: v_near, 9: v_far})
                frames.append((mesh, {"person_points": PointLayer(st, P, R, who)}, vel))

            def once(ev=ev, frames=frames, k=[0], reuse=reuse) -> None:  # noqa: B006 (the call counter)
                i = k[0]
                k[0] += 1
                mesh, pts, vel = frames[min(i // PEOPLE_EVALS, len(frames) - 1)] if reuse else frames[0]
                st = 10**9 + i * 10_000_000  # the robot at 100 Hz (exact: one frame, growing older)
                prev = (st - 10_000_000, Ts[(i - 1) % n_states]) if i else None
                ev.evaluate(st * 1e-9, (st, Ts[i % n_states]), prev, mesh, faces, vel, points=pts)

            for _ in range(20):  # warm-up
                once()
            wall, cpu = np.empty(iters), np.empty(iters)  # s a call: wall clock, and this thread's CPU time
            for j in range(iters):  # (the CPU time leaves out the time other processes of a shared machine took)
                t0, c0 = time.perf_counter(), time.thread_time()
                once()
                wall[j], cpu[j] = time.perf_counter() - t0, time.thread_time() - c0
            d = ev.evaluate(1.0, (10**9, T0), None, frames[0][0], faces, frames[0][2], points=frames[0][1])
            out["cases"][f"{n_people}_reuse_{reuse:g}"] = {
                "people": n_people, "reuse_tolerance_m": reuse, **summary(wall), "cpu": summary(cpu),
                "person_distance_m": {str(k_): v for k_, v in d.detail["person_distance_m"].items()},
            }  # fmt: skip
    return out


def print_people(res: dict[str, Any]) -> None:
    print(f"SeparationEvaluator.evaluate, full Anny mesh ({res['vertices']} vertices a person), UR5e, ms")
    print(f"  {'people, distance reuse':<52} {'median':>9} {'p95':>9}   CPU median / p95   person distances (m)")
    for c in res["cases"].values():
        how = "exact" if c["reuse_tolerance_m"] == 0 else f"reuse {c['reuse_tolerance_m']:g} m, new data every 3rd"
        who = {"1": "1 person", "2": "2 people"}.get(c["people"], c["people"])
        label = f"{who}, {how}"
        dist = ", ".join(f"{k}: {v:.3f}" for k, v in c["person_distance_m"].items())
        print(f"  {label:<52} {_fmt(c)}  {c['cpu']['median_ms']:6.2f} / {c['cpu']['p95_ms']:6.2f}   {dist}")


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
    from rgbd_human_ssm.core.distance import point_shape_distance

    best = np.inf
    for k, s in enumerate(geo.shapes):
        best = min(best, float(point_shape_distance(s, (V - T[k, :3, 3]) @ T[k, :3, :3]).min()))
    return best


def _fcl_whole_mesh(geo: RobotGeometry, V: np.ndarray, F: np.ndarray, T: np.ndarray) -> float:
    import fcl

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


def bench_dds(seconds: float, domain_id: int | None = None) -> dict[str, Any]:
    """robot_twin and separation_monitor as processes: joint states sent, answered by a status carrying
    their stamp, and the latency of those (ms)."""
    from rgbd_human_ssm.tools.graph_env import isolated_ros_env

    isolated_ros_env(domain_id)
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.executors import SingleThreadedExecutor
    from sensor_msgs.msg import JointState, PointCloud2
    from shape_msgs.msg import Mesh, MeshTriangle
    from std_msgs.msg import Header

    from rgbd_human_ssm.core.robot_model import load_robot_model
    from rgbd_human_ssm.ros.conversions import ns_to_stamp, point_cloud, stamp_to_ns
    from rgbd_human_ssm.ros.qos import JOINT_STATES_QOS, LATCHED_QOS, ROBOT_STATE_QOS
    from rgbd_human_ssm.tools.graph_run import console_script

    body, posed = _walking_body()
    V = body.place(posed, (1.2, 0.0), np.pi)["vertices"]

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
    period = 1.0 / DDS_JOINT_RATE_HZ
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
            if i % DDS_MESH_EVERY == 0:
                pub_mesh.publish(point_cloud(V, Header(stamp=ns_to_stamp(now), frame_id="world")))
            i += 1
            end = time.monotonic() + period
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
    out: dict[str, Any] = {
        "seconds": seconds, "joint_rate_hz": DDS_JOINT_RATE_HZ, "mesh_rate_hz": DDS_JOINT_RATE_HZ / DDS_MESH_EVERY,
        "joint_states_sent": len(a) + len(sent), "answered": len(a),
    }  # fmt: skip
    if len(a):
        pct = (("median", 50), ("p95", 95), ("p99", 99))
        out["latency_ms"] = {f"{k}_ms": float(np.percentile(a, p)) for k, p in pct}
    return out


def print_dds(res: dict[str, Any]) -> None:
    print(
        f"over DDS, {res['seconds']:g} s, joint states at {res['joint_rate_hz']:g} Hz, full mesh at "
        f"{res['mesh_rate_hz']:.0f} Hz: {res['answered']} of {res['joint_states_sent']} joint states"
    )
    print("  answered by a status carrying their stamp (others were merged into a newer one by robot_twin)")
    if "latency_ms" in res:
        lat = res["latency_ms"]
        print(
            f"  latency joint_states -> ssm/status (= ssm/speed_scale): median {lat['median_ms']:.2f} ms, "
            f"p95 {lat['p95_ms']:.2f} ms, p99 {lat['p99_ms']:.2f} ms"
        )


def _mp(s: dict[str, float], unit: str = "ms") -> str:
    """``median / p95`` of a ``timing.summary``."""
    return f"{figure(s[f'median_{unit}'])} / {figure(s[f'p95_{unit}'])}"


def format_table(doc: dict[str, Any], provenance_line: str) -> str:
    """The README's tables from ``results/separation_monitor.json`` (``--results separation_monitor``): the
    mesh distance per robot and separation beside the naive broad phase of the same run, the points layer, and
    the fcl baseline, the SSM rule, the numba compile and the DDS latency."""
    res = doc["results"]
    dist, pts = res["distance"], res["points"]
    robots = dist["robots"]
    gaps = [g["gap_m"] for g in next(iter(robots.values()))["gaps"].values()]
    head = ["0 (contact)" if g <= 0.05 else f"{g:g} m" for g in gaps]
    lines = [
        "| robot, separation: ms median / p95 | " + " | ".join(head) + " |",
        "|---|" + "---|" * len(gaps),
    ]

    def cell(g: dict[str, Any]) -> str:
        nominal = 0.0 if g["gap_m"] <= 0.05 else g["gap_m"]  # (the contact case is placed at d = 0 if it can be)
        off = f" ({g['distance_m']:.2f} m)" if abs(g["distance_m"] - nominal) > 0.01 else ""
        return _mp(g) + off

    for name, r in robots.items():
        lines.append(f"| {name} ({r['shapes']} shapes) | " + " | ".join(cell(g) for g in r["gaps"].values()) + " |")
    for name, r in robots.items():
        lines.append(
            f"| {name}: the naive broad phase, every vertex against every shape in numpy (ours ÷ it) | "
            + " | ".join(f"{_mp(g['naive'])} ({g['vs_naive']:.2f}×)" for g in r["gaps"].values())
            + " |"
        )
    counts = sorted({r["points"] for r in pts["runs"]})
    lines += [
        "",
        f"| measured points, {pts['extent_m']:g} m hidden behind each: robot, separation | "
        + " | ".join(f"{n:,} points" for n in counts)
        + " |",
        "|---|" + "---|" * len(counts),
    ]
    by: dict[tuple[str, float], dict[int, dict[str, Any]]] = {}
    for r in pts["runs"]:
        by.setdefault((r["robot"], r["gap_m"]), {})[r["points"]] = r
    for (robot, gap), row in by.items():
        lines.append(f"| {robot}, {gap:g} m | " + " | ".join(_mp(row[n]) if n in row else "–" for n in counts) + " |")
    lines += ["", "| figure | value |", "|---|---|"]
    fcl_rows = [(n, r["fcl_whole_mesh_0.5_m"]) for n, r in robots.items() if "fcl_whole_mesh_0.5_m" in r]
    if fcl_rows:
        lines.append(
            "| a python-fcl BVH of the whole mesh built per frame, plus its query, at 0.5 m, median / p95: "
            + " / ".join(n for n, _ in fcl_rows)
            + " | "
            + "; ".join(f"{_mp(s)} ms" for _, s in fcl_rows)
            + " |"
        )
    lines.append(f"| the SSM rule alone (S_p, solve, states), median / p95 | {_mp(dist['ssm_rule'])} ms |")
    c = res.get("compile")
    if c:
        lines.append(
            f"| `compile_kernels()` (numba {c['numba']}) in a fresh process: an empty cache (a node's first start on "
            f"a machine) / from the cache, median (slowest) of {c['runs']} | {c['first_median_s']:.1f} "
            f"({c['first_max_s']:.1f}) / {c['cached_median_s']:.2f} ({c['cached_max_s']:.2f}) s |"
        )
    d = res.get("dds")
    if d:
        lat = d.get("latency_ms")
        lines.append(
            f"| over DDS, `robot_twin` and `separation_monitor` as processes (joint states at {d['joint_rate_hz']:g} "
            f"Hz, the full mesh at {d['mesh_rate_hz']:.0f} Hz, {d['seconds']:g} s): joint state → `ssm/status` "
            f"carrying its stamp, median / p95 / p99 | "
            + (f"{figure(lat['median_ms'])} / {figure(lat['p95_ms'])} / {figure(lat['p99_ms'])} ms" if lat else "–")
            + f"; {d['answered']:,} of {d['joint_states_sent']:,} joint states answered |"
        )
    m = dist["mesh"]
    lines += [
        "",
        f"Measured {provenance_line}: the full Anny mesh ({m['vertices']:,} vertices, {m['triangles']:,} "
        f"triangles) in a walking pose, every robot joint at 0; {dist['iters']} calls per figure (the naive broad "
        f"phase {dist['naive_iters']}, fcl {dist['fcl_iters']}) (`{doc['command']}`).",
    ]
    return "\n".join(lines)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--iters", type=int, default=300)
    ap.add_argument("--dds-seconds", type=float, default=10.0)
    ap.add_argument("--compile-runs", type=int, default=3, help="fresh processes per numba compile figure (0: skip)")
    ap.add_argument("--domain-id", type=int, default=None, help="ROS domain of the DDS run (default: a random one)")
    ap.add_argument("--points-only", action="store_true", help="only the points + hidden body case")
    ap.add_argument("--people-only", action="store_true", help="only the one person against two people case")
    add_results_arguments(ap)
    args = ap.parse_args()
    if args.points_only or args.people_only:
        if args.results or args.results_out:
            ap.error("--points-only / --people-only measure a part of the figures: no results file")
        if args.points_only:
            print_points(bench_points(args.iters))
        if args.people_only:
            print_people(bench_people(args.iters))
        return 0
    res: dict[str, Any] = {}
    res["distance"] = bench_distance(args.iters)
    print_distance(res["distance"])
    res["points"] = bench_points(args.iters)
    print_points(res["points"])
    res["people"] = bench_people(args.iters)
    print_people(res["people"])
    if args.compile_runs > 0:
        res["compile"] = bench_compile(args.compile_runs)
        print_compile(res["compile"])
    if args.dds_seconds > 0:
        res["dds"] = bench_dds(args.dds_seconds, args.domain_id)
        print_dds(res["dds"])
    write_requested(args, "separation_monitor", res)
    return 0


if __name__ == "__main__":
    sys.exit(main())
