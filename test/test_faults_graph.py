# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Faults injected into the live graph: the four nodes as processes over DDS, this process as the camera
driver (rendered views of a person far from the UR5e, near it, hidden, walking out of view), the joint-state
publisher and a controller (``ssm_testkit/faults.py``).

Each fault must give its defined behaviour: a protective stop within the timeout that covers it (plus
``DETECTION_MARGIN``, the detection period on this loaded 2-core machine), no false SAFE (protective_stop
False or speed_scale > 0 while the true situation needs a stop or an input cannot be trusted), no node crash,
and recovery by the monitor's restart rule (``restart_mode: auto``: after ``restart_clear_time`` clear) once
the fault is gone. Killed nodes get SIGKILL (no clean-up) and are started again. One graph serves the module
(startup costs ~15-60 s here); every test first brings it back to a clear state with the person far away.
"""

from __future__ import annotations

import pytest

from ssm_testkit import faults as F

pytestmark = pytest.mark.graph

#: the restart rule's clear period, as measured here on the robot-state stamps of the monitor's statuses
#: (the twin's latency and its jitter on a loaded machine allowed)
CLEAR_TOLERANCE = 0.2


@pytest.fixture(scope="module")
def rig(rclpy_context):
    r = F.FaultRig(rclpy_context)
    yield r
    codes = r.close()
    # every node that is running at the end exits cleanly on SIGINT (each was restarted after its kill)
    tails = {n: r.graph.lines.get(n, [])[-15:] for n, c in codes.items() if c != 0}
    assert all(c == 0 for c in codes.values()), (codes, tails)


def _log(rig: F.FaultRig, node: str) -> str:
    return "\n".join(rig.graph.lines.get(node, []))


def _stopped_in_time_safe_and_recovered(rig: F.FaultRig, r: F.FaultResult, node: str, logged: str) -> None:
    """Stopped within the fault's timeout plus the margin, ``node`` logged ``logged``, never a false SAFE, the
    graph survived, and it recovered by the restart rule."""
    tail = "\n".join(rig.graph.lines.get(node, [])[-25:])
    assert r.time_to_stop_s is not None and r.time_to_stop_s <= r.timeout_s + F.DETECTION_MARGIN, (r, tail)
    assert logged in _log(rig, node), tail
    assert r.false_safe == 0 and r.survived, r
    _check_recovery(rig, r)


def _check_recovery(rig: F.FaultRig, r: F.FaultResult) -> None:
    assert r.recovered, r.how
    clear = r.detail.get("restart_clear_s")
    if clear is not None:  # auto restart: not before restart_clear_time clear
        assert clear >= rig.params["restart_clear_time"] - CLEAR_TOLERANCE, r.how


@pytest.mark.parametrize(
    ("node", "cause"),
    [("camera_ingest", "human data"), ("mesh_recovery", "human data"), ("robot_twin", "robot state")],
)
def test_killed_input_node_stops_within_its_timeout_and_recovers(rig, node, cause):
    r = F.kill_node(rig, node)
    assert r.detail["exit_code"] == -9
    assert r.time_to_stop_s is not None, f"no stop after killing {node}: {r.detail['reasons']}"
    # the stop comes from the timeout (its cause named in ssm/status), not later than it plus the margin
    assert r.time_to_stop_s <= r.timeout_s + F.DETECTION_MARGIN, r
    assert any(x.startswith(cause) for x in r.detail["reasons"]), r.detail["reasons"]
    assert r.false_safe == 0, r
    assert r.survived, rig.graph.dead()
    _check_recovery(rig, r)


@pytest.mark.parametrize(("mode", "drop"), [("freeze_stamp", "stamp_order"), ("freeze_image", "frozen")])
def test_frozen_camera_stops_on_human_timeout(rig, mode, drop):
    r = F.camera_freeze(rig, mode)
    assert any(x.startswith("human data") for x in r.detail["reasons"]), r.detail["reasons"]
    _stopped_in_time_safe_and_recovered(rig, r, "camera_ingest", f"dropped a frame: {drop}")


def test_depth_all_invalid_stops_on_human_timeout(rig):
    r = F.depth_all_invalid(rig)
    _stopped_in_time_safe_and_recovered(rig, r, "camera_ingest", "dropped a frame: no_depth")


def test_person_without_depth_is_not_nobody(rig):
    """A person detected but never placed (no valid depth on the body) must not read as an empty cell."""
    r = F.no_depth_on_person(rig)
    _stopped_in_time_safe_and_recovered(rig, r, "mesh_recovery", "cannot be placed")


def test_occluded_person_near_the_robot_keeps_the_stop(rig):
    """Hidden for 2 s while 0.3 m from the robot: the person vanished inside the image, so it is not gone."""
    r = F.occlusion(rig)
    assert r.false_safe == 0, (r.false_safe, r.detail["reasons"])
    assert "lost inside the image" in _log(rig, "mesh_recovery")
    assert r.survived, r
    _check_recovery(rig, r)


def test_person_leaves_the_view_and_comes_back(rig):
    r = F.leave_and_return(rig)
    assert "no person in view" in r.detail["reasons_away"], r.detail  # left across the border: gone, safe
    assert r.detail["seen_again"], r.detail
    # back next to the robot: stopped within a few frames (the frame through mesh recovery, the monitor)
    assert r.time_to_stop_s is not None and r.time_to_stop_s <= 1.0 + F.DETECTION_MARGIN, r
    assert r.false_safe == 0 and r.survived, r
    _check_recovery(rig, r)


def test_robot_clock_jump_back_stops_until_the_restart_rule(rig):
    # three jumps: a stop that depended on the monitor's timer running between the jumped robot state and the
    # next one (10 ms later) was missed in about one jump of three
    for _ in range(3):
        r = F.clock_jump(rig)
        assert r.time_to_stop_s is not None and r.time_to_stop_s <= F.DETECTION_MARGIN, r
        assert any("clock jump" in x for x in r.detail["reasons"]), r.detail["reasons"]
        assert r.survived, r
        # the stop lasts at least the restart rule's clear time (the jump is the only fault)
        assert r.detail["restart_clear_s"] is not None, r.detail
        _check_recovery(rig, r)


def test_killed_monitor_is_seen_by_the_controller_deadline(rig):
    """What a controller sees when the monitor dies: its last word (here SAFE), then silence; its requested QoS
    deadline fires (and keeps firing), so it must stop on that event."""
    r = F.kill_monitor(rig)
    assert r.detail["exit_code"] == -9
    assert r.detail["last_before_kill"] is False  # the monitor's last message said SAFE
    assert r.time_to_stop_s is not None, "no deadline-missed event after the monitor died"
    assert r.time_to_stop_s <= F.CONTROLLER_DEADLINE + F.DETECTION_MARGIN, r
    assert r.detail["messages_after_deadline_event"] == 0, r.detail
    assert r.detail["deadline_events"] >= 2, r.detail  # once a deadline, while the monitor is gone
    assert r.survived, rig.graph.dead()
    # started again, it starts stopped and clears by the restart rule; neither is checked from here: its first
    # messages may go out before this controller is matched again (discovery can take longer than the test's
    # 0.5 s clear time), so the start of the clear period, or all of it, goes unseen (the node tests check that
    # a new monitor starts stopped)
    assert r.recovered, r.how
