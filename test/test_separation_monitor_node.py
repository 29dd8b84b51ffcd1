# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""separation_monitor in-process: the distance and scale for a person mesh near the twin, several people in one
mesh (the status names the one acted on), and the fail-safe conditions (no inputs, stale robot state, stale
human data, NaN mesh, malformed person fields) each giving a protective stop."""

from __future__ import annotations

import numpy as np
import pytest
import rclpy
import trimesh
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseArray
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from sensor_msgs.msg import PointCloud2
from shape_msgs.msg import Mesh, MeshTriangle
from std_msgs.msg import Bool, Float64, Header, String
from test_distance import _surface_samples

from rgbd_human_ssm.core.robot_model import load_robot_model
from rgbd_human_ssm.core.robot_twin import RobotTwin
from rgbd_human_ssm.nodes.separation_monitor_node import SeparationMonitorNode
from rgbd_human_ssm.ros.conversions import ns_to_stamp, point_cloud, pose_array
from rgbd_human_ssm.ros.params import ParameterError
from rgbd_human_ssm.ros.qos import LATCHED_QOS, ROBOT_STATE_QOS

from conftest import URDF_DIR, spin_until

URDF = (URDF_DIR / "ur5e.urdf").read_text()


def _person(x: float) -> tuple[np.ndarray, np.ndarray]:
    m = trimesh.creation.capsule(height=1.4, radius=0.2, count=[16, 16])
    m.apply_translation([x, 0.0, 0.9])
    return np.asarray(m.vertices), np.asarray(m.faces)


@pytest.fixture
def graph(rclpy_context):
    nodes = []

    def make(**overrides):
        params = [Parameter(k, value=v) for k, v in {"restart_clear_time": 0.0, "rate": 50.0, **overrides}.items()]
        mon = SeparationMonitorNode(context=rclpy_context, parameter_overrides=params)
        peer = rclpy.create_node("ssm_peer", context=rclpy_context)
        ex = SingleThreadedExecutor(context=rclpy_context)
        ex.add_node(mon)
        ex.add_node(peer)
        nodes.extend([mon, peer])
        got = {"scale": [], "stop": [], "dist": [], "status": []}
        peer.create_subscription(Float64, "ssm/speed_scale", lambda m: got["scale"].append(m.data), ROBOT_STATE_QOS)
        peer.create_subscription(Bool, "ssm/protective_stop", lambda m: got["stop"].append(m.data), ROBOT_STATE_QOS)
        peer.create_subscription(Float64, "ssm/min_distance", lambda m: got["dist"].append(m.data), ROBOT_STATE_QOS)
        peer.create_subscription(DiagnosticArray, "ssm/status", lambda m: got["status"].append(m), ROBOT_STATE_QOS)
        pubs = {
            "desc": peer.create_publisher(String, "robot_description", LATCHED_QOS),
            "poses": peer.create_publisher(PoseArray, "robot/collision_poses", ROBOT_STATE_QOS),
            "mesh": peer.create_publisher(PointCloud2, "human/mesh", ROBOT_STATE_QOS),
            "faces": peer.create_publisher(Mesh, "human/faces", LATCHED_QOS),
        }
        return mon, peer, ex, got, pubs

    yield make
    for n in nodes:
        n.destroy_node()


def _robot_poses(stamp_ns: int) -> PoseArray:
    twin = RobotTwin(load_robot_model(robot_description=URDF))
    st = twin.update([j.name for j in twin.model.actuated_joints], [0.0] * 6, stamp_ns)
    assert st is not None
    return pose_array(st.positions, st.quaternions, Header(stamp=ns_to_stamp(stamp_ns), frame_id="world"))


def _robot_and_faces(mon, ex, pubs, x: float) -> tuple[np.ndarray, np.ndarray]:
    """Publish the robot description and a person's faces (the person ``x`` m out); wait until the monitor has
    both; the person's vertices and faces."""
    pubs["desc"].publish(String(data=URDF))
    V, F = _person(x)
    pubs["faces"].publish(Mesh(triangles=[MeshTriangle(vertex_indices=[int(a) for a in f]) for f in F]))
    assert spin_until(ex, lambda: mon.geometry is not None and mon.faces is not None)
    return V, F


def _status(msg: DiagnosticArray) -> dict[str, str]:
    return {kv.key: kv.value for kv in msg.status[0].values}


