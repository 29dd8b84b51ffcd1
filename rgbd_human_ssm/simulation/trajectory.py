# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""The scripted robot motion of the synthetic scenes: a smooth joint trajectory that ignores the people."""

from __future__ import annotations

import math

import numpy as np


def scripted_trajectory(lower: np.ndarray, upper: np.ndarray, t: float) -> np.ndarray:
    """Joint positions (n,) at time ``t`` s: slow sines around mid-range, within +-0.8 rad of it."""
    lo = np.where(np.isfinite(lower), lower, -math.pi)
    hi = np.where(np.isfinite(upper), upper, math.pi)
    mid = (lo + hi) / 2
    amp = np.minimum(0.8, (hi - lo) / 2 * 0.9)
    k = np.arange(len(lo))
    return mid + amp * np.sin(2 * math.pi * (0.1 + 0.03 * k) * t + k)
