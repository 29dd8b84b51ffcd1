# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""BlazePoseMulti (rgbd_human_ssm/core/multi_pose.py): its mediapipe steps against independent oracles (the
anchors by brute force, the ROI rule and the crop against analytic geometry, NMS and the heatmap refinement on
hand-built input), then the models on rendered frames: against mediapipe's own ``solutions.pose`` on one
person, and the two people of ``two_people`` against their projected ground truth."""

from __future__ import annotations

import math
import sys

import cv2
import numpy as np
import pytest

from rgbd_human_ssm.core.multi_pose import (
    ASSOCIATION_IOU,
    AUTO_TILE_ASPECT,
    AUTO_TILES,
    PoseRoi,
    associate_rois,
    decode_detections,
    detection_input_transform,
    detection_tiles,
    detector_regions,
    merge_region_detections,
    refine_from_heatmap,
    region_input_transform,
    roi_from_points,
    roi_iou,
    roi_transform,
    ssd_anchors,
    weighted_nms,
)
from rgbd_human_ssm.core.pose_network import NetworkUnavailable

pytestmark = pytest.mark.unit


# --------------------------------------------------------------------------------------------- anchors
def test_anchors_are_the_2254_cell_centres_of_the_strides():
    a = ssd_anchors()
    assert a.shape == (2254, 2)
    # brute force, in SsdAnchorsCalculator's loop order: stride 8 (2 anchors a cell), 16 (2), the three 32 (6)
    expected = []
    for stride, per_cell in ((8, 2), (16, 2), (32, 6)):
        n = -(-224 // stride)
        for y in range(n):
            for x in range(n):
                expected += [((x + 0.5) / n, (y + 0.5) / n)] * per_cell
    assert len(expected) == 28 * 28 * 2 + 14 * 14 * 2 + 7 * 7 * 6 == 2254
    np.testing.assert_allclose(a, expected, atol=1e-12)
    # every centre sits half a stride off the grid of its stride, in pixels of the 224 input
    for lo, hi, stride in ((0, 1568, 8), (1568, 1960, 16), (1960, 2254, 32)):
        k = a[lo:hi] * 224 / stride - 0.5
        np.testing.assert_allclose(k, np.round(k), atol=1e-9)
        assert k.min() == 0 and k.max() == 224 // stride - 1


def test_decoding_reads_x_first_scales_by_the_input_and_thresholds_the_sigmoid():
    anchors = np.array([[0.25, 0.5], [0.75, 0.5], [0.5, 0.5]])
    raw = np.zeros((3, 12))
    raw[0, :4] = [22.4, -11.2, 44.8, 67.2]  # centre offset (0.1, -0.05), size (0.2, 0.3)
    raw[0, 4:] = np.arange(8) * 2.24  # keypoint k: anchor + (0.01 * 2k, 0.01 * (2k + 1))
    raw[1, 2:4] = [-10.0, 5.0]  # a negative width: dropped
    logits = np.array([math.log(0.9 / 0.1), 3.0, math.log(0.4 / 0.6)])  # scores 0.9, 0.95, 0.4 (below 0.5)
    boxes, kps, scores = decode_detections(raw, logits, anchors, min_score=0.5)
    assert len(scores) == 1
    np.testing.assert_allclose(scores, [0.9])
    np.testing.assert_allclose(boxes[0], [0.35 - 0.1, 0.45 - 0.15, 0.35 + 0.1, 0.45 + 0.15])
    np.testing.assert_allclose(kps[0], anchors[0] + 0.01 * np.arange(8).reshape(4, 2))


def test_detector_letterbox_pads_the_short_side_symmetrically():
    a, pad = detection_input_transform(640, 480)
    np.testing.assert_allclose(pad, [0.0, 0.125, 0.0, 0.125])  # (1 - 480 / 640) / 2
    # the tensor's corners land on the padded square's: the image centre stays at the centre
    np.testing.assert_allclose(a @ [112, 112, 1], [320, 240])
    np.testing.assert_allclose(a @ [0, 0, 1], [0, -80])
    np.testing.assert_allclose(a @ [224, 224, 1], [640, 560])


# ------------------------------------------------------------------------------------------- the tiles
@pytest.mark.parametrize(
    ("w", "h", "n"), [(424, 240, 2), (640, 480, 2), (848, 480, 2), (240, 424, 2), (1280, 240, 7), (300, 300, 1)]
)
def test_tiles_are_squares_of_the_short_side_covering_the_image_with_the_overlap(w, h, n):
    tiles = detection_tiles(w, h, min_overlap=0.2)
    side = min(w, h)
    assert tiles.shape == (n, 4)
    assert np.all(tiles[:, 2] - tiles[:, 0] == side) and np.all(tiles[:, 3] - tiles[:, 1] == side)
    assert tiles[:, :2].min() == 0 and tiles[:, 2].max() == w and tiles[:, 3].max() == h  # inside, end to end
    covered = np.zeros((h, w), bool)
    for x0, y0, x1, y1 in tiles:
        covered[y0:y1, x0:x1] = True
    assert covered.all()  # brute force: every pixel in some tile
    axis = 0 if w >= h else 1
    starts = np.sort(tiles[:, axis])
    overlaps = side - np.diff(starts)
    assert np.all(overlaps >= 0.2 * side)
    if n > 2:  # the fewest tiles: one fewer, evenly spaced, would overlap less than asked
        assert side - (max(w, h) - side) / (n - 2) < 0.2 * side
    if n > 1:
        assert np.ptp(overlaps) <= 1  # evenly spaced (rounded to px)


def test_tiles_of_the_two_camera_streams():
    np.testing.assert_array_equal(detection_tiles(424, 240, 0.2), [[0, 0, 240, 240], [184, 0, 424, 240]])
    np.testing.assert_array_equal(detection_tiles(640, 480, 0.2), [[0, 0, 480, 480], [160, 0, 640, 480]])
    # a larger overlap asked: more tiles (424 - 240 = 184 px to cover in steps of at most 240 * 0.5)
    np.testing.assert_array_equal(detection_tiles(424, 240, 0.5)[:, 0], [0, 92, 184])


def test_detector_regions_by_mode():
    full = [[0, 0, 424, 240]]
    tiles = detection_tiles(424, 240).tolist()
    assert detector_regions(424, 240, "full").tolist() == full
    assert detector_regions(424, 240, "tiles").tolist() == tiles
    assert detector_regions(424, 240, "full+tiles").tolist() == full + tiles
    assert detector_regions(300, 300, "tiles").tolist() == [[0, 0, 300, 300]]  # one tile: the image, once
    assert detector_regions(300, 300, "full+tiles").tolist() == [[0, 0, 300, 300]]
    # auto: tiles at and above AUTO_TILE_ASPECT, the whole image alone below it
    wide = round(AUTO_TILE_ASPECT * 240) + 1
    assert len(detector_regions(wide, 240, "auto")) == len(detector_regions(wide, 240, AUTO_TILES))
    assert detector_regions(wide - 2, 240, "auto").tolist() == [[0, 0, wide - 2, 240]]
    # the two camera streams: 16:9 tiled, 4:3 whole (mediapipe's input)
    assert detector_regions(424, 240, "auto").tolist() == detector_regions(424, 240, AUTO_TILES).tolist()
    assert AUTO_TILES == "tiles" and detector_regions(424, 240, "auto").tolist() == tiles
    assert detector_regions(640, 480, "auto").tolist() == [[0, 0, 640, 480]]
    with pytest.raises(ValueError, match="detector_tiles"):
        detector_regions(424, 240, "grid")


@pytest.mark.parametrize("region", [(0, 0, 424, 240), (184, 0, 424, 240), (0, 0, 240, 240), (0, 100, 300, 400)])
def test_a_point_in_a_regions_tensor_maps_back_to_its_image_pixel(region):
    """A dot drawn at image px p shows up in the region's detector tensor where the region's affine puts it,
    and a detection decoded there (normalised to the tensor) maps back to p, for the whole (letterboxed) image
    and for tiles: tensor px t <-> image px (x0, y0) + t * side / 224 (+ the letterbox offset)."""
    x0, y0, x1, y1 = region
    a = region_input_transform(x0, y0, x1 - x0, y1 - y0)
    side = max(x1 - x0, y1 - y0)
    off = np.array([x0 + (x1 - x0) / 2 - side / 2, y0 + (y1 - y0) / 2 - side / 2])
    np.testing.assert_allclose(a, [[side / 224, 0, off[0]], [0, side / 224, off[1]]])
    if region == (0, 0, 424, 240):  # the whole image: mediapipe's letterbox removal, (k - pad) / (1 - 2 pad) * w
        a_full, pad = detection_input_transform(424, 240)
        np.testing.assert_allclose(a, a_full)
        k = np.array([0.3, 0.6])
        lb = [(k[0] - pad[0]) / (1 - pad[0] - pad[2]) * 424, (k[1] - pad[1]) / (1 - pad[1] - pad[3]) * 240]
        np.testing.assert_allclose(a[:, :2] @ (k * 224) + a[:, 2], lb)
    img = np.zeros((480, 640), np.uint8)
    p = np.array([x0 + 0.37 * (x1 - x0), y0 + 0.71 * (y1 - y0)])
    cv2.circle(img, (round(p[0] * 16), round(p[1] * 16)), 3 * 16, 255, -1, shift=4)
    t = cv2.warpAffine(img, a, (224, 224), flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP).astype(float)
    ys, xs = np.nonzero(t > 0)
    wt = t[ys, xs]
    centroid = np.array([(xs * wt).sum() / wt.sum(), (ys * wt).sum() / wt.sum()])
    np.testing.assert_allclose(centroid, (p - off) * 224 / side, atol=0.15)
    np.testing.assert_allclose(a[:, :2] @ centroid + a[:, 2], p, atol=0.15 * side / 224)


def test_cut_detections_are_those_reaching_a_tiles_inner_edge():
    from rgbd_human_ssm.core.multi_pose import _cut_by_region

    boxes = np.array([[10.0, 5, 60, 200], [190, 5, 230, 200], [200, 5, 239, 200], [0, 0, 30, 240]])
    left = np.array([0, 0, 240, 240])  # its right edge (x = 240) lies inside a 424 px wide image
    np.testing.assert_array_equal(_cut_by_region(boxes, left, 424, 240, margin=0.02), [False, False, True, False])
    right = np.array([184, 0, 424, 240])  # its left edge (x = 184) is inside: only boxes reaching x <= 188.8
    boxes_r = np.array([[186.0, 5, 230, 200], [250, 5, 420, 239], [190, 0, 424, 240]])
    np.testing.assert_array_equal(_cut_by_region(boxes_r, right, 424, 240, margin=0.02), [True, False, False])
    whole = np.array([0, 0, 424, 240])  # the image: no inner edge
    assert not _cut_by_region(boxes, whole, 424, 240).any()


def test_region_merge_keeps_one_per_person_whole_before_cut_then_by_score():
    boxes = np.array([_box(200, 100, 60, 180), _box(205, 100, 60, 180), _box(60, 100, 30, 80), _box(62, 101, 30, 80)])
    kps = np.zeros((4, 4, 2))
    scores = np.array([0.95, 0.7, 0.6, 0.8])
    cut = np.array([True, False, False, False])  # the best one is cut by its tile's edge: the whole view wins
    keep = merge_region_detections(boxes, kps, scores, cut)
    np.testing.assert_array_equal(keep, [3, 1])  # by descending score; 0 (cut) and 2 (lower score) suppressed
    # far apart: all kept, whatever their cut flags
    far = np.array([_box(50, 50, 20, 20), _box(150, 50, 20, 20), _box(250, 50, 20, 20)])
    keep = merge_region_detections(far, np.zeros((3, 4, 2)), np.array([0.5, 0.9, 0.7]), np.array([True, False, True]))
    np.testing.assert_array_equal(keep, [1, 2, 0])


# ------------------------------------------------------------------------------------------------- NMS
def _box(cx, cy, w, h):
    return [cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2]


def test_weighted_nms_merges_overlaps_by_score_and_keeps_the_rest():
    # A and B overlap with IoU 1/3 (> 0.3: merged), C is far away, D overlaps A with IoU 0.25 (< 0.3: kept)
    boxes = np.array([_box(0.3, 0.3, 0.2, 0.2), _box(0.4, 0.3, 0.2, 0.2), _box(0.8, 0.8, 0.1, 0.1),
                      _box(0.3, 0.42, 0.2, 0.2)])  # fmt: skip
    inter_ab = 0.1 * 0.2
    assert inter_ab / (0.04 + 0.04 - inter_ab) == pytest.approx(1 / 3)
    inter_ad = 0.2 * 0.08
    assert inter_ad / (0.08 - inter_ad) == pytest.approx(0.25)
    kps = np.stack([np.full((4, 2), v) for v in (0.1, 0.4, 0.9, 0.5)])
    scores = np.array([0.9, 0.6, 0.8, 0.7])
    out_b, out_k, out_s = weighted_nms(boxes, kps, scores, threshold=0.3)
    np.testing.assert_allclose(out_s, [0.9, 0.8, 0.7])  # the best one's score, descending
    w = np.array([0.9, 0.6])
    np.testing.assert_allclose(out_b[0], (boxes[:2] * w[:, None]).sum(0) / w.sum())
    np.testing.assert_allclose(out_k[0], np.full((4, 2), (0.1 * 0.9 + 0.4 * 0.6) / 1.5))
    np.testing.assert_allclose(out_b[1], boxes[2])
    np.testing.assert_allclose(out_b[2], boxes[3])  # D was not merged into A (and B had gone with A)


def test_weighted_nms_merges_a_chain_only_with_the_best_remaining():
    # B overlaps A and C, A and C do not overlap: A takes B, C stays alone
    boxes = np.array([_box(0.3, 0.5, 0.2, 0.2), _box(0.4, 0.5, 0.2, 0.2), _box(0.5, 0.5, 0.2, 0.2)])
    out_b, _, out_s = weighted_nms(boxes, np.zeros((3, 4, 2)), np.array([0.9, 0.8, 0.7]), threshold=0.3)
    np.testing.assert_allclose(out_s, [0.9, 0.7])
    np.testing.assert_allclose(out_b[1], boxes[2])


# ------------------------------------------------------------------------------------------------ ROIs
@pytest.mark.parametrize("theta_deg", [0.0, 30.0, 90.0, -120.0, 180.0])
def test_roi_rule_against_hand_built_keypoints(theta_deg):
    """Mid-hip at c, the size/rotation point at distance d, tilted by theta from straight up (clockwise on the
    screen): the ROI is centred on c, 2 * d * 1.25 wide and high, rotated by theta."""
    theta = math.radians(theta_deg)
    c = np.array([300.0, 200.0])
    d = 80.0
    p = c + d * np.array([math.sin(theta), -math.cos(theta)])
    roi = roi_from_points(c, p)
    assert (roi.x_center, roi.y_center) == pytest.approx(tuple(c))
    assert roi.width == pytest.approx(2 * d * 1.25) and roi.height == pytest.approx(2 * d * 1.25)
    expected = math.remainder(theta, 2 * math.pi)  # in [-pi, pi]; mediapipe's range is [-pi, pi)
    if expected == pytest.approx(math.pi):
        expected = -math.pi
    assert roi.rotation == pytest.approx(expected, abs=1e-12)


@pytest.mark.parametrize("theta_deg", [0.0, 35.0, -90.0])
def test_crop_puts_the_rois_top_at_the_tensors_top(theta_deg):
    """A dot drawn in the image towards the ROI's top (its scale point's side) shows up straight above the
    crop's centre, at the analytic distance."""
    theta = math.radians(theta_deg)
    roi = PoseRoi(320.0, 240.0, 200.0, 200.0, theta)
    a = roi_transform(roi, 256)
    np.testing.assert_allclose(a @ [128, 128, 1], [320, 240])
    up = np.array([math.sin(theta), -math.cos(theta)])
    np.testing.assert_allclose(a @ [128, 0, 1], np.array([320, 240]) + 100 * up)
    img = np.zeros((480, 640), np.uint8)
    dot = np.array([320, 240]) + 0.6 * 100 * up
    cv2.circle(img, (round(dot[0] * 16), round(dot[1] * 16)), 4 * 16, 255, -1, shift=4)
    crop = cv2.warpAffine(img, a, (256, 256), flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP).astype(float)
    ys, xs = np.nonzero(crop > 0)
    w = crop[ys, xs]
    # tensor pixel k samples the image at a @ k (mediapipe's corner-to-corner map, OpenCV's pixel centres)
    centroid = np.array([(xs * w).sum() / w.sum(), (ys * w).sum() / w.sum()])
    np.testing.assert_allclose(centroid, [128, 128 - 0.6 * 128], atol=0.3)


