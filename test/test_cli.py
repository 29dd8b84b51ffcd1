# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""The rgbd-ssm command line: describe, evaluate-mesh, evaluate on camera-only bags, and their errors."""

from __future__ import annotations

import json

import pytest

from rgbd_human_ssm.cli import main

from conftest import URDF_DIR

pytestmark = pytest.mark.unit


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


@pytest.mark.slow
def test_evaluate_mesh_writes_the_report(tmp_path, capsys):
    from rgbd_human_ssm.simulation.synth import SynthConfig, generate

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


def _camera_only_bag(path, calibration: bool = True):
    """Three small camera frames and no /joint_states (a camera-only recording), with a calibration.yaml
    placing the UR5e unless ``calibration`` is False."""
    import numpy as np
    from std_msgs.msg import Header

    from rgbd_human_ssm.core.camera import CameraIntrinsics
    from rgbd_human_ssm.ros.conversions import camera_info_msg, color_msg, depth_msg, ns_to_stamp
    from rgbd_human_ssm.tools.bag_io import BagWriter

    cam = CameraIntrinsics(64, 48, 50.0, 50.0, 32.0, 24.0)
    with BagWriter(path) as w:
        for i in range(3):
            t = 10**9 + i * 10**8
            h = Header(stamp=ns_to_stamp(t), frame_id="camera_color_optical_frame")
            w.write("/camera/color/image_raw", t, color_msg(np.zeros((48, 64, 3), np.uint8), h))
            w.write("/camera/aligned_depth_to_color/image_raw", t, depth_msg(np.full((48, 64), 2.0, np.float32), h))
            w.write("/camera/color/camera_info", t, camera_info_msg(cam, h))
    if calibration:
        urdf = URDF_DIR / "ur5e.urdf"
        (path / "calibration.yaml").write_text(
            f"camera: {{position: [0, 0, 1], orientation: [0, 0, 0, 1]}}\nrobot: {{urdf: {urdf}}}\n"
        )
    return path


def test_evaluate_a_camera_only_bag_errors_in_one_line(tmp_path, capsys):
    """Without /joint_states, a calibration, or with a bad --robot-at: exit 1 with one ``error:`` line that
    says what to give, and no traceback (nothing runs: the checks come before the first frame)."""
    bag = _camera_only_bag(tmp_path / "bag")
    out = str(tmp_path / "out")
    cases = [
        ([], ("no messages on /joint_states", "--robot-at JOINTS", "--perception-only")),
        (["--robot-at", "home"], ("--robot-at 'home': not a number", "zeros, or mid")),
        (["--robot-at=-1.5708,0"], ("2 values for 6 joints", "shoulder_pan_joint, shoulder_lift_joint")),
        (["--robot-at", "elbow_joint=9"], ("missing shoulder_pan_joint",)),
        (["--calibration", str(tmp_path / "none.yaml"), "--perception-only"], ("no such calibration file",)),
    ]
    for extra, wanted in cases:
        assert main(["evaluate", str(bag), "-o", out, *extra]) == 1, extra
        err = capsys.readouterr().err
        lines = [ln for ln in err.splitlines() if ln.strip()]
        assert len(lines) == 1 and lines[0].startswith("error: "), (extra, err)
        assert all(w in lines[0] for w in wanted), (extra, lines[0])
    bare = _camera_only_bag(tmp_path / "bare", calibration=False)
    assert main(["evaluate", str(bare), "--perception-only", "-o", out]) == 1
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert "no calibration.yaml" in line and "--calibration FILE" in line, line
    assert not (tmp_path / "out").exists()
