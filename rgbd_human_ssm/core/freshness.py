# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Input freshness and the fail-safe rules of the separation monitor, ROS-free. The ``separation_monitor``
node and the offline ``rgbd-ssm evaluate`` both use this class; there is no second copy.

Two clocks, and an input must be fresh on both:

* **Stamps.** The robot state is stamped by the twin with its joint state's stamp, the human data (mesh,
  measured points) with its camera frame's stamp. The newest robot stamp is the data clock: the human data's
  age is ``robot stamp - human stamp``. A camera frame that waited in a queue anywhere on its way (driver,
  mesh recovery, DDS) is as old as its stamp says, however recently it arrived.
* **Silence** (a steady clock: monotonic in the node, the bag's clock offline): the time since each input
  last arrived, so a dead publisher, a paused bag or a frozen clock also stops.

Rules (the first that holds is the fault, a protective stop with that text; None = fresh):
no robot state yet; the robot state silent for more than ``robot_timeout``; with ``camera_expected``, no
human data yet, or human data older than ``human_timeout`` on either clock. A robot stamp more than
``clock_jump`` (s) behind the newest one is a clock jump: :meth:`robot` returns False and the caller
reports it as a bad input. Times in s, stamps in ns.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["FreshnessLimits", "InputFreshness"]


@dataclass(frozen=True)
class FreshnessLimits:
    """Timeouts (s) and whether human data must keep arriving."""

    robot_timeout: float = 0.1
    human_timeout: float = 0.5
    camera_expected: bool = True
    clock_jump: float = 1.0

    def __post_init__(self) -> None:
        for name in ("robot_timeout", "human_timeout", "clock_jump"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be finite and > 0, got {v}")


class InputFreshness:
    """The last stamp and arrival time of the robot state and of the human data (see the module docstring)."""

    def __init__(self, limits: FreshnessLimits) -> None:
        self.limits = limits
        self.robot_stamp_ns: int | None = None
        self.robot_rx_s: float | None = None
        self.human_stamp_ns: int | None = None
        self.human_rx_s: float | None = None

    def reset_robot(self) -> None:
        """Forget the robot state (a new robot model, or a clock jump)."""
        self.robot_stamp_ns = self.robot_rx_s = None

    def robot(self, stamp_ns: int, rx_s: float) -> bool:
        """A robot state stamped ``stamp_ns`` arrived at ``rx_s``; False (and nothing kept) when its stamp
        jumped back by more than ``clock_jump`` (the caller reports the fault)."""
        if self.robot_stamp_ns is not None and stamp_ns < self.robot_stamp_ns - self.limits.clock_jump * 1e9:
            self.reset_robot()
            return False
        self.robot_stamp_ns = stamp_ns if self.robot_stamp_ns is None else max(self.robot_stamp_ns, stamp_ns)
        self.robot_rx_s = rx_s
        return True

    def human(self, stamp_ns: int, rx_s: float) -> None:
        """Human data (a mesh, "nobody", measured points) stamped ``stamp_ns`` arrived at ``rx_s``."""
        self.human_stamp_ns = stamp_ns
        self.human_rx_s = rx_s

    def robot_age(self, now_s: float) -> float:
        """s since the robot state last arrived (inf: never)."""
        return math.inf if self.robot_rx_s is None else max(0.0, now_s - self.robot_rx_s)

    def human_age(self, now_s: float) -> float:
        """The human data's age (s, inf: none yet): the larger of its lag behind the newest robot stamp and
        the time since it arrived."""
        if self.human_rx_s is None or self.human_stamp_ns is None:
            return math.inf
        silent = now_s - self.human_rx_s
        lag = 0.0 if self.robot_stamp_ns is None else (self.robot_stamp_ns - self.human_stamp_ns) * 1e-9
        return max(0.0, silent, lag)

    def fault(self, now_s: float) -> str | None:
        """The fail-safe rule that holds at ``now_s`` (the steady clock), or None when the inputs are fresh."""
        lim = self.limits
        if self.robot_rx_s is None:
            return "no robot state"
        age = self.robot_age(now_s)
        if age > lim.robot_timeout:
            return f"robot state {age:.3f} s old (timeout {lim.robot_timeout} s)"
        if lim.camera_expected:
            if self.human_rx_s is None:
                return "no human data yet"
            age = self.human_age(now_s)
            if age > lim.human_timeout:
                return f"human data {age:.3f} s old (timeout {lim.human_timeout} s)"
        return None
