# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Camera model, image decoding/validation, registration, pairing and depth filters (ROS-free)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rgbd_human_ssm.core.camera import (
    CameraIntrinsics,
    DepthFilter,
    ImageError,
    StampPairer,
    decode_color,
    decode_depth,
    encode_depth,
    register_depth,
)

pytestmark = pytest.mark.unit

CAM = CameraIntrinsics(64, 48, 50.0, 52.0, 31.5, 23.5)


def test_intrinsics_validation():
    with pytest.raises(ImageError, match="all zeros"):
        CameraIntrinsics.from_k(640, 480, [0.0] * 9)
    with pytest.raises(ImageError, match="focal lengths must be positive"):
        CameraIntrinsics(640, 480, -1.0, 1.0, 0, 0)
    with pytest.raises(ImageError, match="size must be positive"):
        CameraIntrinsics(0, 480, 1.0, 1.0, 0, 0)
    with pytest.raises(ImageError, match="9 numbers"):
        CameraIntrinsics.from_k(640, 480, [1.0] * 8)
    with pytest.raises(ImageError, match="missing"):
        CameraIntrinsics.from_dict({"width": 1})


def test_projection_against_hand_values():
    p = np.array([[1.0, 0.5, 2.0]])
    uv = CAM.project(p)
    assert uv[0] == pytest.approx([50.0 * 0.5 + 31.5, 52.0 * 0.25 + 23.5])
    assert CAM.back_project(uv, p[:, 2]) == pytest.approx(p)
    rays = CAM.rays()
    assert rays.shape == (48, 64, 3) and rays[23, 31] == pytest.approx([-0.5 / 50.0, -0.5 / 52.0, 1.0])


def _pack(img: np.ndarray, pad: int = 0) -> tuple[bytes, int]:
    rows = img.reshape(img.shape[0], -1)
    padded = np.hstack([rows, np.zeros((rows.shape[0], pad), rows.dtype)]) if pad else rows
    return padded.tobytes(), padded.shape[1] * padded.itemsize


@pytest.mark.parametrize("pad", [0, 3])
def test_decode_color_encodings(pad):
    rgb = np.random.default_rng(0).integers(0, 255, (4, 5, 3), dtype=np.uint8)
    data, step = _pack(rgb, pad)
    assert np.array_equal(decode_color("rgb8", 4, 5, step, data), rgb)
    data, step = _pack(rgb[:, :, ::-1].copy(), pad)
    assert np.array_equal(decode_color("bgr8", 4, 5, step, data), rgb)
    rgba = np.dstack([rgb, np.full((4, 5), 7, np.uint8)])
    data, step = _pack(rgba, pad)
    assert np.array_equal(decode_color("rgba8", 4, 5, step, data), rgb)
    gray = rgb[:, :, 0].copy()
    data, step = _pack(gray, pad)
    assert np.array_equal(decode_color("mono8", 4, 5, step, data), np.repeat(gray[:, :, None], 3, 2))


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("yuv422", 2, 2, 4, bytes(8)), "not supported"),
        (("rgb8", 0, 2, 6, b""), "zero size"),
        (("rgb8", 2, 2, 5, bytes(10)), "step 5 is less than"),
        (("rgb8", 2, 2, 6, bytes(7)), "truncated"),
        (("rgb8", 2, 2, 6, bytes(20)), "expected step*height"),
    ],
)
def test_decode_color_errors(args, message):
    with pytest.raises(ImageError, match=message.replace("*", r"\*")):
        decode_color(*args)


def test_decode_depth_units_and_invalid():
    mm = np.array([[0, 1000], [2500, 65535]], dtype="<u2")
    d = decode_depth("16UC1", 2, 2, 4, mm.tobytes())
    assert math.isnan(d[0, 0]) and d[0, 1] == pytest.approx(1.0) and d[1, 0] == pytest.approx(2.5)
    big = mm.astype(">u2")
    assert np.allclose(decode_depth("16UC1", 2, 2, 4, big.tobytes(), is_bigendian=1), d, equal_nan=True)
    f = np.array([[0.0, np.nan], [np.inf, 1.25]], dtype="<f4")
    d = decode_depth("32FC1", 2, 2, 8, f.tobytes())
    assert np.isnan(d[:1]).all() and np.isnan(d[1, 0]) and d[1, 1] == pytest.approx(1.25)
    with pytest.raises(ImageError, match="negative"):
        decode_depth("32FC1", 1, 1, 4, np.array([-1.0], "<f4").tobytes())
    with pytest.raises(ImageError, match="not supported"):
        decode_depth("8UC1", 1, 1, 1, b"\x00")


@pytest.mark.parametrize("encoding", ["16UC1", "32FC1"])
def test_encode_decode_round_trip(encoding):
    d = np.array([[np.nan, 0.5], [1.234, 7.0]], dtype=np.float32)
    data, step = encode_depth(d, encoding)
    back = decode_depth(encoding, 2, 2, step, data)
    tol = 0.0005 if encoding == "16UC1" else 1e-7
    assert np.allclose(back, d, atol=tol, equal_nan=True)


