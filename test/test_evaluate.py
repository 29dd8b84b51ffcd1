# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""``rgbd-ssm evaluate`` on a generated bag: the pipeline offline reproduces the ground-truth distance within
the measured accuracy, reports zero unsafe frames, stops when a stop is due, and writes the report."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

from rgbd_human_ssm.cli import main
from rgbd_human_ssm.core.body_model import AnnyBody
from rgbd_human_ssm.tools.evaluate import RunConfig, run_bag, safety_metrics
from rgbd_human_ssm.tools.synth import D455_424x240, SynthConfig, generate


@pytest.fixture(scope="module")
def body():
    return AnnyBody()


@pytest.fixture(scope="module")
def reach_bag(tmp_path_factory, body):
    """A person walks up to the robot and reaches toward it (3 s, 10 FPS, 424x240)."""
    out = tmp_path_factory.mktemp("ev") / "reach"
    generate(SynthConfig(scenario="reach", duration=3.0, fps=10, camera=D455_424x240, seed=3), out, body=body)
    return out


def test_offline_run_matches_the_truth_and_is_safe(reach_bag, body):
    r = run_bag(reach_bag, RunConfig(), body=body)
    assert r.frames == 30 and r.detected >= 25
    assert len(r.eval_t) > 250  # every joint state (100 Hz) is evaluated
    s = safety_metrics(r)
    assert s["unsafe_frames"] == 0
    # the person comes within a stop: every frame where a stop is due has it
    assert s["frames_stop_due"] > 0 and s["frames_stop_due_but_moving"] == 0
    # the estimated minimum distance follows the truth within the mesh's measured accuracy: the closest
    # body part here is the reaching hand, whose measured error is ~10 cm median (README, mesh_recovery)
    assert s["distance_error_frames"] >= 25
    assert s["distance_error_median_abs_m"] < 0.15, s
    td, ed = np.asarray(r.frame_true_distance), np.asarray(r.frame_est_distance)
    assert np.corrcoef(td[np.isfinite(ed)], ed[np.isfinite(ed)])[0, 1] > 0.9


def test_cli_report_and_compare(reach_bag, tmp_path, capsys):
    assert main(["evaluate", str(reach_bag), "-o", str(tmp_path / "a"), "--max-frames", "12"]) == 0
    out = capsys.readouterr().out
    assert "unsafe frames" in out and "index.html" in out
    for f in ("index.html", "metrics.json", "distance.png", "speed_scale.png", "views.png", "pelvis_trajectory.png"):
        assert (tmp_path / "a" / f).stat().st_size > 0, f
    m = json.loads((tmp_path / "a" / "metrics.json").read_text())
    assert m["frames"] == 12 and "safety" in m and "accuracy" in m
    # a second parameter set, compared side by side
    args = ["evaluate", str(reach_bag), "-o", str(tmp_path / "b"), "--max-frames", "12", "--set", "ssm.Z_d=0.5"]
    assert main(args) == 0
    capsys.readouterr()
    assert main(["compare", str(tmp_path / "a"), str(tmp_path / "b")]) == 0
    table = capsys.readouterr().out
    assert "safety.unsafe_frames" in table and "detection_rate" in table


def test_bad_settings_and_bags_exit_1(reach_bag, tmp_path, capsys):
    assert main(["evaluate", str(reach_bag), "-o", str(tmp_path / "x"), "--set", "ssm.nope=1"]) == 1
    assert "--set" in capsys.readouterr().err
    (tmp_path / "empty").mkdir()
    assert main(["evaluate", str(tmp_path / "empty"), "-o", str(tmp_path / "y")]) == 1
    assert "calibration.yaml" in capsys.readouterr().err


def _hide_person(src, dst, t_from: float, t_to: float) -> int:
    """``src`` copied to ``dst`` with the colour image grey for bag times in [t_from, t_to) s from the first
    frame (the network misses the person, who is still there: the depth and the ground truth are unchanged).
    Returns the number of frames hidden."""
    import shutil

    from rclpy.serialization import serialize_message

    from rgbd_human_ssm.tools.bag_io import BagWriter, read_bag

    msgs = list(read_bag(src))
    t0 = min(m.t_ns for m in msgs if m.topic == "/camera/color/image_raw")
    hidden = 0
    with BagWriter(dst) as w:
        for m in msgs:
            w.add_topic(m.topic, m.msgtype)
            data = m.data
            if m.topic == "/camera/color/image_raw" and t_from <= (m.t_ns - t0) * 1e-9 < t_to:
                img = m.decode()
                img.data = bytes([128]) * len(img.data)
                data, hidden = serialize_message(img), hidden + 1
            w.write(m.topic, m.t_ns, data)
    shutil.copy(src / "calibration.yaml", dst / "calibration.yaml")
    return hidden


def test_a_person_lost_inside_the_image_stops_as_in_the_live_graph(reach_bag, body, tmp_path):
    # the network misses the person for 1.5 s while they are near the robot: the tracker coasts for max_gap,
    # then the estimate is withheld (not "nobody"), and once the last human data is older than human_timeout
    # every evaluation is a stop. Before this rule the offline run read "nobody here" and allowed full speed
    # (restart_clear_time 0 so that the stop before the gap does not hide that)
    assert _hide_person(reach_bag, tmp_path / "hidden", 1.2, 2.7) == 15
    cfg = RunConfig(ssm=replace(RunConfig().ssm, restart_clear_time=0.0))
    r = run_bag(tmp_path / "hidden", cfg, body=body)
    assert r.frames == 30
    assert sum(r.withheld_frames.values()) >= 5, r.withheld_frames
    assert set(r.withheld_frames) == {"the person was lost inside the image (hidden or missed), not seen leaving it"}
    t, status = np.asarray(r.frame_t), np.asarray(r.frame_status)
    last_mesh = max(ti for ti, s in zip(t, status, strict=True) if s != "no_person" and ti < 2.7)  # coasting
    stale = (t > last_mesh + cfg.human_timeout + 1e-6) & (t < 2.7)
    assert stale.sum() >= 3
    assert np.asarray(r.frame_stop)[stale].all() and (np.asarray(r.frame_scale)[stale] == 0.0).all()
    et = np.asarray(r.eval_t)  # the joint-state evaluations in that time stop too
    in_gap = (et > last_mesh + cfg.human_timeout + 0.01) & (et < 2.65)
    assert in_gap.sum() >= 20 and np.asarray(r.eval_stop)[in_gap].all()
    assert safety_metrics(r)["unsafe_frames"] == 0