@pytest.mark.node
def test_distance_scale_and_stop(graph, rclpy_context):
    mon, peer, ex, got, pubs = graph(camera_expected=True, human_timeout=5.0, robot_timeout=5.0)
    V, F = _robot_and_faces(mon, ex, pubs, 1.5)
    # before any robot state or human data: stopped, with the reason
    assert spin_until(ex, lambda: got["status"] and "no robot state" in _status(got["status"][-1])["reason"])
    assert got["stop"][-1] is True
    t = 1_000_000_000
    pubs["poses"].publish(_robot_poses(t))
    pubs["mesh"].publish(point_cloud(V, Header(stamp=ns_to_stamp(t), frame_id="world")))
    assert spin_until(ex, lambda: mon.mesh is not None and got["status"] and "S_p_m" in _status(got["status"][-1]))
    s = _status(got["status"][-1])
    # the distance against an oracle that shares no code with the node's geometry: the exact point-to-mesh
    # distance (trimesh) of dense samples of each collision shape's surface, placed by the published poses
    # (the same as test_distance's brute force); the sampled minimum is attained, so never below the truth,
    # and at most the sampling spacing above it
    model = load_robot_model(robot_description=URDF)
    person = trimesh.Trimesh(V, F, process=False)
    h = 0.01
    oracle, oracle_link = np.inf, ""
    for sh, p in zip(model.collision_shapes, _robot_poses(t).poses, strict=True):
        o = p.orientation
        R = trimesh.transformations.quaternion_matrix([o.w, o.x, o.y, o.z])
        pts = _surface_samples(sh, h) @ R[:3, :3].T + [p.position.x, p.position.y, p.position.z]
        d = float(trimesh.proximity.closest_point(person, pts)[1].min())
        if d < oracle:
            oracle, oracle_link = d, sh.link
    d_node = float(s["min_distance_m"])
    assert oracle - h <= d_node <= oracle + 1e-4  # (the status prints 0.1 mm)
    assert got["dist"][-1] == pytest.approx(d_node, abs=1e-4)
    assert s["human_speed_mps"] == "1.600"  # no velocity: the ISO 13855 value
    assert s["closest_link"] == oracle_link
    # a person touching the robot: stop at once
    V2, _ = _person(0.25)
    pubs["poses"].publish(_robot_poses(t + 10_000_000))
    pubs["mesh"].publish(point_cloud(V2, Header(stamp=ns_to_stamp(t + 10_000_000), frame_id="world")))
    assert spin_until(ex, lambda: got["stop"] and got["stop"][-1] is True and got["scale"][-1] == 0.0)
    # far away: cleared by the restart rule (restart_clear_time 0) and the scale ramps up
    V3, _ = _person(4.0)
    for i in range(2, 40):
        pubs["poses"].publish(_robot_poses(t + i * 10_000_000))
        pubs["mesh"].publish(point_cloud(V3, Header(stamp=ns_to_stamp(t + i * 10_000_000), frame_id="world")))
        ex.spin_once(timeout_sec=0.02)
    assert spin_until(ex, lambda: got["stop"][-1] is False and got["scale"][-1] > 0.0)


#: two links of a probe robot: a ball (r 0.1 m) and a bar (0.1 x 0.1 x 0.6 m box, long along its z)
PROBE_URDF = """<robot name="probe">
  <link name="ball"><collision><geometry><sphere radius="0.1"/></geometry></collision></link>
  <link name="bar"><collision><geometry><box size="0.1 0.1 0.6"/></geometry></collision></link>
  <joint name="fixed" type="fixed"><parent link="ball"/><child link="bar"/></joint>
</robot>"""


def _probe_poses(stamp_ns: int, ball: list[float], bar: list[float], bar_q: list[float]) -> PoseArray:
    """The probe's shape poses T_world_shape (ball, bar), the bar's orientation a quaternion x, y, z, w."""
    positions = np.array([ball, bar], dtype=float)
    quaternions = np.array([[0.0, 0.0, 0.0, 1.0], bar_q], dtype=float)
    return pose_array(positions, quaternions, Header(stamp=ns_to_stamp(stamp_ns), frame_id="world"))


