# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""RGB-D camera model and frame handling (ROS-free).

Conventions: images are row-major, ``(H, W)`` or ``(H, W, 3)``; pixel ``(u, v)`` = (column, row), the
centre of the top-left pixel at (0, 0). Camera frames follow REP 103's optical convention (x right, y down,
z forward). Depth is metres as float32, with NaN where there is no measurement (0 in ``16UC1`` and 0 or
NaN in ``32FC1`` on the wire both mean "no depth").
"""

from __future__ import annotations

import bisect
import math
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Generic, TypeVar

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "CameraIntrinsics",
    "DepthFilter",
    "ImageError",
    "StampPairer",
    "decode_color",
    "decode_depth",
    "encode_depth",
    "register_depth",
]

COLOR_ENCODINGS = ("rgb8", "bgr8", "rgba8", "bgra8", "mono8")
DEPTH_ENCODINGS = ("16UC1", "mono16", "32FC1")
#: Depth is only trusted within this range, m (a RealSense D455 reads 0.4-6 m well; farther is noise).
DEFAULT_DEPTH_RANGE = (0.1, 10.0)


class ImageError(ValueError):
    """An image or camera model that cannot be used; the message names the field and the problem."""


@dataclass(frozen=True)
class CameraIntrinsics:
    """A pinhole camera with optional plumb-bob / rational-polynomial distortion (ROS CameraInfo model).

    Attributes:
        width, height: image size, px.
        fx, fy, cx, cy: focal lengths and principal point, px.
        distortion_model: "plumb_bob", "rational_polynomial" or "" (none).
        d: distortion coefficients in OpenCV order.
    """

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    distortion_model: str = ""
    d: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        if self.width <= 0 or self.height <= 0:
            raise ImageError(f"camera size must be positive, got {self.width}x{self.height}")
        vals = (self.fx, self.fy, self.cx, self.cy)
        if not all(math.isfinite(v) for v in vals):
            raise ImageError(f"camera intrinsics must be finite, got fx,fy,cx,cy={vals}")
        if self.fx <= 0 or self.fy <= 0:
            raise ImageError(f"focal lengths must be positive (K all zeros?), got fx={self.fx}, fy={self.fy}")
        if not all(math.isfinite(v) for v in self.d):
            raise ImageError(f"distortion coefficients must be finite, got {self.d}")

    @property
    def K(self) -> NDArray[np.float64]:
        """3x3 camera matrix."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    @property
    def has_distortion(self) -> bool:
        return any(abs(v) > 0.0 for v in self.d)

    @classmethod
    def from_k(
        cls, width: int, height: int, k: Sequence[float], distortion_model: str = "", d: Sequence[float] = ()
    ) -> CameraIntrinsics:
        """From a row-major 3x3 K (9 numbers), as in sensor_msgs/CameraInfo."""
        k = [float(v) for v in k]
        if len(k) != 9:
            raise ImageError(f"K must have 9 numbers, got {len(k)}")
        if not any(k):
            raise ImageError("K is all zeros (an uncalibrated camera)")
        return cls(int(width), int(height), k[0], k[4], k[2], k[5], distortion_model, tuple(float(v) for v in d))

    @classmethod
    def from_dict(cls, data: dict) -> CameraIntrinsics:
        """From ``{width, height, fx, fy, cx, cy[, distortion_model, d]}`` (an intrinsics JSON/YAML file)."""
        try:
            return cls(
                int(data["width"]),
                int(data["height"]),
                float(data["fx"]),
                float(data["fy"]),
                float(data["cx"]),
                float(data["cy"]),
                str(data.get("distortion_model", "")),
                tuple(float(v) for v in data.get("d", ())),
            )
        except KeyError as exc:
            raise ImageError(f"intrinsics need width, height, fx, fy, cx, cy: missing {exc}") from exc
        except (TypeError, ValueError, OverflowError) as exc:  # (int(inf) is an OverflowError)
            raise ImageError(f"intrinsics values are not numbers: {exc}") from exc

    def scaled(self, width: int, height: int) -> CameraIntrinsics:
        """The same camera at another resolution."""
        sx, sy = width / self.width, height / self.height
        return CameraIntrinsics(
            width,
            height,
            self.fx * sx,
            self.fy * sy,
            (self.cx + 0.5) * sx - 0.5,
            (self.cy + 0.5) * sy - 0.5,
            self.distortion_model,
            self.d,
        )

    def project(self, points_cam: NDArray[np.float64]) -> NDArray[np.float64]:
        """(N, 3) points in the optical frame (m) to (N, 2) pixels (u, v); distortion is not applied."""
        p = np.asarray(points_cam, dtype=np.float64)
        z = p[:, 2]
        return np.stack([self.fx * p[:, 0] / z + self.cx, self.fy * p[:, 1] / z + self.cy], axis=1)

    def back_project(self, uv: NDArray[np.float64], depth_m: NDArray[np.float64]) -> NDArray[np.float64]:
        """(N, 2) pixels and (N,) depths (m, along z) to (N, 3) points in the optical frame."""
        uv = np.asarray(uv, dtype=np.float64)
        z = np.asarray(depth_m, dtype=np.float64)
        return np.stack([(uv[:, 0] - self.cx) / self.fx * z, (uv[:, 1] - self.cy) / self.fy * z, z], axis=1)

    def rays(self) -> NDArray[np.float64]:
        """(H, W, 3) ray directions with z = 1 through every pixel centre."""
        u, v = np.meshgrid(np.arange(self.width, dtype=np.float64), np.arange(self.height, dtype=np.float64))
        return np.stack([(u - self.cx) / self.fx, (v - self.cy) / self.fy, np.ones_like(u)], axis=-1)


