# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""One moment of a run as a 3D scene: the human mesh, the measured points, the robot and the closest-point
line, in the world frame (m).

- :func:`scene_glb`: a binary glTF (``.glb``) that opens in any glTF viewer (Blender, three.js editor,
  Windows 3D Viewer, gltf-viewer): the human mesh (blue), the robot's collision shapes (orange), the measured
  points (one point primitive per layer) and the closest-point line (a red 5 mm cylinder, since glTF lines
  have no width). glTF is +Y up; the scene is rotated from the world's +Z up (``Z_UP_TO_Y_UP``) so that
  viewers show the floor as the floor.
- :func:`scenes_figure`: an interactive plotly figure of several scenes, one shown at a time (buttons), for
  the report's self-contained HTML.
- :func:`scene_from_outputs`: the scene at a time of a recorded run (``rgbd-ssm demo``'s ``outputs`` bag, or
  any bag with the graph's ``/human/mesh``, ``/human/faces``, ``/robot/collision_poses`` and
  ``/robot_description``): ``rgbd-ssm scene``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..core.geometry import primitive_mesh
from ..core.robot_model import RobotModel

__all__ = ["Scene", "robot_triangles", "scene_glb", "scenes_figure", "scene_from_outputs", "Z_UP_TO_Y_UP"]

#: world (+Z up) -> glTF (+Y up): a rotation of -90 degrees about +X
Z_UP_TO_Y_UP = np.array([[1.0, 0, 0, 0], [0, 0, 1.0, 0], [0, -1.0, 0, 0], [0, 0, 0, 1.0]])

HUMAN_RGBA = (70, 130, 220, 255)
ROBOT_RGBA = (240, 150, 40, 255)
LINE_RGBA = (220, 30, 30, 255)
POINT_RGBA = {"person_points": (30, 160, 60, 255), "unknown_points": (140, 60, 170, 255)}


@dataclass
class Scene:
    """One moment, world frame, m.

    Attributes:
        label: what it shows (e.g. "t = 5.73 s, closest true approach").
        human_vertices: (V, 3) the body mesh's vertices, or None (nobody).
        human_faces: (F, 3) int triangles into ``human_vertices``.
        robot: the robot's collision shapes, each (V_k, 3) vertices and (F_k, 3) triangles, posed in world.
        points: layer name -> (N, 3) measured points.
        line: (human point (3,), robot point (3,)) of the minimum distance, or None.
    """

    label: str
    human_vertices: NDArray[np.floating] | None
    human_faces: NDArray[np.integer] | None
    robot: list[tuple[NDArray[np.float64], NDArray[np.int64]]]
    points: dict[str, NDArray[np.floating]] = field(default_factory=dict)
    line: tuple[NDArray[np.floating], NDArray[np.floating]] | None = None


def robot_triangles(model: RobotModel, shape_poses: NDArray[np.float64]) -> list[tuple[NDArray, NDArray]]:
    """The collision shapes as world-frame triangle meshes. ``shape_poses``: (K, 4, 4) T_world_shape, in
    ``model.collision_shapes`` order (``robot/collision_poses``)."""
    shapes = model.collision_shapes
    if len(shape_poses) != len(shapes):
        raise ValueError(f"{len(shape_poses)} shape poses for a robot of {len(shapes)} collision shapes")
    out = []
    for s, T in zip(shapes, shape_poses, strict=True):
        V, F = primitive_mesh(s.kind, s.size, s.radius, s.length, s.vertices, s.faces)
        out.append((np.asarray(V) @ T[:3, :3].T + T[:3, 3], np.asarray(F, dtype=np.int64)))
    return out


def _segment(a: NDArray, b: NDArray, radius: float = 0.005) -> Any:
    """A cylinder from a to b (the closest-point line), or a small sphere when they coincide (contact)."""
    import trimesh

    a, b = np.asarray(a, float), np.asarray(b, float)
    if np.linalg.norm(b - a) < 1e-6:
        m = trimesh.creation.icosphere(subdivisions=1, radius=2 * radius)
        m.apply_translation(a)
        return m
    return trimesh.creation.cylinder(radius=radius, segment=np.stack([a, b]), sections=12)