@pytest.mark.node
def test_min_distance_is_the_closed_form_for_a_probe_robot(graph):
    """The published distance against hand-computed geometry: a box-shaped person (an exact mesh, 12
    triangles) and a robot of a ball and a bar posed at known transforms. Ball to box: the centre's distance
    to the box minus the radius; bar (rotated) to box: two axis-aligned boxes, the norm of the per-axis gaps."""
    mon, peer, ex, got, pubs = graph(camera_expected=True, human_timeout=5.0, robot_timeout=5.0)
    pubs["desc"].publish(String(data=PROBE_URDF))
    box = trimesh.creation.box(extents=[0.4, 0.5, 1.7])  # x 1.3..1.7, y -0.25..0.25, z 0..1.7 once moved
    box.apply_translation([1.5, 0.0, 0.85])
    V, F = np.asarray(box.vertices), np.asarray(box.faces)
    pubs["faces"].publish(Mesh(triangles=[MeshTriangle(vertex_indices=[int(a) for a in f]) for f in F]))
    assert spin_until(ex, lambda: mon.geometry is not None and len(mon.geometry.shapes) == 2 and mon.faces is not None)
    half_turn_x = [np.sin(np.pi / 4), 0.0, 0.0, np.cos(np.pi / 4)]  # 90 deg about x: the bar's z along world y
    cases = [
        # the ball nearest, beside a vertical edge of the box: gaps x 1.3 - 0.5, y 0.9 - 0.25, z 0
        (([0.5, 0.9, 0.85], [-3.0, 0.0, 0.5], [0.0, 0.0, 0.0, 1.0]), np.hypot(0.8, 0.65) - 0.1, "ball"),
        # the bar nearest, off a corner: x 0.85..0.95, y 0.3..0.9 (turned), z 1.95..2.05; gaps 0.35, 0.05, 0.25
        # (unturned, its z 1.7..2.3 would touch the box's top height and give hypot(0.35, 0.3) = 0.461)
        (([-3.0, 0.0, 0.85], [0.9, 0.6, 2.0], half_turn_x), np.sqrt(0.35**2 + 0.05**2 + 0.25**2), "bar"),
        # the bar upright beside the box's face: x 1.8..1.9 against 1.7 (y, z overlap): 0.1
        (([-3.0, 0.0, 0.85], [1.85, 0.1, 1.0], [0.0, 0.0, 0.0, 1.0]), 0.1, "bar"),
    ]
    for i, ((ball, bar, bar_q), want, link) in enumerate(cases):
        st = 1_000_000_000 + i * 10_000_000
        pubs["poses"].publish(_probe_poses(st, ball, bar, bar_q))
        pubs["mesh"].publish(point_cloud(V, Header(stamp=ns_to_stamp(st), frame_id="world")))

        def done(st=st):
            if not got["status"]:
                return False
            s = _status(got["status"][-1])
            return s.get("human_stamp_ns") == str(st) and s.get("robot_stamp_ns") == str(st) and "S_p_m" in s

        assert spin_until(ex, done), _status(got["status"][-1]) if got["status"] else "no status"
        s = _status(got["status"][-1])
        assert float(s["min_distance_m"]) == pytest.approx(want, abs=1e-4), (i, s)  # (printed to 0.1 mm)
        assert got["dist"][-1] == pytest.approx(want, abs=1e-6), i
        assert s["closest_link"] == link, (i, s)


@pytest.mark.node
def test_fail_safe_timeouts_and_bad_mesh(graph):
    mon, peer, ex, got, pubs = graph(camera_expected=True, human_timeout=0.3, robot_timeout=0.2)
    V, F = _robot_and_faces(mon, ex, pubs, 3.0)
    t = 1_000_000_000

    def feed(i: int, mesh: np.ndarray | None = V) -> None:
        pubs["poses"].publish(_robot_poses(t + i * 10_000_000))
        if mesh is not None:
            pubs["mesh"].publish(point_cloud(mesh, Header(stamp=ns_to_stamp(t + i * 10_000_000), frame_id="world")))

    for i in range(10):
        feed(i)
        ex.spin_once(timeout_sec=0.02)
    assert spin_until(ex, lambda: got["stop"] and got["stop"][-1] is False)
    # the robot state stops: stop within robot_timeout (+ one timer period)
    assert spin_until(
        ex, lambda: got["stop"][-1] is True and "robot state" in _status(got["status"][-1])["reason"], timeout=2.0
    )
    # human data stops while the camera is expected
    for i in range(10, 60):
        feed(i, None)
        ex.spin_once(timeout_sec=0.02)
    assert spin_until(ex, lambda: got["stop"][-1] is True and "human data" in _status(got["status"][-1])["reason"])
    # a NaN mesh: dropped, logged, stop with the reason
    bad = V.copy()
    bad[3] = np.nan
    feed(61, bad)
    assert spin_until(ex, lambda: "NaN" in _status(got["status"][-1])["reason"])
    assert got["stop"][-1] is True
    # an empty mesh (no person, camera live) is safe: cleared (restart_clear_time 0)
    for i in range(62, 80):
        pubs["poses"].publish(_robot_poses(t + i * 10_000_000))
        pubs["mesh"].publish(point_cloud(np.zeros((0, 3)), Header(stamp=ns_to_stamp(t + i * 10_000_000))))
        ex.spin_once(timeout_sec=0.02)
    assert spin_until(ex, lambda: got["stop"][-1] is False and got["scale"][-1] > 0)


@pytest.mark.node
def test_parameters_rejected(rclpy_context):
    with pytest.raises(ParameterError, match="body parts"):
        SeparationMonitorNode(
            context=rclpy_context, parameter_overrides=[Parameter("body_part_padding", value=["tail=0.1"])]
        )
    with pytest.raises(ParameterError, match="T_r"):
        SeparationMonitorNode(context=rclpy_context, parameter_overrides=[Parameter("T_r", value=-1.0)])