def _check_layout(
    encoding: str, height: int, width: int, step: int, data: bytes | bytearray | memoryview, channels: int, size: int
) -> None:
    if height <= 0 or width <= 0:
        raise ImageError(f"{encoding} image has zero size ({width}x{height})")
    row = width * channels * size
    if step < row:
        raise ImageError(f"{encoding} image step {step} is less than width*bytes_per_pixel = {row}")
    need = step * (height - 1) + row
    if len(data) < need:
        raise ImageError(f"{encoding} image data is truncated: {len(data)} bytes, need {need} for {width}x{height}")
    if len(data) != step * height and len(data) != need:
        raise ImageError(f"{encoding} image data has {len(data)} bytes, expected step*height = {step * height}")


def _rows(data: bytes | bytearray | memoryview, height: int, step: int, row: int) -> NDArray[np.uint8]:
    """(height, row) bytes of the image rows, a copy. ``data`` holds at least ``step * (height - 1) + row``
    bytes (checked by :func:`_check_layout`): the last row may come without its padding, and nothing is
    allocated beyond the image itself (a huge ``step`` with one row must not allocate ``step`` bytes)."""
    buf = np.frombuffer(data, dtype=np.uint8)
    if buf.size >= step * height:
        return buf[: step * height].reshape(height, step)[:, :row].copy()
    out = np.empty((height, row), np.uint8)
    if height > 1:
        out[:-1] = buf[: step * (height - 1)].reshape(height - 1, step)[:, :row]
    out[-1] = buf[step * (height - 1) : step * (height - 1) + row]
    return out


