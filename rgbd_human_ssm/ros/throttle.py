# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""One log line per reason and period: a flood of one kind of bad input must not flood the log, nor hide
another kind (rclpy's ``throttle_duration_sec`` throttles a call site, not a reason)."""

from __future__ import annotations

import time
from collections.abc import Callable

__all__ = ["PerReasonThrottle"]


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
