# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""The live graph (four node processes over DDS, this process as the camera driver and the controller) with
the empty cell's background model: something person-sized 0.3 m from the robot that the pose network does
not see as a person (a second person it missed, a carried object) is unknown occupancy, and the monitor
stops for it as for a person. Without the measured layers the same view read "no person in view": SAFE."""

from __future__ import annotations

import time

import pytest

from ssm_testkit import faults as F

pytestmark = pytest.mark.graph


def test_an_undetected_person_near_the_robot_stops_it(rclpy_context, tmp_path):
    rig = F.FaultRig(rclpy_context, background=str(tmp_path / "background.npz"))
    try:
        d = rig.driver
        assert rig.scenes["obstacle_near"].true_distance < 0.35  # a stop is due: the truth of the view
        t0 = time.monotonic()
        shown = rig.show("obstacle_near")

        def unknown_closest() -> bool:
            s = d.last_status()
            return int(s.get("human_stamp_ns") or 0) >= shown and s.get("closest_layer") == "unknown_points"

        assert rig.wait(unknown_closest, 20.0), d.last_status()
        stop = rig.stop_after(t0, 10.0)
        assert stop is not None and stop <= 1.0 + F.DETECTION_MARGIN, (stop, d.last_status())
        # no SAFE from the first status that used a frame of the obstacle on, while it is there
        rig.pause(1.5)
        used = [s for _, s in d.statuses(t0) if int(s.get("human_stamp_ns") or 0) >= shown]
        assert used and all(s["protective_stop"] == "True" for s in used), [s["reason"] for s in used][:5]
        assert "no person in view" not in {s["reason"] for s in used}
        # it leaves: the monitor restarts by its rule
        rig.settle("far", 60.0)  # (raises with the last status's reason if it does not clear)
    finally:
        codes = rig.close()
    tails = {n: rig.graph.lines.get(n, [])[-15:] for n, c in codes.items() if c != 0}  # the evidence, if any
    assert all(c == 0 for c in codes.values()), (codes, tails)
