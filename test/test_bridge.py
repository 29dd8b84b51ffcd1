# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""ssm_bridge's core (core/bridge.py): the fail-safe scale, the slider's rate limit, the verified slowdown."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rgbd_human_ssm.core.bridge import SliderLimiter, SlowdownVerifier, VerifierConfig, commanded_scale, percent

pytestmark = pytest.mark.unit


@pytest.mark.parametrize(
    ("scale", "sage", "stop", "tage", "fault", "expect", "why"),
    [
        (0.7, 0.01, False, 0.01, False, 0.7, ""),
        (0.7, 0.01, True, 0.01, False, 0.0, "protective stop"),
        (None, None, False, 0.01, False, 0.0, "no monitor output"),
        (0.7, 0.01, None, None, False, 0.0, "no monitor output"),
        (0.7, 0.30, False, 0.01, False, 0.0, "older than"),
        (0.7, 0.01, False, 0.30, False, 0.0, "older than"),
        (math.nan, 0.01, False, 0.01, False, 0.0, "not within"),
        (1.5, 0.01, False, 0.01, False, 0.0, "not within"),
        (-0.1, 0.01, False, 0.01, False, 0.0, "not within"),
        (math.inf, 0.01, False, 0.01, False, 0.0, "not within"),
        (0.7, 0.01, False, 0.01, True, 0.0, "bridge fault"),
        (1.0, 0.0, False, 0.0, False, 1.0, ""),
    ],
)
def test_commanded_scale_is_zero_whenever_the_monitor_cannot_be_trusted(scale, sage, stop, tage, fault, expect, why):
    cmd, reason = commanded_scale(scale, sage, stop, tage, 0.25, fault)
    assert cmd == expect
    assert why in reason if why else reason == ""


def test_percent_rounds_down_and_clamps():
    assert [percent(x) for x in (0.0, 0.299999, 0.3, 0.999, 1.0, 1.7, -1.0, math.nan)] == [
        0,
        29,
        30,
        99,
        100,
        100,
        0,
        0,
    ]


def test_slider_slows_down_at_once_and_speeds_up_rate_limited_with_hysteresis():
    lim = SliderLimiter(hysteresis=0.05, min_interval=0.2, timeout=0.5)
    assert lim.decide(0.0, 1.0) == 1.0  # the first value always goes
    assert lim.decide(0.01, 0.5) is None  # one call in flight at a time
    lim.done(True)
    assert lim.applied == 1.0
    assert lim.decide(0.02, 0.97) is None  # within the hysteresis
    assert lim.decide(0.03, 0.5) == 0.5  # a decrease goes at once, however recent the last call
    lim.done(True)
    assert lim.decide(0.04, 0.0) == 0.0  # and 0 always
    lim.done(True)
    assert lim.decide(0.10, 0.6) is None  # an increase waits min_interval after the last call (0.04)
    assert lim.decide(0.25, 0.6) == 0.6
    lim.done(True)
    assert lim.decide(0.50, 0.62) is None  # below the hysteresis
    assert lim.decide(0.50, 1.0) == 1.0  # full speed exactly
    lim.done(True)
    assert lim.calls == 5 and lim.failures == 0


def test_slider_failure_and_timeout_count_and_force_a_resend():
    lim = SliderLimiter(hysteresis=0.05, min_interval=0.0, timeout=0.5)
    assert lim.decide(0.0, 0.4) == 0.4
    lim.done(False)
    assert lim.failures == 1 and lim.applied is None
    assert lim.decide(0.1, 0.4) == 0.4  # unknown state: sent again
    assert not lim.expired(0.5)
    assert lim.expired(0.61)  # no response in 0.5 s
    assert lim.failures == 2 and lim.pending is None
    assert lim.decide(0.62, 0.4) == 0.4


LIMITS = np.array([3.0, 3.0, 1.5])


def test_a_compliant_robot_is_never_flagged_and_one_that_ignores_a_stop_is_flagged_after_ts_plus_margin():
    cfg = VerifierConfig(stopping_time=0.3, margin=0.1, tolerance=0.03)
    ok, bad = SlowdownVerifier(LIMITS, cfg), SlowdownVerifier(LIMITS, cfg)
    for v in (ok, bad):
        v.command(0.0, 1.0)
    t_stop = 1.0
    first_flag = None
    for k in range(300):
        t = k * 0.01
        if t >= t_stop:
            ok.command(t, 0.0)
            bad.command(t, 0.0)
        # compliant: full speed (80 % of the limits) decelerating linearly to 0 within T_s; the other keeps going
        frac = 0.8 if t < t_stop else 0.8 * max(0.0, 1 - (t - t_stop) / 0.3)
        assert ok.check(t, np.zeros(3), LIMITS * frac) == ""
        why = bad.check(t, np.zeros(3), LIMITS * 0.8)
        if why and first_flag is None:
            first_flag = t
    assert first_flag is not None and "not slowing down" in bad.check(3.0, np.zeros(3), LIMITS * 0.8)
    assert t_stop + 0.4 <= first_flag <= t_stop + 0.4 + 0.011  # T_s + margin, to the next joint state


def test_speed_from_positions_when_no_velocities_and_the_slowest_joint_limit_counts():
    v = SlowdownVerifier(LIMITS, VerifierConfig(window=0.05))
    v.command(0.0, 1.0)
    speeds = [v.joint_speed(k * 0.01, np.array([0.0, 0.0, 0.75 * k * 0.01])) for k in range(10)]
    assert speeds[-1] == pytest.approx(0.5)  # 0.75 rad/s of 1.5
    assert v.joint_speed(0.2, np.zeros(3), np.array([-3.0, 0.0, 0.0])) == pytest.approx(1.0)
    with pytest.raises(ValueError, match="3 velocity limits"):
        v.joint_speed(0.3, np.zeros(2), np.zeros(2))


def test_a_partial_slowdown_and_the_reported_scaling():
    cfg = VerifierConfig(stopping_time=0.2, margin=0.1, nominal=0.5, tolerance=0.02)
    v = SlowdownVerifier(LIMITS, cfg)
    v.command(0.0, 1.0)
    assert v.check(0.1, np.zeros(3), LIMITS * 0.5) == ""  # the programmed speed at scale 1
    v.command(1.0, 0.5)
    assert v.check(1.25, np.zeros(3), LIMITS * 0.5) == ""  # still within T_s + margin
    assert "not slowing down" in v.check(1.31, np.zeros(3), LIMITS * 0.4)  # 0.5 x 0.5 + 0.02 allowed
    assert v.check(1.32, np.zeros(3), LIMITS * 0.26) == ""
    assert "reports speed scaling" in v.check(1.33, np.zeros(3), LIMITS * 0.2, reported=0.9)
    assert v.check(1.34, np.zeros(3), LIMITS * 0.2, reported=0.5) == ""
    v.command(2.0, 1.0)  # an increase is allowed at once
    assert v.check(2.0, np.zeros(3), LIMITS * 0.5) == ""