def scene_glb(scene: Scene) -> bytes:
    """``scene`` as a binary glTF 2.0 file (bytes). Node names: ``human``, ``robot``, ``closest_points`` and
    ``points_<layer>``."""
    import trimesh

    tm = trimesh.Scene()
    if scene.human_vertices is not None and scene.human_faces is not None and len(scene.human_vertices):
        h = trimesh.Trimesh(np.asarray(scene.human_vertices, float), np.asarray(scene.human_faces), process=False)
        h.visual.face_colors = HUMAN_RGBA
        tm.add_geometry(h, node_name="human", geom_name="human")
    if scene.robot:
        r = trimesh.util.concatenate([trimesh.Trimesh(V, F, process=False) for V, F in scene.robot])
        r.visual.face_colors = ROBOT_RGBA
        tm.add_geometry(r, node_name="robot", geom_name="robot")
    if scene.line is not None:
        seg = _segment(*scene.line)
        seg.visual.face_colors = LINE_RGBA
        tm.add_geometry(seg, node_name="closest_points", geom_name="closest_points")
    for name, P in scene.points.items():
        if len(P):
            pc = trimesh.PointCloud(
                np.asarray(P, float), colors=np.tile(POINT_RGBA.get(name, (90, 90, 90, 255)), (len(P), 1))
            )
            tm.add_geometry(pc, node_name=f"points_{name}", geom_name=f"points_{name}")
    if not tm.geometry:
        raise ValueError(f"{scene.label}: nothing to export (no human, robot or points)")
    tm.apply_transform(Z_UP_TO_Y_UP)
    return tm.export(file_type="glb")


def _mesh3d(V: NDArray, F: NDArray, color: str, name: str, visible: bool, opacity: float = 1.0) -> Any:
    import plotly.graph_objects as go

    return go.Mesh3d(
        x=V[:, 0], y=V[:, 1], z=V[:, 2], i=F[:, 0], j=F[:, 1], k=F[:, 2], color=color, opacity=opacity,
        name=name, showlegend=True, visible=visible, flatshading=True, hoverinfo="name",
    )  # fmt: skip


def scenes_figure(scenes: list[Scene], title: str = "") -> Any:
    """A plotly figure showing one of ``scenes`` at a time (a button per scene; axes in m, equal scale)."""
    import plotly.graph_objects as go

    if not scenes:
        raise ValueError("no scenes to show")
    fig = go.Figure()
    owner: list[int] = []  # scene index of each trace
    for i, sc in enumerate(scenes):
        vis = i == 0
        if sc.human_vertices is not None and sc.human_faces is not None and len(sc.human_vertices):
            fig.add_trace(
                _mesh3d(np.asarray(sc.human_vertices), np.asarray(sc.human_faces), "royalblue", "human mesh", vis)
            )
            owner.append(i)
        if sc.robot:
            offs = np.cumsum([0] + [len(V) for V, _ in sc.robot[:-1]])
            V = np.concatenate([V for V, _ in sc.robot])
            F = np.concatenate([F + o for (_, F), o in zip(sc.robot, offs, strict=True)])
            fig.add_trace(_mesh3d(V, F, "darkorange", "robot", vis, 0.6))
            owner.append(i)
        for name, P in sc.points.items():
            if len(P):
                P = np.asarray(P)
                fig.add_trace(
                    go.Scatter3d(
                        x=P[:, 0], y=P[:, 1], z=P[:, 2], mode="markers", marker={"size": 1.5},
                        name=name.replace("_", " "), visible=vis,
                    )
                )  # fmt: skip
                owner.append(i)
        if sc.line is not None:
            L = np.stack([np.asarray(sc.line[0], float), np.asarray(sc.line[1], float)])
            fig.add_trace(
                go.Scatter3d(
                    x=L[:, 0], y=L[:, 1], z=L[:, 2], mode="lines+markers", line={"color": "red", "width": 6},
                    marker={"size": 3, "color": "red"}, name="closest points", visible=vis,
                )
            )  # fmt: skip
            owner.append(i)
    buttons = [
        {
            "label": sc.label,
            "method": "update",
            "args": [{"visible": [o == i for o in owner]}, {"title": {"text": f"{title}{sc.label}"}}],
        }
        for i, sc in enumerate(scenes)
    ]
    fig.update_layout(
        title={"text": f"{title}{scenes[0].label}", "x": 0.4},
        scene={
            "aspectmode": "data",
            "xaxis_title": "x (m)",
            "yaxis_title": "y (m)",
            "zaxis_title": "z (m)",
        },
        updatemenus=[{"buttons": buttons, "direction": "down", "x": 0.0, "xanchor": "left", "y": 1.08}],
        margin={"l": 0, "r": 0, "t": 60, "b": 0},
        height=640,
        legend={"x": 1.0, "xanchor": "right"},
    )
    return fig


