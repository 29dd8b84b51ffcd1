# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Triangle meshes of collision primitives (URDF conventions), for ray casting and 3D scenes.

Product code: the separation monitor's robot depth (:class:`~rgbd_human_ssm.core.depth_scene.RobotDepthRenderer`)
and the report's 3D scenes (``tools/scene_export.py``) cast rays against them; the synthetic renderer
(``simulation/render.py``) draws them.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["primitive_mesh"]


def primitive_mesh(
    kind: str,
    size: NDArray | None = None,
    radius: float = 0.0,
    length: float = 0.0,
    vertices: NDArray | None = None,
    faces: NDArray | None = None,
) -> tuple[NDArray, NDArray]:
    """(V, F) of a collision primitive in its own frame (URDF conventions), for rendering."""
    import trimesh

    if kind == "box":
        m = trimesh.creation.box(extents=size)
    elif kind == "sphere":
        m = trimesh.creation.icosphere(subdivisions=2, radius=radius)
    elif kind == "cylinder":
        m = trimesh.creation.cylinder(radius=radius, height=length, sections=32)
    elif kind == "capsule":
        m = trimesh.creation.capsule(height=length, radius=radius, count=[16, 16])
    else:
        assert vertices is not None and faces is not None
        return np.asarray(vertices, dtype=np.float64), np.asarray(faces, dtype=np.int64)
    return np.asarray(m.vertices, dtype=np.float64), np.asarray(m.faces, dtype=np.int64)