@pytest.mark.node
def test_more_fail_safe_conditions(graph):
    """A short point cloud, a mesh whose size disagrees with the faces, a robot clock jump, and an exception
    inside the evaluation: each a protective stop with its reason; the node keeps publishing."""
    mon, peer, ex, got, pubs = graph(camera_expected=True, human_timeout=5.0, robot_timeout=5.0)
    V, F = _robot_and_faces(mon, ex, pubs, 3.0)
    t = 5_000_000_000

    def feed(i: int, mesh_msg: PointCloud2 | None = None) -> None:
        st = t + i * 10_000_000
        pubs["poses"].publish(_robot_poses(st))
        pubs["mesh"].publish(mesh_msg or point_cloud(V, Header(stamp=ns_to_stamp(st), frame_id="world")))
        ex.spin_once(timeout_sec=0.02)

    def reason() -> str:
        return _status(got["status"][-1])["reason"] if got["status"] else ""

    for i in range(10):
        feed(i)
    assert spin_until(ex, lambda: got["stop"] and got["stop"][-1] is False)
    short = point_cloud(V, Header(stamp=ns_to_stamp(t + 200_000_000), frame_id="world"))
    short.data = bytes(short.data)[:100]
    feed(20, short)
    assert spin_until(ex, lambda: got["stop"][-1] is True and "human/mesh" in reason())
    feed(21, point_cloud(V[:50], Header(stamp=ns_to_stamp(t + 210_000_000), frame_id="world")))
    assert spin_until(ex, lambda: "faces index" in reason())
    for i in range(22, 30):  # valid again: the restart rule clears it (restart_clear_time 0)
        feed(i)
    assert spin_until(ex, lambda: got["stop"][-1] is False)
    pubs["poses"].publish(_robot_poses(t - 3_000_000_000))  # the robot clock jumps 3 s back (a bag loop)
    assert spin_until(ex, lambda: "clock jump" in reason() and got["stop"][-1] is True)
    for i in range(-290, -280):
        feed(i)
    assert spin_until(ex, lambda: got["stop"][-1] is False)

    def boom(*args, **kwargs):
        raise RuntimeError("injected failure")

    mon.geometry.distance = boom  # an internal error in the evaluation
    n = len(got["status"])
    assert spin_until(ex, lambda: len(got["status"]) > n + 3 and "internal error" in reason())
    assert got["stop"][-1] is True and got["scale"][-1] == 0.0


@pytest.mark.unit
def test_the_node_defaults_are_the_cores_and_the_yamls():
    """The live monitor and ``rgbd-ssm evaluate`` (SSMParams' defaults) run the same S_p: every SSM parameter
    the node declares defaults to SSMParams' value, and config/separation_monitor.yaml ships the same."""
    import dataclasses
    from pathlib import Path

    import yaml

    from rgbd_human_ssm.core.ssm import SSMParams
    from rgbd_human_ssm.nodes.separation_monitor_node import PARAMS

    core = {f.name: f.default for f in dataclasses.fields(SSMParams)}
    node = {p.name: p.default for p in PARAMS if p.name in core}
    assert len(node) >= 15
    assert node == {k: core[k] for k in node}
    cfg = yaml.safe_load((Path(__file__).parents[1] / "config" / "separation_monitor.yaml").read_text())
    shipped = next(iter(cfg.values()))["ros__parameters"]
    assert {k: shipped[k] for k in node if k in shipped} == {k: core[k] for k in node if k in shipped}


@pytest.mark.node
def test_the_mesh_support_field_is_read(graph):
    """``human/mesh``'s ``support`` field (depth_scene.SUPPORT_*): measured vertices give the S_p margin Z_d_seen,
    a support field with values outside the three is ignored (the mesh's Z_d), and no field is no support."""
    from rgbd_human_ssm.core.depth_scene import SUPPORT_SEEN

    mon, peer, ex, got, pubs = graph(camera_expected=True, human_timeout=5.0, robot_timeout=5.0)
    V, F = _robot_and_faces(mon, ex, pubs, 1.5)
    t = 1_000_000_000
    cases = [
        ({"support": np.full(len(V), float(SUPPORT_SEEN))}, mon.ssm.Z_d_seen),
        ({"support": np.full(len(V), 7.0)}, mon.ssm.Z_d),
        ({}, mon.ssm.Z_d),
    ]
    for i, (fields, z_d) in enumerate(cases):
        st = t + i * 10_000_000
        pubs["poses"].publish(_robot_poses(st))
        pubs["mesh"].publish(point_cloud(V, Header(stamp=ns_to_stamp(st), frame_id="world"), fields))

        def done(st=st, z_d=z_d):
            if not got["status"]:
                return False
            s = _status(got["status"][-1])
            return s.get("human_stamp_ns") == str(st) and "Z_d_m" in s and float(s["Z_d_m"]) == pytest.approx(z_d)

        assert spin_until(ex, done), _status(got["status"][-1]) if got["status"] else "no status"


