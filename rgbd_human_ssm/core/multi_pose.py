# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Every person in a frame with the BlazePose models of mediapipe 0.10.14, run directly on TFLite.

mediapipe's ``solutions.pose`` (:class:`~.pose_network.BlazePose`) finds one person: its graph runs the
detector only while it tracks nobody and keeps the first detection. :class:`BlazePoseMulti` runs the same two
models (``pose_detection.tflite`` and ``pose_landmark_full.tflite``, the weights inside the mediapipe wheel)
through ``ai_edge_litert`` and reimplements, in numpy + OpenCV, what the graph does with them for each person.
The wheel holds no graph text (``.pbtxt``); the configs below are the ones compiled into mediapipe 0.10.14's
``_framework_bindings`` (the subgraphs ``PoseDetectionCpu``, ``PoseDetectionToRoi``, ``PoseLandmarkByRoiCpu``,
``TensorsToPoseLandmarksAndSegmentation``, ``PoseLandmarksAndSegmentationInverseProjection`` and
``PoseLandmarksToRoi``, decoded from their serialized ``CalculatorGraphConfig``), and the calculators are
mediapipe's C++ ones, step for step:

1. Detector input (``ImageToTensorCalculator``): the whole image (or a tile of it: below), padded to a
   centred square (keep aspect ratio, zero border), resized to 224 x 224 (bilinear), values to [-1, 1].
2. Anchors (``SsdAnchorsCalculator``): 5 layers, strides 8, 16, 32, 32, 32, offset 0.5, one aspect ratio and
   the interpolated scale (2 anchors per cell and layer), fixed size 1: 28^2 x 2 + 14^2 x 2 + 7^2 x 6 = 2254.
3. Decoding (``TensorsToDetectionsCalculator``): 12 values per anchor in x, y order (``reverse_output_order``):
   box centre and size, then 4 keypoints, each ``/ 224 * anchor size + anchor centre``; score
   ``sigmoid(clip(raw, +-100))``, kept at ``>= min_detection_confidence`` (the graph's 0.5, the solution's
   ``min_detection_confidence``), boxes of negative size dropped.
4. ``NonMaxSuppressionCalculator``: weighted, IoU > 0.3 (box and keypoints the score-weighted mean of the
   overlapping ones, the score the best one's); then the letterbox removed (``DetectionLetterboxRemoval``).
5. Detection to ROI (``AlignmentPointsRectsCalculator`` + ``RectTransformationCalculator``): centre at
   keypoint 0 (mid-hip), side ``2 |k1 - k0|`` px (k1 encodes size and rotation), rotation
   ``pi/2 - atan2(-(y1 - y0), x1 - x0)`` normalised to [-pi, pi), square on the long side, scaled by 1.25.
6. Landmark input: the rotated ROI cropped to 256 x 256 (bilinear; the ROI's corners to the tensor's,
   ``cv::boxPoints`` order; replicated border, the option's default), values to [0, 1].
7. ``TensorsToPoseLandmarksAndSegmentation``: pose flag (no activation) below ``min_presence`` -> no person
   (the graph's ``ThresholdingCalculator``, the solution's ``min_tracking_confidence``); 39 landmarks x 5
   (x, y, z in tensor px / 256, ``sigmoid`` visibility and presence); refined on the 64 x 64 heatmap
   (``RefineLandmarksFromHeatmapCalculator``: 7 x 7 window, sigmoid weights, moved when its max >= 0.5);
   world landmarks 39 x 3 m; segmentation 256 x 256 ``sigmoid``.
8. ``PoseLandmarksAndSegmentationInverseProjection``: landmarks back through the ROI (rotation and size),
   world landmarks rotated by the ROI's rotation about z, the mask warped back into the image (the inverse of
   the crop, bilinear, zero border).
9. Tracking (``PoseLandmarksToRoi``): the next frame's ROI of a person from its auxiliary landmarks 33
   (centre) and 34 (size and rotation), by the rule of 5 (scale 1.25 in 0.10.14).

What is not mediapipe's single-person graph: the detector runs every frame (to find new people), every
detection becomes a person, and the ROIs are merged as mediapipe's multi-hand graph merges them
(``AssociationNormRectCalculator``, ``min_similarity_threshold`` 0.5): a ROI whose axis-aligned rectangle
(rotation ignored) has IoU > :data:`ASSOCIATION_IOU` with a later one is dropped, the detections coming first
and the tracked ROIs last, so that a tracked person is not added twice. After the landmark pass the people are
merged again by the same rule on their next ROIs (two tracks that converged on one person), the higher pose
presence kept. Not implemented: the solution's landmark and mask smoothing (one-euro and low-pass filters of
``PoseLandmarkFiltering`` / ``PoseSegmentationFiltering``); :class:`BlazePoseMulti` with ``tracking=False``
and ``detector_tiles="full"`` equals ``solutions.pose`` in static mode for the first person.

The detector on tiles (``detector_tiles``, :func:`detector_regions`), also not mediapipe's: letterboxed whole,
a wide image leaves a person far from the camera small in the detector's 224 px input (at 424x240 a person
~80 px tall is ~42 px there, and scores below 0.5: ``two_people``'s second person, waiting 3 m away at the
image's side, went undetected for 3.5 s). Square tiles of the image's short side (:func:`detection_tiles`: at
424x240 a left and a right 240 px square, overlapping by 56 px) show it 1.77x larger (0.98 on the same frames).
Each tile's detections go through steps 1-4 on their own (the tile is its own letterboxed image), are mapped
back to image px by the tile's affine (:func:`region_input_transform`), and the regions' detections merged by
plain NMS, a view cut by a tile's inner edge ranked after the whole ones (:func:`merge_region_detections`),
before step 5 and the association. With tracking, ``detector_cycle`` runs one region a frame, in turn, while
someone is tracked (every region while nobody is): the detector costs one pass a frame, as on the whole
image, and a new person is found within as many frames as there are regions (2 at 424x240).

