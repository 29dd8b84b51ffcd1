# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Shared timing helper of the benchmark scripts."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np


def measure(fn: Callable[[], object], iters: int, warmup: int = 50) -> np.ndarray:
    """Seconds per call: ``iters`` samples after ``warmup`` calls."""
    for _ in range(warmup):
        fn()
    out = np.empty(iters)
    for i in range(iters):
        t = time.perf_counter()
        fn()
        out[i] = time.perf_counter() - t
    return out


def summary(samples_s: np.ndarray, unit: str = "ms", per: int = 1) -> dict[str, float]:
    """``{"median_<unit>": .., "p95_<unit>": ..}`` of ``measure``'s samples in ``unit`` (s, ms or us), per
    item when one call handles ``per`` items (6 significant digits)."""
    a = np.asarray(samples_s) * ({"s": 1.0, "ms": 1e3, "us": 1e6}[unit] / per)
    return {f"median_{unit}": float(f"{np.median(a):.6g}"), f"p95_{unit}": float(f"{np.percentile(a, 95):.6g}")}


def cm(v: Any) -> str:
    """A length in m as cm for a table (one decimal); "–" when there is none (None, nan, inf)."""
    return "–" if v is None or (isinstance(v, float) and not math.isfinite(v)) else f"{100 * v:.1f}"


def pct(v: Any) -> str:
    """A fraction as a percentage for a table; "–" when there is none (None, nan, inf)."""
    return "–" if v is None or (isinstance(v, float) and not math.isfinite(v)) else f"{100 * v:.0f} %"


def figure(v: float) -> str:
    """A measured figure for a table, with the digits that matter at its size (0.012, 1.23, 12.3, 123)."""
    return f"{v:.3f}" if v < 0.1 else f"{v:.2f}" if v < 10 else f"{v:.1f}" if v < 100 else f"{v:.0f}"