def test_association_keeps_the_tracked_roi_over_the_detection_it_overlaps():
    track = PoseRoi(100, 100, 80, 80, 0.1)
    same = PoseRoi(104, 98, 84, 84, -0.2)  # the same person, detected
    other = PoseRoi(300, 100, 80, 80, 0.0)
    assert roi_iou(track, same) > ASSOCIATION_IOU and roi_iou(track, other) == 0.0
    out = associate_rois([[("det", same), ("det", other)], [("track", track)]], key=lambda x: x[1])
    assert out == [("det", other), ("track", track)]
    # IoU of the axis-aligned rectangles, rotation ignored: half overlapping squares have IoU 1/3
    assert roi_iou(PoseRoi(0, 0, 2, 2, 0.0), PoseRoi(1, 0, 2, 2, 1.0)) == pytest.approx(1 / 3)


# ---------------------------------------------------------------------------------------- heatmap
def test_heatmap_refinement_moves_to_the_weighted_peak_only_when_confident():
    hm = np.full((64, 64, 3), -30.0)
    # landmark 0: a symmetric blob around cell (row 30, col 40) -> exactly that cell
    hm[29:32, 39:42, 0] = 1.0
    hm[30, 40, 0] = 4.0
    # landmark 1: a flat low blob (sigmoid(-1) = 0.27 < 0.5): not refined
    hm[10:13, 10:13, 1] = -1.0
    # landmark 2: two cells of equal weight in its window, at cols 20 and 23 of row 5 -> col 21.5
    hm[5, 20, 2] = hm[5, 23, 2] = 6.0
    lms = np.array([[41.5 / 64, 31.2 / 64], [11 / 64, 11 / 64], [21.9 / 64, 5.5 / 64]])
    out = refine_from_heatmap(lms, hm, kernel=7, min_confidence=0.5)
    np.testing.assert_allclose(out[0], [40 / 64, 30 / 64], atol=1e-6)
    np.testing.assert_allclose(out[1], lms[1])
    np.testing.assert_allclose(out[2], [21.5 / 64, 5 / 64], atol=1e-6)
    # a landmark outside the heatmap stays; one just left of it is truncated to column 0 (C++'s int cast, toward
    # zero) and refined on the window there (a floor would have skipped it)
    edge_hm = np.full((64, 64, 2), -30.0)
    edge_hm[0, 0, 0] = edge_hm[30, 1, 1] = 6.0
    edge = refine_from_heatmap(np.array([[1.2, 0.5], [-0.5 / 64, 30 / 64]]), edge_hm)
    np.testing.assert_allclose(edge[0], [1.2, 0.5])
    np.testing.assert_allclose(edge[1], [1 / 64, 30 / 64], atol=1e-6)


