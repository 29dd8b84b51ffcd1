# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""``rgbd-ssm calibrate-floor BAG``: check the camera calibration against the floor the camera measures.

The bag's depth frames (``/camera/aligned_depth_to_color/image_raw``; at most ``max_frames`` of them, evenly
spread over the bag) are sampled on the analysis grid (every ``decimation``-th pixel, as ``rgbd-ssm
background`` does) and their per-cell median is taken (:meth:`BackgroundModel.learn`, without robot masks:
the robot stands on its table above the floor and does not make a floor-sized horizontal plane), so people
moving through do not count. The floor is fitted in those median points (:func:`floor_from_background`:
the lowest of the large near-horizontal planes) and compared with the calibration (:class:`FloorCheck`):
the camera's height above the floor ``z = floor_height`` and its tilt, measured against the calibration's.
A disagreement beyond the tolerances is flagged (the report says so; the command still succeeds), and the
corrected calibration (height, pitch and roll from the floor; yaw, x, y and the robot section kept) can be
written.

The calibration is ``BAG/calibration.yaml`` or ``calibration`` (a file of that schema, or a folder with one).
"""

from __future__ import annotations

import math
import shutil
import sys
import tempfile
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from ..core.camera import CameraIntrinsics
from ..core.depth_scene import AnalysisGrid, BackgroundModel
from ..core.floor import FloorCheck, FloorCheckResult, FloorNotFound, floor_from_background
from ..core.transforms import matrix_to_quat_xyzw
from .bag_frames import decode_part
from .bag_io import (
    BagError,
    BagSkip,
    Calibration,
    bag_info,
    read_bag,
    read_calibration,
    read_calibration_file,
    write_calibration,
)

DEPTH, INFO = "/camera/aligned_depth_to_color/image_raw", "/camera/color/camera_info"

__all__ = ["FloorCalibration", "NoFloor", "calibrate_floor", "corrected_calibration", "median_background", "save"]


class NoFloor(BagError):
    """The bag has no usable depth frames, or no floor was found in them (``rgbd-ssm calibrate-floor``: exit 2)."""


@dataclass(frozen=True)
class FloorCalibration:
    """What :func:`calibrate_floor` found: the check, the calibration checked and its file, the frames used."""

    result: FloorCheckResult
    calibration: Calibration
    calibration_path: Path
    frames: int
    background: BackgroundModel

    @property
    def proposed(self) -> Calibration:
        """The calibration corrected by the floor (:func:`corrected_calibration`)."""
        return corrected_calibration(self.calibration, self.result)


def _calibration(bag: Path, calibration: str | Path) -> tuple[Calibration, Path]:
    if calibration:
        path = Path(calibration)
        return read_calibration_file(path), path / "calibration.yaml" if path.is_dir() else path
    calib = read_calibration(bag)
    if calib is None:
        raise BagError(f"{bag}: no calibration.yaml (the camera's pose to check): give one with --calibration FILE")
    return calib, bag / "calibration.yaml"


def median_background(
    bag: str | Path,
    T_world_camera: np.ndarray,
    decimation: int = 4,
    max_frames: int = 300,
    progress: Callable[[int, int], None] | None = None,
) -> BackgroundModel:
    """The per-cell median depth of ``bag``'s depth frames (at most ``max_frames``, every k-th) on the
    analysis grid, as a :class:`BackgroundModel` posed at ``T_world_camera`` (4, 4).

    Raises:
        NoFloor: no camera_info or no usable depth frame.
        BagError: the bag cannot be read.
    """
    from ..ros.conversions import stamp_to_ns

    bag = Path(bag)
    if max_frames < 1:
        raise ValueError(f"max_frames must be >= 1, got {max_frames}")
    info = bag_info(bag)
    missing = [t for t in (DEPTH, INFO) if info.counts.get(t, 0) == 0]
    if missing:
        raise NoFloor(f"{bag}: no depth to fit the floor in (no messages on {', '.join(missing)})")

    def on_skip(s: BagSkip) -> None:
        print(f"warning: {s}", file=sys.stderr)

    cam: CameraIntrinsics | None = None
    for m in read_bag(bag, [INFO], on_skip=on_skip):
        try:
            msg = m.decode()
            cam = CameraIntrinsics.from_k(msg.width, msg.height, msg.k)
            break
        except Exception as exc:  # an undecodable message is skipped
            print(f"warning: skipped a {INFO} message: {type(exc).__name__}: {exc}", file=sys.stderr)
    if cam is None:
        raise NoFloor(f"{bag}: no valid {INFO} could be read")
    grid = AnalysisGrid(cam, decimation)
    total = info.counts[DEPTH]
    stride = max(1, math.ceil(total / max_frames))
    frames: list[np.ndarray] = []
    seen: set[int] = set()
    bad = 0
    for k, m in enumerate(read_bag(bag, [DEPTH], on_skip=on_skip)):
        if progress is not None:
            progress(k + 1, total)
        if k % stride:
            continue
        try:
            msg = m.decode()
            st = stamp_to_ns(msg.header.stamp)
            depth = decode_part("depth", msg)
        except Exception:  # an image that fails validation, or bad CDR
            bad += 1
            continue
        if np.shape(depth) != (cam.height, cam.width) or st in seen:
            bad += 1
            continue
        seen.add(st)
        frames.append(grid.sample(np.asarray(depth)).astype(np.float32))
    if not frames:
        raise NoFloor(f"{bag}: no depth frame could be used ({bad} unusable)")
    return BackgroundModel.learn(frames, cam, T_world_camera, decimation)


def calibrate_floor(
    bag: str | Path,
    calibration: str | Path = "",
    *,
    check: FloorCheck | None = None,
    decimation: int = 4,
    max_frames: int = 300,
    progress: Callable[[int, int], None] | None = None,
) -> FloorCalibration:
    """Fit the floor in ``bag``'s median depth and check the calibration against it (the module docstring).

    Raises:
        NoFloor: no usable depth, or no floor found.
        BagError: no calibration, or the bag cannot be read.
    """
    bag = Path(bag)
    check = check or FloorCheck()
    calib, path = _calibration(bag, calibration)
    T = calib.T_world_camera
    bg = median_background(bag, T, decimation, max_frames, progress)
    try:
        plane = floor_from_background(bg, T)
    except FloorNotFound as exc:
        raise NoFloor(f"{bag}: no floor found in the depth: {exc}") from exc
    return FloorCalibration(check.check(plane, T), calib, path, bg.frames, bg)


def corrected_calibration(calib: Calibration, result: FloorCheckResult) -> Calibration:
    """``calib`` with the camera pose of ``result.proposed_T_world_camera`` (everything else kept)."""
    P = result.proposed_T_world_camera
    return replace(
        calib,
        camera_position=tuple(float(v) for v in P[:3, 3]),  # type: ignore[arg-type]
        camera_orientation=tuple(float(v) for v in matrix_to_quat_xyzw(P)),  # type: ignore[arg-type]
    )


def save(calib: Calibration, path: str | Path) -> Path:
    """Write ``calib`` as a ``calibration.yaml`` file at ``path`` (a folder: ``path/calibration.yaml``)."""
    path = Path(path)
    calib = replace(  # plain floats (YAML cannot write numpy scalars)
        calib,
        camera_position=tuple(float(v) for v in calib.camera_position),  # type: ignore[arg-type]
        camera_orientation=tuple(float(v) for v in calib.camera_orientation),  # type: ignore[arg-type]
        robot_base_position=tuple(float(v) for v in calib.robot_base_position),  # type: ignore[arg-type]
        robot_base_orientation=tuple(float(v) for v in calib.robot_base_orientation),  # type: ignore[arg-type]
    )
    if path.is_dir():
        return write_calibration(path, calib)
    path.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=path.parent) as tmp:  # (write_calibration names its file itself)
        shutil.move(str(write_calibration(tmp, calib)), str(path))
    return path