@settings(max_examples=300, deadline=None)
@given(
    enc=st.sampled_from(["rgb8", "bgr8", "mono8", "rgba8", "16UC1", "32FC1", "mono16", "bad", ""]),
    h=st.integers(-2, 6),
    w=st.integers(-2, 6),
    step=st.integers(-4, 40),
    data=st.binary(max_size=200),
    big=st.integers(0, 1),
)
def test_decoders_never_fail_other_than_image_error(enc, h, w, step, data, big):
    """Property (a fuzz of the decoders): any input gives an array of the declared shape or an ImageError."""
    for fn in (decode_color, decode_depth):
        try:
            out = fn(enc, h, w, step, data, big)
        except ImageError:
            continue
        assert out.shape[:2] == (h, w)


def test_registration_against_analytic_shift():
    """A fronto-parallel plane at 2 m seen by a depth camera 5 cm to the colour camera's left: in the colour
    camera the plane is still at 2 m, and nothing lands on the columns the baseline hides."""
    cam = CameraIntrinsics(80, 60, 60.0, 60.0, 39.5, 29.5)
    depth = np.full((60, 80), 2.0, np.float32)
    T = np.eye(4)
    T[0, 3] = -0.05  # depth origin is at x = -5 cm in the colour frame
    reg = register_depth(depth, cam, cam, T)
    valid = np.isfinite(reg)
    assert np.allclose(reg[valid], 2.0)
    shift = 60.0 * 0.05 / 2.0  # 1.5 px to the left
    cols = np.flatnonzero(valid.any(axis=0))
    assert cols.max() == pytest.approx(79 - math.ceil(shift - 0.5), abs=1)
    ident = register_depth(depth, cam, cam, np.eye(4))
    assert np.allclose(ident, depth)


def test_registration_keeps_the_nearest_surface():
    cam = CameraIntrinsics(40, 30, 30.0, 30.0, 19.5, 14.5)
    depth = np.full((30, 40), 3.0, np.float32)
    depth[10:20, 10:20] = 1.0  # an object in front
    T = np.eye(4)
    T[0, 3] = 0.1
    reg = register_depth(depth, cam, cam, T)
    assert np.nanmin(reg) == pytest.approx(1.0) and np.nanmax(reg) == pytest.approx(3.0)
    # the object's columns 10..19 move right by fx*0.1/1 = 3 px (to 13..22), the background by fx*0.1/3 = 1 px;
    # where both land the object (nearer) wins
    assert reg[15, 22] == pytest.approx(1.0) and reg[15, 13] == pytest.approx(1.0)
    assert reg[15, 23] == pytest.approx(3.0)
    # the background behind the object was never seen by the depth camera: a shadow of no depth, not a guess
    assert np.isnan(reg[15, 11:13]).all() and reg[15, 10] == pytest.approx(3.0)


def test_registration_size_check():
    with pytest.raises(ImageError, match="depth image is"):
        register_depth(np.ones((10, 10), np.float32), CAM, CAM, np.eye(4))


def test_pairer_pairs_nearest_within_tolerance():
    p: StampPairer[str] = StampPairer(tolerance_ns=10)
    assert p.add_color(100, "c100") == []
    assert p.add_depth(95, "d95") == []  # a nearer depth frame may still come
    out = p.add_depth(104, "d104")
    assert out == [(100, "c100", 104, "d104")]
    assert p.add_depth(150, "d150") == []
    assert p.add_color(130, "c130") == []  # nearest depth 150 is 20 away: dropped
    assert p.dropped >= 1


@settings(max_examples=200, deadline=None)
@given(
    colors=st.lists(st.integers(0, 10_000), max_size=40),
    depths=st.lists(st.integers(0, 10_000), max_size=40),
    tol=st.integers(0, 300),
    order=st.randoms(use_true_random=False),
)
def test_pairer_properties(colors, depths, tol, order):
    events = [("c", s) for s in colors] + [("d", s) for s in depths]
    order.shuffle(events)
    p: StampPairer[int] = StampPairer(tolerance_ns=tol, max_buffer=8)
    pairs = []
    for kind, s in events:
        pairs += p.add_color(s, s) if kind == "c" else p.add_depth(s, s)
        assert len(p._color) <= 8 and len(p._depth) <= 8  # bounded memory
    for cs, c, ds, d in pairs:
        assert abs(cs - ds) <= tol and c == cs and d == ds
    used_depth = [ds for _, _, ds, _ in pairs]
    assert len(used_depth) <= len(depths)


def test_temporal_filter_reduces_noise_and_keeps_holes():
    rng = np.random.default_rng(1)
    f = DepthFilter(temporal_window=8)
    truth = np.full((40, 40), 2.0, np.float32)
    out = None
    for _ in range(8):
        noisy = truth + rng.normal(0, 0.01, truth.shape).astype(np.float32)
        noisy[0, 0] = np.nan
        out = f(noisy)
    assert np.isnan(out[0, 0])
    assert np.nanstd(out - truth) < 0.5 * 0.01  # ~1/sqrt(8) = 0.35 of the input noise
    with pytest.raises(ValueError):
        DepthFilter(temporal_window=0)


@pytest.mark.parametrize("kind", ["median", "gaussian"])
def test_spatial_filters_use_valid_pixels_only(kind):
    d = np.full((20, 20), 1.5, np.float32)
    d[5, 5] = np.nan
    d[10, 10] = 9.0  # an outlier
    out = DepthFilter(spatial=kind, kernel=5)(d)
    assert np.isnan(out[5, 5])  # invalid stays invalid
    assert out[5, 6] == pytest.approx(1.5, abs=1e-5)  # the hole does not pull its neighbours to 0
    if kind == "median":
        assert out[10, 10] == pytest.approx(1.5)