def test_missing_runtime_names_the_pip_command(monkeypatch):
    from rgbd_human_ssm.core.multi_pose import BlazePoseMulti

    monkeypatch.setitem(sys.modules, "ai_edge_litert.interpreter", None)  # import of it raises ImportError
    with pytest.raises(NetworkUnavailable, match=r"pip install ai-edge-litert==2\.3\.0"):
        BlazePoseMulti()


# --------------------------------------------------------------------------------- rendered frames
LIMBS = ("left_shoulder", "right_shoulder", "left_elbow", "right_elbow", "left_wrist", "right_wrist",
         "left_hip", "right_hip", "left_knee", "right_knee", "left_ankle", "right_ankle")  # fmt: skip


@pytest.fixture(scope="module")
def body():
    from rgbd_human_ssm.core.body_model import AnnyBody

    return AnnyBody(threads=1)


def _renderer(body, scenario):
    from rgbd_human_ssm.simulation.synth import D455_640x480, SynthConfig, _FrameRenderer

    return _FrameRenderer(SynthConfig(scenario=scenario, camera=D455_640x480, seed=0), body)


def _truth_uv(fr, ent):
    """The entity's 12 limb keypoints projected into the image (px)."""
    from rgbd_human_ssm.core.body_model import COCO_KEYPOINTS

    T = fr.T_world_cam
    kc = (ent.posed["keypoints"] - T[:3, 3]) @ T[:3, :3]
    return fr.cfg.camera.project(kc)[[COCO_KEYPOINTS.index(n) for n in LIMBS]]


