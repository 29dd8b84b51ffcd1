# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""What ``ssm_bridge`` commands a robot controller (ROS-free): the fail-safe scale, the UR slider's rate limit,
and the check that the robot did slow down.

* :func:`commanded_scale`: the monitor's ``ssm/speed_scale`` and ``ssm/protective_stop`` as one scale in
  [0, 1]: 0 when the stop is asserted, when either output is missing, older than the input timeout, or not a
  number in [0, 1] (a scale that cannot be trusted is a stop, never a guess), and 0 while the bridge is in
  fault (a failed slider call, a robot that did not slow down).
* :class:`SliderLimiter`: when to call the UR driver's ``set_speed_slider``: at once for any decrease past the
  hysteresis and for 0 (a slowdown is never delayed, beyond the one call in flight), an increase only past
  the hysteresis and ``min_interval`` after the last call, one call in flight at a time. A call that fails
  (``success`` false) or has no response within ``timeout`` is a fault.
* :class:`SlowdownVerifier`: the robot's measured speed against the command. Speed is the fraction of the
  joints' velocity limits, ``max_i |qdot_i| / vmax_i`` (joint states' velocities, else differences of
  positions). A command ``c`` allows at most ``c * nominal + tolerance`` of it once ``stopping_time + margin``
  has passed since ``c`` took effect, where ``nominal`` is the cell's programmed speed as a fraction of the
  limits (1.0: any speed at scale 1) and ``tolerance`` absorbs the velocity noise. Over that time the
  allowance is the largest command of the window: a robot is given ``T_s + margin`` to follow each decrease,
  and an increase is allowed at once. A robot faster than allowed is non-compliant: the bridge says so and
  commands 0. With ``reported`` (the UR driver's ``speed_scaling_state_broadcaster/speed_scaling``, as a
  fraction: the node converts the driver's percent), the reported scaling must also be within ``tolerance``
  of the command's allowance.

Units: s (monotonic or ROS time, one clock per instance), rad/s or m/s, scales as fractions 0..1.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "SliderLimiter",
    "SlowdownVerifier",
    "VerifierConfig",
    "commanded_scale",
    "percent",
]


def commanded_scale(
    scale: float | None,
    scale_age: float | None,
    stop: bool | None,
    stop_age: float | None,
    timeout: float,
    fault: bool = False,
) -> tuple[float, str]:
    """The scale to command (0..1) and why it is 0 ("" when it is the monitor's own).

    ``scale``/``stop``: the monitor's last ``ssm/speed_scale`` and ``ssm/protective_stop`` (None: none yet);
    ``*_age``: s since each arrived; ``timeout``: s after which an output is stale; ``fault``: the bridge's own
    fault (a failed slider call, a robot that did not slow down)."""
    if fault:
        return 0.0, "bridge fault"
    if scale is None or stop is None:
        return 0.0, "no monitor output yet"
    if scale_age is None or stop_age is None or scale_age > timeout or stop_age > timeout:
        return 0.0, f"monitor outputs older than {timeout:.3g} s"
    if stop:
        return 0.0, "protective stop"
    if not (math.isfinite(scale) and 0.0 <= scale <= 1.0):
        return 0.0, f"speed scale {scale!r} is not within [0, 1]"
    return float(scale), ""


def percent(scale: float) -> int:
    """A scale 0..1 as the peers' override percentage, an integer 0..100, rounded down (never faster)."""
    if not math.isfinite(scale):
        return 0
    return int(math.floor(min(max(scale, 0.0), 1.0) * 100.0 + 1e-9))


class SliderLimiter:
    """When to call ``set_speed_slider`` (module docstring). ``hysteresis``: least change sent (fraction);
    ``min_interval``: s between calls for an increase; ``timeout``: s to wait for a response."""

    def __init__(self, hysteresis: float = 0.05, min_interval: float = 0.2, timeout: float = 0.5) -> None:
        if not (0.0 <= hysteresis < 1.0 and min_interval >= 0.0 and timeout > 0.0):
            raise ValueError(
                f"bad slider limits: hysteresis {hysteresis}, min_interval {min_interval}, timeout {timeout}"
            )
        self.hysteresis, self.min_interval, self.timeout = hysteresis, min_interval, timeout
        self.applied: float | None = None  # the value the driver last confirmed
        self.pending: tuple[float, float] | None = None  # (value, sent at) of the call in flight
        self.last_call: float = -math.inf
        self.calls = 0
        self.failures = 0

    def due(self, now: float, target: float) -> bool:
        """Whether ``target`` is to be sent now (no call in flight, and the rules of the class docstring)."""
        if self.pending is not None:
            return False
        cur = self.applied
        if cur is None:
            return True
        if target < cur:
            return target == 0.0 or cur - target >= self.hysteresis  # slow down at once
        if target == cur or now - self.last_call < self.min_interval:
            return False
        # an increase past the hysteresis, or to full speed exactly whatever the hysteresis
        return target - cur >= self.hysteresis or (target == 1.0 and cur < 1.0)

    def decide(self, now: float, target: float) -> float | None:
        """The value to send now, or None (nothing to send, or a call in flight). The caller sends it and reports
        the outcome with :meth:`done`; call :meth:`expired` first to learn of a call that timed out."""
        if not self.due(now, target):
            return None
        self.pending = (target, now)
        self.last_call = now
        self.calls += 1
        return target

    def expired(self, now: float) -> bool:
        """Whether the call in flight has waited longer than ``timeout`` (it is dropped and counted as failed)."""
        if self.pending is not None and now - self.pending[1] > self.timeout:
            self.pending = None
            self.failures += 1
            self.applied = None  # unknown: the next decision sends again
            return True
        return False

    def unavailable(self) -> None:
        """A call that was due could not be made (no service): a failure, and the driver's value is unknown."""
        self.failures += 1
        self.applied = None

    def done(self, success: bool) -> None:
        """The response to the call in flight: ``success`` as the driver said it."""
        if self.pending is None:
            return
        value, _ = self.pending
        self.pending = None
        if success:
            self.applied = value
        else:
            self.failures += 1
            self.applied = None


