# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""The 2D/3D human pose network behind a small interface, with BlazePose GHUM (MediaPipe) as the backbone.

:class:`PoseNetwork` is what the rest of the package calls; another backbone (e.g. an SMPL regressor whose
checkpoint a user supplies) implements the same ``detect``. :class:`BlazePose` uses mediapipe 0.10.14's
BlazePose GHUM *full* model (``model_complexity=1``), whose weights ship inside the wheel (lite and heavy
would be downloaded, which this package never does).
"""

from __future__ import annotations

import contextlib
import os
import re
import sys
import tempfile
import warnings
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

__all__ = ["BLAZEPOSE_LANDMARKS", "BlazePose", "PoseDetection", "PoseNetwork"]

#: BlazePose's 33 landmarks, in its order.
BLAZEPOSE_LANDMARKS = (
    "nose",
    "left_eye_inner",
    "left_eye",
    "left_eye_outer",
    "right_eye_inner",
    "right_eye",
    "right_eye_outer",
    "left_ear",
    "right_ear",
    "mouth_left",
    "mouth_right",
    "left_shoulder",
    "right_shoulder",
    "left_elbow",
    "right_elbow",
    "left_wrist",
    "right_wrist",
    "left_pinky",
    "right_pinky",
    "left_index",
    "right_index",
    "left_thumb",
    "right_thumb",
    "left_hip",
    "right_hip",
    "left_knee",
    "right_knee",
    "left_ankle",
    "right_ankle",
    "left_heel",
    "right_heel",
    "left_foot_index",
    "right_foot_index",
)


@dataclass(frozen=True)
class PoseDetection:
    """One person in one image.

    Attributes:
        keypoints_2d: (33, 2) pixel coordinates (u, v).
        visibility: (33,) in [0, 1].
        landmarks_3d: (33, 3) metric, hip-centred, camera-aligned (x right, y down, z away), m.
        mask: (H, W) float32 person probability, or None.
        score: the landmark model's pose presence in [0, 1] (:class:`~.multi_pose.BlazePoseMulti`; 1.0 where
            the network does not say).
        roi: the region the landmarks were taken from, ``(x_center, y_center, width, height, rotation)`` in px
            and rad (image axes, rotation clockwise on the screen), or None.
    """

    keypoints_2d: NDArray[np.float64]
    visibility: NDArray[np.float64]
    landmarks_3d: NDArray[np.float64]
    mask: NDArray[np.float32] | None
    score: float = 1.0
    roi: tuple[float, ...] | None = None


class PoseNetwork(Protocol):
    """A single-person pose estimator on RGB images."""

    def detect(self, rgb: NDArray[np.uint8]) -> PoseDetection | None:
        """The person in an (H, W, 3) uint8 RGB image, or None if there is none."""
        ...

    def close(self) -> None: ...


#: what mediapipe's native code prints when its models load, every time, to the process's stderr (fd 2): the
#: TFLite XNNPACK delegate (it runs on the CPU, as intended), absl's note that logging is not initialised, and
#: the feedback-tensor notice of single-signature models. None is a fault; everything else is passed through.
NATIVE_NOISE = (
    re.compile(r"^INFO: Created TensorFlow Lite XNNPACK delegate for CPU\.$"),
    re.compile(r"^WARNING: All log messages before absl::InitializeLog\(\) is called are written to STDERR$"),
    re.compile(r"^W0000 .*inference_feedback_manager\.cc:\d+\] Feedback manager requires a model with a single"),
)


@contextlib.contextmanager
def native_stderr_filtered(noise: tuple[re.Pattern[str], ...] = NATIVE_NOISE) -> Iterator[list[str]]:
    """Capture the process's file descriptor 2 (native libraries write there, beneath Python's
    ``sys.stderr``) while the block runs; afterwards write back every line that no pattern of ``noise``
    matches, so that nothing but the known start-up notices is lost. Yields the list the dropped lines are
    appended to. Output of other threads during the block is delayed, not lost."""
    dropped: list[str] = []
    sys.stderr.flush()
    saved = os.dup(2)
    with tempfile.TemporaryFile(mode="w+b") as tmp:
        os.dup2(tmp.fileno(), 2)
        try:
            yield dropped
        finally:
            sys.stderr.flush()
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            keep = []
            for line in tmp.read().decode(errors="replace").splitlines(keepends=True):
                (dropped if any(p.search(line.rstrip("\n")) for p in noise) else keep).append(line)
            if keep:
                sys.stderr.write("".join(keep))
                sys.stderr.flush()


class NetworkUnavailable(RuntimeError):
    """The pose network's library is not installed (the message names the command that installs it)."""


class BlazePose:
    """BlazePose GHUM full (mediapipe 0.10.14 ``solutions.pose``), tracking across frames by default.

    The native notices of its models loading (:data:`NATIVE_NOISE`) are filtered out, and protobuf's
    deprecation warning of mediapipe's ``SymbolDatabase.GetPrototype`` call is ignored: both are printed on
    every start and mean nothing for the user."""

    def __init__(
        self,
        tracking: bool = True,
        min_detection_confidence: float = 0.5,
        min_tracking_confidence: float = 0.5,
        segmentation: bool = True,
    ) -> None:
        try:
            from mediapipe.python.solutions import pose as mp_pose
        except ImportError as exc:  # pip install . does not bring it: its declared dependencies are not wanted
            raise NetworkUnavailable(
                "the pose network needs mediapipe 0.10.14 without its declared dependencies: "
                "pip install --no-deps mediapipe==0.10.14"
            ) from exc
        warnings.filterwarnings(
            "ignore", message=r"SymbolDatabase\.GetPrototype\(\) is deprecated", category=UserWarning
        )
        # the models load on mediapipe's own threads right after the graph starts, and their native notices
        # follow within ~0.1 s; one inference on a black frame waits for them inside the filter (no pose is
        # found in it, so the tracking starts from nothing, as without it)
        with native_stderr_filtered():
            self._pose = mp_pose.Pose(
                static_image_mode=not tracking,
                model_complexity=1,
                smooth_landmarks=tracking,
                enable_segmentation=segmentation,
                smooth_segmentation=tracking,
                min_detection_confidence=min_detection_confidence,
                min_tracking_confidence=min_tracking_confidence,
            )
            self._pose.process(np.zeros((256, 256, 3), np.uint8))

    def detect(self, rgb: NDArray[np.uint8]) -> PoseDetection | None:
        if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
            raise ValueError(f"expected an (H, W, 3) uint8 RGB image, got {rgb.dtype} {rgb.shape}")
        h, w = rgb.shape[:2]
        res = self._pose.process(np.ascontiguousarray(rgb))
        if res.pose_landmarks is None:
            return None
        lm = res.pose_landmarks.landmark
        kp = np.array([[p.x * w, p.y * h] for p in lm], dtype=np.float64)
        vis = np.array([p.visibility for p in lm], dtype=np.float64)
        world = res.pose_world_landmarks.landmark
        l3 = np.array([[p.x, p.y, p.z] for p in world], dtype=np.float64)
        mask = None if res.segmentation_mask is None else np.asarray(res.segmentation_mask, dtype=np.float32)
        return PoseDetection(kp, vis, l3, mask)

    def close(self) -> None:
        self._pose.close()

    def __enter__(self) -> BlazePose:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