def decode_color(
    encoding: str, height: int, width: int, step: int, data: bytes | bytearray | memoryview, is_bigendian: int = 0
) -> NDArray[np.uint8]:
    """A sensor_msgs/Image colour buffer to an (H, W, 3) uint8 RGB array (a copy).

    Raises:
        ImageError: unsupported encoding, zero size, step smaller than a row, truncated or oversized data.
    """
    enc = encoding.lower()
    channels = {"rgb8": 3, "bgr8": 3, "rgba8": 4, "bgra8": 4, "mono8": 1}.get(enc)
    if channels is None:
        raise ImageError(f"colour encoding {encoding!r} is not supported (use one of {', '.join(COLOR_ENCODINGS)})")
    _check_layout(encoding, height, width, step, data, channels, 1)
    img = _rows(data, height, step, width * channels).reshape(height, width, channels)
    if enc == "mono8":
        return np.repeat(img, 3, axis=2)
    if enc in ("bgr8", "bgra8"):
        return np.ascontiguousarray(img[:, :, 2::-1])
    return np.ascontiguousarray(img[:, :, :3])


def decode_depth(
    encoding: str, height: int, width: int, step: int, data: bytes | bytearray | memoryview, is_bigendian: int = 0
) -> NDArray[np.float32]:
    """A sensor_msgs/Image depth buffer to (H, W) float32 metres, NaN where there is no depth.

    ``16UC1``/``mono16`` are millimetres (0 = no depth); ``32FC1`` is metres (0, NaN, inf = no depth).

    Raises:
        ImageError: as :func:`decode_color`, and negative depths in 32FC1.
    """
    if encoding in ("16UC1", "mono16"):
        dtype, scale = np.dtype(">u2" if is_bigendian else "<u2"), 1e-3
    elif encoding == "32FC1":
        dtype, scale = np.dtype(">f4" if is_bigendian else "<f4"), 1.0
    else:
        raise ImageError(f"depth encoding {encoding!r} is not supported (use one of {', '.join(DEPTH_ENCODINGS)})")
    _check_layout(encoding, height, width, step, data, 1, dtype.itemsize)
    raw = _rows(data, height, step, width * dtype.itemsize).view(dtype).reshape(height, width)
    depth = raw.astype(np.float32) * np.float32(scale)
    if encoding == "32FC1" and np.any(depth < 0):
        raise ImageError("32FC1 depth has negative values")
    depth[~np.isfinite(depth) | (depth <= 0)] = np.nan
    return depth


def encode_depth(depth_m: NDArray[np.floating], encoding: str = "16UC1") -> tuple[bytes, int]:
    """(H, W) metres (NaN = none) to ``(data, step)`` in ``16UC1`` millimetres (0 = none) or ``32FC1``."""
    d = np.asarray(depth_m, dtype=np.float32)
    if encoding == "16UC1":
        mm = np.where(np.isfinite(d), np.rint(d * 1000.0), 0.0)
        mm = np.clip(mm, 0, 65535).astype("<u2")
        return mm.tobytes(), d.shape[1] * 2
    if encoding == "32FC1":
        out = np.where(np.isfinite(d), d, np.nan).astype("<f4")
        return out.tobytes(), d.shape[1] * 4
    raise ImageError(f"depth encoding {encoding!r} cannot be written (use 16UC1 or 32FC1)")


def register_depth(
    depth_m: NDArray[np.float32],
    depth_camera: CameraIntrinsics,
    color_camera: CameraIntrinsics,
    T_color_depth: NDArray[np.float64],
) -> NDArray[np.float32]:
    """Re-project a depth image into the colour camera (registration), keeping the nearest surface.

    Every valid depth pixel is back-projected with ``depth_camera``, moved by ``T_color_depth`` (4x4,
    depth optical frame to colour optical frame) and projected into ``color_camera``; where several land on
    one colour pixel the nearest wins (z-buffer). Colour pixels nothing lands on are NaN. Returns
    (color.height, color.width) float32 metres, depth along the colour camera's z.
    """
    H, W = depth_m.shape
    if (W, H) != (depth_camera.width, depth_camera.height):
        raise ImageError(f"depth image is {W}x{H} but its camera is {depth_camera.width}x{depth_camera.height}")
    valid = np.isfinite(depth_m)
    v, u = np.nonzero(valid)
    z = depth_m[v, u].astype(np.float64)
    pts = depth_camera.back_project(np.stack([u, v], axis=1), z)
    T = np.asarray(T_color_depth, dtype=np.float64)
    pc = pts @ T[:3, :3].T + T[:3, 3]
    front = pc[:, 2] > 1e-6
    pc = pc[front]
    uv = np.rint(color_camera.project(pc)).astype(np.int64)
    inside = (uv[:, 0] >= 0) & (uv[:, 0] < color_camera.width) & (uv[:, 1] >= 0) & (uv[:, 1] < color_camera.height)
    uv, zc = uv[inside], pc[inside, 2]
    pix = uv[:, 1] * color_camera.width + uv[:, 0]
    order = np.lexsort((zc, pix))  # by pixel, nearest first
    pix, zc = pix[order], zc[order]
    first = np.ones(len(pix), bool)
    first[1:] = pix[1:] != pix[:-1]  # the nearest surface of each pixel (z-buffer)
    out = np.full(color_camera.width * color_camera.height, np.nan)
    out[pix[first]] = zc[first]
    return out.reshape(color_camera.height, color_camera.width).astype(np.float32)