def scene_from_outputs(bag: str | Path, t_s: float, relative: bool = True) -> tuple[Scene, float]:
    """The scene nearest to ``t_s`` in a recorded run: the ``/human/mesh`` closest in time, the
    ``/robot/collision_poses`` closest to that mesh's stamp, ``/ssm/closest_points`` at it (if recorded),
    the latched ``/human/faces`` and ``/robot_description``. ``t_s``: s from the first ``/human/mesh``
    (``relative``) or bag time in s. Returns (scene, the mesh's time in s on the same scale).

    Raises:
        BagError: a topic the scene needs was not recorded, or holds no message.
    """
    from ..core.robot_model import load_robot_model
    from ..ros.conversions import cloud_fields, stamp_to_ns, transforms_from_pose_array
    from .bag_io import BagError, bag_info, read_bag

    need = ("/human/mesh", "/human/faces", "/robot/collision_poses", "/robot_description")
    info = bag_info(bag)
    missing = [t for t in need if info.counts.get(t, 0) == 0]
    if missing:
        raise BagError(f"{bag}: no messages on {', '.join(missing)} (record them to export a scene)")
    meshes: list[tuple[int, Any]] = []
    poses: list[tuple[int, Any]] = []
    lines: list[tuple[int, Any]] = []
    faces = urdf = None
    topics = [*need, "/ssm/closest_points"]
    for m in read_bag(bag, topics):
        msg = m.decode()
        if m.topic == "/human/mesh":
            meshes.append((stamp_to_ns(msg.header.stamp), msg))
        elif m.topic == "/robot/collision_poses":
            poses.append((stamp_to_ns(msg.header.stamp), msg))
        elif m.topic == "/ssm/closest_points":
            lines.append((stamp_to_ns(msg.header.stamp), msg))
        elif m.topic == "/human/faces":
            faces = np.array([list(t.vertex_indices) for t in msg.triangles], dtype=np.int64)
        else:
            urdf = msg.data
    t0 = meshes[0][0] if relative else 0
    want = t0 + int(round(t_s * 1e9))
    stamp, mesh = min(meshes, key=lambda sm: abs(sm[0] - want))
    V = cloud_fields(mesh, ("x", "y", "z")) if mesh.width * mesh.height else np.zeros((0, 3), np.float32)
    model = load_robot_model(robot_description=urdf)
    _, pose_msg = min(poses, key=lambda sp: abs(sp[0] - stamp))
    robot = robot_triangles(model, transforms_from_pose_array(pose_msg))
    line = None
    if lines:
        ls, lm = min(lines, key=lambda sl: abs(sl[0] - stamp))
        if len(lm.points) == 2 and abs(ls - stamp) < 200_000_000:
            line = tuple(np.array([p.x, p.y, p.z]) for p in lm.points)
    t = (stamp - t0) * 1e-9
    return Scene(f"t = {t:.2f} s", V if len(V) else None, faces, robot, {}, line), t  # type: ignore[arg-type]