def _limbs(det):
    from rgbd_human_ssm.core.pose_network import BLAZEPOSE_LANDMARKS

    return det.keypoints_2d[[BLAZEPOSE_LANDMARKS.index(n) for n in LIMBS]]


@pytest.fixture(scope="module")
def static_net():
    from rgbd_human_ssm.core.multi_pose import BlazePoseMulti

    with BlazePoseMulti(tracking=False, detector_tiles="full") as net:  # mediapipe's detector input
        yield net


@pytest.mark.slow
def test_one_person_agrees_with_mediapipes_solution(body, static_net):
    """On one-person frames (walk_past), the same landmarks, visibility, world landmarks and mask as
    mediapipe's solutions.pose in static mode. Measured on these frames: median keypoint distance 0.11-0.28 px
    per frame (largest single landmark 1.8 px), visibility within 0.015, world landmarks within 0.014 m, mask
    mean difference 1e-4 (IoU at 0.5 of 0.994)."""
    from rgbd_human_ssm.core.pose_network import BlazePose

    fr = _renderer(body, "walk_past")
    medians = []
    with BlazePose(tracking=False) as ref:
        for t in (0.5, 2.5, 4.5, 9.0):
            rgb = fr.render(t)[0].color
            a = ref.detect(rgb)
            found = static_net.detect_all(rgb)
            assert a is not None and len(found) == 1, t
            b = found[0]
            d = np.linalg.norm(a.keypoints_2d - b.keypoints_2d, axis=1)
            medians.append(float(np.median(d)))
            assert d.max() < 4.0, (t, d.max())
            assert np.abs(a.visibility - b.visibility).max() < 0.05
            assert np.abs(a.landmarks_3d - b.landmarks_3d).max() < 0.04
            assert a.mask is not None and b.mask is not None and a.mask.shape == b.mask.shape == rgb.shape[:2]
            ma, mb = a.mask > 0.5, b.mask > 0.5
            assert (ma & mb).sum() / (ma | mb).sum() > 0.97
            assert 0.5 <= b.score <= 1.0 and b.roi is not None
    assert max(medians) < 1.0, medians


