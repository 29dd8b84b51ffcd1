# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""The body's girth from the measured surface, over frames (ROS-free).

The fit places the body model by its joints: the scale s' follows the person's size, but not their girth,
and the mesh's hidden side is only as wide as the model's. A heavy person modelled with the default
phenotype is up to ~7 cm too thin on each side of the waist (Anny: waist depth 0.238 m at the default, 0.377
m at build 1 / muscle 0), and that side, often the one facing the robot, is where the mesh alone measures.

:class:`GirthEstimator` compares the person's measured foreground points with the fitted mesh on the torso:
each point whose nearest vertex of the whole body is a torso vertex (a point nearest an arm is the arm's), its
signed offset from that vertex along the vertex's normal (positive: the measured surface lies outside the
mesh), on vertices that face the camera (the silhouette's flying pixels and grazing rays left out). The
median over a frame's points is one observation. Once ``min_frames`` observations have
accumulated, their median is compared with what each candidate body of :data:`GIRTH_FAMILY` would change at
the torso (the median offset of its rest-pose torso vertices from the current body's along the current
body's normals, scaled by s'); the candidate that explains the residual best becomes the body, when it moves
the surface by more than ``min_change``. Observations restart with each change (they are residuals against
the current body). A new track starts from the configured phenotype.

Frames: points and vertices in any one frame (world, m); rays are unit viewing directions in that frame.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from .body_model import AnnyBody, Phenotype
from .contracts import BODY_PARTS

__all__ = ["GIRTH_FAMILY", "GirthConfig", "GirthEstimator", "vertex_normals"]

#: (build, muscle) of the candidate bodies, slim to heavy; the default phenotype's (0.45, 0.5) among them.
#: Anny's weight alone moves the waist by ~1 cm at muscle 0.5; with the muscle lowered it spans a heavy body.
GIRTH_FAMILY: tuple[tuple[float, float], ...] = (
    (0.0, 0.5),
    (0.45, 0.5),
    (0.7, 0.3),
    (0.85, 0.15),
    (1.0, 0.0),
)


@dataclass(frozen=True)
class GirthConfig:
    """Parameters (m, frames)."""

    min_frames: int = 20  # observations before a change is considered
    max_offset: float = 0.15  # m: points farther than this from the torso along the normal are not its surface
    min_points: int = 15  # torso points a frame needs to count as an observation
    facing: float = 0.5  # least cosine between a vertex normal and the direction to the camera
    min_change: float = 0.01  # m at the torso (median): smaller changes of body are not made
    every: int = 2  # observe every this many calls (the cost: a KD-tree over the body, a query, 9 ms)
    window: int = 60  # the latest observations kept


def vertex_normals(V: NDArray[np.float64], F: NDArray[np.int64]) -> NDArray[np.float64]:
    """(V, 3) unit area-weighted vertex normals of the triangle mesh (V, 3) / (F, 3), outward for Anny's
    counter-clockwise faces."""
    fn = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    n = np.zeros_like(V)
    for k in range(3):
        np.add.at(n, F[:, k], fn)
    return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)


class GirthEstimator:
    """The girth of one tracked person (see the module docstring)."""

    def __init__(self, body: AnnyBody, base: Phenotype, config: GirthConfig | None = None) -> None:
        self.body = body
        self.base = base
        self.cfg = config or GirthConfig()
        self.torso = np.flatnonzero(body.part_of_vertex == BODY_PARTS.index("torso"))
        torso_set = np.zeros(body.n_vertices, bool)
        torso_set[self.torso] = True
        self._torso_faces = body.faces[torso_set[body.faces].all(axis=1)]
        self._is_torso = torso_set
        self.candidates = [replace(base, build=b, muscle=m) for b, m in GIRTH_FAMILY]
        if base not in self.candidates:
            self.candidates.append(base)
        self._rest: dict[Phenotype, NDArray[np.float64]] = {}
        self._offsets: tuple[Phenotype, NDArray[np.float64]] | None = None  # candidate_offsets of a current body
        self.current = base
        self.changes = 0  # bodies changed since the last reset
        self._obs: list[float] = []
        self._calls = 0

    def reset(self) -> None:
        """A new track: the configured phenotype, no observations."""
        self.current = self.base
        self._obs = []
        self._calls = 0
        self.changes = 0

    def _rest_vertices(self, ph: Phenotype) -> NDArray[np.float64]:
        """The candidate's rest-pose vertices (body frame, scale 1), computed once."""
        if ph not in self._rest:
            self._rest[ph] = self.body.forward(self.body.aim_pose({}, ph), ph)["vertices"]
        return self._rest[ph]

    def candidate_offsets(self) -> NDArray[np.float64]:
        """(K,) how far each candidate's torso surface lies outside the current body's (m at scale 1, median
        along the current body's rest-pose normals)."""
        if self._offsets is not None and self._offsets[0] == self.current:
            return self._offsets[1]
        V0 = self._rest_vertices(self.current)
        n0 = vertex_normals(V0, self.body.faces)[self.torso]
        off = np.array(
            [float(np.median(np.einsum("ij,ij->i", self._rest_vertices(c)[self.torso] - V0[self.torso], n0)))
             for c in self.candidates]
        )  # fmt: skip
        self._offsets = (self.current, off)
        return off

    def observe(
        self,
        vertices: NDArray[np.float64],
        points: NDArray[np.float64],
        rays: NDArray[np.float64],
    ) -> float | None:
        """One frame: the fitted mesh ``vertices`` (V, 3), the person's measured points (N, 3) and their unit
        viewing directions (N, 3, camera to point). Returns the frame's median torso offset (m; None when the
        frame is skipped or has too few torso points)."""
        from scipy.spatial import cKDTree

        c = self.cfg
        self._calls += 1
        if (self._calls - 1) % max(1, c.every) or len(points) < c.min_points:
            return None
        # each point's nearest vertex of the whole body: a point nearest an arm is the arm's, not the torso's
        d, k = cKDTree(vertices).query(points, distance_upper_bound=c.max_offset)
        ok = np.isfinite(d)
        ok[ok] = self._is_torso[k[ok]]
        if ok.sum() < c.min_points:
            return None
        k, P, R = k[ok], points[ok], rays[ok]
        n = vertex_normals(vertices, self._torso_faces)[k]  # (the torso's own triangles: its vertices' normals)
        facing = -np.einsum("ij,ij->i", n, R) >= c.facing
        off = np.einsum("ij,ij->i", P - vertices[k], n)
        use = facing & (np.abs(off) <= c.max_offset)
        if use.sum() < c.min_points:
            return None
        m = float(np.median(off[use]))
        self._obs = [*self._obs[-(c.window - 1) :], m]
        return m

    def update(self, scale: float) -> Phenotype | None:
        """The body to change to (None: keep the current one), from the observations so far and the fit's
        scale s'; a change restarts the observations."""
        c = self.cfg
        if len(self._obs) < c.min_frames or not np.isfinite(scale) or scale <= 0:
            return None
        residual = float(np.median(self._obs))
        offsets = self.candidate_offsets() * scale
        best = int(np.argmin(np.abs(offsets - residual)))
        if self.candidates[best] == self.current or abs(offsets[best]) < c.min_change:
            return None
        self.current = self.candidates[best]
        self._obs = []
        self.changes += 1
        return self.current
