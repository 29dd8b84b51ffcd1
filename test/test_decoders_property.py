# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Property tests of every message decoder and validator: for any input, each either returns a well-formed
result (shapes, dtypes, finite where promised) or raises its documented error type, never anything else.

The contracts (``check_*``) and the input strategies are ``ssm_testkit/decoder_properties.py``'s (its
docstring lists each decoder with its documented error); ``benchmarks/fuzz_decoders.py`` runs the same checks
for much longer, and on byte-mutated CDR messages.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from sensor_msgs.msg import PointCloud2, PointField
from std_msgs.msg import Header

from rgbd_human_ssm.ros.conversions import cloud_fields, decode_color_msg, decode_depth_msg, image_msg
from ssm_testkit.decoder_properties import (
    ACCEPTED,
    UR5E_XML,
    calib_dicts,
    calibration_text,
    camera_infos,
    check_bag,
    check_calibration_dict,
    check_calibration_yaml,
    check_camera_info,
    check_cloud,
    check_color,
    check_depth,
    check_intrinsics_dict,
    check_joint_state,
    check_pose,
    check_pose_array,
    check_quaternion,
    check_urdf,
    clouds,
    floats,
    images,
    intrinsics_dicts,
    joint_states,
    mutate_bag,
    mutated_text,
    pose_arrays,
    quaternions,
    seed_bag,
    small_floats,
)

pytestmark = pytest.mark.unit

QUICK = settings(max_examples=150, deadline=None, suppress_health_check=list(HealthCheck), database=None)


@QUICK
@given(images())
def test_colour_images(msg):
    check_color(msg)


@QUICK
@given(images())
def test_depth_images(msg):
    check_depth(msg)


@QUICK
@given(
    st.integers(1, 5),
    st.integers(1, 5),
    st.sampled_from(["rgb8", "bgr8", "mono8", "16UC1", "32FC1"]),
    st.integers(0, 5),
    st.booleans(),
    st.integers(0, 2**32 - 1),
)
def test_valid_images_decode_exactly(h, w, enc, pad, short_last_row, seed):
    """Any well-formed image (with row padding, the last row with or without it) decodes to its pixels."""
    rng = np.random.default_rng(seed)
    if enc in ("16UC1", "32FC1"):
        d = rng.uniform(0.2, 9.0, (h, w)).astype(np.float32)
        d[rng.random((h, w)) < 0.2] = np.nan
        dtype = "<u2" if enc == "16UC1" else "<f4"
        raw = np.where(np.isnan(d), 0, d * 1000).round().astype(dtype) if enc == "16UC1" else d.astype(dtype)
        truth = np.where(raw == 0, np.nan, raw.astype(np.float32) * (1e-3 if enc == "16UC1" else 1.0))
        truth[np.isnan(d)] = np.nan
        rows = raw.reshape(h, -1).view(np.uint8)
    else:
        c = 1 if enc == "mono8" else 3
        pix = rng.integers(0, 256, (h, w, c), dtype=np.uint8)
        truth = np.repeat(pix, 3, axis=2) if c == 1 else (pix[:, :, ::-1] if enc == "bgr8" else pix)
        rows = pix.reshape(h, -1)
    padded = np.hstack([rows, np.full((h, pad), 0xAB, np.uint8)])
    data = padded.tobytes()
    if short_last_row:
        data = data[: len(data) - pad]  # the last row without its padding
    msg = image_msg(np.zeros((h, w)), enc, Header(), data, padded.shape[1])
    if enc in ("16UC1", "32FC1"):
        assert check_depth(msg) == ACCEPTED
        assert np.allclose(decode_depth_msg(msg), truth, equal_nan=True, rtol=1e-6)
    else:
        assert check_color(msg) == ACCEPTED
        assert np.array_equal(decode_color_msg(msg), truth)


@QUICK
@given(camera_infos())
def test_camera_info(msg):
    check_camera_info(msg)


@QUICK
@given(intrinsics_dicts())
def test_intrinsics_files(data):
    check_intrinsics_dict(data)


@QUICK
@given(clouds(), st.sampled_from([("x", "y", "z"), ("x", "y", "z", "part"), ("x", "y", "z", "valid")]))
def test_point_clouds(msg, names):
    check_cloud(msg, names)


@QUICK
@given(
    st.lists(st.lists(st.floats(-100, 100), min_size=3, max_size=3), max_size=20),
    st.integers(1, 4),
    st.integers(0, 12),
    st.booleans(),
)
def test_valid_point_clouds_decode_exactly(pts, height, pad, big):
    """Organised (row padding) and big-endian clouds give back their points."""
    n = (len(pts) // height) * height
    P = np.array(pts[:n], dtype=np.float32).reshape(n, 3)
    w = n // height
    rows = (
        P.astype(">f4" if big else "<f4").reshape(height, w * 3).view(np.uint8)
        if n
        else np.zeros((height, 0), np.uint8)
    )
    data = np.hstack([rows, np.zeros((height, pad), np.uint8)]).tobytes()
    msg = PointCloud2(height=height, width=w, point_step=12, row_step=w * 12 + pad, is_bigendian=big)
    msg.fields = [PointField(name=c, offset=4 * i, datatype=PointField.FLOAT32, count=1) for i, c in enumerate("xyz")]
    msg.data = data
    assert check_cloud(msg) == ACCEPTED
    assert np.array_equal(cloud_fields(msg, ("x", "y", "z")), P)


@settings(max_examples=100, deadline=None, suppress_health_check=list(HealthCheck), database=None)
@given(joint_states())
def test_joint_states(msg):
    check_joint_state(msg)


@QUICK
@given(pose_arrays())
def test_pose_arrays(msg):
    check_pose_array(msg)


@QUICK
@given(st.one_of(quaternions(), st.lists(st.sampled_from([1e308, -1e308, 1e-200, 0.0, 1.0]), min_size=4, max_size=4)),
       st.booleans())  # fmt: skip
def test_quaternions(q, strict):
    check_quaternion(q, strict)


@QUICK
@given(st.lists(st.one_of(small_floats, floats), min_size=3, max_size=3), quaternions())
def test_camera_poses(position, quaternion):
    check_pose(position, quaternion)


@QUICK
@given(calib_dicts)
def test_calibration_dicts(data):
    check_calibration_dict(data)


@settings(max_examples=80, deadline=None, suppress_health_check=list(HealthCheck), database=None)
@given(mutated_text(calibration_text()))
def test_calibration_files(tmp_path_factory, text):
    check_calibration_yaml(text, tmp_path_factory.mktemp("cal", numbered=True))


@settings(max_examples=60, deadline=None, suppress_health_check=list(HealthCheck), database=None)
@given(mutated_text(UR5E_XML, max_edits=3))
def test_robot_descriptions(xml):
    check_urdf(xml)


@settings(max_examples=40, deadline=None, suppress_health_check=list(HealthCheck), database=None)
@given(st.data())
def test_mutated_bags(tmp_path_factory, data):
    bag = tmp_path_factory.mktemp("bag", numbered=True) / "b"
    mutate_bag(data, bag, seed_bag(bag), edits=3, chunk=16)
    check_bag(bag)
