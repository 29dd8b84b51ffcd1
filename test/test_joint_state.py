# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Joint-state validation and merging (ROS-free)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rgbd_human_ssm.core.joint_state import JointStateRejected, JointStateTracker
from rgbd_human_ssm.core.robot_model import load_robot_model

from conftest import URDF_DIR

pytestmark = pytest.mark.unit

MODEL = load_robot_model(URDF_DIR / "ur5e.urdf")
NAMES = list(MODEL.actuated_joint_names)


def tracker(**kw):
    return JointStateTracker(MODEL, **kw)


def test_any_order_and_subsets_keep_last_known():
    t = tracker()
    upd = t.update(NAMES[::-1], [6, 5, 4, 3, 2, 1.0], 10)  # reversed order
    assert t.ready and upd.positions == pytest.approx([1, 2, 3, 4, 5, 6])
    upd = t.update(["elbow_joint"], [0.5], 20)
    assert upd.positions == pytest.approx([1, 2, 0.5, 4, 5, 6])
    assert upd.updated.tolist() == [False, False, True, False, False, False]


def test_not_ready_until_every_joint_known():
    t = tracker()
    t.update(NAMES[:3], [0, 0, 0], 1)
    assert not t.ready and t.missing_joints() == NAMES[3:]
    t.update(NAMES[3:], [0, 0, 0], 2)
    assert t.ready and t.missing_joints() == []
    assert tracker(initial_positions=[0.0] * 6).ready


def test_unknown_names_mixed_are_ignored_unknown_only_rejected():
    t = tracker()
    upd = t.update(NAMES + ["gripper_joint"], [0] * 6 + [0.01], 1)
    assert upd.ignored == ("gripper_joint",)
    with pytest.raises(JointStateRejected) as e:
        t.update(["gripper_joint", "other"], [0.0, 0.0], 2)
    assert e.value.reason == "unknown_names" and "gripper_joint" in str(e.value)


@pytest.mark.parametrize(
    ("names", "pos", "reason"),
    [
        (NAMES, [0, 0, math.nan, 0, 0, 0], "non_finite"),
        (NAMES, [0, 0, 0, math.inf, 0, 0], "non_finite"),
        (NAMES[:2], [0.0], "length_mismatch"),
        (["elbow_joint", "elbow_joint"], [0.1, 0.2], "duplicate_names"),
        (["elbow_joint"], [math.pi + 0.1], "out_of_limits"),
        ([], [], "unknown_names"),
    ],
)
def test_rejections_leave_state_unchanged(names, pos, reason):
    t = tracker(initial_positions=[0.1] * 6)
    t.update(NAMES, [0.1] * 6, 100)
    before = t.positions
    with pytest.raises(JointStateRejected) as e:
        t.update(names, pos, 200)
    assert e.value.reason == reason
    assert t.positions == pytest.approx(before) and t.last_stamp_ns == 100


def test_within_tolerance_is_clamped():
    t = tracker(limit_tolerance=0.05)
    upd = t.update(["elbow_joint"], [math.pi + 0.04], 1)
    assert upd.clamped == ("elbow_joint",) and upd.positions[2] == pytest.approx(math.pi)
    with pytest.raises(JointStateRejected, match="outside its limits"):
        t.update(["elbow_joint"], [math.pi + 0.06], 2)


def test_stamps_going_backwards_are_rejected_equal_accepted():
    t = tracker()
    t.update(NAMES, [0] * 6, 1_000)
    t.update(["elbow_joint"], [0.2], 1_000)  # a second publisher at the same stamp
    with pytest.raises(JointStateRejected) as e:
        t.update(["elbow_joint"], [0.3], 999)
    assert e.value.reason == "stamp_backwards"
    t.reset()
    t.update(["elbow_joint"], [0.3], 5)
    assert t.positions[2] == pytest.approx(0.3)


def test_bad_construction():
    with pytest.raises(ValueError, match="limit_tolerance"):
        tracker(limit_tolerance=-1.0)
    with pytest.raises(ValueError, match="initial_positions"):
        tracker(initial_positions=[0.0] * 5)
    with pytest.raises(ValueError, match="outside the joint limits"):
        tracker(initial_positions=[0, 0, 4.0, 0, 0, 0])


names_st = st.lists(st.sampled_from(NAMES + ["x", "gripper", ""]), max_size=9)
pos_st = st.lists(st.floats(allow_nan=True, allow_infinity=True, width=64), max_size=9)


@settings(max_examples=300, deadline=None)
@given(names=names_st, pos=pos_st, stamp=st.integers(0, 2**62))
def test_any_message_is_accepted_whole_or_rejected_whole(names, pos, stamp):
    """Property: either the state changes consistently with the message, or nothing changes."""
    t = tracker(initial_positions=[0.0] * 6)
    t.update(NAMES, [0.0] * 6, 2**61)
    before = t.positions
    try:
        upd = t.update(names, pos, stamp)
    except JointStateRejected:
        assert t.positions == pytest.approx(before) and t.last_stamp_ns == 2**61
        return
    lo, hi = MODEL.limits()
    assert np.all(np.isfinite(upd.positions)) and np.all(upd.positions >= lo) and np.all(upd.positions <= hi)
    for n, p in zip(names, pos, strict=True):
        if n in NAMES:
            assert upd.positions[NAMES.index(n)] == pytest.approx(np.clip(p, lo[NAMES.index(n)], hi[NAMES.index(n)]))
