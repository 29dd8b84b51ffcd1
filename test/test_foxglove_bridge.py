# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""The Foxglove bridge: the ROS-free scene (core/foxglove_scene.py) on analytic inputs, decoded with the
Foxglove SDK's own schemas; the bridge node in-process with a real WebSocket client speaking the Foxglove
protocol (serverInfo, advertise, subscribe, binary messageData frames) that receives the scene; and
``rgbd-ssm run --foxglove`` as a process. The SDK (``foxglove-sdk``, an optional runtime package) and
``websockets`` are installed by ``make setup``: a test fails, not skips, without them."""

from __future__ import annotations

import base64
import contextlib
import importlib
import json
import math
import os
import re
import signal
import socket
import struct
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np
import pytest
import yaml

from rgbd_human_ssm.core import foxglove_scene as sx
from rgbd_human_ssm.core.robot_model import CollisionShape
from rgbd_human_ssm.core.transforms import quat_xyzw_to_matrix

from conftest import REPO, URDF_DIR

SUBPROTOCOL = "foxglove.sdk.v1"
Q_90_Z = [0.0, 0.0, math.sqrt(0.5), math.sqrt(0.5)]  # 90 deg about z
Q_90_X = [math.sqrt(0.5), 0.0, 0.0, math.sqrt(0.5)]  # 90 deg about x: z -> -y


def _shape(kind: str, **kw: Any) -> CollisionShape:
    return CollisionShape(index=kw.pop("index", 0), link="l", name=kind, kind=kind, origin=np.eye(4), **kw)


def _decoder(schema_name: str, descriptor_set: bytes) -> Any:
    """The protobuf message class of a Foxglove schema from its FileDescriptorSet (what the SDK advertises)."""
    from google.protobuf import descriptor_pb2, descriptor_pool, message_factory

    pool = descriptor_pool.DescriptorPool()
    for f in descriptor_pb2.FileDescriptorSet.FromString(descriptor_set).file:
        pool.Add(f)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(schema_name))


def _scene_update_class() -> Any:
    fxm = importlib.import_module("foxglove.messages")
    return _decoder("foxglove.SceneUpdate", fxm.SceneUpdate.get_schema().data)


# ----------------------------------------------------------------------------------- the ROS-free scene


@pytest.mark.unit
def test_a_box_is_a_cube_at_its_pose():
    [p] = sx.robot_primitives([_shape("box", size=np.array([0.1, 0.2, 0.3]))], [[1.0, 2.0, 3.0]], [Q_90_Z])
    assert p.kind == "cube" and p.shape_index == 0
    np.testing.assert_allclose(p.size, [0.1, 0.2, 0.3])
    np.testing.assert_allclose(p.position, [1.0, 2.0, 3.0])
    np.testing.assert_allclose(p.orientation, Q_90_Z)


@pytest.mark.unit
def test_cylinder_sphere_and_capsule_sizes_and_caps():
    shapes = [
        _shape("cylinder", index=0, radius=0.05, length=0.4),
        _shape("sphere", index=1, radius=0.1),
        _shape("capsule", index=2, radius=0.05, length=0.4),
    ]
    P = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 1.0]]
    prims = sx.robot_primitives(shapes, P, [Q_90_X] * 3)
    assert [(r.kind, r.shape_index) for r in prims] == [
        ("cylinder", 0), ("sphere", 1), ("cylinder", 2), ("sphere", 2), ("sphere", 2)
    ]  # fmt: skip
    np.testing.assert_allclose(prims[0].size, [0.1, 0.1, 0.4])  # 2r, 2r, length: along its z axis
    np.testing.assert_allclose(prims[1].size, [0.2, 0.2, 0.2])
    np.testing.assert_allclose(prims[2].size, [0.1, 0.1, 0.4])
    # the caps at the ends of the cylindrical part: its z axis, turned 90 deg about x, is -y
    np.testing.assert_allclose(quat_xyzw_to_matrix(Q_90_X)[:, 2], [0.0, -1.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(prims[3].position, [0.0, 0.8, 1.0], atol=1e-12)
    np.testing.assert_allclose(prims[4].position, [0.0, 1.2, 1.0], atol=1e-12)
    np.testing.assert_allclose(prims[3].size, [0.1, 0.1, 0.1])


@pytest.mark.unit
def test_a_mesh_shape_is_a_triangle_list_and_the_pose_count_is_checked():
    V, F = np.eye(3), np.array([[0, 1, 2]])
    [p] = sx.robot_primitives([_shape("mesh", vertices=V, faces=F)], [[0.0, 0.0, 1.0]], [[0.0, 0.0, 0.0, 1.0]])
    assert p.kind == "triangles" and p.vertices is V and p.faces is F
    with pytest.raises(ValueError, match="for 1 collision shapes"):
        sx.robot_primitives([_shape("sphere", radius=0.1)], np.zeros((2, 3)), np.tile([0, 0, 0, 1.0], (2, 1)))
    with pytest.raises(ValueError, match="not finite"):
        sx.robot_primitives([_shape("sphere", radius=0.1)], [[math.nan, 0, 0]], [[0, 0, 0, 1.0]])


@pytest.mark.unit
def test_support_values_are_depth_scenes():
    from rgbd_human_ssm.core import depth_scene

    assert (sx.SUPPORT_HIDDEN, sx.SUPPORT_SEEN, sx.SUPPORT_FREE) == (
        depth_scene.SUPPORT_HIDDEN, depth_scene.SUPPORT_SEEN, depth_scene.SUPPORT_FREE,
    )  # fmt: skip


@pytest.mark.unit
def test_vertex_colors_follow_support():
    c = sx.mesh_vertex_colors(4, [1.0, 0.0, 2.0, 7.0])
    assert c is not None
    want = [sx.SUPPORT_COLORS[k] for k in (sx.SUPPORT_SEEN, sx.SUPPORT_HIDDEN, sx.SUPPORT_FREE, sx.SUPPORT_HIDDEN)]
    np.testing.assert_allclose(c, want)
    assert sx.mesh_vertex_colors(4, None) is None and sx.mesh_vertex_colors(4, [1, 1, 1, 1], "flat") is None
    with pytest.raises(ValueError):
        sx.mesh_vertex_colors(3, [1, 1])


@pytest.mark.unit
def test_state_message_numbers_and_null_for_inf():
    msg = sx.state_message(
        {"state": "REDUCED", "protective_stop": "False", "speed_scale": "0.4000", "min_distance_m": "inf",
         "S_p_m": "0.8123", "reason": "distance", "human_stamp_ns": "1500000000", "robot_stamp_ns": "", "x": "y"}
    )  # fmt: skip
    assert msg["state"] == "REDUCED" and msg["state_level"] == 2 and msg["protective_stop"] is False
    assert msg["speed_scale"] == 0.4 and msg["S_p_m"] == 0.8123 and msg["min_distance_m"] is None
    assert msg["human_stamp_ns"] == 1_500_000_000 and msg["robot_stamp_ns"] is None and msg["Z_d_m"] is None
    assert msg["reason"] == "distance" and msg["x"] == "y"
    json.dumps(msg, allow_nan=False)  # valid JSON: no NaN / Infinity
    stop = sx.state_message({"state": "???"})
    assert stop["state_level"] == sx.STATE_LEVELS["STOP"] and stop["protective_stop"] is True
    for key in sx.STATE_SCHEMA["required"]:
        assert key in msg and key in sx.STATE_SCHEMA["properties"]


@pytest.mark.unit
def test_closest_label():
    d, mid, text = sx.closest_label([0.0, 0.0, 1.0], [0.3, 0.4, 1.0])
    assert d == pytest.approx(0.5) and text == "0.50 m"
    np.testing.assert_allclose(mid, [0.15, 0.2, 1.0])


@pytest.mark.unit
def test_two_triangle_mesh_decodes_with_the_sdk_schema():
    SceneUpdate = _scene_update_class()
    V = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.5]])
    F = np.array([[0, 1, 2], [1, 3, 2]])
    colors = sx.mesh_vertex_colors(4, [1, 0, 2, 1])
    data = sx.encode_triangle_update(1_500_000_001, "world", "human", V, F, (0.1, 0.2, 0.3, 0.4), colors)
    [e] = SceneUpdate.FromString(data).entities
    assert (e.id, e.frame_id, e.timestamp.seconds, e.timestamp.nanos) == ("human", "world", 1, 500_000_001)
    assert e.lifetime.seconds == 0 and e.lifetime.nanos == 0  # until replaced or deleted
    [t] = e.triangles
    np.testing.assert_array_equal([[p.x, p.y, p.z] for p in t.points], V)
    assert list(t.indices) == [0, 1, 2, 1, 3, 2]
    np.testing.assert_allclose([[c.r, c.g, c.b, c.a] for c in t.colors], colors)
    assert (t.color.r, t.color.g, t.color.b, t.color.a) == (0.1, 0.2, 0.3, 0.4)
    assert (t.pose.orientation.w, t.pose.position.x) == (1.0, 0.0)
    # the same message built with the SDK's classes decodes to the same thing
    fxm = importlib.import_module("foxglove.messages")
    sdk = fxm.SceneUpdate(
        entities=[
            fxm.SceneEntity(
                timestamp=fxm.Timestamp(1, 500_000_001),
                frame_id="world",
                id="human",
                triangles=[
                    fxm.TriangleListPrimitive(
                        pose=fxm.Pose(position=fxm.Vector3(), orientation=fxm.Quaternion(w=1.0)),
                        points=[fxm.Point3(x=a, y=b, z=c) for a, b, c in V.tolist()],
                        color=fxm.Color(r=0.1, g=0.2, b=0.3, a=0.4),
                        indices=F.ravel().tolist(),
                    )
                ],
            )
        ]
    ).encode()
    flat = sx.encode_triangle_update(1_500_000_001, "world", "human", V, sx.encode_indices(F), (0.1, 0.2, 0.3, 0.4))
    assert SceneUpdate.FromString(flat) == SceneUpdate.FromString(sdk)


@pytest.mark.unit
def test_deletions_and_an_sdk_update_joined_with_an_encoded_one():
    SceneUpdate = _scene_update_class()
    fxm = importlib.import_module("foxglove.messages")
    m = SceneUpdate.FromString(sx.encode_scene_update(deletions=[(2_000_000_000, "robot"), (0, "robot_meshes")]))
    assert [(d.id, d.type, d.timestamp.seconds) for d in m.deletions] == [("robot", 0, 2), ("robot_meshes", 0, 0)]
    # the bridge's robot: the SDK's entity of primitives, then an encoded entity of mesh shapes, one message
    cube = fxm.CubePrimitive(size=fxm.Vector3(x=0.1, y=0.2, z=0.3))
    head = fxm.SceneUpdate(entities=[fxm.SceneEntity(frame_id="world", id="robot", cubes=[cube])]).encode()
    tri = sx.encode_triangle_list(
        sx.encode_points(np.eye(3)), sx.encode_indices([[0, 1, 2]]), (1.0, 0.5, 0.0, 1.0), b"", [0, 0, 1], Q_90_Z
    )
    both = SceneUpdate.FromString(head + sx.encode_scene_update([(5, "world", "robot_meshes", [tri])]))
    assert [e.id for e in both.entities] == ["robot", "robot_meshes"]
    assert both.entities[0].cubes[0].size.z == pytest.approx(0.3)
    t = both.entities[1].triangles[0]
    assert len(t.points) == 3 and list(t.indices) == [0, 1, 2] and t.pose.position.z == 1.0
    assert t.pose.orientation.z == pytest.approx(Q_90_Z[2])


@pytest.mark.unit
def test_config_yaml_matches_the_declared_parameters():
    from rgbd_human_ssm.nodes import foxglove_bridge_node as node

    path = REPO / "config" / "foxglove_bridge.yaml"
    data = yaml.safe_load(path.read_text())
    assert list(data) == ["foxglove_bridge"] and list(data["foxglove_bridge"]) == ["ros__parameters"]
    params = data["foxglove_bridge"]["ros__parameters"]
    specs = {s.name: s for s in node.PARAMS}
    assert set(params) == set(specs)
    for key, value in params.items():
        assert type(value) is type(specs[key].default), key
        assert specs[key].validate(value) is None, specs[key].validate(value)
    assert params["host"] == "127.0.0.1" and params["port"] == 8765  # this machine only, the documented port
    lines = path.read_text().splitlines()
    for i, line in enumerate(lines):
        if re.match(r"\s{4}\w+:", line):
            j = i - 1
            while re.match(r"\s{4}\w+:", lines[j]):  # keys sharing one comment
                j -= 1
            assert lines[j].strip().startswith("#"), f"{line.strip()} has no comment (unit, meaning)"


def _layout_leaves(node: Any) -> list[str]:
    return [node] if isinstance(node, str) else _layout_leaves(node["first"]) + _layout_leaves(node["second"])


@pytest.mark.unit
def test_layout_shows_the_bridges_channels():
    layout = json.loads((REPO / "config" / "foxglove_layout.json").read_text())
    panels = layout["configById"]
    assert sorted(_layout_leaves(layout["layout"])) == sorted(panels)
    kinds = {p.split("!")[0] for p in panels}
    assert {"3D", "Image", "Plot", "Indicator", "RawMessages", "StateTransitions"} == kinds
    channels = {
        "/camera/color/image_raw", "/camera/color/camera_calibration", "/tf", "/human/mesh", "/human/points",
        "/scene/unknown_points", "/human/joints", "/robot/collision_shapes", "/ssm/closest_points", "/ssm/state",
    }  # fmt: skip
    scene = panels["3D!ssm_scene"]
    assert {"/human/mesh", "/robot/collision_shapes", "/ssm/closest_points", "/human/points"} <= set(scene["topics"])
    assert set(scene["topics"]) <= channels and scene["followTf"] == "world"
    assert panels["Image!camera"]["imageMode"]["imageTopic"] == "/camera/color/image_raw"
    paths = [p["value"] for p in panels["Plot!separation"]["paths"]]
    assert paths == ["/ssm/state.min_distance_m", "/ssm/state.S_p_m", "/ssm/state.speed_scale"]
    for path in [*paths, panels["Indicator!state"]["path"]]:
        topic, field = path.split(".", 1)
        assert topic == "/ssm/state" and field in sx.STATE_SCHEMA["properties"], path
    assert {r["rawValue"] for r in panels["Indicator!state"]["rules"]} == set(sx.STATE_LEVELS)


# ----------------------------------------------------------------------------------- a Foxglove client


class FoxgloveClient:
    """A Foxglove WebSocket client (``websockets``, subprotocol foxglove.sdk.v1): reads serverInfo and the
    advertised channels, subscribes by channel id, and decodes messageData frames (opcode 1: subscription id
    u32, log time u64, payload) with the channel's schema (protobuf from its FileDescriptorSet, or JSON)."""

    def __init__(self, url: str, timeout: float = 20.0) -> None:
        from websockets.sync.client import connect

        self._stack = contextlib.ExitStack()  # (websockets 17: a connection is a context manager)
        self.ws = self._stack.enter_context(
            connect(url, subprotocols=[SUBPROTOCOL], max_size=None, open_timeout=timeout)
        )
        assert self.ws.subprotocol == SUBPROTOCOL
        self.server_info = json.loads(self.ws.recv(timeout=timeout))
        assert self.server_info["op"] == "serverInfo"
        self.channels: dict[str, dict[str, Any]] = {}
        self._subs: dict[int, dict[str, Any]] = {}
        self._decoders: dict[int, Callable[[bytes], Any]] = {}

    def wait_channels(self, topics: set[str], timeout: float = 10.0) -> None:
        deadline = time.monotonic() + timeout
        while not topics <= set(self.channels):
            left = deadline - time.monotonic()
            assert left > 0, f"not advertised: {sorted(topics - set(self.channels))}"
            self._handle(self.ws.recv(timeout=left))

    def subscribe(self, topics: list[str]) -> None:
        subs = []
        for topic in topics:
            ch = self.channels[topic]
            sid = len(self._subs) + 1
            self._subs[sid] = ch
            self._decoders[sid] = self._decoder(ch)
            subs.append({"id": sid, "channelId": ch["id"]})
        self.ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))

    @staticmethod
    def _decoder(ch: dict[str, Any]) -> Callable[[bytes], Any]:
        if ch["encoding"] == "json":
            return lambda b: json.loads(b.decode())
        assert ch["encoding"] == "protobuf" and ch["schemaEncoding"] == "protobuf", ch
        return _decoder(ch["schemaName"], base64.b64decode(ch["schema"])).FromString

    def _handle(self, frame: str | bytes) -> tuple[str, Any] | None:
        if isinstance(frame, str):
            msg = json.loads(frame)
            if msg["op"] == "advertise":
                self.channels.update({c["topic"]: c for c in msg["channels"]})
            return None
        if frame[0] != 1:  # (only messageData is expected: no time or service capability)
            return None
        sid, _log_time = struct.unpack_from("<IQ", frame, 1)
        return self._subs[sid]["topic"], self._decoders[sid](frame[13:])

    def receive(self, until: Callable[[str, Any], bool], timeout: float, between: Callable[[], None] = lambda: None):
        """Read messages until ``until(topic, message)`` is true (returns that message) or ``timeout`` s;
        ``between`` runs at least every 0.1 s (the test's publishers)."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            between()
            try:
                frame = self.ws.recv(timeout=0.1)
            except TimeoutError:
                continue
            got = self._handle(frame)
            if got is not None and until(*got):
                return got[1]
        raise AssertionError(f"no such message within {timeout} s")

    def close(self) -> None:
        self._stack.close()


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


# ----------------------------------------------------------------------------------- the bridge in-process


@pytest.fixture
def bridge(rclpy_context) -> Iterator[dict[str, Any]]:
    """The bridge (port 0: a free one, stale_after 0.6 s) and a peer node publishing the graph's outputs,
    spun in a background thread; a Foxglove client connected to it."""
    importlib.import_module("foxglove")
    importlib.import_module("websockets")
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter

    from rgbd_human_ssm.nodes.foxglove_bridge_node import FoxgloveBridge

    node = FoxgloveBridge(
        context=rclpy_context,
        parameter_overrides=[Parameter("port", value=0), Parameter("stale_after", value=0.6)],
    )
    peer = rclpy.create_node("fake_graph", context=rclpy_context)
    ex = SingleThreadedExecutor(context=rclpy_context)
    ex.add_node(node)
    ex.add_node(peer)
    stop = threading.Event()

    def spin() -> None:
        while not stop.is_set():
            ex.spin_once(timeout_sec=0.05)

    thread = threading.Thread(target=spin, daemon=True)
    thread.start()
    client = FoxgloveClient(node.url)
    try:
        yield {"node": node, "peer": peer, "client": client}
    finally:
        client.close()
        stop.set()
        thread.join(timeout=5.0)
        ex.shutdown()
        node.destroy_node()
        peer.destroy_node()


def _graph_messages(stamp_ns: int) -> dict[str, Any]:
    """One of each of the graph's outputs the bridge shows (the real message types and layouts)."""
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
    from geometry_msgs.msg import Point, PoseStamped
    from std_msgs.msg import ColorRGBA, Header, String
    from visualization_msgs.msg import Marker

    from rgbd_human_ssm.core.robot_model import load_robot_model
    from rgbd_human_ssm.core.robot_twin import RobotTwin
    from rgbd_human_ssm.ros.conversions import color_msg, ns_to_stamp, point_cloud, pose_array

    header = Header(stamp=ns_to_stamp(stamp_ns), frame_id="world")
    urdf = (URDF_DIR / "ur5e.urdf").read_text()
    twin = RobotTwin(load_robot_model(robot_description=urdf))
    st = twin.update([j.name for j in twin.model.actuated_joints], [0.0] * 6, stamp_ns)
    assert st is not None
    rgb = np.arange(4 * 6 * 3, dtype=np.uint8).reshape(4, 6, 3)
    values = {"state": "REDUCED", "protective_stop": "False", "speed_scale": "0.5000", "min_distance_m": "0.9000",
              "S_p_m": "0.8000", "reason": "distance"}  # fmt: skip
    status = DiagnosticArray(
        header=header,
        status=[
            DiagnosticStatus(
                name="ssm", message="REDUCED", values=[KeyValue(key=k, value=v) for k, v in values.items()]
            )
        ],
    )
    line = Marker(header=header, ns="ssm", id=0, type=Marker.LINE_LIST, action=Marker.ADD)
    line.scale.x = 0.01
    line.color = ColorRGBA(r=1.0, g=0.8, b=0.1, a=1.0)
    line.points = [Point(x=1.0, y=0.0, z=1.0), Point(x=1.3, y=0.4, z=1.0)]
    cam = PoseStamped(header=Header(frame_id="world"))
    cam.pose.position.x, cam.pose.orientation.w = 3.0, 1.0
    return {
        "robot_description": String(data=urdf),
        "robot/collision_poses": pose_array(st.positions, st.quaternions, header),
        "human/mesh": point_cloud(MESH_V, header, {"part": np.zeros(4), "support": np.array([1.0, 0.0, 2.0, 1.0])}),
        "human/points": point_cloud(
            np.array([[1.0, 0.0, 1.0], [1.1, 0.0, 1.2]]),
            header,
            {"vx": np.ones(2), "vy": np.zeros(2), "vz": np.zeros(2)},
        ),
        "camera/color/image_raw": color_msg(rgb, Header(stamp=header.stamp, frame_id="camera_color_optical_frame")),
        "ssm/status": status,
        "ssm/closest_points": line,
        "camera/pose": cam,
    }