T = TypeVar("T")


@dataclass
class StampPairer(Generic[T]):
    """Pairs colour and depth frames by stamp: each colour frame with the nearest depth frame within
    ``tolerance_ns``. Unpaired frames older than the newest paired one are dropped; each buffer holds at
    most ``max_buffer`` frames (oldest dropped first), so memory stays bounded under any input.
    """

    tolerance_ns: int
    max_buffer: int = 30
    _color: deque[tuple[int, T]] = field(default_factory=deque)
    _depth: deque[tuple[int, T]] = field(default_factory=deque)
    dropped: int = 0

    def add_color(self, stamp_ns: int, item: T) -> list[tuple[int, T, int, T]]:
        self._push(self._color, stamp_ns, item)
        return self._match()

    def add_depth(self, stamp_ns: int, item: T) -> list[tuple[int, T, int, T]]:
        self._push(self._depth, stamp_ns, item)
        return self._match()

    def flush(self) -> list[tuple[int, T, int, T]]:
        """At the end of a finite input: decide the waiting colour frames with the depth frames there are."""
        out = []
        while self._color:
            cs, c = self._color.popleft()
            if not self._depth:
                self.dropped += 1
                continue
            best = min(range(len(self._depth)), key=lambda k: abs(self._depth[k][0] - cs))
            ds, d = self._depth[best]
            if abs(ds - cs) <= self.tolerance_ns:
                out.append((cs, c, ds, d))
                for _ in range(best + 1):
                    self._depth.popleft()
            else:
                self.dropped += 1
        return out

    def _push(self, buf: deque[tuple[int, T]], stamp_ns: int, item: T) -> None:
        stamps = [s for s, _ in buf]
        i = bisect.bisect_right(stamps, stamp_ns)
        buf.insert(i, (stamp_ns, item))
        while len(buf) > self.max_buffer:
            buf.popleft()
            self.dropped += 1

    def _match(self) -> list[tuple[int, T, int, T]]:
        """Return ``[(color_stamp, color, depth_stamp, depth), ...]`` for the pairs now decidable.

        A colour frame is decided once a depth frame at or after its stamp exists (later depth frames can
        only be farther): it pairs with the nearest depth frame if that is within the tolerance, else it
        is dropped. Depth frames too old for the oldest colour frame are dropped.
        """
        out = []
        while self._color:
            cs, c = self._color[0]
            while len(self._depth) > 1 and self._depth[0][0] < cs - self.tolerance_ns:
                self._depth.popleft()  # too old for this and every later colour frame
                self.dropped += 1
            after = next((k for k, (ds, _) in enumerate(self._depth) if ds >= cs), None)
            if after is None:
                break  # a nearer depth frame may still come
            cands = [after] + ([after - 1] if after > 0 else [])
            best = min(cands, key=lambda k: abs(self._depth[k][0] - cs))
            ds, d = self._depth[best]
            self._color.popleft()
            if abs(ds - cs) <= self.tolerance_ns:
                out.append((cs, c, ds, d))
                for _ in range(best + 1):  # this depth frame is used; older ones cannot match later colour
                    self._depth.popleft()
            else:
                self.dropped += 1
        return out