@pytest.fixture(scope="module")
def mediapipe_detector():
    """mediapipe's own ``PoseDetectionCpu`` subgraph (the one compiled into the wheel) as a function of an RGB
    image: its detections as (score, keypoints (4, 2) in px)."""
    import os
    import warnings

    import mediapipe as mp
    from google.protobuf import text_format
    from mediapipe.framework import calculator_pb2
    from mediapipe.framework.formats import detection_pb2
    from mediapipe.python import packet_creator, packet_getter
    from mediapipe.python._framework_bindings import calculator_graph, resource_util

    from rgbd_human_ssm.core.pose_network import native_stderr_filtered

    warnings.filterwarnings("ignore", message=r"SymbolDatabase\.GetPrototype\(\) is deprecated")
    resource_util.set_resource_dir(os.path.dirname(os.path.dirname(mp.__file__)))
    cfg = text_format.Parse(
        'input_stream: "image" output_stream: "detections" node { calculator: "PoseDetectionCpu" '
        'input_stream: "IMAGE:image" output_stream: "DETECTIONS:detections" }',
        calculator_pb2.CalculatorGraphConfig(),
    )
    graph = calculator_graph.CalculatorGraph(graph_config=cfg)
    out: dict[int, list] = {}
    graph.observe_output_stream(
        "detections",
        lambda _, pkt: out.setdefault(pkt.timestamp.value, []).extend(
            detection_pb2.Detection.FromString(d.SerializeToString()) for d in packet_getter.get_proto_list(pkt)
        ),
    )
    graph.start_run()
    ts = [0]

    def detect(rgb):
        h, w = rgb.shape[:2]
        ts[0] += 1
        with native_stderr_filtered():
            frame = packet_creator.create_image_frame(image_format=mp.ImageFormat.SRGB, data=rgb)
            graph.add_packet_to_input_stream("image", frame.at(ts[0]))
            graph.wait_until_idle()
        return [
            (d.score[0], np.array([[k.x * w, k.y * h] for k in d.location_data.relative_keypoints]))
            for d in out.get(ts[0], [])
        ]

    yield detect
    graph.close()