Coordinates: image px (u right, v down, pixel centres at integers as in OpenCV); the ROI is
``(x_center, y_center, width, height, rotation)`` in px and rad; world landmarks in m, hip-centred, camera
axes (x right, y down, z away).
"""

from __future__ import annotations

import importlib.util
import math
import time
from pathlib import Path
from typing import Any, NamedTuple

import cv2
import numpy as np
from numpy.typing import NDArray

from .pose_network import NetworkUnavailable, PoseDetection, native_stderr_filtered

__all__ = [
    "ASSOCIATION_IOU",
    "AUTO_TILES",
    "AUTO_TILE_ASPECT",
    "BlazePoseMulti",
    "PoseRoi",
    "associate_rois",
    "same_person",
    "decode_detections",
    "detection_input_transform",
    "detection_tiles",
    "detector_regions",
    "merge_region_detections",
    "refine_from_heatmap",
    "region_input_transform",
    "roi_from_points",
    "roi_iou",
    "roi_transform",
    "ssd_anchors",
    "weighted_nms",
]

DETECTOR_SIZE = 224
LANDMARK_SIZE = 256
HEATMAP_KERNEL = 7
HEATMAP_MIN_CONFIDENCE = 0.5
NMS_IOU = 0.3
ROI_SCALE = 1.25
#: IoU of two ROIs' axis-aligned rectangles above which they are one person (AssociationNormRectCalculator)
ASSOCIATION_IOU = 0.5
#: IoU above which a new detection's ROI is the same person as a tracked ROI, before any landmark pass (not
#: mediapipe's 0.5: two people standing side by side 0.6 m apart have square ROIs of IoU ~0.55, and one was
#: dropped; a detection of a tracked person has IoU ~0.8 and more; one that passes is caught after its landmark
#: pass by :data:`SAME_PERSON_LANDMARKS`)
TRACKED_IOU = 0.7
#: two landmark results are one person when the median distance of their 33 landmarks is below this fraction of
#: the larger ROI's side (people side by side have landmarks a body width apart, ~0.25 of it)
SAME_PERSON_LANDMARKS = 0.08
#: The ROI of a box that holds a person (:func:`roi_from_box`), times its longer side.
BOX_ROI_SCALE = 1.25
N_LANDMARKS = 39  # 33 pose + 2 auxiliary (ROI) + 4 unused
#: the detector's regions (:func:`detector_regions`)
TILE_MODES = ("auto", "full", "tiles", "full+tiles")
#: ``"auto"`` tiles an image whose long side is at least this many times its short one (16:9, 424x240: the
#: whole image misses far people; 4:3, 640x480: it found them, as the tiles did: benchmarks/detection_multi.py) ...
AUTO_TILE_ASPECT = 1.5
#: ... with these regions (the whole image with them found no one more at 424x240)
AUTO_TILES = "tiles"
#: least overlap of consecutive tiles, as a fraction of their side (:func:`detection_tiles`)
TILE_MIN_OVERLAP = 0.2
#: a tile's detection whose box comes within this fraction of the tile's side of an edge inside the image is cut
TILE_EDGE_MARGIN = 0.02
MODEL_FILES = ("modules/pose_detection/pose_detection.tflite", "modules/pose_landmark/pose_landmark_full.tflite")


class PoseRoi(NamedTuple):
    """A rotated square region of the image: centre and size in px, rotation in rad (image axes: the ROI's
    x axis is (cos r, sin r), its y axis (-sin r, cos r); 0 = upright)."""

    x_center: float
    y_center: float
    width: float
    height: float
    rotation: float


# ------------------------------------------------------------------------------------------ the detector
def ssd_anchors(
    input_size: int = DETECTOR_SIZE,
    strides: tuple[int, ...] = (8, 16, 32, 32, 32),
    offset: float = 0.5,
    anchors_per_layer: int = 2,
) -> NDArray[np.float64]:
    """Anchor centres (N, 2) (x, y) normalised to the detector input, in ``SsdAnchorsCalculator``'s order:
    consecutive layers of the same stride merged, then rows, columns, and the anchors of a cell (one per
    aspect ratio plus the interpolated scale: 2 per layer here). Sizes are all 1 (``fixed_anchor_size``)."""
    out = []
    i = 0
    while i < len(strides):
        j = i
        while j < len(strides) and strides[j] == strides[i]:
            j += 1
        n = math.ceil(input_size / strides[i])
        per_cell = anchors_per_layer * (j - i)
        y, x = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
        c = np.stack([(x.ravel() + offset) / n, (y.ravel() + offset) / n], axis=1)
        out.append(np.repeat(c, per_cell, axis=0))
        i = j
    return np.concatenate(out)


def detection_input_transform(width: int, height: int, size: int = DETECTOR_SIZE) -> tuple[NDArray, NDArray]:
    """The detector's input of a ``width`` x ``height`` image: the 2x3 affine from tensor px to image px (the
    image padded to a centred square) and the letterbox padding ``(left, top, right, bottom)`` as fractions of
    the tensor (``ImageToTensorCalculator``'s keep_aspect_ratio)."""
    side = float(max(width, height))
    a = region_input_transform(0.0, 0.0, width, height, size)
    ph = (1.0 - width / side) / 2.0
    pv = (1.0 - height / side) / 2.0
    return a, np.array([ph, pv, ph, pv])


def region_input_transform(
    x0: float, y0: float, width: float, height: float, size: int = DETECTOR_SIZE
) -> NDArray[np.float64]:
    """The 2x3 affine from detector tensor px (``size`` x ``size``) to image px of the region ``(x0, y0)`` +
    ``width`` x ``height`` of an image, padded to a centred square (``ImageToTensorCalculator``'s
    keep_aspect_ratio): the whole image is the region ``(0, 0, W, H)`` (:func:`detection_input_transform`), a
    square tile ``(x0, y0, s, s)`` maps tensor px ``t`` to ``(x0, y0) + t * s / size``. A detection decoded to
    ``p`` (normalised to the tensor) lies at image px ``A[:, :2] @ (p * size) + A[:, 2]`` (the letterbox removal
    of step 4, for any region)."""
    side = float(max(width, height))
    return np.array([[side / size, 0.0, x0 + width / 2 - side / 2], [0.0, side / size, y0 + height / 2 - side / 2]])


def detection_tiles(width: int, height: int, min_overlap: float = TILE_MIN_OVERLAP) -> NDArray[np.int64]:
    """The detector's tiles of a ``width`` x ``height`` image, (n, 4) ``(x0, y0, x1, y1)`` in px (x1, y1
    exclusive): squares of the short side, in a row along the long side from one end to the other, evenly spaced
    (offsets rounded to px), the fewest such that consecutive tiles overlap by at least ``min_overlap`` of the
    side (a person narrower than the overlap lies whole in one tile). One tile, the image, when it is square;
    424x240, 640x480 and 848x480 give two (overlaps 56, 320 and 112 px at 0.2)."""
    if width < 1 or height < 1:
        raise ValueError(f"image size must be positive, got {width}x{height}")
    if not 0.0 <= min_overlap < 1.0:
        raise ValueError(f"min_overlap must be within [0, 1), got {min_overlap}")
    side, long = min(width, height), max(width, height)
    n = 1 if long == side else 1 + math.ceil((long - side) / (side * (1.0 - min_overlap)) - 1e-9)
    n = max(n, 1 if long == side else 2)
    starts = np.rint(np.linspace(0.0, long - side, n)).astype(np.int64)
    zeros = np.zeros(n, np.int64)
    if width >= height:
        return np.stack([starts, zeros, starts + side, zeros + side], axis=1)
    return np.stack([zeros, starts, zeros + side, starts + side], axis=1)


def detector_regions(
    width: int, height: int, mode: str = "auto", min_overlap: float = TILE_MIN_OVERLAP
) -> NDArray[np.int64]:
    """The image regions (n, 4) ``(x0, y0, x1, y1)`` px the detector runs on, by ``mode`` (:data:`TILE_MODES`):
    ``"full"`` the whole image (mediapipe's), ``"tiles"`` :func:`detection_tiles`, ``"full+tiles"`` the whole
    image first, then the tiles; ``"auto"``: :data:`AUTO_TILES` (``"tiles"``) when the long side is at least
    :data:`AUTO_TILE_ASPECT` (1.5) times the short one, else ``"full"``. A square image has one tile, the image
    itself: every mode gives the whole image once."""
    if mode not in TILE_MODES:
        raise ValueError(f"detector_tiles must be one of {', '.join(TILE_MODES)}, got {mode!r}")
    if mode == "auto":
        mode = AUTO_TILES if max(width, height) >= AUTO_TILE_ASPECT * min(width, height) else "full"
    full = np.array([[0, 0, width, height]], np.int64)
    if mode == "full" or width == height:
        return full
    tiles = detection_tiles(width, height, min_overlap)
    return tiles if mode == "tiles" else np.concatenate([full, tiles])


def merge_region_detections(
    boxes: NDArray[np.float64],
    keypoints: NDArray[np.float64],
    scores: NDArray[np.float64],
    cut: NDArray[np.bool_],
    threshold: float = NMS_IOU,
) -> NDArray[np.int64]:
    """The detections of several regions (each region's already through :func:`weighted_nms`), in image px:
    boxes (M, 4), keypoints (M, 4, 2), scores (M,), ``cut`` (M,) True where the box reaches a tile's edge inside
    the image (the person may be cut there). Plain NMS: the detections ranked uncut first, then by score; each
    kept one removes the later ones whose box IoU exceeds ``threshold`` (one person seen in two regions is kept
    once, whole rather than cut; no averaging: a cut view would drag the whole one). Returns the kept indices,
    by descending score."""
    order = sorted(range(len(scores)), key=lambda i: (bool(cut[i]), -float(scores[i])))
    kept: list[int] = []
    for i in order:
        if not kept or box_iou(boxes[i], boxes[kept]).max() <= threshold:
            kept.append(i)
    return np.array(sorted(kept, key=lambda i: -float(scores[i])), np.int64)


def decode_detections(
    raw: NDArray[np.floating],
    raw_scores: NDArray[np.floating],
    anchors: NDArray[np.float64],
    min_score: float,
    size: int = DETECTOR_SIZE,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """``TensorsToDetectionsCalculator`` of the pose detector: ``raw`` (N, 12) regressors, ``raw_scores`` (N,)
    logits, ``anchors`` (N, 2) -> boxes (M, 4) ``(xmin, ymin, xmax, ymax)``, keypoints (M, 4, 2) and scores
    (M,), normalised to the detector input, of the anchors scoring at least ``min_score``."""
    raw = np.asarray(raw, np.float64).reshape(len(anchors), -1)
    scores = 1.0 / (1.0 + np.exp(-np.clip(np.asarray(raw_scores, np.float64).ravel(), -100.0, 100.0)))
    centre = raw[:, 0:2] / size + anchors
    wh = raw[:, 2:4] / size
    boxes = np.concatenate([centre - wh / 2, centre + wh / 2], axis=1)
    kps = raw[:, 4:12].reshape(-1, 4, 2) / size + anchors[:, None, :]
    keep = (scores >= min_score) & (wh[:, 0] >= 0) & (wh[:, 1] >= 0)
    return boxes[keep], kps[keep], scores[keep]


def box_iou(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """IoU of one box ``a`` (4,) ``(xmin, ymin, xmax, ymax)`` with boxes ``b`` (M, 4); 0 where they do not
    intersect or the union is empty (mediapipe's ``OverlapSimilarity``)."""
    iw = np.minimum(a[2], b[:, 2]) - np.maximum(a[0], b[:, 0])
    ih = np.minimum(a[3], b[:, 3]) - np.maximum(a[1], b[:, 1])
    inter = np.where((iw > 0) & (ih > 0), iw * ih, 0.0)
    union = (a[2] - a[0]) * (a[3] - a[1]) + (b[:, 2] - b[:, 0]) * (b[:, 3] - b[:, 1]) - inter
    return np.where(union > 0, inter / np.where(union > 0, union, 1.0), 0.0)


def weighted_nms(
    boxes: NDArray[np.float64],
    keypoints: NDArray[np.float64],
    scores: NDArray[np.float64],
    threshold: float = NMS_IOU,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """mediapipe's weighted non-max suppression: take the best remaining detection, merge every remaining one
    whose IoU with it exceeds ``threshold`` (itself included) into the score-weighted mean box and keypoints,
    keep the best one's score; repeat on the rest. Outputs in descending score."""
    order = np.argsort(-scores, kind="stable")
    remaining = list(order)
    out_b, out_k, out_s = [], [], []
    while remaining:
        top = remaining[0]
        idx = np.array(remaining)
        iou = box_iou(boxes[top], boxes[idx])
        cand = idx[iou > threshold]
        rest = idx[~(iou > threshold)]
        if len(cand):
            w = scores[cand]
            out_b.append((boxes[cand] * w[:, None]).sum(0) / w.sum())
            out_k.append((keypoints[cand] * w[:, None, None]).sum(0) / w.sum())
        else:
            out_b.append(boxes[top])
            out_k.append(keypoints[top])
        out_s.append(scores[top])
        if len(rest) == len(idx):  # nothing was merged (an empty box): mediapipe stops here
            break
        remaining = list(rest)
    if not out_s:
        return np.zeros((0, 4)), np.zeros((0, 4, 2)), np.zeros(0)
    return np.array(out_b), np.array(out_k), np.array(out_s)


# ----------------------------------------------------------------------------------------- the ROIs
def normalize_radians(angle: float) -> float:
    """``angle`` in [-pi, pi) (mediapipe's NormalizeRadians)."""
    return angle - 2 * math.pi * math.floor((angle + math.pi) / (2 * math.pi))


def roi_from_points(
    centre: NDArray[np.floating], scale_point: NDArray[np.floating], scale: float = ROI_SCALE
) -> PoseRoi:
    """The ROI of two alignment points in px (``AlignmentPointsRectsCalculator`` with the rotation vector
    from the first to the second at 90 deg, then ``RectTransformationCalculator`` square_long and ``scale``):
    centred on ``centre``, side ``2 |scale_point - centre| * scale``, upright when ``scale_point`` is straight
    above ``centre``."""
    x0, y0 = float(centre[0]), float(centre[1])
    x1, y1 = float(scale_point[0]), float(scale_point[1])
    side = 2.0 * math.hypot(x1 - x0, y1 - y0) * scale
    rotation = normalize_radians(math.pi / 2 - math.atan2(-(y1 - y0), x1 - x0))
    return PoseRoi(x0, y0, side, side, rotation)


def roi_from_box(box: NDArray[np.floating] | tuple[float, ...], scale: float = BOX_ROI_SCALE) -> PoseRoi:
    """An upright square ROI around a box ``(u0, v0, u1, v1)`` px that holds a whole person or part of one: centred
    on the box, side ``scale`` times its longer side (the detector's ROI is centred on the hips and spans the
    person's extent from them, 1.25 x; a standing person's box centre is near the hips)."""
    u0, v0, u1, v1 = (float(x) for x in box)
    side = max(u1 - u0, v1 - v0) * scale
    return PoseRoi(0.5 * (u0 + u1), 0.5 * (v0 + v1), side, side, 0.0)


def roi_transform(roi: PoseRoi, size: int = LANDMARK_SIZE) -> NDArray[np.float64]:
    """The 2x3 affine from tensor px (``size`` x ``size``) to image px of ``roi``: the tensor's corners
    (0, 0), (size, 0), (0, size) on the ROI's corners (``cv::boxPoints``: top-left, top-right, bottom-left of
    the rotated ROI), as mediapipe's OpenCV ``ImageToTensorConverter`` maps them."""
    c, s = math.cos(roi.rotation), math.sin(roi.rotation)
    ax = np.array([c, s]) * roi.width / size  # image px per tensor px along the tensor's x
    ay = np.array([-s, c]) * roi.height / size
    origin = np.array([roi.x_center, roi.y_center]) - ax * size / 2 - ay * size / 2
    return np.column_stack([ax, ay, origin])


def roi_iou(a: PoseRoi, b: PoseRoi) -> float:
    """IoU of two ROIs' axis-aligned rectangles (centre +- size / 2, rotation ignored), as
    ``AssociationNormRectCalculator`` compares them."""

    def box(r: PoseRoi) -> NDArray[np.float64]:
        half = np.array([r.width / 2, r.height / 2])
        c = np.array([r.x_center, r.y_center])
        return np.concatenate([c - half, c + half])

    return float(box_iou(box(a), box(b)[None])[0])


def associate_rois(groups: list[list[Any]], key: Any = None, threshold: float = ASSOCIATION_IOU) -> list[Any]:
    """``AssociationCalculator``: the items of ``groups`` in order, each one removing the earlier ones whose ROI
    (``key(item)``, default the item) has IoU > ``threshold`` with its own; later items win. Returns the kept
    items in the order they were added."""
    key = key or (lambda x: x)
    out: list[Any] = []
    for group in groups:
        for item in group:
            r = key(item)
            out = [o for o in out if roi_iou(key(o), r) <= threshold]
            out.append(item)
    return out


# --------------------------------------------------------------------------------------- the landmarks
def refine_from_heatmap(
    landmarks: NDArray[np.float64],
    heatmap: NDArray[np.floating],
    kernel: int = HEATMAP_KERNEL,
    min_confidence: float = HEATMAP_MIN_CONFIDENCE,
) -> NDArray[np.float64]:
    """``RefineLandmarksFromHeatmapCalculator``: each landmark (L, 2) (x, y normalised to the crop) moved to
    the sigmoid-weighted mean cell of its ``kernel`` x ``kernel`` heatmap window ((Hh, Wh, L) logits; cells
    outside count 0) when the window's max weight is at least ``min_confidence``; landmarks whose cell
    (truncated toward zero, as C++ converts) lies outside the heatmap stay."""
    hh, hw, nl = heatmap.shape
    out = np.array(landmarks, np.float64, copy=True)
    col = np.trunc(out[:, 0] * hw).astype(np.int64)
    row = np.trunc(out[:, 1] * hh).astype(np.int64)
    inside = (col >= 0) & (col < hw) & (row >= 0) & (row < hh)
    off = np.arange(kernel) - (kernel - 1) // 2
    rows = row[:, None] + off[None, :]  # (L, k)
    cols = col[:, None] + off[None, :]
    valid = ((rows >= 0) & (rows < hh))[:, :, None] & ((cols >= 0) & (cols < hw))[:, None, :]
    lm = np.arange(nl)[:, None, None]
    rr, cc = np.clip(rows, 0, hh - 1)[:, :, None], np.clip(cols, 0, hw - 1)[:, None, :]
    vals = np.asarray(heatmap, np.float64)[rr, cc, lm]
    conf = np.where(valid, _sigmoid(vals), 0.0)  # (L, k, k)
    total = conf.sum(axis=(1, 2))
    peak = conf.max(axis=(1, 2))
    wc = (conf * np.where(valid, cols[:, None, :], 0)).sum(axis=(1, 2))
    wr = (conf * np.where(valid, rows[:, :, None], 0)).sum(axis=(1, 2))
    move = inside & (peak >= min_confidence) & (total > 0)
    safe = np.where(total > 0, total, 1.0)
    out[move, 0] = (wc / hw / safe)[move]
    out[move, 1] = (wr / hh / safe)[move]
    return out


def _sigmoid(x: NDArray[np.floating]) -> NDArray[np.float64]:
    return 1.0 / (1.0 + np.exp(-np.clip(np.asarray(x, np.float64), -80.0, 80.0)))


def same_person(a: PoseDetection, b: PoseDetection, fraction: float = SAME_PERSON_LANDMARKS) -> bool:
    """Whether two landmark results are one person: the median distance of their 33 2D landmarks (px) is below
    ``fraction`` of the larger ROI's side (``PoseDetection.roi``'s size; without ROIs, of the larger landmark
    box's diagonal)."""
    d = float(np.median(np.linalg.norm(a.keypoints_2d - b.keypoints_2d, axis=1)))
    if a.roi is not None and b.roi is not None:
        size = max(a.roi[2], a.roi[3], b.roi[2], b.roi[3])
    else:
        size = max(float(np.linalg.norm(np.ptp(k.keypoints_2d, axis=0))) for k in (a, b))
    return d < fraction * size


class _Person(NamedTuple):
    detection: PoseDetection
    next_roi: PoseRoi | None


def _one_per_person(people: list[_Person]) -> list[_Person]:
    """Of results that found one person twice (their landmarks coincide, :func:`same_person`), the one with the
    higher presence; by descending presence."""
    kept: list[_Person] = []
    for p in sorted(people, key=lambda p: -p.detection.score):
        if not any(same_person(p.detection, k.detection) for k in kept):
            kept.append(p)
    return kept


def _checked_rgb(rgb: NDArray[np.uint8]) -> NDArray[np.uint8]:
    """``rgb`` as a contiguous (H, W, 3) uint8 image (ValueError for any other array)."""
    if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
        raise ValueError(f"expected an (H, W, 3) uint8 RGB image, got {rgb.dtype} {rgb.shape}")
    return np.ascontiguousarray(rgb)


def _cut_by_region(
    boxes: NDArray[np.float64], region: NDArray[np.int64], width: int, height: int, margin: float = TILE_EDGE_MARGIN
) -> NDArray[np.bool_]:
    """(M,) True where a box (M, 4) px of ``region``'s detections reaches within ``margin`` of the region's side
    of one of its edges that lies inside the image (a tile's inner edge: the person may continue beyond it)."""
    x0, y0, x1, y1 = (float(v) for v in region)
    m = margin * min(x1 - x0, y1 - y0)
    cut = np.zeros(len(boxes), bool)
    if x0 > 0:
        cut |= boxes[:, 0] <= x0 + m
    if y0 > 0:
        cut |= boxes[:, 1] <= y0 + m
    if x1 < width:
        cut |= boxes[:, 2] >= x1 - m
    if y1 < height:
        cut |= boxes[:, 3] >= y1 - m
    return cut


def _mediapipe_dir() -> Path:
    spec = importlib.util.find_spec("mediapipe")  # the package's location, without importing it
    if spec is None or not spec.submodule_search_locations:
        raise NetworkUnavailable(
            "the multi-person pose network needs mediapipe 0.10.14's models: pip install --no-deps mediapipe==0.10.14"
        )
    return Path(next(iter(spec.submodule_search_locations)))


class BlazePoseMulti:
    """Every person in an RGB image with BlazePose (detector + GHUM full landmarks), tracking by default.

    ``max_people`` caps the landmark passes per frame (tracked people first, then new detections by score);
    ``min_detection_confidence`` is the detector's score threshold, ``min_presence`` the landmark model's pose
    flag below which a ROI holds no person (and a track ends); ``segmentation`` gives each person's mask;
    ``threads`` the TFLite interpreters' CPU threads.

    ``detector_tiles`` (:data:`TILE_MODES`, :func:`detector_regions`): where the detector runs, ``"full"`` the
    whole image letterboxed (mediapipe's), ``"tiles"`` squares of the short side overlapping by at least
    ``tile_overlap`` of their side, ``"full+tiles"`` both, ``"auto"`` (default) :data:`AUTO_TILES` on an image at
    least :data:`AUTO_TILE_ASPECT`:1 and the whole image otherwise. ``detector_cycle`` (with ``tracking``): while
    someone is tracked, one of those regions a frame, in turn; every region while nobody is.
    ``timings_ms`` holds the last frame's ``{"detector": ms (all its regions), "regions": n, "landmarks": [ms
    per pass], "total": ms}``, ``last_regions`` the regions (n, 4) ``(x0, y0, x1, y1)`` px the detector ran on."""

    def __init__(
        self,
        max_people: int = 4,
        tracking: bool = True,
        min_detection_confidence: float = 0.5,
        min_presence: float = 0.5,
        segmentation: bool = True,
        threads: int = 1,
        detector_tiles: str = "auto",
        tile_overlap: float = TILE_MIN_OVERLAP,
        detector_cycle: bool = True,
        search: bool = False,
    ) -> None:
        """``search``: load :meth:`detect_in`'s own landmark model now, not at its first call (a caller that
        will search loads it before its first frame, not in the middle of a run: the load and its allocations
        are tens of ms and MB)."""
        if max_people < 1:
            raise ValueError(f"max_people must be >= 1, got {max_people}")
        if detector_tiles not in TILE_MODES:
            raise ValueError(f"detector_tiles must be one of {', '.join(TILE_MODES)}, got {detector_tiles!r}")
        if not 0.0 <= tile_overlap < 1.0:
            raise ValueError(f"tile_overlap must be within [0, 1), got {tile_overlap}")
        try:
            from ai_edge_litert.interpreter import Interpreter
        except ImportError as exc:
            raise NetworkUnavailable(
                "the multi-person pose network needs the TFLite runtime: pip install ai-edge-litert==2.3.0"
            ) from exc
        root = _mediapipe_dir()
        paths = [root / f for f in MODEL_FILES]
        missing = [str(p) for p in paths if not p.is_file()]
        if missing:
            raise NetworkUnavailable(
                f"mediapipe's pose models are missing ({', '.join(missing)}): pip install --no-deps mediapipe==0.10.14"
            )
        self.max_people = max_people
        self.tracking = tracking
        self.min_detection_confidence = min_detection_confidence
        self.min_presence = min_presence
        self.segmentation = segmentation
        self.detector_tiles = detector_tiles
        self.tile_overlap = tile_overlap
        self.detector_cycle = detector_cycle
        self._cycle = 0
        self._model_paths = [str(p) for p in paths]
        self._threads = threads
        self._lmk_boxes: Any = None  # detect_in's own landmark model, loaded with ``search`` or at its first call
        self.last_regions: NDArray[np.int64] = np.zeros((0, 4), np.int64)
        self.anchors = ssd_anchors()
        self._tracks: list[PoseRoi] = []
        self.timings_ms: dict[str, Any] = {}
        # XNNPACK announces itself on fd 2 when a model is first prepared: load and run each once inside the filter
        with native_stderr_filtered():
            self._det = Interpreter(model_path=str(paths[0]), num_threads=threads)
            self._lmk = Interpreter(model_path=str(paths[1]), num_threads=threads)
            for it in (self._det, self._lmk):
                it.allocate_tensors()
                inp = it.get_input_details()[0]
                it.set_tensor(inp["index"], np.zeros(inp["shape"], np.float32))
                it.invoke()
        self._det_in = self._det.get_input_details()[0]["index"]
        det_out = {tuple(d["shape"]): d["index"] for d in self._det.get_output_details()}
        self._det_boxes, self._det_scores = det_out[(1, len(self.anchors), 12)], det_out[(1, len(self.anchors), 1)]
        self._lmk_in = self._lmk.get_input_details()[0]["index"]
        by_shape = {tuple(d["shape"]): d["index"] for d in self._lmk.get_output_details()}
        self._lm_idx = by_shape[(1, N_LANDMARKS * 5)]
        self._flag_idx = by_shape[(1, 1)]
        self._seg_idx = by_shape[(1, LANDMARK_SIZE, LANDMARK_SIZE, 1)]
        self._hm_idx = by_shape[(1, 64, 64, N_LANDMARKS)]
        self._world_idx = by_shape[(1, N_LANDMARKS * 3)]
        if search:
            self._load_box_model()

    def _load_box_model(self) -> None:
        """:meth:`detect_in`'s own instance of the landmark model, allocated and run once (XNNPACK prepares it
        then, inside the stderr filter)."""
        from ai_edge_litert.interpreter import Interpreter

        with native_stderr_filtered():
            it = Interpreter(model_path=self._model_paths[1], num_threads=self._threads)
            it.allocate_tensors()
            inp = it.get_input_details()[0]
            it.set_tensor(inp["index"], np.zeros(inp["shape"], np.float32))
            it.invoke()
        self._lmk_boxes = it

    # ------------------------------------------------------------------------------------------ stages
    def detect_region(
        self, rgb: NDArray[np.uint8], region: tuple[int, int, int, int] | NDArray[np.int64] | None = None
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """The detector on one ``region`` ``(x0, y0, x1, y1)`` px of ``rgb`` (None: the whole image), steps 1-4:
        boxes (M, 4) ``(xmin, ymin, xmax, ymax)`` and keypoints (M, 4, 2) in image px, scores (M,), by
        descending score."""
        h, w = rgb.shape[:2]
        x0, y0, x1, y1 = (0, 0, w, h) if region is None else (int(v) for v in region)
        a = region_input_transform(x0, y0, x1 - x0, y1 - y0)
        crop = cv2.warpAffine(
            rgb, a, (DETECTOR_SIZE, DETECTOR_SIZE), flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
            borderMode=cv2.BORDER_CONSTANT, borderValue=0,
        )  # fmt: skip
        x = crop.astype(np.float32) * np.float32(2.0 / 255.0) - np.float32(1.0)
        self._det.set_tensor(self._det_in, x[None])
        self._det.invoke()
        raw = self._det.get_tensor(self._det_boxes)[0]
        raw_scores = self._det.get_tensor(self._det_scores)[0, :, 0]
        boxes, kps, scores = decode_detections(raw, raw_scores, self.anchors, self.min_detection_confidence)
        if len(scores) == 0:
            return np.zeros((0, 4)), np.zeros((0, 4, 2)), np.zeros(0)
        boxes, kps, scores = weighted_nms(boxes, kps, scores)
        # letterbox removal: tensor-normalised -> image px (the region's affine)
        lin, off = a[:, :2] * DETECTOR_SIZE, a[:, 2]
        kps = kps @ lin.T + off
        boxes = np.concatenate([boxes[:, :2] @ lin.T + off, boxes[:, 2:] @ lin.T + off], axis=1)
        return boxes, kps, scores

    def detect_rois(self, rgb: NDArray[np.uint8]) -> list[tuple[PoseRoi, float]]:
        """The detector's people in ``rgb`` as (ROI, score), by descending score (steps 1-5), on every region of
        ``detector_tiles`` (:func:`detector_regions`), merged by :func:`merge_region_detections`."""
        h, w = rgb.shape[:2]
        regions = detector_regions(w, h, self.detector_tiles, self.tile_overlap)
        if self.detector_cycle and self.tracking and self._tracks and len(regions) > 1:
            regions = regions[self._cycle % len(regions) :][:1]  # someone tracked: one region a frame, in turn
            self._cycle += 1
        per = [self.detect_region(rgb, r) for r in regions]
        boxes = np.concatenate([b for b, _, _ in per])
        kps = np.concatenate([k for _, k, _ in per])
        scores = np.concatenate([s for _, _, s in per])
        self.last_regions = regions
        if len(scores) == 0:
            return []
        if len(regions) > 1:
            cut = np.concatenate([_cut_by_region(b, r, w, h) for (b, _, _), r in zip(per, regions, strict=True)])
            keep = merge_region_detections(boxes, kps, scores, cut)
            boxes, kps, scores = boxes[keep], kps[keep], scores[keep]
        out = []
        for i in range(len(scores)):
            roi = roi_from_points(kps[i, 0], kps[i, 1])
            if roi.width > 0:
                out.append((roi, float(scores[i])))
        return out

    def landmarks(
        self, rgb: NDArray[np.uint8], roi: PoseRoi, interpreter: Any = None, min_presence: float | None = None
    ) -> tuple[PoseDetection, PoseRoi | None] | None:
        """The person in ``roi`` of ``rgb`` and its ROI for the next frame, or None when the pose flag is below
        ``min_presence`` (None: the network's, steps 6-9). ``interpreter``: another instance of the landmark
        model (None: the tracker's own)."""
        lmk = self._lmk if interpreter is None else interpreter
        h, w = rgb.shape[:2]
        a = roi_transform(roi)
        crop = cv2.warpAffine(
            rgb, a, (LANDMARK_SIZE, LANDMARK_SIZE), flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
            borderMode=cv2.BORDER_REPLICATE,
        )  # fmt: skip
        lmk.set_tensor(self._lmk_in, (crop.astype(np.float32) * np.float32(1.0 / 255.0))[None])
        lmk.invoke()
        flag = float(lmk.get_tensor(self._flag_idx)[0, 0])
        if not flag >= (self.min_presence if min_presence is None else min_presence):
            return None
        raw = lmk.get_tensor(self._lm_idx)[0].reshape(N_LANDMARKS, 5).astype(np.float64)
        norm = refine_from_heatmap(raw[:, :2] / LANDMARK_SIZE, lmk.get_tensor(self._hm_idx)[0])
        uv = (a[:, :2] @ (norm * LANDMARK_SIZE).T).T + a[:, 2]  # crop -> image px (no letterbox: the ROI is square)
        vis = _sigmoid(raw[:33, 3])
        world = lmk.get_tensor(self._world_idx)[0].reshape(N_LANDMARKS, 3).astype(np.float64)[:33]
        c, s = math.cos(roi.rotation), math.sin(roi.rotation)
        world = np.column_stack([c * world[:, 0] - s * world[:, 1], s * world[:, 0] + c * world[:, 1], world[:, 2]])
        mask = None
        if self.segmentation:
            seg = _sigmoid(lmk.get_tensor(self._seg_idx)[0, :, :, 0]).astype(np.float32)
            mask = cv2.warpAffine(
                seg, a, (w, h), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT, borderValue=0.0
            )  # a maps mask px -> image px: warpAffine inverts it per pixel
        nxt = roi_from_points(uv[33], uv[34]) if self.tracking else None
        if nxt is not None and not nxt.width > 0:
            nxt = None
        return PoseDetection(uv[:33].copy(), vis, world, mask, flag, tuple(roi)), nxt

    # ---------------------------------------------------------------------------------------- the API
    def detect_all(self, rgb: NDArray[np.uint8]) -> list[PoseDetection]:
        """Every person in an (H, W, 3) uint8 RGB image, by descending pose presence, at most ``max_people``."""
        rgb = _checked_rgb(rgb)
        t0 = time.perf_counter()
        detected = self.detect_rois(rgb)
        t1 = time.perf_counter()
        tracked = self._tracks if self.tracking else []
        # AssociationNormRect: detections first, the tracked ROIs last (they win over the detections they overlap)
        groups = [[("det", r, s) for r, s in detected], [("track", r, 1.0) for r in tracked]]
        items = associate_rois(groups, key=lambda x: x[1], threshold=TRACKED_IOU)
        items = [i for i in items if i[0] == "track"] + sorted((i for i in items if i[0] == "det"), key=lambda x: -x[2])
        people: list[_Person] = []
        passes = []
        for _, roi, _ in items[: self.max_people]:
            t = time.perf_counter()
            res = self.landmarks(rgb, roi)
            passes.append((time.perf_counter() - t) * 1e3)
            if res is not None:
                people.append(_Person(*res))
        kept = _one_per_person(people)  # two ROIs that found one person
        self._tracks = [p.next_roi for p in kept if p.next_roi is not None] if self.tracking else []
        self.timings_ms = {
            "detector": (t1 - t0) * 1e3,
            "regions": len(self.last_regions),
            "landmarks": passes,
            "total": (time.perf_counter() - t0) * 1e3,
        }
        return [p.detection for p in kept]

    def detect_in(
        self,
        rgb: NDArray[np.uint8],
        boxes: list[NDArray[np.float64]],
        min_presence: float | None = None,
        scale: float = BOX_ROI_SCALE,
    ) -> list[PoseDetection]:
        """The people found in ``boxes`` ``(u0, v0, u1, v1)`` px of ``rgb`` (:func:`roi_from_box` with ``scale``,
        one landmark pass each; none where the pose flag is below ``min_presence``, None: the network's), one result per
        person (:func:`same_person`), by descending presence. A function of the image and the boxes alone: it
        runs its own instance of the landmark model and leaves the tracked ROIs alone (a thread may run
        :meth:`detect_all` meanwhile)."""
        rgb = _checked_rgb(rgb)
        if not boxes:
            return []
        if self._lmk_boxes is None:
            self._load_box_model()
        found = []
        for box in boxes:
            roi = roi_from_box(box, scale)
            if roi.width > 0 and (res := self.landmarks(rgb, roi, self._lmk_boxes, min_presence)) is not None:
                found.append(_Person(*res))
        return [p.detection for p in _one_per_person(found)]

    def detect(self, rgb: NDArray[np.uint8]) -> PoseDetection | None:
        """The person with the highest pose presence, or None (the :class:`~.pose_network.PoseNetwork` protocol)."""
        people = self.detect_all(rgb)
        return people[0] if people else None

    def reset(self) -> None:
        """Forget the tracked people (the next frame starts from the detector alone, on its first region)."""
        self._tracks = []
        self._cycle = 0

    def close(self) -> None:
        self._tracks = []
        self._det = None  # type: ignore[assignment]
        self._lmk = None  # type: ignore[assignment]
        self._lmk_boxes = None

    def __enter__(self) -> BlazePoseMulti:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
