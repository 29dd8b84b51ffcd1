# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""The Anny parametric body model (Apache-2.0, data in the wheel): shape, pose, mesh, keypoints, body parts.

Anny's body frame: metres, +Z up, the person faces -Y, +X is the person's left, the pelvis at the origin for
an identity root. ``world`` here is REP 103 (x forward, y left, z up); :data:`R_WORLD_BODY` turns a body that
faces -Y into one that faces +x. A body placed in the world is ``p_world = R_yaw @ R_WORLD_BODY @ p_body +
t``, with the feet on z = 0.

Everything runs on the CPU with ``skinning_method="lbs"`` (pure torch; no Warp compile). The first
``Anny()`` on a machine builds a cache (~2 min on 2 cores, ``$ANNY_CACHE_DIR`` or ``~/.cache/anny``); later ones load
in under a second. Nothing is downloaded.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import torch
from numpy.typing import NDArray

# the contracts (torch-free, in core/contracts.py), here for the body model's users
from .contracts import BODY_PARTS, COCO_KEYPOINTS, SHAPE_PARAMETERS, BodyPart

__all__ = ["BODY_PARTS", "COCO_KEYPOINTS", "SHAPE_PARAMETERS", "AnnyBody", "BodyPart", "Phenotype", "R_WORLD_BODY"]

#: Anny body frame (X left, Y back, Z up) -> REP 103 world (x forward, y left, z up) for a person facing +x.
R_WORLD_BODY = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])


@dataclass(frozen=True)
class Phenotype:
    """An adult body: height in metres, build in [0, 1] (0 slim, 0.5 average, 1 heavy), gender in [0, 1]
    (0 male, 1 female), age in years (18-90), muscle in [0, 1]. The fields are
    :data:`~rgbd_human_ssm.core.contracts.SHAPE_PARAMETERS`, in that order."""

    height_m: float = 1.75
    build: float = 0.45
    gender: float = 0.0
    age_years: float = 30.0
    muscle: float = 0.5

    def __post_init__(self) -> None:
        if not 1.40 <= self.height_m <= 2.10:
            raise ValueError(f"height_m must be 1.40-2.10 m for an adult, got {self.height_m}")
        if not 18 <= self.age_years <= 90:
            raise ValueError(f"age_years must be 18-90, got {self.age_years}")
        for name in ("build", "gender", "muscle"):
            v = getattr(self, name)
            if not 0.0 <= v <= 1.0:
                raise ValueError(f"{name} must be in [0, 1], got {v}")


def _age_param(years: float) -> float:
    """Anny's morphological age for adult years (anny.shape_distribution's piecewise-linear anchors)."""
    xs, ys = [18.0, 64.0, 110.0], [0.77, 0.83, 1.0]
    return float(np.interp(years, xs, ys))