@pytest.mark.slow
def test_detector_agrees_with_mediapipes_pose_detection_graph(body, static_net, mediapipe_detector):
    """The anchors, decoding, threshold, weighted NMS and letterbox removal against mediapipe's PoseDetectionCpu
    on the same frames: the same number of people, scores within 0.005 (measured 1e-4..5e-4), the ROI centred on
    its keypoint 0 (within 0.2 px measured) and 2.5 |k1 - k0| wide."""
    fr = _renderer(body, "two_people")
    counts = []
    for t in (1.0, 7.0, 11.0):
        rgb = fr.render(t)[0].color
        ref = mediapipe_detector(rgb)
        mine = static_net.detect_rois(rgb)
        counts.append(len(ref))
        assert len(mine) == len(ref), t
        for (roi, score), (ref_score, kps) in zip(mine, ref, strict=True):
            assert score == pytest.approx(ref_score, abs=0.005)
            assert np.hypot(roi.x_center - kps[0, 0], roi.y_center - kps[0, 1]) < 1.0
            assert roi.width == pytest.approx(2.5 * np.linalg.norm(kps[1] - kps[0]), abs=2.0)
    assert counts == [2, 1, 0]  # both, the reaching person1 missed (score 0.17), both missed: below 0.5


def _match(fr, ents, found):
    """Each person's detection (the one nearest its truth) and its median limb error (px)."""
    out = []
    for e in ents:
        uv = _truth_uv(fr, e)
        errs = [float(np.median(np.linalg.norm(_limbs(d) - uv, axis=1))) for d in found]
        out.append((int(np.argmin(errs)), min(errs), float(np.ptp(uv[:, 1]))))
    return out


@pytest.mark.slow
def test_two_people_in_view_are_two_detections_at_their_truth(body, static_net):
    """two_people at 1 s (both standing in full view): two people, each one's keypoints near its own projected
    ground truth (measured: 1.3-1.6 px median of the 12 limb keypoints), each mask on its own rendered
    silhouette, the two masks nearly disjoint."""
    from rgbd_human_ssm.simulation.synth import LABEL_PERSON, LABEL_PERSON1

    fr = _renderer(body, "two_people")
    res, ents, _ = fr.render(1.0)
    found = static_net.detect_all(res.color)
    assert len(found) == 2
    assert found[0].score >= found[1].score
    match = _match(fr, ents, found)
    assert sorted(m[0] for m in match) == [0, 1]  # one detection per person
    for (_, err, height), e in zip(match, ents, strict=True):
        assert err < 6.0 and err < 0.05 * height, (e.name, err)
    for (k, _, _), label in zip(match, (LABEL_PERSON, LABEL_PERSON1), strict=True):
        m = found[k].mask
        assert m is not None
        sil = res.label == label
        assert ((m > 0.5) & sil).sum() / ((m > 0.5) | sil).sum() > 0.8
    m0, m1 = found[0].mask, found[1].mask
    assert np.minimum(m0, m1).sum() / min(m0.sum(), m1.sum()) < 0.05


@pytest.mark.slow
def test_tracking_carries_a_person_the_detector_misses_and_ends_on_an_empty_frame(body):
    """two_people from 4 s to 8 s: person1 walks up and reaches toward the robot, where the detector scores it
    below 0.5 (0.17 at 7 s); with tracking both people are found in every frame near their truth, with one
    landmark pass per person (the tracked ROI and its detection are one), and a blank frame ends both tracks."""
    from rgbd_human_ssm.core.multi_pose import BlazePoseMulti

    fr = _renderer(body, "two_people")
    missed = 0
    with BlazePoseMulti(tracking=True, detector_tiles="full") as tracked:
        for t in np.arange(4.0, 8.01, 0.5):
            res, ents, _ = fr.render(float(t))
            found = tracked.detect_all(res.color)
            assert len(found) == 2, t
            # one landmark pass per person, and at most one more: a detection of a tracked person whose ROI
            # overlaps the tracked one by less than TRACKED_IOU gets its own pass, and same_person merges it
            assert 2 <= len(tracked.timings_ms["landmarks"]) <= 3, t
            match = _match(fr, ents, found)
            assert sorted(m[0] for m in match) == [0, 1], t
            assert all(err < 8.0 for _, err, _ in match), (t, match)
            missed += len(tracked.detect_rois(res.color)) < 2
        assert missed >= 1  # the detector alone lost person1 at least once: the tracking carried it
        blank = np.full((480, 640, 3), 128, np.uint8)
        assert tracked.detect_all(blank) == []
        assert len(tracked.timings_ms["landmarks"]) == 2  # the two tracked ROIs were tried, and ended
        assert tracked.detect_all(blank) == [] and tracked.timings_ms["landmarks"] == []


# ------------------------------------------------------------------------------------ the detector's tiles
@pytest.fixture(scope="module")
def frame_424(body):
    """two_people at 424x240 (the mesh pipeline's stream), 2 s: both people waiting far from the camera, ~80 px
    tall; and their projected truth."""
    from rgbd_human_ssm.core.body_model import COCO_KEYPOINTS
    from rgbd_human_ssm.simulation.synth import RESOLUTIONS, SynthConfig, _FrameRenderer

    fr = _FrameRenderer(SynthConfig(scenario="two_people", camera=RESOLUTIONS["424x240"], seed=0), body)
    res, ents, _ = fr.render(2.0)
    hips = [COCO_KEYPOINTS.index("left_hip"), COCO_KEYPOINTS.index("right_hip")]
    T = fr.T_world_cam
    mid_hip = [fr.cfg.camera.project((e.posed["keypoints"] - T[:3, 3]) @ T[:3, :3])[hips].mean(0) for e in ents]
    return res.color, [_truth_uv(fr, e) for e in ents], mid_hip


