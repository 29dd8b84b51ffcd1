# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Depth error model of an active-stereo RGB-D camera (RealSense D455-like).

Product code, in ``core``: the separation monitor's depth scene (``core/depth_scene.py``) takes its noise
tolerances from :meth:`StereoDepthNoise.sigma_z` (the sensor's sigma(z)), and ``rgbd-ssm synth``
(``simulation/synth.py``) applies the whole model to its exact depth.

The specification (what ``test/test_render.py`` checks):

* Disparity ``d = f b / z`` (f focal length in px, b baseline in m) gets Gaussian noise of ``sigma_disparity``
  px and is quantised to ``disparity_step`` px; depth is ``f b / d``. So the depth spread grows with z²:
  ``sigma_z ~= z^2 sigma_disparity / (f b)`` (8.6 mm at 2 m, 35 mm at 4 m for the D455 defaults), and the
  mean error is ~0 (the reciprocal's bias, ``z (sigma_d / d)^2``, is below 0.1 mm at 4 m).
* Output depth is rounded to 1 mm (the 16UC1 wire format).
* Invalid (no depth): beyond ``max_range`` or below ``min_range``; where the surface is seen at a grazing
  angle (beyond ``grazing_angle_deg`` from the ray, with probability rising to 1 at 90 degrees); random
  dropouts with probability ``dropout``; and near depth edges (> ``edge_jump`` m between neighbours) with
  probability ``edge_hole``.
* Flying pixels: at depth edges, with probability ``flying``, a pixel takes a depth uniformly between the
  near and the far side (what stereo matching does across a discontinuity).
* Every random draw is one per pixel of the image, whatever the scene: a pixel's noise depends on its own
  exact depth (and its neighbours', at edges) and the generator's state alone. So a scene rendered with and
  without one of its people has the same noise wherever that person is not (``benchmarks/multi_person.py``
  compares the two; one draw per flying pixel shifted every later draw, and the near person's depth noise with
  it).

Defaults: D455 baseline 95 mm; 0.08 px sub-pixel RMS (Intel's D400 datasheet gives <= 0.1 px); range
0.4-6 m at 640x480.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["StereoDepthNoise"]


@dataclass(frozen=True)
class StereoDepthNoise:
    """Parameters of the model (see the module docstring). Lengths in m, angles in degrees."""

    baseline: float = 0.095
    sigma_disparity: float = 0.08
    disparity_step: float = 1.0 / 32.0
    min_range: float = 0.4
    max_range: float = 6.0
    grazing_angle_deg: float = 75.0
    dropout: float = 0.003
    edge_jump: float = 0.10
    edge_hole: float = 0.3
    flying: float = 0.15

    def sigma_z(self, z: NDArray[np.float64] | float, focal_px: float) -> NDArray[np.float64] | float:
        """Predicted depth standard deviation (m) at depth z for focal length ``focal_px``."""
        return np.asarray(z) ** 2 * self.sigma_disparity / (focal_px * self.baseline)

    def apply(
        self,
        depth_m: NDArray[np.floating],
        focal_px: float,
        rng: np.random.Generator,
        cos_incidence: NDArray[np.floating] | None = None,
    ) -> NDArray[np.float32]:
        """Noisy (H, W) float32 depth, NaN = invalid, from exact depth (NaN/inf = nothing hit).

        ``cos_incidence`` (H, W) is |cos| of the angle between the viewing ray and the surface normal.
        """
        z = np.asarray(depth_m, dtype=np.float64)
        hit = np.isfinite(z) & (z > 0)
        fb = focal_px * self.baseline
        out = np.full(z.shape, np.nan)
        # every draw is one per pixel (not one per hit or flying pixel), so that a pixel's noise depends on its
        # own geometry only: the same scene with or without a second person has the same noise elsewhere
        zs = z[hit]
        disp = fb / zs + rng.normal(0.0, self.sigma_disparity, z.shape)[hit]
        if self.disparity_step > 0:
            disp = np.round(disp / self.disparity_step) * self.disparity_step
        with np.errstate(divide="ignore", invalid="ignore"):
            noisy = np.where(disp > 0, fb / disp, np.nan)
        out[hit] = np.round(noisy * 1000.0) / 1000.0

        # depth edges: 4-neighbour jumps in the exact depth
        zf = np.where(hit, z, 1e6)
        jump = np.zeros(z.shape, bool)
        near = np.zeros(z.shape)
        far = np.zeros(z.shape)
        padded = np.pad(zf, 1, mode="edge")  # no wrap-around at the image border
        h, w = z.shape
        for dv, du in ((-1, 0), (1, 0), (0, -1), (0, 1)):
            other = padded[1 + dv : 1 + dv + h, 1 + du : 1 + du + w]
            j = np.abs(other - zf) > self.edge_jump
            jump |= j
            near = np.where(j, np.minimum(zf, other), near)
            far = np.where(j, np.maximum(zf, other), far)
        edge = jump & hit
        u = rng.random(z.shape)
        between = rng.random(z.shape)
        fly = edge & (u < self.flying) & (far < 1e5)
        out[fly] = near[fly] + between[fly] * (far[fly] - near[fly])
        holes = edge & ~fly & (u < self.flying + self.edge_hole)
        out[holes] = np.nan

        if cos_incidence is not None:
            cos_limit = np.cos(np.deg2rad(self.grazing_angle_deg))
            c = np.clip(np.asarray(cos_incidence, dtype=np.float64), 0.0, 1.0)
            p_lost = np.clip((cos_limit - c) / max(cos_limit, 1e-9), 0.0, 1.0)
            out[rng.random(z.shape) < p_lost] = np.nan
        out[rng.random(z.shape) < self.dropout] = np.nan
        with np.errstate(invalid="ignore"):
            out[(out < self.min_range) | (out > self.max_range)] = np.nan
        return out.astype(np.float32)
