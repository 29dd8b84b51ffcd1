# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""The per-reason log throttle of the nodes' dropped-input warnings."""

from __future__ import annotations

import time

from rgbd_human_ssm.ros.throttle import PerReasonThrottle


def test_one_line_per_reason_and_period():
    th = PerReasonThrottle(0.05)
    assert th.ready("bad_image") and not th.ready("bad_image")
    assert th.ready("stamp_order")  # another reason is not hidden by the first
    time.sleep(0.06)  # bounded: one period
    assert th.ready("bad_image") and th.ready("stamp_order")