MESH_V = np.array([[1.0, 0.0, 0.0], [1.0, 0.5, 0.0], [1.0, 0.0, 1.5], [1.0, 0.5, 1.5]])
MESH_F = [[0, 1, 2], [1, 3, 2]]


def _publishers(peer: Any, matched: dict[str, Any] | None = None) -> dict[str, Any]:
    """The graph's publishers on ``peer``; ``matched``: topic -> a callback of its publisher's matched event
    (``QoSPublisherMatchedInfo``: a subscription came or went)."""
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import PoseArray, PoseStamped
    from rclpy.event_handler import PublisherEventCallbacks
    from sensor_msgs.msg import Image, PointCloud2
    from shape_msgs.msg import Mesh
    from std_msgs.msg import String
    from visualization_msgs.msg import Marker

    from rgbd_human_ssm.ros.qos import LATCHED_QOS, ROBOT_STATE_QOS, SENSOR_QOS

    types = {
        "robot_description": (String, LATCHED_QOS),
        "human/faces": (Mesh, LATCHED_QOS),
        "camera/pose": (PoseStamped, LATCHED_QOS),
        "robot/collision_poses": (PoseArray, ROBOT_STATE_QOS),
        "human/mesh": (PointCloud2, ROBOT_STATE_QOS),
        "human/points": (PointCloud2, ROBOT_STATE_QOS),
        "camera/color/image_raw": (Image, SENSOR_QOS),
        "ssm/status": (DiagnosticArray, ROBOT_STATE_QOS),
        "ssm/closest_points": (Marker, ROBOT_STATE_QOS),
    }  # fmt: skip (the publishers' profiles of the graph's nodes)
    matched = matched or {}
    return {
        t: peer.create_publisher(
            cls, t, qos, event_callbacks=PublisherEventCallbacks(matched=matched[t]) if t in matched else None
        )
        for t, (cls, qos) in types.items()
    }