@pytest.mark.node
def test_a_frame_is_reported_once_its_measured_layers_are_in(graph):
    """A camera frame's mesh and measured layers are separate topics, arriving in no fixed order: a status
    names a frame (``human_stamp_ns``) only once its mesh and its layers were all used; a layer that arrives
    after its mesh is acted on at once (not at the next robot state or tick), one that arrives before it is
    held for it (each evaluation uses one frame's mesh and layers), and used without it after LAYER_HOLD_S."""
    mon, peer, ex, got, pubs = graph(camera_expected=True, human_timeout=5.0, robot_timeout=5.0)
    pub_unknown = peer.create_publisher(PointCloud2, "scene/unknown_points", ROBOT_STATE_QOS)
    V, F = _robot_and_faces(mon, ex, pubs, 1.5)
    t1, t2 = 1_000_000_000, 1_066_000_000
    rays = {k: np.full(1, v) for k, v in (("vx", 0.0), ("vy", 0.0), ("vz", -1.0))}

    def unknown(x: float, st: int) -> PointCloud2:
        return point_cloud(np.array([[x, 0.0, 0.9]]), Header(stamp=ns_to_stamp(st), frame_id="world"), rays)

    def last(key: str) -> str | None:
        return _status(got["status"][-1]).get(key) if got["status"] else None

    pubs["poses"].publish(_robot_poses(t2))
    pub_unknown.publish(unknown(1.5, t1))
    pubs["mesh"].publish(point_cloud(V, Header(stamp=ns_to_stamp(t1), frame_id="world")))
    assert spin_until(ex, lambda: last("human_stamp_ns") == str(t1) and "S_p_m" in _status(got["status"][-1]))
    # frame 2's mesh (the person left) before its unknown layer (something near the robot)
    pubs["mesh"].publish(point_cloud(np.zeros((0, 3)), Header(stamp=ns_to_stamp(t2), frame_id="world")))
    assert spin_until(ex, lambda: mon.mesh is not None and mon.mesh.stamp_ns == t2)
    n = len(got["status"])
    assert spin_until(ex, lambda: len(got["status"]) > n)
    assert last("human_stamp_ns") == str(t1)  # the mesh is frame 2's, the layer still frame 1's
    # the layer's callback itself evaluates (no spin: no timer or robot state in between)
    k = mon.evaluations
    mon._on_points(unknown(0.3, t2), "unknown_points")
    assert mon.evaluations == k + 1 and mon.last_out.protective_stop
    assert spin_until(ex, lambda: last("human_stamp_ns") == str(t2))
    assert last("closest_layer") == "unknown_points" and last("protective_stop") == "True"
    # the same layer again (a duplicate): nothing new to act on
    mon._on_points(unknown(0.3, t2), "unknown_points")
    assert mon.evaluations == k + 1
    # frame 3's layer before its mesh: held (the previous frame's layers meanwhile), used with that mesh
    t3, t4 = t2 + 66_000_000, t2 + 132_000_000
    mon._on_points(unknown(1.2, t3), "unknown_points")
    assert mon.evaluations == k + 1 and "unknown_points" in mon.pending and mon.points["unknown_points"].stamp_ns == t2
    mon.evaluate()
    assert mon.points["unknown_points"].stamp_ns == t2  # not yet: held for its mesh
    mon._on_mesh(point_cloud(np.zeros((0, 3)), Header(stamp=ns_to_stamp(t3), frame_id="world")))
    assert not mon.pending and mon.points["unknown_points"].stamp_ns == t3
    assert spin_until(ex, lambda: last("human_stamp_ns") == str(t3))
    # frame 4's layer and no mesh (withheld): used once held for LAYER_HOLD_S (its arrival set back here)
    from rgbd_human_ssm.nodes.separation_monitor_node import LAYER_HOLD_S

    mon._on_points(unknown(1.1, t4), "unknown_points")
    data, rx = mon.pending["unknown_points"]
    mon.evaluate()
    assert mon.points["unknown_points"].stamp_ns == t3
    mon.pending["unknown_points"] = (data, rx - LAYER_HOLD_S)
    mon.evaluate()
    assert not mon.pending and mon.points["unknown_points"].stamp_ns == t4


