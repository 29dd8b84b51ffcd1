# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""The nodes' shared input rules: the per-reason log throttle, the stamp-order rule."""

from __future__ import annotations

import pytest

from rgbd_human_ssm.ros.throttle import PerReasonThrottle

pytestmark = pytest.mark.unit


def test_one_line_per_reason_and_period():
    now = [10**12]  # ns, a clock the test moves
    th = PerReasonThrottle(0.05, clock=lambda: now[0])
    assert th.ready("bad_image") and not th.ready("bad_image")
    assert th.ready("stamp_order")  # another reason is not hidden by the first
    now[0] += 49_999_999  # just within the period
    assert not th.ready("bad_image") and not th.ready("stamp_order")
    now[0] += 1  # one period after the first line
    assert th.ready("bad_image") and th.ready("stamp_order")
    assert not th.ready("bad_image")  # the period starts again from there


def test_stamp_step_rule():
    from rgbd_human_ssm.core.stamps import stamp_step

    s = 10**9
    assert stamp_step(None, 5, s) == "new"
    assert stamp_step(100, 101, s) == "new"
    assert stamp_step(100, 100, s) == "old" and stamp_step(100, 50, s) == "old"  # repeat, out of order
    assert stamp_step(3 * s, s - 1, s) == "reset"  # more than reset_ns back
    assert stamp_step(3 * s, 2 * s, s) == "old"  # exactly reset_ns back: still out of order
    assert stamp_step(3 * s, 0, 0) == "old"  # 0: never a reset
