# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""The rgbd-ssm command line: describe, and the twin demo (the README's main job) on a short run."""

from __future__ import annotations

import json
import os

from rgbd_human_ssm.cli import main

from conftest import URDF_DIR


def test_describe_lists_joints_and_shapes_in_order(capsys):
    assert main(["describe", str(URDF_DIR / "ur5e.urdf")]) == 0
    out = capsys.readouterr().out
    assert "actuated joints (6)" in out and "collision shapes (9)" in out
    lines = [ln for ln in out.splitlines() if ln.strip().startswith(("0 ", "8 "))]
    assert "base_link" in lines[0] and "wrist_3_link" in lines[-1]


def test_describe_broken_urdf_exits_1(tmp_path, capsys):
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'>")
    assert main(["describe", str(bad)]) == 1
    assert "not valid XML" in capsys.readouterr().err


def test_twin_demo_short_run(tmp_path, capsys):
    out = tmp_path / "summary.json"
    domain = os.environ["ROS_DOMAIN_ID"]  # stay in this test process's domain
    code = main(["twin-demo", "--duration", "2", "--rate", "200", "--out", str(out), "--domain-id", domain])
    text = capsys.readouterr().out
    assert code == 0, text
    data = json.loads(out.read_text())
    assert data["sent"] >= 350  # 2 s at 200 Hz, paced by the demo's own loop
    assert data["twin_accepted"] == data["sent"] + data["warmup_sent"]
    assert data["received"] + data["twin_coalesced"] >= 0.95 * data["sent"]
    assert data["twin_exit_code"] == 0
    assert data["latency_ms"]["p50"] < 1000.0  # sanity: stamps and clocks agree (both ends read one clock)
    assert "latency joint_states -> poses" in text


def test_evaluate_mesh_writes_the_report(tmp_path, capsys):
    from rgbd_human_ssm.tools.synth import SynthConfig, generate

    bag = tmp_path / "bag"
    generate(SynthConfig(scenario="walk_poses", duration=0.6, fps=5, seed=1), bag)
    assert main(["evaluate-mesh", str(bag), "-o", str(tmp_path / "rep")]) == 0
    out = capsys.readouterr().out
    assert "mpjpe_median" in out and "report:" in out
    data = json.loads((tmp_path / "rep" / "metrics.json").read_text())
    assert data["frames"] == 3


def test_evaluate_mesh_on_a_bag_without_calibration_exits_1(tmp_path, capsys):
    (tmp_path / "empty").mkdir()
    assert main(["evaluate-mesh", str(tmp_path / "empty")]) == 1
    assert "error:" in capsys.readouterr().err
