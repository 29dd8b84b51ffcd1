# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Validation and merging of joint-state messages (ROS-free).

A message is ``(names, positions, stamp_ns)``: joint names, positions in rad or m, and its header stamp in
integer nanoseconds. :class:`JointStateTracker` keeps the last known position of every actuated joint of a
:class:`RobotModel`; a message may name any subset in any order. A message is either accepted whole or
rejected whole (:class:`JointStateRejected`, with a reason naming the fault), so a bad message never
half-updates the state.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .robot_model import RobotModel

__all__ = ["JointStateRejected", "JointStateTracker", "JointUpdate"]


class JointStateRejected(ValueError):
    """A joint-state message that was dropped; ``reason`` is a short machine-readable code."""

    def __init__(self, reason: str, detail: str) -> None:
        super().__init__(f"{reason}: {detail}")
        self.reason = reason
        self.detail = detail


@dataclass(frozen=True)
class JointUpdate:
    """The state after an accepted message.

    Attributes:
        stamp_ns: the message's stamp, ns.
        positions: (n_actuated,) every actuated joint's position (rad or m), model order.
        updated: (n_actuated,) bool, the joints this message set.
        clamped: names of joints that were within the tolerance outside their limits, clamped.
        ignored: names in the message that are not actuated joints of the model (unknown or mimic).
    """

    stamp_ns: int
    positions: NDArray[np.float64]
    updated: NDArray[np.bool_]
    clamped: tuple[str, ...]
    ignored: tuple[str, ...]


class JointStateTracker:
    """Last known position of every actuated joint, updated from validated messages.

    Args:
        model: the robot.
        limit_tolerance: how far (rad or m) a position may lie outside its URDF limits and still be
            accepted (then clamped to the limit); further is a rejection.
        initial_positions: optional (n_actuated,) start state; without it a joint is unknown until a
            message names it, and :attr:`ready` is False until every joint is known.
    """

    def __init__(
        self,
        model: RobotModel,
        limit_tolerance: float = 0.02,
        initial_positions: Sequence[float] | None = None,
    ) -> None:
        if not (math.isfinite(limit_tolerance) and limit_tolerance >= 0.0):
            raise ValueError(f"limit_tolerance must be finite and >= 0, got {limit_tolerance}")
        self.model = model
        self.limit_tolerance = float(limit_tolerance)
        self._index = {n: i for i, n in enumerate(model.actuated_joint_names)}
        self._lower, self._upper = model.limits()
        n = len(self._index)
        self._positions = np.zeros(n)
        self._known = np.zeros(n, dtype=bool)
        if initial_positions is not None:
            init = np.asarray(initial_positions, dtype=np.float64)
            if init.shape != (n,) or not np.all(np.isfinite(init)):
                raise ValueError(f"initial_positions must be {n} finite numbers, got {init.tolist()}")
            if np.any(init < self._lower - self.limit_tolerance) or np.any(init > self._upper + self.limit_tolerance):
                raise ValueError("initial_positions lie outside the joint limits")
            self._positions = np.clip(init, self._lower, self._upper)
            self._known[:] = True
        self.last_stamp_ns: int | None = None

    @property
    def ready(self) -> bool:
        """True once every actuated joint has a known position."""
        return bool(self._known.all())

    @property
    def positions(self) -> NDArray[np.float64]:
        """(n_actuated,) a copy of the current positions (zeros where unknown)."""
        return self._positions.copy()

    def missing_joints(self) -> list[str]:
        """Names of the actuated joints no message has set yet."""
        names = self.model.actuated_joint_names
        return [names[i] for i in np.flatnonzero(~self._known)]

    def reset(self) -> None:
        """Forget the stamp history (e.g. after the clock jumped back on a bag loop); positions are kept."""
        self.last_stamp_ns = None

    def update(self, names: Sequence[str], positions: Sequence[float], stamp_ns: int) -> JointUpdate:
        """Validate one message and merge it into the state.

        Raises:
            JointStateRejected: ``length_mismatch``, ``duplicate_names``, ``non_finite``, ``unknown_names``,
                ``out_of_limits`` or ``stamp_backwards``; the state is unchanged.
        """
        names = list(names)
        pos = np.asarray(positions, dtype=np.float64).reshape(-1)
        if len(names) != pos.shape[0]:
            raise JointStateRejected("length_mismatch", f"{len(names)} names but {pos.shape[0]} positions")
        if len(set(names)) != len(names):  # (Counter: a long message must not cost O(n^2))
            dup = sorted(n for n, c in Counter(names).items() if c > 1)
            raise JointStateRejected("duplicate_names", f"joint names repeated: {dup[:8]}")
        if not np.all(np.isfinite(pos)):
            bad = [n for n, p in zip(names, pos, strict=True) if not math.isfinite(p)]
            raise JointStateRejected("non_finite", f"non-finite position for {bad}")
        idx = np.array([self._index.get(n, -1) for n in names], dtype=np.int64)
        known = idx >= 0
        if not names:
            raise JointStateRejected("unknown_names", "the message names no joints")
        if not known.any():
            shown = names[:8] + (["..."] if len(names) > 8 else [])
            raise JointStateRejected(
                "unknown_names",
                f"none of {shown} is an actuated joint of {self.model.name!r} "
                f"(expects {list(self.model.actuated_joint_names)})",
            )
        if self.last_stamp_ns is not None and stamp_ns < self.last_stamp_ns:
            raise JointStateRejected(
                "stamp_backwards",
                f"stamp {stamp_ns * 1e-9:.6f} s is {(self.last_stamp_ns - stamp_ns) * 1e-9:.6f} s "
                "before the previous accepted one",
            )
        k_idx = idx[known]
        k_pos = pos[known]
        lo, hi = self._lower[k_idx], self._upper[k_idx]
        tol = self.limit_tolerance
        outside = (k_pos < lo - tol) | (k_pos > hi + tol)
        if outside.any():
            j = int(np.flatnonzero(outside)[0])
            jname = self.model.actuated_joint_names[k_idx[j]]
            raise JointStateRejected(
                "out_of_limits",
                f"{jname}={k_pos[j]:.6g} is outside its limits [{lo[j]:.6g}, {hi[j]:.6g}] by more than {tol:g}",
            )
        clipped = np.clip(k_pos, lo, hi)
        clamped_mask = clipped != k_pos
        self._positions[k_idx] = clipped
        self._known[k_idx] = True
        self.last_stamp_ns = int(stamp_ns)
        updated = np.zeros_like(self._known)
        updated[k_idx] = True
        kn = [n for n, k in zip(names, known, strict=True) if k]
        return JointUpdate(
            stamp_ns=int(stamp_ns),
            positions=self._positions.copy(),
            updated=updated,
            clamped=tuple(n for n, c in zip(kn, clamped_mask, strict=True) if c),
            ignored=tuple(n for n, k in zip(names, known, strict=True) if not k),
        )