SCENE_TOPICS = ["/human/mesh", "/camera/color/image_raw", "/ssm/state", "/robot/collision_shapes",
                "/ssm/closest_points", "/human/points", "/tf"]  # fmt: skip


@pytest.mark.node
def test_a_websocket_client_receives_the_scene(bridge):
    from shape_msgs.msg import Mesh, MeshTriangle

    node, peer, client = bridge["node"], bridge["peer"], bridge["client"]
    assert client.server_info["name"] == "rgbd_human_ssm"
    client.wait_channels(set(SCENE_TOPICS))
    pubs = _publishers(peer)
    msgs = _graph_messages(1_700_000_000_123_456_789)
    pubs["human/faces"].publish(Mesh(triangles=[MeshTriangle(vertex_indices=f) for f in MESH_F]))
    for t in ("robot_description", "camera/pose"):
        pubs[t].publish(msgs[t])
    # on demand: nothing of the streams is subscribed before the client subscribes to their channels
    assert peer.count_subscribers("human/mesh") == 0 and peer.count_subscribers("ssm/status") == 0
    client.subscribe(SCENE_TOPICS)
    last = [0.0]

    def publish() -> None:  # (the bridge subscribes within 0.5 s of the client; until then nothing arrives)
        if time.monotonic() - last[0] >= 0.1:
            last[0] = time.monotonic()
            for t, m in msgs.items():
                if t not in ("robot_description", "camera/pose"):
                    pubs[t].publish(m)

    got: dict[str, Any] = {}

    def until(topic: str, m: Any) -> bool:
        if topic == "/human/mesh" and not m.entities:
            return False
        got.setdefault(topic, m)
        return set(SCENE_TOPICS) <= set(got)

    client.receive(until, timeout=30.0, between=publish)
    # the mesh: one entity of the body's triangles, coloured by support
    [e] = got["/human/mesh"].entities
    assert (e.id, e.frame_id, e.timestamp.seconds, e.timestamp.nanos) == ("human", "world", 1_700_000_000, 123_456_789)
    [tri] = e.triangles
    np.testing.assert_allclose([[p.x, p.y, p.z] for p in tri.points], MESH_V, atol=1e-6)
    assert list(tri.indices) == [i for f in MESH_F for i in f]
    np.testing.assert_allclose([[c.r, c.g, c.b, c.a] for c in tri.colors], sx.mesh_vertex_colors(4, [1, 0, 2, 1]))
    # the image, as it came
    img = got["/camera/color/image_raw"]
    assert (img.width, img.height, img.encoding, img.step) == (6, 4, "rgb8", 18)
    assert img.data == np.arange(72, dtype=np.uint8).tobytes() and img.frame_id == "camera_color_optical_frame"
    # the state: numbers a Plot panel can draw
    state = got["/ssm/state"]
    assert state["state"] == "REDUCED" and state["state_level"] == 2 and state["protective_stop"] is False
    assert state["S_p_m"] == 0.8 and state["min_distance_m"] == 0.9 and state["speed_scale"] == 0.5
    # the robot: the UR5e's 8 cylinders and 1 box at their poses
    [robot] = got["/robot/collision_shapes"].entities
    assert robot.id == "robot" and len(robot.cylinders) == 8 and len(robot.cubes) == 1
    assert all(c.bottom_scale == 1.0 and c.top_scale == 1.0 for c in robot.cylinders)
    pose0 = msgs["robot/collision_poses"].poses[0].position
    assert robot.cylinders[0].pose.position.z == pytest.approx(pose0.z)
    assert robot.cylinders[0].size.z == pytest.approx(0.09)  # base_link: r 0.0745, length 0.09
    # the closest-point line and its length
    [line] = got["/ssm/closest_points"].entities
    assert [(p.x, p.y) for p in line.lines[0].points] == [(1.0, 0.0), (1.3, pytest.approx(0.4))]
    assert line.texts[0].text == "0.50 m"
    pts = np.frombuffer(got["/human/points"].data, dtype="<f4").reshape(-1, 3)
    np.testing.assert_allclose(pts, [[1.0, 0.0, 1.0], [1.1, 0.0, 1.2]], atol=1e-6)
    [tf] = got["/tf"].transforms
    assert (tf.parent_frame_id, tf.child_frame_id, tf.translation.x) == ("world", "camera_color_optical_frame", 3.0)
    # nobody in view: the mesh is deleted at once
    from std_msgs.msg import Header

    from rgbd_human_ssm.ros.conversions import ns_to_stamp, point_cloud

    empty = point_cloud(np.zeros((0, 3)), Header(stamp=ns_to_stamp(1_700_000_001_000_000_000), frame_id="world"))
    msgs["human/mesh"] = empty
    client.receive(lambda t, m: t == "/human/mesh" and [d.id for d in m.deletions] == ["human"], 10.0, publish)
    assert node.forwarded["/human/mesh"] >= 2


