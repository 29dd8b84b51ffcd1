# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""`colcon build` of the package installs what `ros2 run` / `ros2 launch` need, and the installed node runs."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import REPO

pytestmark = pytest.mark.graph


def test_colcon_build_installs_ament_layout(tmp_path):
    colcon = Path(sys.executable).parent / "colcon"
    if not colcon.is_file():
        pytest.fail("colcon is not installed (colcon-common-extensions is in requirements-test.txt)")
    src = tmp_path / "ws" / "src" / "rgbd_human_ssm"
    ignore = shutil.ignore_patterns(".venv", ".git", "build", "install", "log", "out", "__pycache__", "*.egg-info")
    shutil.copytree(REPO, src, ignore=ignore)
    ws = tmp_path / "ws"
    res = subprocess.run(
        [str(colcon), "build", "--packages-select", "rgbd_human_ssm", "--event-handlers", "console_direct-"],
        cwd=ws,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert res.returncode == 0, res.stdout + res.stderr
    prefix = ws / "install" / "rgbd_human_ssm"
    share = prefix / "share" / "rgbd_human_ssm"
    assert (prefix / "share" / "ament_index" / "resource_index" / "packages" / "rgbd_human_ssm").is_file()
    for rel in (
        "package.xml",
        "config/robot_twin.yaml",
        "launch/robot_twin.launch.py",
        "urdf/ur5e.urdf",
        "urdf/indy_rp2.urdf",
        "config/sros2/policy.xml",
    ):
        assert (share / rel).is_file(), rel
    exe = prefix / "lib" / "rgbd_human_ssm" / "robot_twin"  # where `ros2 run rgbd_human_ssm robot_twin` looks
    assert exe.is_file() and os.access(exe, os.X_OK)
    assert (prefix / "lib" / "rgbd_human_ssm" / "rgbd-ssm").is_file()
    # only the product is installed: the simulation subpackage (rgbd-ssm synth), not the test and benchmark
    # support (ssm_testkit/, test/, benchmarks/), and colcon finds one package in the tree
    (site,) = (prefix / "lib").glob("python3*/site-packages")
    assert (site / "rgbd_human_ssm" / "simulation" / "synth.py").is_file()
    assert not {p.name for p in site.iterdir()} & {"ssm_testkit", "test", "benchmarks"}, sorted(site.iterdir())
    listed = subprocess.run([str(colcon), "list", "--names-only"], cwd=ws, capture_output=True, text=True, timeout=60)
    assert listed.stdout.split() == ["rgbd_human_ssm"], listed.stdout + listed.stderr
    # the installed node runs from the install space and finds its share files through the ament index
    env = dict(os.environ, AMENT_PREFIX_PATH=str(prefix))
    env["PYTHONPATH"] = os.pathsep.join(str(p) for p in (prefix / "lib").glob("python3*/site-packages"))
    run = subprocess.run(
        [str(exe), "--ros-args", "-p", "urdf_path:=package://rgbd_human_ssm/urdf/missing.urdf"],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert run.returncode == 1
    # (resolved through the ament index into the install space's share folder, then refused: not a file)
    assert f"resolved {share}/urdf/missing.urdf) is not an existing regular file" in run.stderr, run.stderr