@pytest.mark.node
@pytest.mark.parametrize("max_rate", [50.0, 0.0])
def test_robot_states_faster_than_max_rate_are_merged_and_the_newest_is_evaluated(graph, max_rate):
    """A 1 kHz robot: fewer evaluations than robot states (those within a period are held), and the newest
    robot state is always evaluated (by the timer, within 1.5 periods), so no robot state is more than that
    behind; human data is evaluated at once regardless. With max_rate 0 every robot state is evaluated."""
    mon, peer, ex, got, pubs = graph(camera_expected=False, robot_timeout=5.0, max_rate=max_rate)
    _robot_and_faces(mon, ex, pubs, 1.5)
    base = 1_000_000_000
    pubs["poses"].publish(_robot_poses(base))
    assert spin_until(ex, lambda: mon.poses is not None and mon.poses[0] == base)
    k0 = mon.evaluations
    n = 60
    for i in range(1, n + 1):
        pubs["poses"].publish(_robot_poses(base + i * 1_000_000))
        assert spin_until(ex, lambda i=i: mon.poses[0] == base + i * 1_000_000)
    newest = str(base + n * 1_000_000)
    assert spin_until(ex, lambda: got["status"] and _status(got["status"][-1])["robot_stamp_ns"] == newest)
    if max_rate > 0:
        assert mon.held_robot_states > 0 and mon.evaluations - k0 < n
    else:
        assert mon.held_robot_states == 0 and mon.evaluations - k0 >= n
    # a new mesh is evaluated at once, whatever the robot rate (it is not held)
    V, _ = _person(1.5)
    k = mon.evaluations
    pubs["mesh"].publish(point_cloud(V, Header(stamp=ns_to_stamp(base + n * 1_000_000), frame_id="world")))
    assert spin_until(ex, lambda: mon.mesh is not None and mon.evaluations > k)


def _people_msg(st: int, people: dict[int, np.ndarray], person: np.ndarray | None = None) -> PointCloud2:
    """One ``human/mesh`` of these people's vertices (by track id, in order), with the ``person`` field."""
    V = np.concatenate(list(people.values()))
    ids = np.repeat(np.array(list(people), float), [len(v) for v in people.values()]) if person is None else person
    return point_cloud(V, Header(stamp=ns_to_stamp(st), frame_id="world"), {"person": ids})


def _velocities_msg(st: int, velocities: dict[int, list[float]]) -> PointCloud2:
    """``human/velocities``: one point per person, x, y, z = its velocity (m/s), ``person`` = its id."""
    V = np.array(list(velocities.values()), float).reshape(-1, 3)
    return point_cloud(
        V, Header(stamp=ns_to_stamp(st), frame_id="world"), {"person": np.array(list(velocities), float)}
    )


@pytest.mark.node
def test_several_people_in_one_mesh_the_status_names_the_one_acted_on(graph):
    """A two-person ``human/mesh`` (the ``person`` field, each block the faces' 8 box vertices) and their
    ``human/velocities``, against the probe robot's ball (r 0.1 m at the origin; the bar far away): the
    distances are closed form (a box face minus the radius). Standing still, the nearer person (4, 1.2 m) acts;
    the other (11) walking up at 2.5 m/s from 1.5 m allows less speed and acts; ``closest_person`` names each."""
    mon, peer, ex, got, pubs = graph(camera_expected=True, human_timeout=5.0, robot_timeout=5.0)
    pub_vel = peer.create_publisher(PointCloud2, "human/velocities", ROBOT_STATE_QOS)
    topics = {s.topic_name for s in mon.subscriptions}
    assert "/human/velocities" in topics and "/human/velocity" not in topics
    pubs["desc"].publish(String(data=PROBE_URDF))
    box = trimesh.creation.box(extents=[0.4, 0.5, 1.7])
    F = np.asarray(box.faces)
    pubs["faces"].publish(Mesh(triangles=[MeshTriangle(vertex_indices=[int(a) for a in f]) for f in F]))
    assert spin_until(ex, lambda: mon.geometry is not None and len(mon.geometry.shapes) == 2 and mon.faces is not None)
    B = np.asarray(box.vertices)  # x, y, z within +-0.2, +-0.25, +-0.85 of the box's centre
    cases = [
        # person 4 at x 1.3..1.7 (1.2 m from the ball), 11 at x -3.2..-2.8 (2.7 m); both still
        ({4: [1.5, 0.0, 0.85], 11: [-3.0, 0.0, 0.85]}, {4: [0.0, 0.0, 0.0], 11: [0.0, 0.0, 0.0]}, "4", 1.2, 0.3),
        # 11 at x -2.0..-1.6 (1.5 m) walking up at 2.5 m/s: S_p 1.42 m against person 4's 0.54 m
        ({4: [1.5, 0.0, 0.85], 11: [-1.8, 0.0, 0.85]}, {4: [0.0, 0.0, 0.0], 11: [2.5, 0.0, 0.0]}, "11", 1.5, 2.5),
    ]
    for i, (where, vel, who, dist, speed) in enumerate(cases):
        st = 1_000_000_000 + i * 1_000_000_000  # (1 s apart: no body part velocity from the jump between them)
        pubs["poses"].publish(_probe_poses(st, [0.0, 0.0, 0.85], [0.0, 6.0, 0.85], [0.0, 0.0, 0.0, 1.0]))
        pub_vel.publish(_velocities_msg(st, vel))  # (published before its mesh, with its stamp)
        assert spin_until(ex, lambda st=st: mon.velocity is not None and mon.velocity[0] == st)
        pubs["mesh"].publish(_people_msg(st, {pid: B + c for pid, c in where.items()}))

        def done(st=st):
            if not got["status"]:
                return False
            s = _status(got["status"][-1])
            return s.get("human_stamp_ns") == str(st) and s.get("robot_stamp_ns") == str(st) and "S_p_m" in s

        assert spin_until(ex, done), _status(got["status"][-1]) if got["status"] else "no status"
        s = _status(got["status"][-1])
        assert s["closest_person"] == who and s["closest_layer"] == "mesh", (i, s)
        assert float(s["min_distance_m"]) == pytest.approx(dist, abs=1e-4), (i, s)
        assert float(s["human_speed_mps"]) == pytest.approx(speed, abs=1e-3), (i, s)
    assert mon.mesh.people == (4, 11) and not mon.input_faults


