# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Input freshness (core/freshness.py), shared by the separation monitor node and rgbd-ssm evaluate: ages by
stamps against the robot clock and by arrival, every fail-safe rule, clock jumps."""

from __future__ import annotations

import math

import pytest

from rgbd_human_ssm.core.freshness import FreshnessLimits, InputFreshness

pytestmark = pytest.mark.unit

S = 1_000_000_000  # ns per s


def test_nothing_yet_then_fresh():
    f = InputFreshness(FreshnessLimits(robot_timeout=0.1, human_timeout=0.5))
    assert f.fault(0.0) == "no robot state"
    f.robot(10 * S, 0.0)
    assert f.fault(0.0) == "no human data yet"
    f.human(10 * S, 0.0)
    assert f.fault(0.05) is None
    assert f.robot_age(0.05) == pytest.approx(0.05) and f.human_age(0.05) == pytest.approx(0.05)


def test_a_queued_camera_frame_is_as_old_as_its_stamp():
    """A frame that arrives now but was stamped 0.6 s before the newest robot state is stale at once."""
    f = InputFreshness(FreshnessLimits(robot_timeout=0.1, human_timeout=0.5))
    f.robot(10 * S, 100.0)
    f.human(10 * S - 600_000_000, 100.0)  # arrived just now (a receive-time rule would call it fresh)
    assert f.human_age(100.0) == pytest.approx(0.6)
    assert "human data 0.600 s old" in f.fault(100.0)
    f.human(10 * S - 400_000_000, 100.0)
    assert f.fault(100.0) is None


def test_silence_stops_even_when_the_stamps_agree():
    """A dead publisher (or a paused bag: no new stamps) stops by arrival time."""
    f = InputFreshness(FreshnessLimits(robot_timeout=0.1, human_timeout=0.5))
    f.robot(10 * S, 100.0)
    f.human(10 * S, 100.0)
    assert "robot state 0.150 s old" in f.fault(100.15)
    f.robot(10 * S, 100.55)  # the robot goes on with the same stamp (a frozen clock), the camera is silent
    assert "human data 0.550 s old" in f.fault(100.55)


def test_camera_not_expected_and_clock_jumps():
    f = InputFreshness(FreshnessLimits(robot_timeout=0.1, human_timeout=0.5, camera_expected=False))
    f.robot(10 * S, 0.0)
    assert f.fault(0.0) is None and math.isinf(f.human_age(0.0))
    assert f.robot(9 * S + 500_000_000, 0.01)  # back 0.5 s: not a jump (the stamp clock keeps its newest)
    assert f.robot_stamp_ns == 10 * S
    assert not f.robot(8 * S, 0.02)  # back 2 s: a jump, forgotten
    assert f.fault(0.02) == "no robot state"
    assert f.robot(8 * S, 0.03) and f.fault(0.03) is None  # the new clock is taken from then on


def test_limits_are_checked():
    for bad in ({"robot_timeout": 0.0}, {"human_timeout": math.nan}, {"clock_jump": -1.0}):
        with pytest.raises(ValueError):
            FreshnessLimits(**bad)