def _rotation_between_np(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """The smallest rotation taking direction ``a`` to ``b`` (3x3), by Rodrigues' formula
    (antiparallel: pi about z)."""
    a = a / np.linalg.norm(a)
    b = b / np.linalg.norm(b)
    v = np.cross(a, b)
    c = float(a @ b)
    sv = float(np.linalg.norm(v))
    if sv < 1e-8:
        if c > 0:
            return np.eye(3)
        return np.diag([-1.0, -1.0, 1.0])  # pi about z
    k = v / sv
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    th = math.atan2(sv, c)
    return np.eye(3) + math.sin(th) * K + (1.0 - math.cos(th)) * (K @ K)


class AnnyBody:
    """One Anny model (float32, CPU) with helpers to shape, pose and place it.

    Attributes:
        faces: (27420, 3) int64 triangles.
        n_vertices: 13718.
        part_of_vertex: (13718,) int8 :class:`BodyPart` values (index into :data:`BODY_PARTS`).
        keypoint_names: the 23 COCO(+feet) keypoints of Anny's regressor.
    """

    def __init__(self, threads: int | None = None) -> None:
        import anny

        if threads is not None:
            torch.set_num_threads(threads)
        self._anny = anny
        self.model = anny.Anny(skinning_method="lbs").to(dtype=torch.float32)
        self.faces = self.model.faces.numpy().astype(np.int64)
        self.n_vertices = int(self.model.faces.max()) + 1
        self.bone_labels: list[str] = list(self.model.bone_labels)
        self._bone_index = {b: i for i, b in enumerate(self.bone_labels)}
        self.keypoints = anny.KeypointsRegressor.coco(self.model)
        self.keypoint_names: list[str] = list(self.keypoints.labels)
        if tuple(self.keypoint_names) != COCO_KEYPOINTS:
            raise RuntimeError(f"anny's keypoint order changed: {self.keypoint_names}")
        self.part_of_vertex = self._vertex_parts()
        self._ref_joints: dict[Phenotype, torch.Tensor] = {}
        # Anny's skinning weights as a sparse (V, bones) matrix: each vertex has at most 9 bones (2.5 on
        # average), so the blend of the bone transforms is a sparse product, ~4x faster than Anny's dense
        # einsum over all 104 bones (0.45 against 1.9 ms on this machine, one thread) and the same to float
        # rounding (test_body_model_skinning)
        with warnings.catch_warnings():  # ("sparse CSR support is in beta": the product used here is not)
            warnings.simplefilter("ignore", UserWarning)
            self._weights_csr = self.model.dense_vertex_bone_weights.to_sparse_csr()

    def skin(self, rest_vertices: torch.Tensor, bone_transforms: torch.Tensor) -> torch.Tensor:
        """Linear blend skinning: (1, V, 3) rest vertices and (1, 104, 4, 4) bone transforms (Anny's
        ``get_bone_transforms``) -> (1, V, 3) posed vertices, body frame, m."""
        n = bone_transforms.shape[1]
        blend = (self._weights_csr @ bone_transforms[0, :, :3, :].reshape(n, 12)).reshape(-1, 3, 4)
        return (torch.bmm(blend[..., :3], rest_vertices[0, :, :, None])[..., 0] + blend[..., 3])[None]

    # ------------------------------------------------------------------ shape
    @lru_cache(maxsize=64)  # noqa: B019 - one model per process, a handful of phenotypes
    def phenotype_kwargs(self, ph: Phenotype) -> dict[str, float]:
        """Anny phenotype parameters for a :class:`Phenotype` (height solved exactly: it is linear)."""
        base = {
            "gender": ph.gender,
            "age": _age_param(ph.age_years),
            "muscle": ph.muscle,
            "weight": ph.build,
            "proportions": 0.5,
        }
        a = self._anny.Anthropometry(self.model)
        with torch.no_grad():
            h = [
                float(a.height(self.model(phenotype_kwargs={**base, "height": v})["rest_vertices"])) for v in (0.0, 1.0)
            ]
        base["height"] = float(np.clip((ph.height_m - h[0]) / (h[1] - h[0]), 0.0, 1.0))
        return base

    # ------------------------------------------------------------------ pose
    def aim_pose(self, targets: Mapping[str, tuple[str, Sequence[float]]], ph: Phenotype) -> torch.Tensor:
        """(1, 104, 4, 4) pose whose segments point along body-frame directions.

        ``targets``: ``{bone: (end_bone, direction)}``: after posing, bone-head -> end_bone-head points along
        ``direction`` (body frame: X left, Y back, Z up). Other bones keep the reference (A-) pose.
        """
        if ph not in self._ref_joints:
            with torch.no_grad():
                out = self.model(phenotype_kwargs=self.phenotype_kwargs(ph))
            self._ref_joints[ph] = out["bone_poses"][0, :, :3, 3].double().numpy()
        J = self._ref_joints[ph]
        n = self.model.bone_count
        if not hasattr(self, "_parents_list"):
            self._parents_list = [int(p) for p in self.model.bone_parents]
        parents = self._parents_list
        # numpy, not torch: 104 small 3x3 products cost ~10x less (2.1 -> ~0.3 ms)
        D = np.repeat(np.eye(3)[None], n, axis=0)
        Vacc = D.copy()
        for c in range(1, n):
            p = parents[c]
            label = self.bone_labels[c]
            if label in targets:
                end, d = targets[label]
                r = J[self._bone_index[end]] - J[c]
                D[c] = _rotation_between_np(r, Vacc[p].T @ np.asarray(d, dtype=np.float64))
            Vacc[c] = Vacc[p] @ D[c]
        P = torch.eye(4, dtype=self.model.dtype).repeat(1, n, 1, 1)
        P[0, :, :3, :3] = torch.as_tensor(D, dtype=self.model.dtype)
        return P

    # ------------------------------------------------------------------ forward
    def forward(self, pose: torch.Tensor, ph: Phenotype) -> dict[str, NDArray[np.float64]]:
        """Vertices (V, 3), joints (104, 3) (bone heads) and keypoints (23, 3) in the body frame, metres."""
        with torch.no_grad():
            m = self.model
            # the rest shape depends on the phenotype only: computed once per phenotype (Anny's own forward
            # recomputes its blend shapes every call), then only the skinning runs
            if getattr(self, "_rest_key", None) != ph:
                _, phen, local, facial = m.get_tensor_inputs(None, self.phenotype_kwargs(ph), None, None)
                self._rest = m.get_rest_model(m._get_phenotype_blendshape_coefficients(phen, local, facial))
                self._rest_key = ph
            rest = self._rest
            pose_t = m.parse_delta_transforms_dict(pose)
            bone_transforms, bone_poses = m.get_bone_transforms(pose_t, rest["rest_bone_poses"])
            if pose_t.shape[0] == 1 and isinstance(bone_transforms, torch.Tensor):
                vertices = self.skin(rest["rest_vertices"][:1], bone_transforms)
            else:
                vertices = m.get_skinned_vertices(
                    bone_transforms=bone_transforms,
                    rest_vertices=rest["rest_vertices"].expand(pose_t.shape[0], -1, -1),
                )
            out = {**rest, "vertices": vertices, "bone_poses": bone_poses}
            kp = self.keypoints(out)
        return {
            "vertices": out["vertices"][0].double().numpy(),
            "joints": out["bone_poses"][0, :, :3, 3].double().numpy(),
            "keypoints": kp[0].double().numpy(),
        }

    def place(
        self, body: Mapping[str, NDArray[np.float64]], position_xy: Sequence[float], yaw: float
    ) -> dict[str, NDArray[np.float64]]:
        """Body-frame output to world: facing ``yaw`` (rad, about +z from +x), feet on z = 0 at ``position_xy``."""
        c, s = math.cos(yaw), math.sin(yaw)
        R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ R_WORLD_BODY
        floor = float(body["vertices"][:, 2].min())
        t = np.array([position_xy[0], position_xy[1], -floor])
        return {k: v @ R.T + t for k, v in body.items()}

    # ------------------------------------------------------------------ parts
    def _vertex_parts(self) -> NDArray[np.int8]:
        from anny.face_segmentation import get_face_segmentation_mask

        m = self.model
        dom = m.vertex_bone_indices.gather(1, m.vertex_bone_weights.argmax(1, keepdim=True))[:, 0].numpy()
        idx = {p.label: int(p) for p in BodyPart}

        def part(label: str) -> int:
            side = "left" if label.endswith(".L") else "right"
            if label.startswith("upperarm"):
                return idx[f"upper_arm_{side}"]
            if label.startswith("lowerarm"):
                return idx[f"forearm_{side}"]
            if label.startswith(("wrist", "finger", "metacarpal")):
                return idx[f"hand_{side}"]
            if label.startswith("upperleg"):
                return idx[f"thigh_{side}"]
            if label.startswith("lowerleg"):
                return idx[f"shin_{side}"]
            if label.startswith(("foot", "toe")):
                return idx[f"foot_{side}"]
            if label.startswith(("neck", "head", "eye")):
                return idx["head"]
            return idx["torso"]

        table = np.array([part(b) for b in self.bone_labels], dtype=np.int8)
        parts = table[dom]
        faces = self.faces
        for names, label in (
            (["head"], "head"),
            (["hand.L"], "hand_left"),
            (["hand.R"], "hand_right"),
            (["foot.L"], "foot_left"),
            (["foot.R"], "foot_right"),
        ):
            mask = get_face_segmentation_mask(m, names).numpy()
            parts[np.unique(faces[mask].ravel())] = idx[label]
        return parts

    def part_of_face(self, face: int) -> str:
        """Body part of a triangle (its first vertex's part), its label."""
        return BodyPart(int(self.part_of_vertex[self.faces[face, 0]])).label


#: Clothing colour groups of body parts (RGB in [0, 1]) for the renderer.
def part_colors(
    shirt: Sequence[float] = (0.15, 0.35, 0.70),
    trousers: Sequence[float] = (0.20, 0.20, 0.25),
    skin: Sequence[float] = (0.86, 0.67, 0.55),
    shoes: Sequence[float] = (0.10, 0.08, 0.06),
) -> NDArray[np.float64]:
    """(len(BODY_PARTS), 3) colours: skin for head and hands, a shirt, trousers and shoes."""
    table = {
        "head": skin,
        "hand_left": skin,
        "hand_right": skin,
        "foot_left": shoes,
        "foot_right": shoes,
        "thigh_left": trousers,
        "thigh_right": trousers,
        "shin_left": trousers,
        "shin_right": trousers,
    }
    return np.array([table.get(p, shirt) for p in BODY_PARTS], dtype=np.float64)
