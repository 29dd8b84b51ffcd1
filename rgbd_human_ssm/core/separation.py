# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""One separation-monitor evaluation (ROS-free): the person's mesh against the robot's posed shapes, the
speeds toward each other, and the SSM state machine. The ``separation_monitor`` node and the offline
``rgbd-ssm evaluate`` both run this code.

Inputs are in ``world``: shape poses ``T`` (S, 4, 4) at the robot stamp, the previous poses (for the robot's
speed), the last mesh (V, 3) with its stamp and per-vertex body part, the person's velocity (3,) m/s.
Between camera frames the mesh is moved by the velocity to the robot stamp and its age enters Z_d.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .body_model import BODY_PARTS
from .distance import DistanceResult, RobotGeometry
from .robot_model import CollisionShape
from .ssm import SSMMonitor, SSMOutput, SSMParams

__all__ = ["Evaluation", "SeparationEvaluator"]


@dataclass
class Evaluation:
    """One evaluation: the SSM output, the distance result (None without a person or on a fault), the
    closest link and body part, the human estimate's age (s) and the speeds used (m/s)."""

    out: SSMOutput
    result: DistanceResult | None = None
    closest_link: str = ""
    closest_body_part: str = ""
    human_age_s: float = float("nan")
    layer: str = "mesh"  # the layer that was closest (mesh, person_points, unknown_points)
    detail: dict[str, Any] = field(default_factory=dict)


class SeparationEvaluator:
    """Distance + SSM for one robot. ``link_padding`` / ``part_padding``: name -> m."""

    def __init__(
        self,
        shapes: list[CollisionShape],
        params: SSMParams,
        link_padding: dict[str, float] | None = None,
        part_padding: dict[str, float] | None = None,
    ) -> None:
        params.validate()
        unknown = sorted(set(part_padding or {}) - set(BODY_PARTS))
        if unknown:
            raise ValueError(f"unknown body parts {unknown} (known: {', '.join(BODY_PARTS)})")
        self.geometry = RobotGeometry(shapes)
        self.links = [s.link for s in shapes]
        self.shape_pad = np.array([(link_padding or {}).get(link, 0.0) for link in self.links])
        self.part_pad = np.array([(part_padding or {}).get(n, 0.0) for n in BODY_PARTS])
        self.monitor = SSMMonitor(params)

    def evaluate(
        self,
        now_s: float,
        robot: tuple[int, NDArray[np.float64]],
        prev_robot: tuple[int, NDArray[np.float64]] | None,
        mesh: tuple[int, NDArray[np.float64], NDArray[np.int64] | None] | None,
        faces: NDArray[np.int64] | None,
        velocity: tuple[int, NDArray[np.float64]] | None = None,
        fault: str | None = None,
    ) -> Evaluation:
        """Evaluate at ``now_s`` (the caller's monotonic or bag clock, s). ``mesh`` None or with no vertices:
        nobody in view (safe). ``fault``: stop with that reason."""
        if fault is not None:
            return Evaluation(self.monitor.step(now_s, fault=fault))
        if mesh is None or len(mesh[1]) == 0:
            return Evaluation(self.monitor.step(now_s, no_person=True))
        if faces is None:
            return Evaluation(self.monitor.step(now_s, fault="human/mesh without human/faces"))
        st_mesh, V, parts = mesh
        st_robot, T = robot
        age = max(0.0, (st_robot - st_mesh) * 1e-9)
        vel = None
        if velocity is not None and velocity[0] == st_mesh:  # this frame's (a new track has none yet)
            vel = velocity[1]
            V = V + vel * age  # the mesh predicted to the robot state's time
        face_pad = None
        if parts is not None and self.part_pad.any():
            key = (id(parts), id(faces), parts.shape, faces.shape)
            if getattr(self, "_pad_key", None) != key:  # parts and faces stay fixed for a body model
                self._face_pad = self.part_pad[parts][faces].max(axis=1)
                self._pad_key = key
            face_pad = self._face_pad
        res = self.geometry.distance(V, faces, T, self.shape_pad, face_pad)
        n = res.point_human - res.point_robot
        norm = float(np.linalg.norm(n))
        n = n / norm if norm > 1e-9 else np.zeros(3)
        v_h = None if vel is None else (float(-(vel @ n)) if norm > 1e-9 else float(np.linalg.norm(vel)))
        v_r = 0.0
        if prev_robot is not None and norm > 1e-9:
            dt = (st_robot - prev_robot[0]) * 1e-9
            if 0 < dt < 1.0:
                k = res.shape_index
                local = np.linalg.inv(T[k]) @ np.append(res.point_robot, 1.0)
                prev = prev_robot[1][k] @ local
                v_r = max(0.0, float(((res.point_robot - prev[:3]) / dt) @ n))
        out = self.monitor.step(now_s, distance=res.distance, v_h_toward=v_h, v_r_toward=v_r, age=age)
        part = (
            BODY_PARTS[int(parts[faces[res.face_index, 0]])] if parts is not None and res.face_index >= 0 else "unknown"
        )
        return Evaluation(out, res, self.links[res.shape_index], part, age)
