# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""ISO/TS 15066 SSM: each S_p term and the speed scale against hand-computed values; the zone, ramp,
hysteresis and restart state machine, with hypothesis for sequences."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rgbd_human_ssm.core.ssm import (
    SSMMonitor,
    SSMParams,
    SsmState,
    allowed_speed,
    human_speed,
    protective_separation,
)

pytestmark = pytest.mark.unit

P = SSMParams(T_r=0.1, T_s=0.3, a_max=3.0, v_max=1.0, C=0.1, Z_d=0.1, Z_r=0.02, a_h=2.0)


def test_terms_by_hand():
    t = protective_separation(v_h=1.6, v_r=0.5, p=P)
    assert t.S_h == pytest.approx(1.6 * 0.4)  # 0.64
    assert t.S_r == pytest.approx(0.05)
    assert t.S_s == pytest.approx(0.5 * 0.3 / 2)  # T_stop = max(0.3, 0.5 / 3) = 0.3
    assert (t.C, t.Z_d, t.Z_r) == (0.1, 0.1, 0.02)
    assert t.S_p == pytest.approx(0.64 + 0.05 + 0.075 + 0.22)
    # a fast robot is limited by its deceleration: T_stop = 1.5 / 3 = 0.5 s
    assert protective_separation(0.0, 1.5, P).S_s == pytest.approx(1.5 * 0.5 / 2)
    # an estimate 0.2 s old: Z_d grows by a_h age² / 2 = 0.04
    assert protective_separation(0.0, 0.0, P, age=0.2).Z_d == pytest.approx(0.14)


def test_human_speed_floor_and_unknown():
    assert human_speed(None, P) == 1.6 and human_speed(float("nan"), P) == 1.6
    assert human_speed(0.05, P) == P.v_h_floor and human_speed(-1.0, P) == P.v_h_floor
    assert human_speed(1.2, P) == 1.2


def test_allowed_speed_solves_the_inequality():
    # budget = d - (S_h + C + Z_d + Z_r) = 1.5 - (0.64 + 0.22) = 0.64 m; linear: v = 0.64 / (0.1 + 0.15)
    assert allowed_speed(1.5, 1.6, P) == pytest.approx(min(2.56, 3 * (-0.1 + math.sqrt(0.01 + 2 * 0.64 / 3))))
    for d in (0.9, 1.0, 1.3, 2.0, 5.0):
        v = allowed_speed(d, 1.6, P)
        assert protective_separation(1.6, v, P).S_p == pytest.approx(d, abs=1e-9)  # exactly at the limit
        assert protective_separation(1.6, v * 1.01, P).S_p > d
    assert allowed_speed(0.8, 1.6, P) == 0.0  # 0.8 < 0.86: too close even for a still robot


def _run(mon: SSMMonitor, seq, t0=0.0, dt=0.01):
    out = []
    t = t0
    for d in seq:
        out.append(mon.step(t, distance=d, v_h_toward=1.6))
        t += dt
    return out, t


def test_zones_ramp_and_auto_restart():
    mon = SSMMonitor(SSMParams(**{**P.__dict__, "restart_clear_time": 0.5, "ramp_up": 1.0}))
    out, t = _run(mon, [3.0] * 10)
    assert out[-1].state is SsmState.STOP and out[-1].protective_stop  # starts latched until clear for 0.5 s
    out, t = _run(mon, [3.0] * 45, t)
    assert not out[-1].protective_stop and out[-1].speed_scale > 0
    out, t = _run(mon, [3.0] * 200, t)
    assert out[-1].state is SsmState.CLEAR and out[-1].speed_scale == 1.0
    # the scale rose at most ramp_up = 1/s: step to step by at most 0.01
    scales = [x.speed_scale for x in out]
    assert max(b - a for a, b in zip(scales, scales[1:], strict=False)) <= 0.01 + 1e-12
    # approach: REDUCED with the scale from the solve, at once
    o = mon.step(t, distance=1.0, v_h_toward=1.6)
    assert o.state is SsmState.REDUCED and o.speed_scale == pytest.approx(allowed_speed(1.0, 1.6, mon.p) / mon.p.v_max)
    assert 0 < o.speed_scale < 1
    o = mon.step(t + 0.01, distance=0.5, v_h_toward=1.6)
    assert o.state is SsmState.STOP and o.protective_stop and o.speed_scale == 0.0
    # back out: stays stopped until clear for restart_clear_time
    out, t = _run(mon, [3.0] * 30, t + 0.02)
    assert all(x.protective_stop for x in out)
    out, t = _run(mon, [3.0] * 30, t)
    assert not out[-1].protective_stop


