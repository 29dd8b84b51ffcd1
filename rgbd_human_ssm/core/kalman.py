# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Constant-velocity Kalman filter over a parameter vector, with angle wrapping (ROS-free).

State: ``[x (n), v (n)]``. Process model: white acceleration noise of spectral density ``q`` per parameter
(units² / s³), so ``Q = q [[dt³/3, dt²/2], [dt²/2, dt]]``; measurement: ``z = x + noise(r)``. Parameters
flagged as angles (rad) have their innovation and state wrapped to (-pi, pi]. A parameter group (pose,
position, shape) is one filter with its own ``q`` and ``r``. ``predict`` alone (no measurement) lets the
uncertainty grow, which is how gaps (occlusion, missed detections) are bridged; :attr:`age` counts the time
since the last update.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["ConstantVelocityKalman", "wrap_angle"]


def wrap_angle(a: ArrayLike) -> NDArray[np.float64]:
    """Angles to (-pi, pi]."""
    a = np.asarray(a, dtype=np.float64)
    return np.pi - np.mod(np.pi - a, 2 * np.pi)


class ConstantVelocityKalman:
    """See the module docstring. ``q`` and ``r`` are scalars or (n,) arrays."""

    def __init__(
        self, n: int, q: ArrayLike, r: ArrayLike, angles: ArrayLike | None = None, initial_velocity_var: float = 1.0
    ) -> None:
        self.n = n
        self.q = np.broadcast_to(np.asarray(q, dtype=np.float64), (n,)).copy()
        self.r = np.broadcast_to(np.asarray(r, dtype=np.float64), (n,)).copy()
        if np.any(self.q < 0) or np.any(self.r <= 0):
            raise ValueError("q must be >= 0 and r > 0")
        self.angles = np.zeros(n, bool) if angles is None else np.asarray(angles, dtype=bool)
        self.initial_velocity_var = initial_velocity_var
        self.x: NDArray[np.float64] | None = None
        self.P: NDArray[np.float64] | None = None
        self.age = 0.0

    @property
    def initialized(self) -> bool:
        return self.x is not None

    @property
    def position(self) -> NDArray[np.float64]:
        assert self.x is not None
        return self.x[: self.n].copy()

    @property
    def velocity(self) -> NDArray[np.float64]:
        assert self.x is not None
        return self.x[self.n :].copy()

    @property
    def position_std(self) -> NDArray[np.float64]:
        assert self.P is not None
        return np.sqrt(np.diag(self.P)[: self.n])

    @property
    def velocity_std(self) -> NDArray[np.float64]:
        assert self.P is not None
        return np.sqrt(np.diag(self.P)[self.n :])

    def reset(self) -> None:
        self.x, self.P, self.age = None, None, 0.0

    def predict(self, dt: float) -> None:
        if self.x is None or self.P is None:
            return
        if dt < 0:
            raise ValueError(f"dt must be >= 0, got {dt}")
        n = self.n
        F = np.eye(2 * n)
        F[:n, n:] = np.eye(n) * dt
        Q = np.zeros((2 * n, 2 * n))
        Q[:n, :n] = np.diag(self.q * dt**3 / 3)
        Q[:n, n:] = Q[n:, :n] = np.diag(self.q * dt**2 / 2)
        Q[n:, n:] = np.diag(self.q * dt)
        self.x = F @ self.x
        self.x[:n][self.angles] = wrap_angle(self.x[:n][self.angles])
        self.P = F @ self.P @ F.T + Q
        self.age += dt

    def update(self, z: ArrayLike, r_scale: ArrayLike | None = None) -> None:
        """Fuse a measurement ``z`` (n,); NaN entries are skipped; ``r_scale`` scales ``r`` per entry."""
        z = np.asarray(z, dtype=np.float64)
        n = self.n
        r = self.r * (1.0 if r_scale is None else np.asarray(r_scale, dtype=np.float64))
        if self.x is None:
            x0 = np.where(np.isfinite(z), z, 0.0)
            self.x = np.concatenate([x0, np.zeros(n)])
            self.P = np.diag(np.concatenate([np.where(np.isfinite(z), r, 1e6), np.full(n, self.initial_velocity_var)]))
            self.age = 0.0
            return
        assert self.P is not None
        idx = np.flatnonzero(np.isfinite(z))
        if len(idx) == 0:
            return
        H = np.zeros((len(idx), 2 * n))
        H[np.arange(len(idx)), idx] = 1.0
        y = z[idx] - self.x[idx]
        ang = self.angles[idx]
        y[ang] = wrap_angle(y[ang])
        S = H @ self.P @ H.T + np.diag(r[idx])
        K = np.linalg.solve(S, H @ self.P).T
        self.x = self.x + K @ y
        self.x[:n][self.angles] = wrap_angle(self.x[:n][self.angles])
        self.P = (np.eye(2 * n) - K @ H) @ self.P
        self.age = 0.0
