# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Image-sequence sources: the folder layout and the TUM RGB-D layout."""

from __future__ import annotations

import math
from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml

from rgbd_human_ssm.core.rgbd_sources import FolderSequence, SourceError, TumSequence, load_intrinsics_file

pytestmark = pytest.mark.unit

W, H = 32, 24


def write_folder(root: Path, n: int = 3, *, intrinsics: dict | None = None, depth_mm: int = 1500) -> Path:
    (root / "color").mkdir(parents=True)
    (root / "depth").mkdir()
    for i in range(n):
        rgb = np.zeros((H, W, 3), np.uint8)
        rgb[:, :, 0] = 10 * i  # red channel encodes the frame number
        rgb[:, :, 2] = 200
        cv2.imwrite(str(root / "color" / f"{i:05d}.png"), rgb[:, :, ::-1])
        depth = np.full((H, W), depth_mm + i, np.uint16)
        depth[0, 0] = 0
        cv2.imwrite(str(root / "depth" / f"{i:05d}.png"), depth)
    data = intrinsics or {"width": W, "height": H, "fx": 30.0, "fy": 30.0, "cx": 15.5, "cy": 11.5, "fps": 10}
    (root / "intrinsics.yaml").write_text(yaml.safe_dump(data))
    return root


def test_folder_sequence_reads_frames(tmp_path):
    seq = FolderSequence(write_folder(tmp_path / "seq"))
    assert len(seq) == 3
    f = seq.read(2)
    assert f.color.shape == (H, W, 3) and f.color[0, 0].tolist() == [20, 0, 200]  # RGB order
    assert f.depth_m[1, 1] == pytest.approx(1.502) and math.isnan(f.depth_m[0, 0])
    assert f.stamp_ns == 200_000_000  # fps 10
    assert f.registered


def test_folder_sequence_timestamps_and_extrinsics(tmp_path):
    intr = {
        "color": {"width": W, "height": H, "fx": 30.0, "fy": 30.0, "cx": 15.5, "cy": 11.5},
        "depth": {"width": W, "height": H, "fx": 28.0, "fy": 28.0, "cx": 15.5, "cy": 11.5},
        "T_color_depth": {"position": [0.05, 0, 0], "orientation": [0, 0, 0, 1]},
        "depth_scale": 0.0001,
    }
    root = write_folder(tmp_path / "seq", intrinsics=intr)
    (root / "timestamps.txt").write_text("1.0\n1.5\n2.25\n")
    seq = FolderSequence(root)
    f = seq.read(2)
    assert f.stamp_ns == 2_250_000_000 and not f.registered
    assert f.depth_m[1, 1] == pytest.approx(0.1502)
    assert f.T_color_depth[0, 3] == pytest.approx(0.05)


@pytest.mark.parametrize(
    ("mutate", "message"),
    [
        (lambda r: (r / "intrinsics.yaml").unlink(), "no intrinsics.yaml"),
        (lambda r: (r / "intrinsics.yaml").write_text("width: 32\n"), "missing"),
        (
            lambda r: (r / "intrinsics.yaml").write_text("width: 32\nheight: 24\nfx: 0\nfy: 0\ncx: 1\ncy: 1\n"),
            "focal lengths must be positive",
        ),
        (lambda r: (r / "timestamps.txt").write_text("1 2"), "2 times for 3 frames"),
        (lambda r: [p.unlink() for p in (r / "depth").glob("*.png")], "no frame has both"),
    ],
)
def test_folder_sequence_errors(tmp_path, mutate, message):
    root = write_folder(tmp_path / "seq")
    mutate(root)
    with pytest.raises(SourceError, match=message):
        FolderSequence(root)


def test_non_unit_extrinsic_quaternion_refused(tmp_path):
    intr = {
        "color": {"width": W, "height": H, "fx": 30.0, "fy": 30.0, "cx": 15.5, "cy": 11.5},
        "T_color_depth": {"position": [0, 0, 0], "orientation": [0, 0, 0, 3]},
    }
    p = tmp_path / "i.yaml"
    p.write_text(yaml.safe_dump(intr))
    with pytest.raises(SourceError, match="not of unit norm"):
        load_intrinsics_file(p)


def test_image_size_must_match_intrinsics(tmp_path):
    root = write_folder(
        tmp_path / "seq", intrinsics={"width": 64, "height": 48, "fx": 1.0, "fy": 1.0, "cx": 0, "cy": 0}
    )
    with pytest.raises(SourceError, match="intrinsics say 64x48"):
        FolderSequence(root).read(0)


def write_tum(root: Path) -> Path:
    (root / "rgb").mkdir(parents=True)
    (root / "depth").mkdir()
    rgb_lines, depth_lines = ["# color images", "# timestamp filename"], ["# depth maps"]
    for i in range(4):
        t_rgb, t_depth = 1305031102.175304 + i / 30, 1305031102.160407 + i / 30 + 0.004
        rgb = np.full((H, W, 3), 40 * i, np.uint8)
        cv2.imwrite(str(root / "rgb" / f"{t_rgb:.6f}.png"), rgb)
        cv2.imwrite(str(root / "depth" / f"{t_depth:.6f}.png"), np.full((H, W), 5000 * (i + 1), np.uint16))
        rgb_lines.append(f"{t_rgb:.6f} rgb/{t_rgb:.6f}.png")
        depth_lines.append(f"{t_depth:.6f} depth/{t_depth:.6f}.png")
    (root / "rgb.txt").write_text("\n".join(rgb_lines) + "\n")
    (root / "depth.txt").write_text("\n".join(depth_lines) + "\n")
    return root


def test_tum_sequence_pairs_and_scales(tmp_path):
    seq = TumSequence(write_tum(tmp_path / "rgbd_dataset_freiburg1_xyz"))
    assert len(seq) == 4
    f = seq.read(1)
    assert f.depth_m[3, 3] == pytest.approx(2.0)  # 10000 / 5000
    assert f.color_camera.fx == pytest.approx(517.3) and f.color_camera.width == W
    assert f.stamp_ns == int(f"{1305031102.175304 + 1 / 30:.6f}".replace(".", "")) * 1000  # exact, from the text


def test_tum_needs_known_calibration_or_a_file(tmp_path):
    root = write_tum(tmp_path / "my_recording")
    with pytest.raises(SourceError, match="give intrinsics_file"):
        TumSequence(root)
    (root / "rgb.txt").write_text("garbage-line-without-filename\n")
    with pytest.raises(SourceError, match="expected 'timestamp filename'"):
        TumSequence(root)
