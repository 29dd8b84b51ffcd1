# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""A bag's camera frames and ground truth, decoded and grouped by stamp (for the offline tools)."""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

import numpy as np

from ..core.camera import CameraIntrinsics
from .bag_io import BagError, read_bag

TOPICS = {
    "rgb": "/camera/color/image_raw",
    "depth": "/camera/aligned_depth_to_color/image_raw",
    "keypoints": "/ground_truth/human/keypoints",
    "mesh": "/ground_truth/human/mesh",
    "pelvis": "/ground_truth/human/pelvis",
    "separation": "/ground_truth/separation",
}


def decode_part(part: str, msg: object) -> object:
    """One message of :data:`TOPICS` decoded as :func:`load_frames` returns it."""
    from ..ros.conversions import decode_color_msg, decode_depth_msg, points_from_cloud

    if part == "rgb":
        return decode_color_msg(msg)
    if part == "depth":
        return decode_depth_msg(msg)
    if part in ("keypoints", "mesh"):
        return points_from_cloud(msg).astype(np.float64)
    if part == "pelvis":
        return np.array([msg.point.x, msg.point.y, msg.point.z])  # type: ignore[attr-defined]
    return {kv.key: kv.value for kv in msg.status[0].values}  # type: ignore[attr-defined]


def load_frames(bag: str | Path, parts: Iterable[str]) -> tuple[CameraIntrinsics, dict[int, dict]]:
    """``(camera, {stamp_ns: {part: value}})`` for the requested ``parts`` of :data:`TOPICS`.

    Values: ``rgb`` (H, W, 3) uint8; ``depth`` (H, W) float32 m; ``keypoints``, ``mesh`` (N, 3) float64 world;
    ``pelvis`` (3,); ``separation`` the ground truth's key/value dict. Raises BagError without camera_info.
    """
    from ..ros.conversions import stamp_to_ns

    parts = list(parts)
    unknown = set(parts) - set(TOPICS)
    if unknown:
        raise ValueError(f"unknown parts {sorted(unknown)} (use {sorted(TOPICS)})")
    by_topic = {TOPICS[p]: p for p in parts}
    frames: dict[int, dict] = {}
    cam: CameraIntrinsics | None = None
    for m in read_bag(bag, [*by_topic, "/camera/color/camera_info"]):
        msg = m.decode()
        if m.topic == "/camera/color/camera_info":
            cam = cam or CameraIntrinsics.from_k(msg.width, msg.height, msg.k)
            continue
        d = frames.setdefault(stamp_to_ns(msg.header.stamp), {})
        part = by_topic[m.topic]
        d[part] = decode_part(part, msg)
    if cam is None:
        raise BagError(f"{bag}: no /camera/color/camera_info")
    return cam, frames