def test_warning_zone_and_hysteresis():
    p = SSMParams(**{**P.__dict__, "hysteresis": 0.05, "warning_margin": 0.3, "ramp_up": 1e6})
    mon = SSMMonitor(p, scale=1.0, state=SsmState.CLEAR, latched=False, _zone=SsmState.CLEAR)
    full = protective_separation(1.6, p.v_max, p).S_p  # 0.86 + 0.1 + 0.15 = 1.11
    assert mon.step(0.0, full + 0.5, 1.6).state is SsmState.CLEAR
    assert mon.step(0.01, full + 0.2, 1.6).state is SsmState.WARNING
    assert mon.step(0.02, full + 0.32, 1.6).state is SsmState.WARNING  # within the hysteresis band: stays
    assert mon.step(0.03, full + 0.36, 1.6).state is SsmState.CLEAR
    still = protective_separation(1.6, 0.0, p).S_p
    assert mon.step(0.04, still - 0.01, 1.6).state is SsmState.STOP


def test_manual_restart():
    p = SSMParams(**{**P.__dict__, "restart_mode": "manual"})
    mon = SSMMonitor(p)
    ok, why = mon.request_restart()
    assert not ok and "refused" in why  # nothing evaluated yet: still in the stop zone
    out, _ = _run(mon, [3.0] * 300)
    assert all(x.protective_stop for x in out)  # never restarts on its own
    assert mon.request_restart()[0]
    assert not mon.step(3.1, 3.0, 1.6).protective_stop


def test_faults_and_no_person():
    mon = SSMMonitor(SSMParams(**{**P.__dict__, "restart_clear_time": 0.0}))
    assert not mon.step(0.0, no_person=True).protective_stop  # nobody in view is safe
    o = mon.step(0.01, fault="human data 0.6 s old")
    assert o.protective_stop and o.speed_scale == 0.0 and "0.6 s" in o.reason
    assert mon.step(0.02, distance=float("nan")).protective_stop
    assert mon.step(0.03, distance=0.0, v_h_toward=0.0).protective_stop  # contact


@settings(max_examples=300, deadline=None)
@given(
    st.lists(
        st.one_of(
            st.floats(0.0, 4.0),
            st.just(float("nan")),
            st.just("fault"),
            st.just("none"),
        ),
        min_size=1,
        max_size=80,
    ),
    st.floats(0.0, 2.0),
)
def test_never_faster_than_safe(seq, v_h):
    """Whatever the sequence: the published scale is within [0, 1], never above the raw safe scale of that
    step (ramps only ever hold it lower), zero whenever the stop is asserted, and a stop zone always stops."""
    mon = SSMMonitor(SSMParams(**{**P.__dict__, "restart_clear_time": 0.05}))
    t = 0.0
    for x in seq:
        if x == "fault":
            o = mon.step(t, fault="injected")
        elif x == "none":
            o = mon.step(t, no_person=True)
        else:
            o = mon.step(t, distance=x, v_h_toward=v_h)
            if math.isfinite(x) and x <= protective_separation(human_speed(v_h, mon.p), 0.0, mon.p).S_p:
                assert o.protective_stop
        assert 0.0 <= o.speed_scale <= 1.0
        assert o.speed_scale <= o.raw_scale + 1e-12
        if o.protective_stop:
            assert o.speed_scale == 0.0 and o.state is SsmState.STOP
        t += 0.02