@pytest.mark.slow
def test_a_tiles_detections_map_back_to_the_image_shifted_and_scaled(frame_424):
    """The detector on a tile equals the detector on that tile's pixels as an image of their own, moved back by
    the tile's offset and scale. Exact case: a 224 px picture P (the 424x240 frame's right tile, resized) drawn
    2x (each pixel a 2x2 block) at x = 252 into a 700x448 canvas, whose right tile is then P pixel for pixel in
    the detector's input: the tile's boxes and keypoints are 2 x P's + (252, 0), the scores equal."""
    from rgbd_human_ssm.core.multi_pose import BlazePoseMulti

    rgb = frame_424[0]
    with BlazePoseMulti(tracking=False, detector_tiles="tiles") as net:
        tile = detection_tiles(424, 240)[1]
        assert tile.tolist() == [184, 0, 424, 240]
        # shifted: the tile's own pixels as an image (240 x 240: no letterbox), same tensor
        b0, k0, s0 = net.detect_region(np.ascontiguousarray(rgb[:, 184:424]))
        b1, k1, s1 = net.detect_region(rgb, tile)
        assert len(s0) >= 1 and len(s1) == len(s0)
        np.testing.assert_allclose(s1, s0, atol=1e-6)
        np.testing.assert_allclose(k1, k0 + [184, 0], atol=1e-3)
        np.testing.assert_allclose(b1, b0 + [184, 0, 184, 0], atol=1e-3)
        # scaled by 2 and shifted
        pic = cv2.resize(rgb[:, 184:424], (224, 224), interpolation=cv2.INTER_AREA)
        canvas = np.full((448, 700, 3), 90, np.uint8)
        canvas[:, 252:700] = np.repeat(np.repeat(pic, 2, axis=0), 2, axis=1)
        tiles = detection_tiles(700, 448)
        assert tiles[-1].tolist() == [252, 0, 700, 448]
        bp, kp, sp = net.detect_region(pic)
        bc, kc, sc = net.detect_region(canvas, tiles[-1])
        assert len(sp) >= 1 and len(sc) == len(sp)
        np.testing.assert_allclose(sc, sp, atol=1e-6)
        np.testing.assert_allclose(kc, 2 * kp + [252, 0], atol=1e-3)
        np.testing.assert_allclose(bc, 2 * bp + [252, 0, 252, 0], atol=1e-3)


@pytest.mark.slow
def test_the_tiles_find_the_far_people_the_whole_frame_misses(frame_424):
    """two_people at 424x240, 2 s: the two people (~80 px tall, ~45 px in the whole frame's 224 px input) score
    below 0.5 on the whole frame (measured: no detection), and the tiles (240 px, ~75 px in the input) find both
    (measured score 0.98), each detection's ROI centred on its person's projected mid-hip and the landmarks at
    its truth."""
    from rgbd_human_ssm.core.multi_pose import BlazePoseMulti

    rgb, truth, mid_hip = frame_424
    with BlazePoseMulti(tracking=False, detector_tiles="full") as full:
        missed = full.detect_rois(rgb)
        assert len(missed) < 2
        assert full.detect_all(rgb) == [] or len(full.detect_all(rgb)) < 2
    for mode in ("tiles", "full+tiles"):
        with BlazePoseMulti(tracking=False, detector_tiles=mode) as tiled:
            rois = tiled.detect_rois(rgb)
            assert len(rois) == 2, mode
            for hip in mid_hip:  # one ROI on each person (the detector's keypoint 0 is the mid-hip)
                d = [math.hypot(r.x_center - hip[0], r.y_center - hip[1]) for r, _ in rois]
                assert min(d) < 5.0, (mode, d)
            assert min(s for _, s in rois) >= 0.5
            found = tiled.detect_all(rgb)
            assert len(found) == 2 and tiled.timings_ms["regions"] == (2 if mode == "tiles" else 3)
            for uv in truth:
                err = min(float(np.median(np.linalg.norm(_limbs(d) - uv, axis=1))) for d in found)
                assert err < 6.0, (mode, err)


