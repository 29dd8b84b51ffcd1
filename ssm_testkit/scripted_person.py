# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""A scripted person for the graph tests: a capsule published as ``human/mesh`` (track 3, with its velocity on
``human/velocities``) in lock step with a live ``separation_monitor``.

The support of ``test/test_ssm_graph_process.py`` and ``test/test_ssm_bridge_graph.py``. Each :meth:`step`
publishes the person where it is now and waits for the ``ssm/status`` that names that step's stamp, so a loaded
machine takes fewer, longer steps but every answer is the monitor's to that step's input.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np
import trimesh
from diagnostic_msgs.msg import DiagnosticArray
from sensor_msgs.msg import PointCloud2
from shape_msgs.msg import Mesh, MeshTriangle
from std_msgs.msg import Header

from rgbd_human_ssm.ros.conversions import ns_to_stamp, point_cloud
from rgbd_human_ssm.ros.qos import LATCHED_QOS, ROBOT_STATE_QOS

#: the person's track id in human/mesh and human/velocities
TRACK = 3


def status_values(msg: DiagnosticArray) -> dict[str, str]:
    """The key/value pairs of a status array's first status."""
    return {kv.key: kv.value for kv in msg.status[0].values}


class ScriptedPerson:
    """A 1.8 m capsule (radius 0.2 m) standing at ``(x, 0)`` in world, published by ``node`` and answered by the
    monitor. ``dead()``: the graph's dead processes (a step fails at once when one dies); ``before(stamp_ns)``:
    called before each step's person is published (e.g. to publish the robot's joint states with that stamp)."""

    def __init__(
        self,
        node: Any,
        executor: Any,
        dead: Callable[[], object],
        before: Callable[[int], None] | None = None,
    ) -> None:
        self.ex, self.dead, self.before = executor, dead, before
        self.status: list[dict[str, str]] = []
        node.create_subscription(
            DiagnosticArray, "ssm/status", lambda m: self.status.append(status_values(m)), ROBOT_STATE_QOS
        )
        self.pub_mesh = node.create_publisher(PointCloud2, "human/mesh", ROBOT_STATE_QOS)
        self.pub_vel = node.create_publisher(PointCloud2, "human/velocities", ROBOT_STATE_QOS)
        pub_faces = node.create_publisher(Mesh, "human/faces", LATCHED_QOS)
        capsule = trimesh.creation.capsule(height=1.4, radius=0.2, count=[16, 16])
        self.V0 = np.asarray(capsule.vertices) + [0.0, 0.0, 0.9]
        self.F = np.asarray(capsule.faces)
        pub_faces.publish(Mesh(triangles=[MeshTriangle(vertex_indices=[int(a) for a in f]) for f in self.F]))
        self._faces = pub_faces  # (kept: a latched publisher must live for late subscribers)

    def spin_until(self, predicate: Callable[[], bool], timeout: float) -> bool:
        """Spin until ``predicate()`` holds or ``timeout`` s pass; the predicate."""
        deadline = time.monotonic() + timeout
        while not predicate():
            if time.monotonic() > deadline:
                return False
            self.ex.spin_once(timeout_sec=0.02)
        return True

    def step(self, x: float, vx: float) -> dict[str, str]:
        """The person at ``x`` m (moving ``vx`` m/s along world x) now; the monitor's first status for it."""
        ns = time.time_ns()
        if self.before is not None:
            self.before(ns)
        h = Header(stamp=ns_to_stamp(ns), frame_id="world")
        # its velocity (one point per trusted track) just before its mesh
        self.pub_vel.publish(point_cloud(np.array([[vx, 0.0, 0.0]]), h, {"person": np.full(1, float(TRACK))}))
        self.pub_mesh.publish(point_cloud(self.V0 + [x, 0.0, 0.0], h, {"person": np.full(len(self.V0), float(TRACK))}))
        n = len(self.status)

        def answered() -> bool:
            return any(s.get("human_stamp_ns") == str(ns) for s in self.status[n:]) or bool(self.dead())

        assert self.spin_until(answered, 10.0), f"no status for the person at x = {x:.3f} within 10 s"
        assert not self.dead(), self.dead()
        return next(s for s in self.status[n:] if s.get("human_stamp_ns") == str(ns))

    def hold(self, x: float, until: Callable[[dict[str, str]], bool], timeout: float, what: str) -> None:
        """Stand at ``x`` until a status satisfies ``until``; fail with ``what`` after ``timeout`` s."""
        deadline = time.monotonic() + timeout
        while not until(self.step(x, 0.0)):
            assert time.monotonic() < deadline, f"{what} within {timeout} s: {self.status[-1]}"

    def walk(self, x0: float, x1: float, speed: float, rows: list[tuple[float, dict[str, str]]] | None = None) -> float:
        """Walk from ``x0`` to ``x1`` at ``speed`` m/s in real time, one step after another; each (x, status)
        goes into ``rows``. Returns where the walk ended (at or just past ``x1``)."""
        x, t = x0, time.monotonic()
        sign = float(np.sign(x1 - x0))
        while (x - x1) * sign < 0:
            now = time.monotonic()
            x, t = x + sign * speed * (now - t), now
            s = self.step(x, sign * speed)
            if rows is not None:
                rows.append((x, s))
        return x
