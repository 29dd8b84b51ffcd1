# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Independent forward-kinematics oracle from Denavit-Hartenberg tables (numpy only, no URDF, no
pytorch-kinematics). Lengths in metres, angles in radians."""

from __future__ import annotations

import numpy as np


def _rz(t: float) -> np.ndarray:
    c, s = np.cos(t), np.sin(t)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])


def _rx(t: float) -> np.ndarray:
    c, s = np.cos(t), np.sin(t)
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])


def _t(x: float, y: float, z: float) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T


def standard_dh(q, a, d, alpha) -> list[np.ndarray]:
    """Frames 0..n of standard DH: T_i = Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i); returns [T_0_0, ..., T_0_n]."""
    T = np.eye(4)
    out = [T]
    for qi, ai, di, al in zip(q, a, d, alpha, strict=True):
        T = T @ _rz(qi) @ _t(0, 0, di) @ _t(ai, 0, 0) @ _rx(al)
        out.append(T)
    return out


def modified_dh(q, a_prev, d, alpha_prev) -> list[np.ndarray]:
    """Frames 0..n of modified (Craig) DH: T_i = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(q_i) Tz(d_i)."""
    T = np.eye(4)
    out = [T]
    for qi, ai, di, al in zip(q, a_prev, d, alpha_prev, strict=True):
        T = T @ _rx(al) @ _t(ai, 0, 0) @ _rz(qi) @ _t(0, 0, di)
        out.append(T)
    return out


# Published tables (the same numbers the issue and the URDF comments cite).
UR5E = {
    "a": (0.0, -0.425, -0.3922, 0.0, 0.0, 0.0),
    "d": (0.1625, 0.0, 0.0, 0.1333, 0.0997, 0.0996),
    "alpha": (np.pi / 2, 0.0, 0.0, np.pi / 2, -np.pi / 2, 0.0),
}
INDY_RP2 = {
    "alpha": tuple(np.deg2rad([0, -90, 90, -90, 90, -90, 90])),
    "a": (0.0,) * 7,
    "d": (0.300, -0.1935, 0.450, 0.190, 0.350, -0.183, 0.228),
}