@pytest.mark.node
def test_stale_pictures_are_removed_and_a_client_that_leaves_unsubscribes(bridge):
    node, peer, client = bridge["node"], bridge["peer"], bridge["client"]
    client.wait_channels({"/robot/collision_shapes", "/ssm/closest_points"})
    # the bridge's subscriptions as the publishers see them: their matched events (the peer's executor spins)
    watched = ("robot/collision_poses", "ssm/closest_points")
    subscribers = dict.fromkeys(watched, 0)  # the matched count each publisher last reported
    changed = threading.Condition()

    def on_matched(topic: str) -> Any:
        def cb(info: Any) -> None:
            with changed:
                subscribers[topic] = info.current_count
                changed.notify_all()

        return cb

    pubs = _publishers(peer, matched={t: on_matched(t) for t in watched})
    msgs = _graph_messages(1_700_000_000_000_000_000)
    pubs["robot_description"].publish(msgs["robot_description"])
    client.subscribe(["/robot/collision_shapes", "/ssm/closest_points"])
    sending = [True]

    def publish() -> None:
        if sending[0]:
            pubs["robot/collision_poses"].publish(msgs["robot/collision_poses"])
            pubs["ssm/closest_points"].publish(msgs["ssm/closest_points"])

    client.receive(lambda t, m: t == "/robot/collision_shapes" and bool(m.entities), 30.0, publish)
    assert peer.count_subscribers("robot/collision_poses") >= 1
    sending[0] = False  # the robot falls silent: after stale_after (0.6 s) it leaves the view
    t0 = time.monotonic()
    gone = client.receive(lambda t, m: t == "/robot/collision_shapes" and bool(m.deletions), 10.0)
    assert time.monotonic() - t0 >= 0.3 and {d.id for d in gone.deletions} == {"robot", "robot_meshes"}
    with changed:  # the events report the bridge's subscriptions (else a count of 0 below would prove nothing)
        assert changed.wait_for(lambda: all(n >= 1 for n in subscribers.values()), timeout=10.0), subscribers
    client.close()  # no viewer: the bridge lets go of the graph's topics
    with changed:
        assert changed.wait_for(lambda: all(n == 0 for n in subscribers.values()), timeout=10.0), (
            f"the bridge still subscribes with no client: {subscribers}"
        )
    assert node.streams and all(s.sub is None for s in node.streams)


