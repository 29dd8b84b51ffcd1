# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Depth at 2D keypoints and their back-projection into measured 3D joints (ROS-free).

Depth images are (H, W) float32 metres with NaN = no depth, registered to the colour camera. Keypoints are
(K, 2) pixels (u, v). The depth of a keypoint is the median of the valid pixels in a ``window`` x ``window``
box around it that are inside the person mask (when one is given) and within ``depth_range``; at least
``min_valid`` such pixels are needed, else the keypoint has no depth. Points are in the camera's optical frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .camera import CameraIntrinsics

__all__ = ["KeypointDepth", "sample_keypoint_depth"]


@dataclass(frozen=True)
class KeypointDepth:
    """depth (K,) m (NaN where invalid); points (K, 3) optical frame, m (NaN where invalid); valid (K,);
    spread (K,) the median absolute deviation of the window's depths, m (a noise estimate)."""

    depth: NDArray[np.float64]
    points: NDArray[np.float64]
    valid: NDArray[np.bool_]
    spread: NDArray[np.float64]


def sample_keypoint_depth(
    depth_m: NDArray[np.floating],
    uv: NDArray[np.floating],
    camera: CameraIntrinsics,
    mask: NDArray[np.bool_] | None = None,
    window: int = 5,
    depth_range: tuple[float, float] = (0.3, 8.0),
    min_valid: int = 3,
    keypoint_valid: NDArray[np.bool_] | None = None,
) -> KeypointDepth:
    """Median depth in a window around each keypoint and the back-projected 3D point (see the module doc)."""
    if window < 1 or window % 2 == 0:
        raise ValueError(f"window must be odd and >= 1, got {window}")
    d = np.asarray(depth_m)  # (only the keypoints' windows are read: no whole-image pass)
    H, W = d.shape
    if (W, H) != (camera.width, camera.height):
        raise ValueError(f"depth is {W}x{H} but the camera is {camera.width}x{camera.height}")
    uv = np.asarray(uv, dtype=np.float64).reshape(-1, 2)
    K = len(uv)
    r = window // 2
    lo, hi = depth_range
    m = np.asarray(mask, dtype=bool) if mask is not None else None
    depth = np.full(K, np.nan)
    spread = np.full(K, np.nan)
    ok_in = np.all(np.isfinite(uv), axis=1)
    if keypoint_valid is not None:
        ok_in &= np.asarray(keypoint_valid, dtype=bool)
    for k in np.flatnonzero(ok_in):
        u, v = int(round(uv[k, 0])), int(round(uv[k, 1]))
        if u < 0 or v < 0 or u >= W or v >= H:
            continue
        u0, u1, v0, v1 = max(u - r, 0), min(u + r + 1, W), max(v - r, 0), min(v + r + 1, H)
        win = d[v0:v1, u0:u1].astype(np.float64)
        with np.errstate(invalid="ignore"):
            usable = np.isfinite(win) & (win >= lo) & (win <= hi)
        if m is not None:
            usable &= m[v0:v1, u0:u1]
        vals = win[usable]
        if len(vals) >= min_valid:
            med = float(np.median(vals))
            depth[k] = med
            spread[k] = float(np.median(np.abs(vals - med)))
    valid = np.isfinite(depth)
    points = np.full((K, 3), np.nan)
    if valid.any():
        points[valid] = camera.back_project(uv[valid], depth[valid])
    return KeypointDepth(depth, points, valid, spread)
