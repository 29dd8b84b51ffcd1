# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Message conversions: point clouds (with extra fields), images, camera info."""

from __future__ import annotations

import numpy as np
import pytest
from std_msgs.msg import Header

from rgbd_human_ssm.core.camera import CameraIntrinsics, ImageError
from rgbd_human_ssm.ros.conversions import camera_from_info, camera_info_msg, point_cloud, points_from_cloud

pytestmark = pytest.mark.unit


def test_point_cloud_round_trip_with_extra_fields():
    pts = np.array([[1.0, 2.0, 3.0], [-0.5, 0.25, 4.0]])
    msg = point_cloud(pts, Header(frame_id="world"), {"valid": np.array([1.0, 0.0])})
    assert [f.name for f in msg.fields] == ["x", "y", "z", "valid"] and msg.point_step == 16 and msg.width == 2
    assert points_from_cloud(msg) == pytest.approx(pts)
    raw = np.frombuffer(bytes(msg.data), "<f4").reshape(2, 4)
    assert raw[:, 3].tolist() == [1.0, 0.0]
    empty = point_cloud(np.zeros((0, 3)), Header())
    assert empty.width == 0 and points_from_cloud(empty).shape == (0, 3)


def test_cloud_without_xyz_is_refused():
    msg = point_cloud(np.zeros((1, 3)), Header())
    msg.fields = msg.fields[:2]
    with pytest.raises(ImageError, match=r"no float32 field\(s\) z"):
        points_from_cloud(msg)


def test_cloud_fields_reads_named_extra_fields():
    from rgbd_human_ssm.ros.conversions import cloud_fields

    pts = np.array([[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]])
    msg = point_cloud(pts, Header(), {"part": np.array([6.0, 7.0])})
    cols = cloud_fields(msg, ("x", "y", "z", "part"))
    assert cols.tolist() == [[1, 2, 3, 6], [4, 5, 6, 7]]
    with pytest.raises(ImageError, match="valid"):
        cloud_fields(msg, ("x", "valid"))


def test_camera_info_round_trip():
    cam = CameraIntrinsics(640, 480, 385.0, 386.0, 319.5, 239.5, "plumb_bob", (0.1, 0.0, 0.0, 0.0, 0.0))
    assert camera_from_info(camera_info_msg(cam, Header())) == cam
