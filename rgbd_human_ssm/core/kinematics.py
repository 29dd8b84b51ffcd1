# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Forward kinematics of a :class:`RobotModel` with pytorch-kinematics.

Inputs are positions of the model's *actuated* joints, shape (B, n_actuated) or (n_actuated,), radians or
metres, in ``RobotModel.actuated_joint_names`` order. Mimic joints are filled in here
(``multiplier * q_master + offset``) before the chain is evaluated. Outputs are 4x4 float64 transforms in
the robot's root-link frame: ``T_root_link`` (B, n_links, 4, 4) and ``T_root_shape`` (B, n_shapes, 4, 4).

The chain is built from the parsed :class:`RobotModel` (its joints' origins, axes and types, float64), not from
the URDF text: the URDF is parsed once, by :func:`rgbd_human_ssm.core.robot_model.load_robot_model`.
"""

from __future__ import annotations

import numpy as np
import pytorch_kinematics as pk
import torch
from numpy.typing import ArrayLike, NDArray

from .robot_model import RobotModel

__all__ = ["RobotKinematics", "build_chain"]

#: URDF joint type -> pytorch-kinematics joint type (a continuous joint is a revolute one without limits)
_PK_JOINT_TYPES = {"revolute": "revolute", "continuous": "revolute", "prismatic": "prismatic", "fixed": "fixed"}


def build_chain(model: RobotModel, dtype: torch.dtype = torch.float64) -> pk.Chain:
    """The pytorch-kinematics chain of ``model``: one frame per link, named like the link, rooted at
    ``model.root_link``; each joint's frame offset is its ``<origin>`` (``T_parent_joint``, m / rad) and its
    axis the unit ``<axis>`` in the joint frame. Frames are in ``dtype`` (float64: no float32 rounding of the
    origins, as pytorch-kinematics' own URDF reader does). Mimic joints appear as ordinary joints; the caller
    maps them onto their masters (:class:`RobotKinematics`).
    """
    frames = {name: pk.Frame(name, link=pk.Link(name)) for name in model.links}
    for j in model.joints:  # document order, so a link's children keep the URDF order (as pytorch-kinematics')
        frames[j.child].joint = pk.Joint(
            j.name,
            offset=pk.Transform3d(matrix=torch.as_tensor(j.origin, dtype=dtype), dtype=dtype),
            joint_type=_PK_JOINT_TYPES[j.type],
            axis=None if j.type == "fixed" else torch.as_tensor(j.axis, dtype=dtype),
            dtype=dtype,
            limits=None if j.type in ("fixed", "continuous") else (j.lower, j.upper),
            velocity_limits=None if j.type == "fixed" else (-j.velocity, j.velocity),
        )
        frames[j.parent].add_child(frames[j.child])
    return pk.Chain(frames[model.root_link], dtype=dtype)


class RobotKinematics:
    """Batched forward kinematics of every link and collision shape of a robot."""

    def __init__(self, model: RobotModel, dtype: torch.dtype = torch.float64) -> None:
        self.model = model
        self.dtype = dtype
        self.chain = build_chain(model, dtype)
        pk_names = list(self.chain.get_joint_parameter_names())
        act_index = {n: i for i, n in enumerate(model.actuated_joint_names)}
        # pk joint vector = M @ q_actuated + b (mimic joints are linear in their master).
        M = np.zeros((len(pk_names), len(act_index)))
        b = np.zeros(len(pk_names))
        for r, name in enumerate(pk_names):
            mult, off, cur = 1.0, 0.0, model.joint(name)
            while cur.mimic is not None:  # resolve chains of mimic joints
                off = off + mult * cur.mimic.offset
                mult = mult * cur.mimic.multiplier
                cur = model.joint(cur.mimic.joint)
            M[r, act_index[cur.name]] = mult
            b[r] = off
        self._identity_map = M.shape[0] == M.shape[1] and np.array_equal(M, np.eye(M.shape[0])) and not b.any()
        self._M = torch.as_tensor(M.T, dtype=dtype)  # (n_act, n_pk), so th = q @ M.T
        self._b = torch.as_tensor(b, dtype=dtype)
        frame_names = list(model.links)
        self._link_frames = self.chain.get_frame_indices(*frame_names)
        link_pos = {n: i for i, n in enumerate(frame_names)}
        self._shape_link = np.array([link_pos[s.link] for s in model.collision_shapes], dtype=np.int64)
        self._shape_origin = (
            np.stack([s.origin for s in model.collision_shapes]) if model.collision_shapes else np.zeros((0, 4, 4))
        )

    @property
    def n_joints(self) -> int:
        """Number of actuated joints (the input width)."""
        return len(self.model.actuated_joint_names)

    def link_transforms(self, q: ArrayLike) -> NDArray[np.float64]:
        """``T_root_link`` for every link: (B, n_links, 4, 4) (or (n_links, 4, 4) for a 1-D ``q``)."""
        qt = torch.as_tensor(np.asarray(q, dtype=np.float64), dtype=self.dtype)
        single = qt.ndim == 1
        qt = torch.atleast_2d(qt)
        if qt.shape[-1] != self.n_joints:
            raise ValueError(f"expected {self.n_joints} joint positions, got shape {tuple(qt.shape)}")
        with torch.inference_mode():
            th = qt if self._identity_map else qt @ self._M + self._b
            all_T = self.chain.forward_kinematics_tensor(th)  # (n_frames, B, 4, 4)
            out = all_T[self._link_frames].transpose(0, 1).numpy()
        return out[0] if single else out

    def shape_transforms(self, q: ArrayLike, T_world_root: ArrayLike | None = None) -> NDArray[np.float64]:
        """``T_world_shape`` for every collision shape: (B, n_shapes, 4, 4) (or (n_shapes, 4, 4)).

        ``T_world_root`` (4, 4) places the robot's root link in the world (identity if None).
        """
        T_link = self.link_transforms(q)
        T = T_link[..., self._shape_link, :, :] @ self._shape_origin
        if T_world_root is not None:
            T = np.asarray(T_world_root, dtype=np.float64) @ T
        return T
