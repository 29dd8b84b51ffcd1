# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""The mesh-recovery accuracy report and the robustness sweep's geometry, against hand-computed values."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from rgbd_human_ssm.tools.evaluate_mesh import Evaluation, MethodErrors
from rgbd_human_ssm.tools.mesh_report import format_summary, mesh_metrics, write_mesh_report
from ssm_testkit.mesh_sweep import PATH_CENTRE, PELVIS_HEIGHT, Condition, conditions

pytestmark = pytest.mark.unit


def _evaluation() -> Evaluation:
    """Four frames; frame 3 is out of view (ignored); frame 2 is occluded. Mesh joint errors 1, 2, 3 cm in
    the three counted frames (the wrists 10x), skeleton 2 cm with one joint missing."""
    mesh, skel = MethodErrors(), MethodErrors()
    for f in range(4):
        j = np.full(17, 0.01 * (f + 1))
        j[[9, 10]] = 0.1 * (f + 1)
        mesh.joints.append(j)
        mesh.v2v.append(0.05)
        mesh.pelvis.append(0.02 * (f + 1))
        mesh.pelvis_xyz.append(np.array([f, 0.0, 1.0]))
        mesh.right_wrist_depth.append(2.0)
        mesh.ms.append(10.0 + f)
        s = np.full(17, 0.02)
        s[0] = np.nan
        skel.joints.append(s)
        skel.pelvis.append(0.1)
        skel.pelvis_xyz.append(np.array([f, 0.1, 1.0]))
        skel.right_wrist_depth.append(2.1)
        skel.ms.append(1.0)
    return Evaluation(
        frames=4,
        stamps_s=[0.0, 0.1, 0.2, 0.3],
        visible=np.array([1.0, 1.0, 0.5, 1.0]),
        mesh=mesh,
        skeleton=skel,
        truth_pelvis=[np.array([f, 0.0, 1.0]) for f in range(4)],
        truth_right_wrist_depth=[2.0] * 4,
        in_view=np.array([1.0, 1.0, 1.0, 0.2]),
    )


def test_metrics_match_hand_computed_values():
    m = mesh_metrics(_evaluation())
    assert m["frames"] == 4 and m["frames_in_view"] == 3 and m["occluded_frames"] == 1
    mesh = m["mesh"]["all"]
    # 15 body joints at 1, 2, 3 cm and the 2 wrists at 10, 20, 30 cm: the median is 2 cm
    assert mesh["mpjpe_median"] == pytest.approx(0.02)
    assert mesh["hands_median"] == pytest.approx(0.2)
    assert mesh["pelvis_median"] == pytest.approx(0.04) and mesh["v2v_median"] == pytest.approx(0.05)
    assert m["mesh"]["occluded"]["mpjpe_median"] == pytest.approx(0.03)
    assert m["mesh"]["per_joint"]["left_wrist"]["p95"] == pytest.approx(np.percentile([0.1, 0.2, 0.3], 95))
    assert m["mesh"]["ms_beyond_network_median"] == pytest.approx(11.0)
    sk = m["skeleton"]["all"]
    assert sk["joint_coverage"] == pytest.approx(16 / 17) and m["skeleton"]["per_joint"]["nose"]["coverage"] == 0.0
    assert "v2v_median" not in sk
    assert "mpjpe_median" in format_summary(m)


def test_report_files(tmp_path):
    metrics = write_mesh_report(_evaluation(), tmp_path / "rep")
    for f in ("metrics.json", "pelvis_trajectory.png", "right_hand_depth.png", "joint_errors.png"):
        assert (tmp_path / "rep" / f).stat().st_size > 0
    assert json.loads((tmp_path / "rep" / "metrics.json").read_text())["frames"] == metrics["frames"] == 4


@pytest.mark.parametrize("cond", conditions(), ids=lambda c: f"{c.sweep}-{c.label}")
def test_sweep_camera_geometry(cond: Condition):
    """Each clip's camera is ``distance`` m (horizontally) from the path's middle, at ``height``, looking down
    by the condition's tilt (aimed at the pelvis when none is given)."""
    cfg = cond.synth_config()
    cam = np.asarray(cfg.camera_position)
    d = np.asarray(cfg.camera_target) - cam
    assert math.hypot(cam[0] - PATH_CENTRE[0], cam[1] - PATH_CENTRE[1]) == pytest.approx(cond.distance)
    assert cam[2] == pytest.approx(cond.height)
    tilt = math.degrees(math.atan2(-d[2], math.hypot(d[0], d[1])))
    expected = (
        cond.tilt if cond.tilt is not None else math.degrees(math.atan2(cond.height - PELVIS_HEIGHT, cond.distance))
    )
    assert tilt == pytest.approx(expected, abs=1e-9)
    assert cfg.noise.dropout == cond.dropout


def test_sweeps_cover_the_required_ranges():
    c = conditions()
    dist = [x.distance for x in c if x.sweep == "distance"]
    assert min(dist) == 1.0 and max(dist) == 4.0
    hts = [x.height for x in c if x.sweep == "height"]
    assert min(hts) == 1.0 and max(hts) == 2.5
    tilts = [x.tilt_deg() for x in c if x.sweep == "tilt"]
    assert min(tilts) == 0.0 and max(tilts) == 45.0
