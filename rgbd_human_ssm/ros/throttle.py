# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Rate limits: one log line per reason and period (a flood of one kind of bad input must not flood the log,
nor hide another kind; rclpy's ``throttle_duration_sec`` throttles a call site, not a reason), and a callback
group that keeps a subscription out of the executor's wait set until it may run again."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

from rclpy.callback_groups import MutuallyExclusiveCallbackGroup

__all__ = ["PerReasonThrottle", "RateGate"]


class RateGate(MutuallyExclusiveCallbackGroup):
    """A callback group closed until ``open_at`` (time.monotonic() s): rclpy builds its wait set only from
    entities whose group can execute, so a closed gate's subscription wakes nobody; its messages wait in its
    queue (a keep-last-1 queue keeps only the newest, undeserialized)."""

    def __init__(self) -> None:
        super().__init__()
        self.open_at = -math.inf

    def can_execute(self, entity: Any) -> bool:
        return time.monotonic() >= self.open_at and super().can_execute(entity)


class PerReasonThrottle:
    """``ready(reason)`` is True at most once per ``period_s`` (``clock``: ns, the steady clock) for each
    reason."""

    def __init__(self, period_s: float = 1.0, clock: Callable[[], int] = time.monotonic_ns) -> None:
        self.period_ns = int(period_s * 1e9)
        self._clock = clock
        self._last_ns: dict[str, int] = {}

    def ready(self, reason: str) -> bool:
        now = self._clock()
        last = self._last_ns.get(reason)
        if last is not None and now - last < self.period_ns:
            return False
        self._last_ns[reason] = now
        return True