@dataclass(frozen=True)
class VerifierConfig:
    """The verified slowdown's limits (module docstring): ``stopping_time`` T_s (s, the robot's stopping time
    from full speed, the monitor's T_s), ``margin`` (s), ``nominal`` (the programmed speed as a fraction of the
    velocity limits, (0, 1]), ``tolerance`` (fraction of the limits; also the reported scaling's tolerance),
    ``window`` (s of joint states for the speed from positions)."""

    stopping_time: float = 0.3
    margin: float = 0.05
    nominal: float = 1.0
    tolerance: float = 0.03
    window: float = 0.05

    def __post_init__(self) -> None:
        if not (self.stopping_time >= 0 and self.margin >= 0 and 0 < self.nominal <= 1 and 0 <= self.tolerance < 1):
            raise ValueError(f"bad verifier limits: {self}")


class SlowdownVerifier:
    """Checks that the robot follows the command (module docstring). ``limits`` (n,) the joints' velocity
    limits (rad/s or m/s; inf or <= 0: the joint is not checked), in the order of the positions given."""

    def __init__(self, limits: NDArray[np.float64], config: VerifierConfig | None = None) -> None:
        lim = np.asarray(limits, dtype=np.float64)
        self.limits = np.where(np.isfinite(lim) & (lim > 0), lim, np.inf)
        self.cfg = config or VerifierConfig()
        self._commands: deque[tuple[float, float]] = deque()  # (time, command), the last T_s + margin and one more
        self._positions: deque[tuple[float, NDArray[np.float64]]] = deque()
        self.speed = 0.0  # the last measured speed, fraction of the limits
        self.allowed = 1.0

    def command(self, t: float, scale: float) -> None:
        """The bridge commanded ``scale`` at ``t`` (call on every change; repeats are harmless)."""
        if self._commands and self._commands[-1][1] == scale:
            return
        self._commands.append((t, float(scale)))

    def allowance(self, t: float) -> float:
        """The fastest speed the commands allow at ``t``, fraction of the limits: the largest command still
        within ``T_s + margin`` (and the one in effect before them), times ``nominal``, plus ``tolerance``."""
        grace = self.cfg.stopping_time + self.cfg.margin
        while len(self._commands) > 1 and self._commands[1][0] <= t - grace:
            self._commands.popleft()  # the next one is in effect for longer than the grace: this one is over
        if not self._commands:
            return math.inf
        return max(c for _, c in self._commands) * self.cfg.nominal + self.cfg.tolerance

    def joint_speed(
        self, t: float, positions: NDArray[np.float64], velocities: NDArray[np.float64] | None = None
    ) -> float:
        """The robot's speed at ``t`` as a fraction of the limits: ``max |qdot| / vmax`` from ``velocities``
        when given (finite, one per joint), else from the positions ``window`` s apart."""
        q = np.asarray(positions, dtype=np.float64)
        if velocities is not None and len(velocities) == len(q) and np.isfinite(velocities).all():
            qd = np.abs(np.asarray(velocities, dtype=np.float64))
        else:
            self._positions.append((t, q))
            while len(self._positions) > 2 and self._positions[1][0] <= t - self.cfg.window:
                self._positions.popleft()
            t0, q0 = self._positions[0]
            if t - t0 <= 0 or len(q0) != len(q):
                return self.speed
            qd = np.abs(q - q0) / (t - t0)
        if len(qd) != len(self.limits):
            raise ValueError(f"{len(qd)} joint values for {len(self.limits)} velocity limits")
        return float(np.max(qd / self.limits, initial=0.0))

    def check(
        self,
        t: float,
        positions: NDArray[np.float64],
        velocities: NDArray[np.float64] | None = None,
        reported: float | None = None,
    ) -> str:
        """One joint state at ``t``: "" when the robot complies, else why it does not (the speed, or the
        reported scaling, above what the commands allow)."""
        self.speed = self.joint_speed(t, positions, velocities)
        self.allowed = self.allowance(t)
        if self.speed > self.allowed:
            return (
                f"robot not slowing down: speed {100 * self.speed:.1f} % of its velocity limits, the command allows "
                f"{100 * self.allowed:.1f} % after T_s + margin ({self.cfg.stopping_time + self.cfg.margin:.3g} s)"
            )
        if reported is not None and math.isfinite(reported):
            limit = (self.allowed - self.cfg.tolerance) / self.cfg.nominal + self.cfg.tolerance
            if reported > limit:
                return f"the driver reports speed scaling {reported:.3f}, above the commanded {limit:.3f}"
        return ""