@pytest.mark.node
def test_a_taken_port_is_one_clear_error(rclpy_context):
    importlib.import_module("foxglove")
    from rclpy.parameter import Parameter

    from rgbd_human_ssm.nodes.foxglove_bridge_node import FoxgloveBridge
    from rgbd_human_ssm.ros.params import ParameterError

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        with pytest.raises(ParameterError, match=f"cannot serve on 127.0.0.1:{port}"):
            FoxgloveBridge(context=rclpy_context, parameter_overrides=[Parameter("port", value=port)])
    with pytest.raises(ParameterError, match="mesh_color_mode"):
        FoxgloveBridge(context=rclpy_context, parameter_overrides=[Parameter("mesh_color_mode", value="rainbow")])


# ----------------------------------------------------------------------------------- rgbd-ssm run --foxglove


@pytest.mark.graph
def test_run_without_the_sdk_names_the_pip_command(monkeypatch, capsys):
    from rgbd_human_ssm import cli
    from rgbd_human_ssm.nodes import foxglove_bridge_node

    monkeypatch.setattr(foxglove_bridge_node, "foxglove_available", lambda: False)
    assert cli.main(["run", "--foxglove", "--duration", "0"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"error: --foxglove needs the Foxglove SDK: {foxglove_bridge_node.PIP_INSTALL}"]
    assert cli.main(["run", "--foxglove-port", "9000", "--duration", "0"]) == 2


@pytest.mark.graph
def test_run_foxglove_serves_the_channels_as_a_process():
    """``rgbd-ssm run --foxglove`` with the four nodes left out: the bridge alone, as the graph starts it (its
    console script, or ``python -m`` its module), on an isolated domain; a client sees its channels; Ctrl-C
    stops it cleanly."""
    importlib.import_module("foxglove")
    importlib.import_module("websockets")
    port = _free_port()
    without = [
        a for n in ("camera_ingest", "robot_twin", "mesh_recovery", "separation_monitor") for a in ("--without", n)
    ]
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    cmd = [sys.executable, "-m", "rgbd_human_ssm.cli", "run", "--isolated", "--foxglove", "--foxglove-port", str(port)]
    proc = subprocess.Popen([*cmd, *without], env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    # the bridge logs its URL at the end of its start-up, after the server listens: the event to wait for
    # (a Ctrl-C before it would end the start-up first: exit 0, the line never written)
    banner = f"Foxglove WebSocket on ws://127.0.0.1:{port}"
    lines: list[str] = []
    started = threading.Event()

    def read() -> None:
        for line in proc.stdout:  # type: ignore[union-attr]
            lines.append(line)
            if banner in line:
                started.set()
        started.set()  # the output ended: the process exited (checked below)

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    try:
        assert started.wait(timeout=90.0), "no server within 90 s:\n" + "".join(lines)
        assert proc.poll() is None, "".join(lines)
        client = FoxgloveClient(f"ws://127.0.0.1:{port}", timeout=5.0)
        client.wait_channels({"/human/mesh", "/ssm/state", "/robot/collision_shapes", "/camera/color/image_raw"})
        client.close()
    finally:
        proc.send_signal(signal.SIGINT)
        code = proc.wait(timeout=30)
        reader.join(timeout=5)
    out = "".join(lines)
    assert code == 0, out
    assert f"Foxglove WebSocket on ws://127.0.0.1:{port}" in out and "foxglove_bridge: exit 0" in out
