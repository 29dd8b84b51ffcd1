# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""``rgbd-ssm background`` (tools/background.py) on a generated empty cell: what the robot's mask leaves out."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

pytestmark = pytest.mark.unit


@pytest.fixture(scope="module")
def low_camera_empty_cell(tmp_path_factory):
    """2 s of three_people's cell empty (the camera low in front of the table, looking up across the robot: the
    table's edge hides the robot's base), 5 frames a second at 424x240."""
    from rgbd_human_ssm.simulation.synth import RESOLUTIONS, SynthConfig, generate

    cfg = SynthConfig(scenario="three_people", seed=0, fps=5, camera=RESOLUTIONS["424x240"])
    bag = tmp_path_factory.mktemp("bg") / "empty"
    generate(replace(cfg, scenario="empty", duration=2.0, people=None), bag)
    return bag


@pytest.mark.slow
def test_what_stands_in_front_of_the_robot_is_learned_not_masked(low_camera_empty_cell, tmp_path, monkeypatch):
    """The robot's rendered collision geometry does not know that the table hides its base from a low camera:
    masked in every frame, the table's face stayed unknown, and at run time it was unknown occupancy in front of
    the robot (a stop all along). A cell measured more than IN_FRONT_OF_ROBOT in front of the render is learned;
    every cell it adds is such a cell (the rendered robot behind it), the robot's own cells stay out, and the
    cells behind the robot in every frame are reported."""
    from rgbd_human_ssm.core.depth_scene import SOURCE_LEARNED, SOURCE_UNKNOWN, BackgroundModel
    from rgbd_human_ssm.tools import background as B

    lines: list[str] = []
    new = BackgroundModel.load(B.learn_from_bag(low_camera_empty_cell, out=tmp_path / "new.npz", report=lines.append))
    monkeypatch.setattr(B, "IN_FRONT_OF_ROBOT", np.inf)  # every rendered cell masked, as before
    old = BackgroundModel.load(B.learn_from_bag(low_camera_empty_cell, out=tmp_path / "old.npz", report=lambda s: 0))
    gained = (old.source == SOURCE_UNKNOWN) & (new.source == SOURCE_LEARNED)
    assert gained.sum() >= 20, int(gained.sum())  # the table's face below the robot
    assert not ((old.source == SOURCE_LEARNED) & (new.source != SOURCE_LEARNED)).any()
    both = old.source == SOURCE_LEARNED  # the same surfaces (the cells the robot was in front of for some frames
    # have more of them now: their median moves within the depth noise)
    np.testing.assert_allclose(new.depth[both], old.depth[both], atol=0.03)
    # each gained cell is the table's face, below its top (0.75 m; its edge within the depth noise) and in front
    # of the robot's base (x, y = 0): back-projected from the learned depth on the analysis grid, in world
    from rgbd_human_ssm.core.depth_scene import AnalysisGrid

    grid = AnalysisGrid(new.camera, new.decimation)
    rays = grid.rays_camera().reshape(grid.h, grid.w, 3)  # (optical z = 1)
    P = rays[gained] * new.depth[gained][:, None]
    W = P @ new.T_world_camera[:3, :3].T + new.T_world_camera[:3, 3]
    assert (W[:, 2] < 0.75 + 0.06).all() and (np.abs(W[:, :2]).max(axis=1) < 0.45).all(), np.round(W, 2)
    assert any("were behind the robot in every frame" in s for s in lines), lines
    unknown = [s for s in lines if "unknown" in s and "cells learned" in s]
    assert unknown, lines