@pytest.mark.node
def test_malformed_person_fields_stop_with_the_reason(graph):
    """A ``person`` value that is no track id, a person's vertices in two blocks, a block that is not the
    faces' vertex count, a bad ``human/velocities`` and a bad ``person`` in ``human/points``: each dropped, a
    protective stop naming it; valid input clears it (restart_clear_time 0)."""
    mon, peer, ex, got, pubs = graph(camera_expected=True, human_timeout=5.0, robot_timeout=5.0)
    pub_vel = peer.create_publisher(PointCloud2, "human/velocities", ROBOT_STATE_QOS)
    pub_pts = peer.create_publisher(PointCloud2, "human/points", ROBOT_STATE_QOS)
    V, F = _robot_and_faces(mon, ex, pubs, 3.0)
    n = len(V)
    t = 5_000_000_000
    k = [0]

    def reason() -> str:
        return _status(got["status"][-1])["reason"] if got["status"] else ""

    def good() -> None:
        for _ in range(5):
            k[0] += 1
            st = t + k[0] * 10_000_000
            pubs["poses"].publish(_robot_poses(st))
            h = Header(stamp=ns_to_stamp(st), frame_id="world")
            ray = {"vx": [0.0, 0.0], "vy": [0.0, 0.0], "vz": [1.0, 1.0]}
            pub_pts.publish(point_cloud(V[:2] + [0.0, 0.0, 0.01], h, {**ray, "person": np.array([2.0, -1.0])}))
            pub_vel.publish(_velocities_msg(st, {2: [0.0, 0.0, 0.0]}))
            pubs["mesh"].publish(_people_msg(st, {2: V, 5: V + [0.0, 2.0, 0.0]}))
            ex.spin_once(timeout_sec=0.02)
        assert spin_until(ex, lambda: got["stop"] and got["stop"][-1] is False), reason()

    def hdr() -> Header:
        k[0] += 1
        return Header(stamp=ns_to_stamp(t + k[0] * 10_000_000), frame_id="world")

    good()
    two = np.concatenate([V, V + [0.0, 2.0, 0.0], V + [0.0, 4.0, 0.0]])  # (room for a longer block)
    rays = {"vx": np.zeros(1), "vy": np.zeros(1), "vz": np.ones(1)}

    def mesh(*blocks: tuple[float, int]) -> PointCloud2:
        """People's vertices with ``person`` given as (value, count) runs."""
        ids = np.concatenate([np.full(c, v) for v, c in blocks])
        return point_cloud(two[: len(ids)], hdr(), {"person": ids})

    def vels(V: np.ndarray, ids: list[float] | None) -> PointCloud2:
        return point_cloud(V, hdr(), None if ids is None else {"person": np.array(ids)})

    cases = [
        (pubs["mesh"], lambda: mesh((2.0, n), (2.5, n)), "human/mesh: person: "),
        (pubs["mesh"], lambda: mesh((-1.0, n), (5.0, n)), "human/mesh: person: "),
        (pubs["mesh"], lambda: mesh((2.0, n // 2), (5.0, n), (2.0, n - n // 2)), "not one contiguous block"),
        (pubs["mesh"], lambda: mesh((2.0, n), (5.0, n - 1)), f"person 5 has {n - 1} vertices, the faces index {n}"),
        (pubs["mesh"], lambda: mesh((2.0, n + 1), (5.0, n)), f"person 2 has {n + 1} points, the faces index {n}"),
        (pub_vel, lambda: vels(np.zeros((1, 3)), [-1.0]), "human/velocities: person: "),
        (pub_vel, lambda: vels(np.zeros((2, 3)), [2.0, 2.0]), "a person with two velocities"),
        (pub_vel, lambda: vels(np.full((1, 3), np.nan), [2.0]), "human/velocities: NaN"),
        (pub_vel, lambda: vels(np.zeros((1, 3)), None), "human/velocities: the point cloud has no float32 field"),
        (
            pub_pts,
            lambda: point_cloud(np.array([[3.0, 0.0, 0.9]]), hdr(), {**rays, "person": np.array([2.5])}),
            "person_points: person: ",
        ),
    ]
    for pub, make, text in cases:
        pub.publish(make())
        assert spin_until(ex, lambda text=text: text in reason() and got["stop"][-1] is True), (text, reason())
        good()


def _bridge_status(name: str, fault: str) -> DiagnosticArray:
    st = DiagnosticStatus(name=f"{name}: command", level=DiagnosticStatus.ERROR if fault else DiagnosticStatus.OK)
    st.values = [KeyValue(key="command", value="0.0000"), KeyValue(key="fault", value=fault)]
    return DiagnosticArray(status=[st])


@pytest.mark.node
def test_a_controller_bridge_in_fault_stops_and_ssm_status_names_it(graph):
    mon, peer, ex, got, pubs = graph(camera_expected=False, robot_timeout=5.0)
    pub_bridge = peer.create_publisher(DiagnosticArray, "ssm/bridge_status", ROBOT_STATE_QOS)
    _robot_and_faces(mon, ex, pubs, 3.0)
    t = 1_000_000_000

    def feed(i: int) -> None:
        pubs["poses"].publish(_robot_poses(t + i * 10_000_000))
        ex.spin_once(timeout_sec=0.02)

    for i in range(5):
        feed(i)
    assert spin_until(ex, lambda: got["stop"] and got["stop"][-1] is False)
    assert _status(got["status"][-1])["bridge_fault"] == ""
    assert spin_until(ex, lambda: pub_bridge.get_subscription_count() > 0)
    # two bridges (a jtc and a UR one): either in fault is a stop, named with its bridge and why
    n = len(got["status"])
    pub_bridge.publish(_bridge_status("ssm_bridge_ur", ""))
    pub_bridge.publish(_bridge_status("ssm_bridge", "robot at 0.50 of its limits, 0.43 s after a command of 0"))
    assert spin_until(ex, lambda: len(got["status"]) > n and _status(got["status"][-1])["protective_stop"] == "True")
    s = _status(got["status"][-1])
    assert "controller bridge in fault" in s["reason"], s
    assert s["bridge_fault"] == "ssm_bridge: command: robot at 0.50 of its limits, 0.43 s after a command of 0"
    assert got["scale"][-1] == 0.0
    # the other bridge reporting no fault does not clear it; the one in fault reporting none does (then the
    # restart rule: restart_clear_time 0)
    pub_bridge.publish(_bridge_status("ssm_bridge_ur", ""))
    for i in range(5, 15):
        feed(i)
    assert got["stop"][-1] is True and "controller bridge" in _status(got["status"][-1])["reason"]
    pub_bridge.publish(_bridge_status("ssm_bridge", ""))
    for i in range(15, 30):
        feed(i)
    assert spin_until(ex, lambda: _status(got["status"][-1])["protective_stop"] == "False")
    assert _status(got["status"][-1])["bridge_fault"] == ""
    # a bridge that leaves while in fault is forgotten (its controller's last command was the fault's 0)
    pub_bridge.publish(_bridge_status("ssm_bridge", "set_speed_slider: no response within 0.5 s"))
    assert spin_until(ex, lambda: "no response" in _status(got["status"][-1])["bridge_fault"])
    peer.destroy_publisher(pub_bridge)
    i = 30

    def cleared() -> bool:
        nonlocal i
        i += 1
        feed(i)
        s = _status(got["status"][-1])
        return s["protective_stop"] == "False" and s["bridge_fault"] == ""

    assert spin_until(ex, cleared, timeout=10.0), _status(got["status"][-1])


@pytest.mark.node
def test_bridge_status_topic_empty_ignores_the_bridges(graph):
    mon, peer, ex, got, pubs = graph(camera_expected=False, robot_timeout=5.0, bridge_status_topic="")
    pub_bridge = peer.create_publisher(DiagnosticArray, "ssm/bridge_status", ROBOT_STATE_QOS)
    _robot_and_faces(mon, ex, pubs, 3.0)
    for i in range(5):
        pubs["poses"].publish(_robot_poses(1_000_000_000 + i * 10_000_000))
        ex.spin_once(timeout_sec=0.02)
    assert spin_until(ex, lambda: got["stop"] and got["stop"][-1] is False)
    pub_bridge.publish(_bridge_status("ssm_bridge", "robot did not slow down"))
    for i in range(5, 15):
        pubs["poses"].publish(_robot_poses(1_000_000_000 + i * 10_000_000))
        ex.spin_once(timeout_sec=0.02)
    assert got["stop"][-1] is False and pub_bridge.get_subscription_count() == 0