@pytest.mark.slow
def test_cycling_runs_one_tile_a_frame_while_someone_is_tracked(frame_424):
    """detector_cycle with tracking: every tile while nobody is tracked (the first frame finds both people at
    once), then one tile a frame, in turn, the tracking carrying both people in every frame with one landmark
    pass each; reset() starts over from every tile; without tracking every frame runs every tile."""
    from rgbd_human_ssm.core.multi_pose import BlazePoseMulti

    rgb, truth, _ = frame_424
    tiles = detection_tiles(424, 240).tolist()
    with BlazePoseMulti(tracking=True, detector_tiles="tiles", detector_cycle=True) as net:
        seen = []
        for _ in range(5):
            found = net.detect_all(rgb)
            seen.append(net.last_regions.tolist())
            assert len(found) == 2 and len(net.timings_ms["landmarks"]) == 2
            for uv in truth:
                assert min(float(np.median(np.linalg.norm(_limbs(d) - uv, axis=1))) for d in found) < 6.0
        assert seen == [tiles, tiles[:1], tiles[1:], tiles[:1], tiles[1:]]
        net.reset()
        net.detect_all(rgb)
        assert net.last_regions.tolist() == tiles
    with BlazePoseMulti(tracking=False, detector_tiles="tiles", detector_cycle=True) as static:
        for _ in range(2):
            assert len(static.detect_all(rgb)) == 2 and static.last_regions.tolist() == tiles


def test_same_person_by_landmarks_not_by_overlapping_squares():
    """Two people side by side (landmarks a body width apart) have square ROIs that overlap by more than
    mediapipe's association IoU, but are two people; the same person found twice (landmarks a few px apart) is
    one."""
    from rgbd_human_ssm.core.multi_pose import ASSOCIATION_IOU, PoseRoi, roi_iou, same_person
    from rgbd_human_ssm.core.pose_network import PoseDetection

    rng = np.random.default_rng(3)
    body = np.stack([rng.uniform(-25, 25, 33), rng.uniform(-80, 80, 33)], axis=1)  # a 50 x 160 px person

    def person(cx, jitter=0.0):
        kp = body + [cx, 120.0] + rng.normal(0, jitter, (33, 2))
        return PoseDetection(kp, np.ones(33), np.zeros((33, 3)), None, 1.0, (cx, 120.0, 200.0, 200.0, 0.0))

    a, b = person(100.0), person(160.0)  # 60 px apart: 0.6 m at this scale
    assert roi_iou(PoseRoi(*a.roi), PoseRoi(*b.roi)) > ASSOCIATION_IOU  # the squares would merge them
    assert not same_person(a, b)
    assert same_person(a, person(102.0, jitter=2.0))  # the same person, another ROI


def test_roi_of_a_box_is_upright_centred_and_scaled_by_its_longer_side():
    from rgbd_human_ssm.core.multi_pose import BOX_ROI_SCALE, roi_from_box

    r = roi_from_box((100.0, 40.0, 160.0, 240.0))
    assert (r.x_center, r.y_center, r.rotation) == (130.0, 140.0, 0.0)
    assert r.width == r.height == pytest.approx(200.0 * BOX_ROI_SCALE)
    assert roi_from_box((0.0, 0.0, 90.0, 30.0)).width == pytest.approx(90.0 * BOX_ROI_SCALE)


def _silhouette_box(label_img, label):
    v, u = np.nonzero(label_img == label)
    return np.array([u.min(), v.min(), u.max() + 1, v.max() + 1], dtype=np.float64)


@pytest.mark.slow
def test_a_person_is_found_in_the_box_of_their_silhouette(body):
    """detect_in: each person of two_people at 1 s from the box around their rendered silhouette alone (the
    region the depth scene gives for unexplained foreground), at their truth like the detector's result; an
    empty region is nobody; two boxes on one person are one result; the tracked ROIs are left alone."""
    from rgbd_human_ssm.core.multi_pose import BlazePoseMulti
    from rgbd_human_ssm.simulation.synth import LABEL_PERSON, LABEL_PERSON1

    fr = _renderer(body, "two_people")
    res, ents, _ = fr.render(1.0)
    with BlazePoseMulti() as net:
        net.detect_all(res.color)
        tracked = list(net._tracks)
        for label, ent in zip((LABEL_PERSON, LABEL_PERSON1), ents, strict=True):
            box = _silhouette_box(res.label, label)
            (found,) = net.detect_in(res.color, [box])
            uv = _truth_uv(fr, ent)
            err = float(np.median(np.linalg.norm(_limbs(found) - uv, axis=1)))
            assert err < 6.0 and err < 0.05 * float(np.ptp(uv[:, 1])), (ent.name, err)
            assert found.mask is not None and found.score >= net.min_presence
            wider = box + np.array([-10.0, -10.0, 10.0, 10.0])
            assert len(net.detect_in(res.color, [box, wider])) == 1
        # a region of floor and wall only (no person pixel in it): nobody
        empty = np.array([0.0, 0.0, 80.0, 80.0])
        assert not (res.label[:80, :80] == LABEL_PERSON).any() and not (res.label[:80, :80] == LABEL_PERSON1).any()
        assert net.detect_in(res.color, [empty]) == []
        assert net._tracks == tracked
        # loaded up front (search=True: the node's, before its first frame), the same people, to the pixel
        lazy = net.detect_in(res.color, [_silhouette_box(res.label, LABEL_PERSON)])
    with BlazePoseMulti(search=True) as eager:
        assert eager._lmk_boxes is not None
        (e,) = eager.detect_in(res.color, [_silhouette_box(res.label, LABEL_PERSON)])
    np.testing.assert_allclose(e.keypoints_2d, lazy[0].keypoints_2d, atol=1e-4)
