# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Mesh-recovery accuracy across viewing conditions, on generated clips (``benchmarks/mesh_sweep.py``; the
conditions' geometry: ``test/test_mesh_report.py``).

Each condition is a short clip: the person walks side-on across the camera's view (0.4 m/s, 1.2 m), stops
facing the camera with the arms out, and walks on; the robot stands behind the person (it does not occlude).
The camera is ``distance`` m (horizontal) from the middle of the path at ``height`` m, tilted down by
``tilt`` deg (``None``: aimed at the pelvis, 0.95 m). Depth quality varies by a multiple of the stereo noise
and the fraction of dropped (invalid) pixels. The sweeps (the issue's robustness list):

- distance 1, 1.5, 2, 3, 4 m (height 1.6 m, aimed at the pelvis)
- camera height 1.0, 1.5, 2.0, 2.5 m (3 m away, aimed at the pelvis)
- tilt 0, 15, 30, 45 deg (2.5 m high, 2.5 m away)
- depth: 3x noise, 10 % and 30 % of pixels dropped (2.5 m, 1.6 m high)

At 1 m the body does not fit in the image (a D455's 64 deg vertical view covers 1.25 m there): frames count
when half of the body's vertices are in view, and the in-view fraction is reported.
"""

from __future__ import annotations

import json
import math
import tempfile
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from rgbd_human_ssm.core.body_model import AnnyBody
from rgbd_human_ssm.simulation.synth import D455_640x480, PathMotion, SynthConfig, generate
from rgbd_human_ssm.tools.evaluate_mesh import evaluate_bag

PATH_CENTRE = (1.5, 0.0)  # world xy, m: in front of the robot, which stands at the origin
PELVIS_HEIGHT = 0.95  # m, where the camera is aimed when ``tilt`` is None


@dataclass(frozen=True)
class Condition:
    """One viewing condition. Lengths m, angles deg."""

    sweep: str
    label: str
    distance: float = 2.5
    height: float = 1.6
    tilt: float | None = None
    noise_scale: float = 1.0
    dropout: float = 0.003

    def tilt_deg(self) -> float:
        return math.degrees(math.atan2(self.height - PELVIS_HEIGHT, self.distance)) if self.tilt is None else self.tilt

    def synth_config(self, fps: float = 15.0, duration: float = 5.0, seed: int = 0) -> SynthConfig:
        cx, cy = PATH_CENTRE
        cam = (cx + self.distance, cy, self.height)
        target = (cx, cy, self.height - self.distance * math.tan(math.radians(self.tilt_deg())))
        base = SynthConfig()
        noise = replace(base.noise, sigma_disparity=base.noise.sigma_disparity * self.noise_scale, dropout=self.dropout)
        motion = PathMotion(
            ((cx, cy - 0.6), (cx, cy + 0.6)), speed=0.4, stops=((1.5, 1.5, "arms_out"),), face_target=(cam[0], cam[1])
        )
        return SynthConfig(
            scenario="walk_poses",
            duration=duration,
            fps=fps,
            seed=seed,
            camera=D455_640x480,
            camera_position=cam,
            camera_target=target,
            motion=motion,
            noise=noise,
            gt_mesh_every=1,
        )


def conditions() -> list[Condition]:
    """The sweeps of the module docstring."""
    out = [Condition("distance", f"{d:g} m", distance=d) for d in (1.0, 1.5, 2.0, 3.0, 4.0)]
    out += [Condition("height", f"{h:g} m", distance=3.0, height=h) for h in (1.0, 1.5, 2.0, 2.5)]
    out += [Condition("tilt", f"{t:g} deg", distance=2.5, height=2.5, tilt=t) for t in (0.0, 15.0, 30.0, 45.0)]
    out += [
        Condition("depth", "3x noise", noise_scale=3.0),
        Condition("depth", "10 % holes", dropout=0.10),
        Condition("depth", "30 % holes", dropout=0.30),
    ]
    return out


def run_sweep(
    out_dir: str | Path,
    only: str | None = None,
    fps: float = 15.0,
    duration: float = 5.0,
    body: AnnyBody | None = None,
    log: Any = print,
) -> list[dict[str, Any]]:
    """Generate and evaluate every condition (or those of sweep ``only``); write ``sweep.json`` in ``out_dir``."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    body = body or AnnyBody()
    results = []
    conds = [c for c in conditions() if only is None or c.sweep == only]
    if not conds:
        raise ValueError(f"no sweep named {only!r} (use distance, height, tilt or depth)")
    for i, c in enumerate(conds, 1):
        with tempfile.TemporaryDirectory() as tmp:
            bag = Path(tmp) / "clip"
            generate(c.synth_config(fps, duration), bag, body=body)
            ev = evaluate_bag(bag, body=body)
        rows = ev.rows()
        r: dict[str, Any] = {
            "sweep": c.sweep,
            "condition": c.label,
            "distance_m": c.distance,
            "height_m": c.height,
            "tilt_deg": round(c.tilt_deg(), 1),
            "frames_in_view": int(rows.sum()),
            "frames": ev.frames,
            "mean_in_view_fraction": float(np.mean(ev.in_view)) if ev.frames else float("nan"),
            "mesh": ev.mesh.summary(rows) if rows.any() else {},
            "skeleton": ev.skeleton.summary(rows) if rows.any() else {},
        }
        results.append(r)
        log(f"[{i}/{len(conds)}] {format_row(r)}")
    (out / "sweep.json").write_text(json.dumps(results, indent=2, allow_nan=True) + "\n")
    return results


HEADER = (
    f"{'sweep':<9}{'condition':<12}{'tilt':>6}{'frames':>8}  "
    f"{'mesh MPJPE med/p95':>19}{'hands med':>10}{'pelvis':>8}{'V2V':>7}  {'skel med/p95':>13}{'hands':>7}  (cm)"
)


def format_row(r: dict[str, Any]) -> str:
    m, s = r["mesh"], r["skeleton"]

    def cm(d: dict[str, float], k: str) -> str:
        v = d.get(k, float("nan"))
        return f"{v * 100:.1f}"

    return (
        f"{r['sweep']:<9}{r['condition']:<12}{r['tilt_deg']:>6.1f}{r['frames_in_view']:>5}/{r['frames']:<3}"
        f"{cm(m, 'mpjpe_median') + ' / ' + cm(m, 'mpjpe_p95'):>19}{cm(m, 'hands_median'):>10}"
        f"{cm(m, 'pelvis_median'):>8}{cm(m, 'v2v_median'):>7}  "
        f"{cm(s, 'mpjpe_median') + ' / ' + cm(s, 'mpjpe_p95'):>13}{cm(s, 'hands_median'):>7}"
    )
