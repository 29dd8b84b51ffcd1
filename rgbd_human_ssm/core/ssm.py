# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Speed and separation monitoring (ISO/TS 15066, clause 5.5.4), ROS-free.

Protective separation distance (ISO/TS 15066 eq. 1, constant speeds over the intervals)::

    S_p = S_h + S_r + S_s + C + Z_d + Z_r
    S_h = v_h (T_r + T_s)      the person's travel while the robot reacts and stops
    S_r = v_r T_r              the robot's travel while it reacts
    S_s = v_r T_stop / 2       the robot's stopping distance, uniform deceleration from v_r, where
                               T_stop = max(T_s, v_r / a_max) (the stopping time, or longer if the
                               deceleration limit needs it)
    C                          intrusion distance (ISO 13855 reach allowance), parameter
    Z_d                        perception uncertainty: the measured error of the human estimate, plus the
                               growth a_h age^2 / 2 of a mesh predicted ``age`` s past its frame
    Z_r                        robot position uncertainty, parameter

``v_h`` is the person's speed toward the robot (from the tracking, never below ``v_h_floor``; 1.6 m/s per
ISO 13855 when unknown); ``v_r`` the robot's speed toward the person at the closest points. Units: m, s, m/s.

The **speed scale** is the largest ``k`` in [0, 1] such that the separation ``d`` stays >= S_p with the
robot at ``k v_max`` (``v_max``: the robot's top speed toward the person at scale 1, a parameter): the
root of ``v T_r + S_s(v) = d - (S_h + C + Z_d + Z_r)`` (linear and quadratic branches of S_s, the smaller
root wins). Published SSM controllers solve the same inequality (Marvel & Norcross 2017; Byner et al. 2019).

The **state machine** (:class:`SSMMonitor`; its states are :class:`SsmState`, from ``core.contracts``):
CLEAR (scale 1), WARNING (d within ``warning_margin`` of S_p at full speed; scale 1), REDUCED (scale < 1),
STOP (protective stop: d at or below S_p at zero robot speed, a contact, or a fault). The scale leaves a
zone only past ``hysteresis``; it falls to the safe value at once (there is no down ramp: a scale above the
one the separation allows is never published) and rises at most ``ramp_up`` /s. A stop latches: it clears
after the separation has stayed clear of the stop zone for ``restart_clear_time`` s
(``restart_mode="auto"``), or on a manual restart request while clear (``"manual"``). Faults stop the same way.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from .contracts import SsmState

__all__ = [
    "SsmState",
    "SSMParams",
    "SeparationTerms",
    "protective_separation",
    "allowed_speed",
    "safe_scale",
    "SSMMonitor",
    "SSMOutput",
]

ISO13855_WALKING_SPEED = 1.6  # m/s, the speed of an approaching person when it is not measured


@dataclass(frozen=True)
class SSMParams:
    """All SSM parameters (m, s, m/s, m/s²); see the module docstring for where each enters."""

    T_r: float = 0.1  # robot reaction time: detection to the start of braking (perception + controller)
    T_s: float = 0.3  # robot stopping time from full speed (datasheet, stop category 1/2)
    a_max: float = 3.0  # robot deceleration limit along the closest direction
    v_max: float = 1.0  # robot's top speed toward the person at scale 1
    C: float = 0.1  # intrusion distance
    Z_d: float = 0.3  # perception uncertainty of the mesh layer (the measured mesh joint error p95: the README)
    # of the mesh's triangles that the depth measured at all three corners (within the support tolerance and
    # the depth noise; ``human/mesh``'s ``support`` field), m; the hidden ones keep Z_d
    Z_d_seen: float = 0.1
    Z_d_points: float = 0.05  # of the measured person points (depth noise, grid spacing), m
    Z_d_unknown: float = 0.05  # of the unknown-occupancy points, m
    body_thickness: float = 0.1  # m occupied behind a measured point along its ray (a limb; the mesh adds the torso)
    # m: a measured person point farther than this from the fitted mesh is not the mesh's (a reaching hand the fit
    # missed): it moves at the layer's own measured approach (the unknown speed before there is one), not with
    # the mesh's velocity and body parts
    points_explained: float = 0.25
    Z_r: float = 0.02  # robot position uncertainty
    a_h: float = 2.0  # the person's largest acceleration, for the uncertainty of a predicted mesh
    v_h_floor: float = 0.3  # least human speed toward the robot used when it is measured
    v_h_unknown: float = ISO13855_WALKING_SPEED  # used when it is not measured
    contact_distance: float = 0.0  # a separation at or below this is a contact (stop)
    warning_margin: float = 0.3  # WARNING while d < S_p(v_max) + this
    hysteresis: float = 0.05  # a zone is left only this far past its boundary
    ramp_up: float = 0.5  # largest rise of the scale, 1/s
    restart_mode: str = "auto"  # auto | manual
    restart_clear_time: float = 1.0  # s clear of the stop zone before an automatic restart

    def validate(self) -> None:
        """Raise ValueError naming the first inconsistent value."""
        for name in (
            "T_r", "T_s", "C", "Z_d", "Z_d_seen", "Z_d_points", "Z_d_unknown", "body_thickness", "Z_r", "a_h",
            "v_h_floor", "contact_distance", "warning_margin", "points_explained",
        ):  # fmt: skip
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be finite and >= 0, got {v}")
        for name in ("a_max", "v_max", "v_h_unknown", "ramp_up"):
            v = getattr(self, name)
            if not v > 0 or math.isnan(v):
                raise ValueError(f"{name} must be > 0, got {v}")
        if not (0 <= self.hysteresis < 1.0):
            raise ValueError(f"hysteresis must be in [0, 1) m, got {self.hysteresis}")
        if self.restart_mode not in ("auto", "manual"):
            raise ValueError(f"restart_mode must be auto or manual, got {self.restart_mode!r}")
        if not (math.isfinite(self.restart_clear_time) and self.restart_clear_time >= 0):
            raise ValueError(f"restart_clear_time must be >= 0, got {self.restart_clear_time}")


@dataclass(frozen=True)
class SeparationTerms:
    """The terms of S_p (m) and the speeds used (m/s)."""

    S_h: float
    S_r: float
    S_s: float
    C: float
    Z_d: float
    Z_r: float
    v_h: float
    v_r: float

    @property
    def S_p(self) -> float:
        return self.S_h + self.S_r + self.S_s + self.C + self.Z_d + self.Z_r


def stopping_time(v_r: float, p: SSMParams) -> float:
    """T_stop = max(T_s, v_r / a_max), s."""
    return max(p.T_s, v_r / p.a_max)


def human_speed(v_toward: float | None, p: SSMParams) -> float:
    """The v_h used: the measured speed toward the robot (floored), or the ISO 13855 value when unknown."""
    if v_toward is None or not math.isfinite(v_toward):
        return p.v_h_unknown
    return max(p.v_h_floor, v_toward)


def protective_separation(
    v_h: float, v_r: float, p: SSMParams, age: float = 0.0, z_d: float | None = None
) -> SeparationTerms:
    """S_p's terms for human speed ``v_h`` and robot speed ``v_r`` (toward each other, m/s, >= 0) and a
    human estimate ``age`` s old. ``z_d`` (m) replaces ``p.Z_d``: the margin of the layer that measured ``d``
    (the mesh, the measured person points, unknown occupancy), before the age term."""
    v_r = max(0.0, v_r)
    return SeparationTerms(
        S_h=v_h * (p.T_r + p.T_s),
        S_r=v_r * p.T_r,
        S_s=v_r * stopping_time(v_r, p) / 2.0,
        C=p.C,
        Z_d=(p.Z_d if z_d is None else z_d) + 0.5 * p.a_h * max(0.0, age) ** 2,
        Z_r=p.Z_r,
        v_h=v_h,
        v_r=v_r,
    )


def allowed_speed(d: float, v_h: float, p: SSMParams, age: float = 0.0, z_d: float | None = None) -> float:
    """The largest robot speed v (m/s, >= 0) with S_p(v_h, v) <= d; 0 when even a still robot is too close."""
    fixed = protective_separation(v_h, 0.0, p, age, z_d).S_p
    budget = d - fixed
    if budget <= 0:
        return 0.0
    # linear branch (T_stop = T_s): v (T_r + T_s / 2) = budget
    v_lin = budget / (p.T_r + p.T_s / 2.0)
    # quadratic branch (T_stop = v / a): v T_r + v² / (2 a) = budget
    a = p.a_max
    v_quad = a * (-p.T_r + math.sqrt(p.T_r**2 + 2.0 * budget / a))
    return min(v_lin, v_quad)


def safe_scale(d: float, v_h: float, p: SSMParams, age: float = 0.0, z_d: float | None = None) -> float:
    """The largest speed scale in [0, 1] that S_p allows at separation ``d`` (m) and human speed ``v_h``
    (m/s, as used: see :func:`human_speed`): the monitor's raw scale, and the offline evaluation's bound on
    the published scale at the true distance and speed."""
    if not math.isfinite(d):
        return 1.0 if d > 0 else 0.0
    return min(1.0, allowed_speed(d, v_h, p, age, z_d) / p.v_max)


@dataclass
class SSMOutput:
    """One evaluation: the state, the published scale, whether the stop is asserted, and why."""

    state: SsmState
    speed_scale: float
    protective_stop: bool
    reason: str
    raw_scale: float
    terms: SeparationTerms | None
    distance: float


@dataclass
class SSMMonitor:
    """Zones, ramps, hysteresis, the stop latch and the restart rule. Call :meth:`step` with the time (s,
    monotonic in the caller's clock), the separation and speeds, or a fault reason."""

    p: SSMParams = field(default_factory=SSMParams)
    scale: float = 0.0  # starts stopped: nothing is known yet
    state: SsmState = SsmState.STOP
    latched: bool = True
    reason: str = "starting: no inputs yet"
    _t: float | None = None
    _clear_since: float | None = None
    _restart_requested: bool = False
    _zone: SsmState = SsmState.STOP

    def request_restart(self) -> tuple[bool, str]:
        """Manual restart (std_srvs/Trigger): accepted only when the stop zone is clear and no fault holds."""
        if not self.latched:
            return True, "not stopped"
        if self._zone is SsmState.STOP:
            return False, f"refused: still in the stop zone or faulted ({self.reason})"
        self._restart_requested = True
        return True, "restart accepted"

    def _zone_of(self, d: float, terms_still: SeparationTerms, v_allowed: float) -> SsmState:
        """The zone with hysteresis around the previous one."""
        h = self.p.hysteresis
        vm = self.p.v_max
        full = terms_still.S_p + vm * self.p.T_r + vm * stopping_time(vm, self.p) / 2.0  # S_p at full speed
        stop_edge = terms_still.S_p
        prev = self._zone
        if d <= self.p.contact_distance or d <= stop_edge or (prev is SsmState.STOP and d <= stop_edge + h):
            return SsmState.STOP
        if v_allowed < self.p.v_max or (prev in (SsmState.STOP, SsmState.REDUCED) and d <= full + h):
            return SsmState.REDUCED
        if d < full + self.p.warning_margin or (prev is not SsmState.CLEAR and d < full + self.p.warning_margin + h):
            return SsmState.WARNING
        return SsmState.CLEAR

    def step(
        self,
        t: float,
        distance: float | None = None,
        v_h_toward: float | None = None,
        v_r_toward: float = 0.0,
        age: float = 0.0,
        fault: str | None = None,
        no_person: bool = False,
        z_d: float | None = None,
    ) -> SSMOutput:
        """Evaluate at time ``t``: ``distance`` m between person and robot (None with ``no_person``: nobody
        in view, which is safe), speeds toward each other (m/s), the human estimate's ``age`` (s), or a
        ``fault`` (stop, with that reason). ``z_d``: the perception margin of the layer that gave
        ``distance`` (m; default ``p.Z_d``)."""
        p = self.p
        dt = 0.0 if self._t is None else max(0.0, t - self._t)
        self._t = t
        terms = None
        d = math.inf if no_person else (distance if distance is not None else math.nan)
        if fault is None and not no_person and not math.isfinite(d):
            fault = f"invalid separation {d}"
        if fault is not None:
            zone, raw, reason = SsmState.STOP, 0.0, fault
        elif no_person:
            zone, raw, reason = SsmState.CLEAR, 1.0, "no person in view"
        else:
            v_h = human_speed(v_h_toward, p)
            still = protective_separation(v_h, 0.0, p, age, z_d)
            v_allowed = allowed_speed(d, v_h, p, age, z_d)
            terms = protective_separation(v_h, v_r_toward, p, age, z_d)
            zone = self._zone_of(d, still, v_allowed)
            raw = 0.0 if zone is SsmState.STOP else min(1.0, v_allowed / p.v_max)
            reason = (
                f"contact: {d:.3f} m <= {p.contact_distance:.3f} m"
                if d <= p.contact_distance
                else f"separation {d:.3f} m, S_p at standstill {still.S_p:.3f} m"
            )
        self._zone = zone
        # the stop latch and the restart rule
        if zone is SsmState.STOP:
            self.latched = True
            self._clear_since = None
            self._restart_requested = False
            self.reason = reason
        elif self.latched:
            if self._clear_since is None:
                self._clear_since = t
            if p.restart_mode == "auto" and t - self._clear_since >= p.restart_clear_time:
                self.latched = False
            elif p.restart_mode == "manual" and self._restart_requested:
                self.latched = False
                self._restart_requested = False
        target = 0.0 if self.latched else raw
        # the scale falls at once (never above the safe one) and rises at most ramp_up/s
        if target < self.scale:
            self.scale = target
        else:
            self.scale = min(target, self.scale + p.ramp_up * dt)
        if self.latched:
            state = SsmState.STOP
            out_reason = self.reason if zone is SsmState.STOP else f"stopped, awaiting restart ({self.reason})"
        else:
            state = zone if zone is not SsmState.CLEAR or self.scale >= 1.0 else SsmState.REDUCED
            out_reason = reason
        self.state = state
        return SSMOutput(state, self.scale, self.latched, out_reason, raw, terms, d)
