# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Quiet, helpful output: mediapipe's native start-up notices are filtered and nothing else is lost, and a
parameter of the wrong type is one line, not rclpy's traceback."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from rgbd_human_ssm.core.pose_network import BlazePose, native_stderr_filtered

BIN = Path(sys.executable).parent


@pytest.mark.unit
def test_the_native_notices_are_dropped_and_every_other_line_of_fd_2_is_kept(capfd):
    noise = (
        "INFO: Created TensorFlow Lite XNNPACK delegate for CPU.\n"
        "WARNING: All log messages before absl::InitializeLog() is called are written to STDERR\n"
        "W0000 00:00:1797610635.807013    7926 inference_feedback_manager.cc:114] Feedback manager requires a "
        "model with a single signature inference. Disabling support for feedback tensors.\n"
    )
    real = "E0000 00:00:1.0 1 calculator_graph.cc:1] a real error\n"
    with native_stderr_filtered() as dropped:
        os.write(2, (noise + real).encode())  # as native code writes: beneath sys.stderr
    err = capfd.readouterr().err
    assert err == real
    assert len(dropped) == 3


@pytest.mark.unit
def test_the_first_inference_prints_nothing_to_stderr(capfd):
    net = BlazePose(tracking=True)
    try:
        capfd.readouterr()
        rng = np.random.default_rng(0)
        for _ in range(2):
            net.detect(rng.integers(0, 255, (240, 320, 3), dtype=np.uint8))
    finally:
        net.close()
    err = capfd.readouterr().err
    assert err == "", err


@pytest.mark.graph
@pytest.mark.parametrize(
    ("node", "override", "says"),
    [
        ("separation_monitor", "T_r:=fast", "Trying to set parameter 'T_r' to 'fast' of type 'STRING'"),
        ("separation_monitor", "T_r:=1", "decimal point"),
        ("robot_twin", "max_rate:=fast", "Trying to set parameter 'max_rate' to 'fast'"),
    ],
)
def test_a_parameter_of_the_wrong_type_is_one_line_and_exit_1(node, override, says):
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    proc = subprocess.run(
        [str(BIN / node), "--ros-args", "-p", override], capture_output=True, text=True, timeout=120, env=env
    )
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert proc.returncode == 1, proc.stderr
    assert len(lines) == 1 and lines[0].startswith(f"[{node}] error: ") and says in lines[0], proc.stderr
