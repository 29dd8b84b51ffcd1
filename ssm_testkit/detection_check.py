# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""How often the pose network finds the person in a bag with ground truth (``benchmarks/detection_check.py
BAG``, ``test/test_synth.py``).

A frame counts when the person is in view (at least half of the body's vertices project into the image) and
not occluded beyond half of the body (at least half of its silhouette visible), from the bag's
``/ground_truth/separation``. The person is *found* when BlazePose returns a pose whose visible landmarks lie
near the true keypoints: the median 2D distance of the 12 limb landmarks (shoulders, elbows, wrists, hips,
knees, ankles) to the projected truth is under 15 % of the true body height in pixels.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from rgbd_human_ssm.core.body_model import COCO_KEYPOINTS
from rgbd_human_ssm.core.pose_network import BLAZEPOSE_LANDMARKS, BlazePose
from rgbd_human_ssm.tools.bag_frames import load_frames
from rgbd_human_ssm.tools.bag_io import BagError, bag_info, read_bag, read_calibration

#: The 12 limb keypoints scored (shoulders, elbows, wrists, hips, knees, ankles).
LIMBS = COCO_KEYPOINTS[5:17]


@dataclass
class DetectionReport:
    """Counts and figures of one bag."""

    frames: int = 0
    eligible: int = 0
    found: int = 0
    detected_any: int = 0
    errors_px: list[float] = field(default_factory=list)
    ms: list[float] = field(default_factory=list)

    @property
    def rate(self) -> float:
        return self.found / self.eligible if self.eligible else float("nan")


def check_bag(
    bag: str | Path,
    min_visible: float = 0.5,
    min_in_view: float = 0.5,
    progress: Callable[[int, int], None] | None = None,
) -> DetectionReport:
    """Run BlazePose over every colour frame of ``bag`` and score it against the ground truth;
    ``progress(done, total)`` after each frame."""
    import time

    from rgbd_human_ssm.ros.conversions import decode_color_msg, stamp_to_ns

    calib = read_calibration(bag)
    if calib is None:
        raise BagError(f"{bag}: no calibration.yaml (needed to project the truth)")
    T_wc = calib.T_world_camera
    cam, frames = load_frames(bag, ["separation", "keypoints"])
    truth = {st: d["separation"] for st, d in frames.items() if "separation" in d}
    keypoints = {st: d["keypoints"] for st, d in frames.items() if "keypoints" in d}
    if not truth:
        raise BagError(f"{bag}: no /ground_truth/separation: not a generated bag")
    rep = DetectionReport()
    idx_bp = [BLAZEPOSE_LANDMARKS.index(n) for n in LIMBS]
    idx_gt = [COCO_KEYPOINTS.index(n) for n in LIMBS]
    total = bag_info(bag).counts.get("/camera/color/image_raw", 0)
    with BlazePose(tracking=True) as net:
        for m in read_bag(bag, ["/camera/color/image_raw"]):
            img = m.decode()
            stamp = stamp_to_ns(img.header.stamp)
            rgb = decode_color_msg(img)
            t = time.perf_counter()
            det = net.detect(rgb)
            rep.ms.append((time.perf_counter() - t) * 1e3)
            rep.frames += 1
            if progress is not None:
                progress(rep.frames, total)
            gt = truth.get(stamp)
            if gt is None or stamp not in keypoints:
                continue
            if det is not None:
                rep.detected_any += 1
            if float(gt.get("visible_fraction", 0)) < min_visible or float(gt.get("in_view_fraction", 0)) < min_in_view:
                continue
            rep.eligible += 1
            if det is None:
                continue
            kc = (keypoints[stamp] - T_wc[:3, 3]) @ T_wc[:3, :3]
            uv = cam.project(kc)
            height_px = float(np.ptp(uv[:, 1]))
            err = float(np.median(np.linalg.norm(det.keypoints_2d[idx_bp] - uv[idx_gt], axis=1)))
            rep.errors_px.append(err)
            if err < 0.15 * max(height_px, 1.0):
                rep.found += 1
    return rep