class DepthFilter:
    """Optional depth clean-up (off by default): temporal averaging over the last ``temporal_window``
    frames and a spatial ``median``/``gaussian`` filter of ``kernel`` px, both over valid pixels only.

    A pixel is valid in the output only where it is valid in the newest frame (so the filters never invent
    depth where the sensor saw none, e.g. over an arm that moved in).
    """

    def __init__(
        self, temporal_window: int = 1, spatial: str = "none", kernel: int = 5, max_step_m: float = 0.05
    ) -> None:
        if temporal_window < 1:
            raise ValueError(f"temporal_window must be >= 1, got {temporal_window}")
        if spatial not in ("none", "median", "gaussian"):
            raise ValueError(f"spatial filter must be none, median or gaussian, got {spatial!r}")
        if kernel < 3 or kernel % 2 == 0:
            raise ValueError(f"kernel must be an odd number >= 3, got {kernel}")
        self.temporal_window = temporal_window
        self.spatial = spatial
        self.kernel = kernel
        self.max_step_m = max_step_m
        self._history: deque[NDArray[np.float32]] = deque(maxlen=temporal_window)

    @property
    def enabled(self) -> bool:
        return self.temporal_window > 1 or self.spatial != "none"

    def reset(self) -> None:
        self._history.clear()

    def __call__(self, depth_m: NDArray[np.float32]) -> NDArray[np.float32]:
        import cv2

        out = depth_m
        valid = np.isfinite(depth_m)
        if self.temporal_window > 1:
            if self._history and self._history[-1].shape != depth_m.shape:
                self._history.clear()
            self._history.append(depth_m)
            stack = np.stack(self._history)
            # average only samples within max_step_m of the newest (a moving surface is not smeared)
            close = np.abs(stack - depth_m[None]) <= self.max_step_m
            close &= np.isfinite(stack)
            with np.errstate(invalid="ignore"):
                out = (np.where(close, stack, 0.0).sum(0) / np.maximum(close.sum(0), 1)).astype(np.float32)
            out[~valid] = np.nan
        if self.spatial != "none":
            filled = np.where(valid, out, 0.0).astype(np.float32)
            weight = valid.astype(np.float32)
            if self.spatial == "gaussian":
                num = cv2.GaussianBlur(filled, (self.kernel, self.kernel), 0)
                den = cv2.GaussianBlur(weight, (self.kernel, self.kernel), 0)
                with np.errstate(invalid="ignore", divide="ignore"):
                    out = np.where(den > 1e-6, num / den, np.nan).astype(np.float32)
            else:
                # median of a k x k window (OpenCV, 16-bit mm) after filling holes with the normalised Gaussian
                # of their valid neighbours, so that holes do not drag their neighbours towards 0
                num = cv2.GaussianBlur(np.where(valid, out, 0.0).astype(np.float32), (self.kernel, self.kernel), 0)
                den = cv2.GaussianBlur(valid.astype(np.float32), (self.kernel, self.kernel), 0)
                with np.errstate(invalid="ignore", divide="ignore"):
                    fill = np.where(den > 1e-6, num / den, 0.0)
                mm = np.clip(np.rint(np.where(valid, out, fill) * 1000.0), 0, 65535).astype(np.uint16)
                if self.kernel <= 5:
                    out = cv2.medianBlur(mm, self.kernel).astype(np.float32) / 1000.0
                else:  # OpenCV's 16-bit median supports 3 and 5 only
                    from scipy.ndimage import median_filter

                    out = median_filter(mm, size=self.kernel).astype(np.float32) / 1000.0
            out[~valid] = np.nan
        return out
