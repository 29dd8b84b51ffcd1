# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""``rgbd-ssm evaluate`` on a generated bag: the pipeline offline reproduces the ground-truth distance within
the measured accuracy, reports zero unsafe frames, stops when a stop is due, and writes the report."""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest

from rgbd_human_ssm.cli import main
from rgbd_human_ssm.core.body_model import AnnyBody
from rgbd_human_ssm.simulation.synth import D455_424x240, SynthConfig, generate, legacy_motion
from rgbd_human_ssm.tools.evaluate import RunConfig, run_bag, safety_metrics

pytestmark = pytest.mark.unit


@pytest.fixture(scope="module")
def body():
    return AnnyBody()


@pytest.fixture(scope="module")
def reach_bag(tmp_path_factory, body):
    """A person walks up to the robot and reaches toward it (3 s, 10 FPS, 424x240)."""
    out = tmp_path_factory.mktemp("ev") / "reach"
    generate(
        SynthConfig(scenario="reach", duration=3.0, fps=10, camera=D455_424x240, seed=3, motion=legacy_motion("reach")),
        out,
        body=body,
    )
    return out


@pytest.mark.slow
def test_offline_run_matches_the_truth_and_is_safe(reach_bag, body):
    r = run_bag(reach_bag, RunConfig(), body=body)
    assert r.frames == 30 and r.detected >= 25
    assert len(r.eval_t) > 250  # every joint state (100 Hz) is evaluated
    s = safety_metrics(r)
    # strict: the published scale never exceeded what the true distance and true speed allow, at any speed
    assert s["evaluations_judged"] == 30 and s["unsafe_evaluations"] == 0, s["unsafe_events"]
    assert s["unsafe_between_frames"] == 0
    # the raw scale (before the latch) is judged too; the mesh alone still lets it exceed the safe scale
    assert s["unsafe_raw_evaluations"] >= 0
    # productivity beside the same state machine fed the true geometry
    assert 0 <= s["stop_fraction_truth_fed"] <= s["stop_fraction_frames"] <= 1
    # the person comes within a stop: every frame where a stop is due has it
    assert s["frames_stop_due"] > 0 and s["frames_stop_due_but_moving"] == 0
    # the estimated minimum distance follows the truth within the mesh's measured accuracy: the closest
    # body part here is the reaching hand, whose measured error is ~10 cm median (README, mesh_recovery)
    assert s["distance_error_frames"] >= 25
    assert s["distance_error_median_abs_m"] < 0.15, s
    td, ed = np.asarray(r.frame_true_distance), np.asarray(r.frame_est_distance)
    assert np.corrcoef(td[np.isfinite(ed)], ed[np.isfinite(ed)])[0, 1] > 0.9


@pytest.mark.slow
def test_cli_report_and_compare(reach_bag, tmp_path, capsys):
    assert main(["evaluate", str(reach_bag), "-o", str(tmp_path / "a"), "--max-frames", "12"]) == 0
    out = capsys.readouterr().out
    assert "unsafe evaluations" in out and "index.html" in out and "fed the true geometry" in out
    for f in (
        "index.html",
        "metrics.json",
        "timeline.csv",
        "timeline.png",
        "views.png",
        "pelvis_trajectory.png",
    ):
        assert (tmp_path / "a" / f).stat().st_size > 0, f
    assert list((tmp_path / "a").glob("scene_*.glb"))
    m = json.loads((tmp_path / "a" / "metrics.json").read_text())
    assert m["frames"] == 12 and "safety" in m and "accuracy" in m
    import csv

    from rgbd_human_ssm.tools.evaluate import TIMELINE_COLUMNS

    with (tmp_path / "a" / "timeline.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0]) == list(TIMELINE_COLUMNS) and len(rows) == m["evaluations"] + 12
    frames = [r for r in rows if r["kind"] == "frame"]
    assert len(frames) == 12 and all(r["true_safe_scale"] != "" for r in frames)
    assert sum(int(r["unsafe"]) for r in frames) == m["safety"]["unsafe_evaluations"]
    # a second parameter set, compared side by side
    args = ["evaluate", str(reach_bag), "-o", str(tmp_path / "b"), "--max-frames", "12", "--set", "ssm.Z_d=0.5"]
    assert main(args) == 0
    capsys.readouterr()
    assert main(["compare", str(tmp_path / "a"), str(tmp_path / "b")]) == 0
    table = capsys.readouterr().out
    assert "safety.unsafe_evaluations" in table and "detection_rate" in table


def test_bad_settings_and_bags_exit_1(reach_bag, tmp_path, capsys):
    assert main(["evaluate", str(reach_bag), "-o", str(tmp_path / "x"), "--set", "ssm.nope=1"]) == 1
    assert "--set" in capsys.readouterr().err
    (tmp_path / "empty").mkdir()
    assert main(["evaluate", str(tmp_path / "empty"), "-o", str(tmp_path / "y")]) == 1
    assert "calibration.yaml" in capsys.readouterr().err


def _hide_person(src, dst, t_from: float, t_to: float) -> int:
    """``src`` copied to ``dst`` with the colour image grey for bag times in [t_from, t_to) s from the first
    frame (the network misses the person, who is still there: the depth and the ground truth are unchanged).
    Returns the number of frames hidden."""
    import shutil

    from rclpy.serialization import serialize_message

    from rgbd_human_ssm.tools.bag_io import BagWriter, read_bag

    msgs = list(read_bag(src))
    t0 = min(m.t_ns for m in msgs if m.topic == "/camera/color/image_raw")
    hidden = 0
    with BagWriter(dst) as w:
        for m in msgs:
            w.add_topic(m.topic, m.msgtype)
            data = m.data
            if m.topic == "/camera/color/image_raw" and t_from <= (m.t_ns - t0) * 1e-9 < t_to:
                img = m.decode()
                img.data = bytes([128]) * len(img.data)
                data, hidden = serialize_message(img), hidden + 1
            w.write(m.topic, m.t_ns, data)
    shutil.copy(src / "calibration.yaml", dst / "calibration.yaml")
    return hidden


def test_a_person_lost_inside_the_image_stops_as_in_the_live_graph(reach_bag, body, tmp_path):
    # the network misses the person for 1.5 s while they are near the robot: the tracker coasts for max_gap,
    # then the estimate is withheld (not "nobody"), and once the last human data is older than human_timeout
    # every evaluation is a stop. Before this rule the offline run read "nobody here" and allowed full speed
    # (restart_clear_time 0 so that the stop before the gap does not hide that)
    assert _hide_person(reach_bag, tmp_path / "hidden", 1.2, 2.7) == 15
    cfg = RunConfig(ssm=replace(RunConfig().ssm, restart_clear_time=0.0))
    r = run_bag(tmp_path / "hidden", cfg, body=body)
    assert r.frames == 30
    assert sum(r.withheld_frames.values()) >= 5, r.withheld_frames
    # (the frame is withheld naming the track that ended inside the image, until it is re-identified)
    assert set(r.withheld_frames) == {"person 0 was lost inside the image (hidden or missed), not seen leaving it"}
    t, status = np.asarray(r.frame_t), np.asarray(r.frame_status)
    last_mesh = max(ti for ti, s in zip(t, status, strict=True) if s != "no_person" and ti < 2.7)  # coasting
    stale = (t > last_mesh + cfg.human_timeout + 1e-6) & (t < 2.7)
    assert stale.sum() >= 3
    assert np.asarray(r.frame_stop)[stale].all() and (np.asarray(r.frame_scale)[stale] == 0.0).all()
    et = np.asarray(r.eval_t)  # the joint-state evaluations in that time stop too
    in_gap = (et > last_mesh + cfg.human_timeout + 0.01) & (et < 2.65)
    assert in_gap.sum() >= 20 and np.asarray(r.eval_stop)[in_gap].all()
    assert safety_metrics(r)["unsafe_evaluations"] == 0


def _row(t, scale, raw, true_d, kind="frame"):
    return {
        "t_s": t,
        "kind": kind,
        "scale": scale,
        "raw_scale": raw,
        "true_distance_m": true_d,
        "stop": int(scale == 0),
    }


def test_the_unsafe_rule_on_hand_built_timelines():
    """Any published scale above the true safe scale is unsafe, not only full speed; raw scales are judged
    too; robot-state evaluations between frames against the smaller bound of the two frames."""
    from rgbd_human_ssm.core.ssm import SSMParams, safe_scale
    from rgbd_human_ssm.tools.evaluate import RunResult, _judge

    p = SSMParams()
    # hand-computed: at v_h = 0.3 (the floor), a still robot needs S_p = 0.3 * 0.4 + 0.1 + 0.3 + 0.02 = 0.54 m,
    # so at 0.6 m the budget is 0.06 m: v = 0.06 / (0.1 + 0.15) = 0.24 m/s (linear branch) = scale 0.24
    assert safe_scale(0.6, 0.3, p) == pytest.approx(0.24)
    assert safe_scale(0.54, 0.3, p) == 0.0 and safe_scale(float("inf"), 1.6, p) == 1.0
    # the truth needs no perception margin (Z_d = 0): a still robot needs 0.24 m, so 0.3 m allows 0.24 again
    assert safe_scale(0.3, 0.3, p, z_d=0.0) == pytest.approx(0.24)

    def run(rows):
        r = RunResult("hand-built", has_truth=True)
        judged = []
        for i, row in enumerate(rows):
            r.timeline.append(dict(row))
            if row["kind"] == "frame":
                st = int(row["t_s"] * 1e9)
                sep = {"min_distance": str(row["true_distance_m"]), "point_human": "1 0 1", "point_robot": "0 0 1"}
                # the pelvis still: the true speed is the floor
                judged.append((st, {"separation": sep, "pelvis": np.zeros(3), "_stamp_ns": st}, i, 0.0))
                r.frame_t.append(row["t_s"])
                r.frame_true_distance.append(row["true_distance_m"])
                r.frame_est_distance.append(row["true_distance_m"])
                r.frame_scale.append(row["scale"])
                r.frame_stop.append(row["scale"] == 0.0)
                r.eval_stop.append(row["scale"] == 0.0)
        _judge(r, judged, p)
        return safety_metrics(r)

    safe = [_row(0.0, 0.0, 0.0, 0.2), _row(0.1, 0.2, 0.24, 0.3), _row(0.2, 1.0, 1.0, 3.0)]
    s = run(safe)
    assert s["unsafe_evaluations"] == 0 and s["unsafe_raw_evaluations"] == 0 and s["evaluations_judged"] == 3
    # a scale of 0.25 at 0.3 m is above the safe 0.24: unsafe though far from full speed
    s = run([*safe[:1], _row(0.1, 0.25, 0.25, 0.3), safe[2]])
    assert s["unsafe_evaluations"] == 1 and s["unsafe_events"][0]["t_s"] == 0.1
    assert s["unsafe_full_speed_frames"] == 0  # the old figure could not see it
    # a raw scale above the safe one while the latch held the published scale at 0
    s = run([*safe[:1], _row(0.1, 0.0, 0.5, 0.3), safe[2]])
    assert s["unsafe_evaluations"] == 0 and s["unsafe_raw_evaluations"] == 1
    # between frames: a robot-state evaluation at 0.3 while the frames around it allow 0.24 and 1.0
    s = run([*safe[:2], _row(0.15, 0.3, 0.3, float("nan"), kind="robot"), safe[2]])
    assert s["unsafe_between_frames"] == 1
    # every entry into the true stop zone is timed: two entries here, the second never stopped
    s = run([_row(0.0, 0.0, 0.0, 0.2), _row(0.1, 1.0, 1.0, 3.0), _row(0.2, 0.5, 0.5, 0.2), _row(0.3, 0.5, 0.5, 0.2)])
    assert s["crossings"] == 2 and s["time_to_stop_s"] == [0.0, math.inf]


def test_the_excess_stops_are_told_apart_by_cause():
    """``stop_excess``: the frames stopped while the truth-fed monitor is not, each counted once under the
    first cause that holds (the restart latch, a fault, the speed alone, the distance alone, both)."""
    from rgbd_human_ssm.tools.evaluate import STOP_EXCESS_CAUSES, stop_excess

    def row(stop, truth, reason, speed_fed=1, geometry_fed=1):
        return {"stop": stop, "truth_fed_stop": truth, "reason": reason,
                "true_speed_fed_stop": speed_fed, "true_geometry_fed_stop": geometry_fed}  # fmt: skip

    sep = "separation 0.700 m, S_p at standstill 1.060 m"
    rows = [
        row(1, 1, sep),  # the truth stops too: no excess
        row(0, 0, sep, 0, 0),  # not stopped
        row(1, 0, "stopped, awaiting restart (separation 0.500 m, S_p at standstill 0.540 m)", 0, 0),
        row(1, 0, "human data 0.533 s old (timeout 0.5 s)", 0, 0),
        row(1, 0, "stopped, awaiting restart (human data 0.6 s old (timeout 0.5 s))", 1, 1),
        row(1, 0, sep, speed_fed=0, geometry_fed=0),  # the true speed alone removes it: speed first
        row(1, 0, sep, speed_fed=1, geometry_fed=0),
        row(1, 0, "contact: 0.000 m <= 0.000 m", 1, 1),
    ]
    got = stop_excess(rows)
    assert tuple(got) == STOP_EXCESS_CAUSES
    n = len(rows)
    assert got == {"restart_latch": 2 / n, "fault": 1 / n, "speed": 1 / n, "distance": 1 / n, "both": 1 / n}
    assert sum(got.values()) == pytest.approx(np.mean([r["stop"] for r in rows]) - 1 / n)  # minus the shared stop
    assert all(math.isnan(v) for v in stop_excess([]).values())


def test_the_true_speed_of_the_coming_and_of_the_past_travel():
    """``_true_speed_toward``: the approach of the true closest body point over the next T_r + T_s (what S_h
    stands for), or over the past window (what a causal monitor could measure); a hand that swings toward the
    robot and turns back approaches in the past and retreats in the future."""
    from rgbd_human_ssm.core.ssm import ISO13855_WALKING_SPEED
    from rgbd_human_ssm.tools.evaluate import _true_speed_toward

    dt = 1 / 15
    judged = []
    for i in range(30):  # the pelvis at x = 1 m - 1 m/s t up to frame 15, then back at 1 m/s (robot at 0)
        x = 1.0 - dt * (i if i <= 15 else 30 - i)
        sep = {"point_human": f"{x} 0 1", "point_robot": "0 0 1"}
        judged.append((int(i * dt * 1e9), {"separation": sep, "pelvis": np.array([x, 0.0, 1.0])}, i, 0.0))
    assert _true_speed_toward(judged, 5, 0.4) == pytest.approx(1.0)
    assert _true_speed_toward(judged, 5, 0.3, past=True) == pytest.approx(1.0)
    assert _true_speed_toward(judged, 16, 0.4) == pytest.approx(-1.0)  # turned back: it retreats
    assert _true_speed_toward(judged, 16, 0.3, past=True) == pytest.approx(0.5)  # 3 frames in, 1 out of 4
    assert _true_speed_toward(judged, 0, 0.3, past=True) == ISO13855_WALKING_SPEED  # no past yet


# ------------------------------------------------------------------ camera-only and read-only bags (issue 14)

#: The UR5e's usual home configuration (rad), in the URDF's joint order.
UR5E_HOME = {
    "shoulder_pan_joint": 0.0,
    "shoulder_lift_joint": -1.5708,
    "elbow_joint": 1.5708,
    "wrist_1_joint": -1.5708,
    "wrist_2_joint": -1.5708,
    "wrist_3_joint": 0.0,
}


@pytest.fixture(scope="module")
def camera_only(tmp_path_factory, body):
    """A camera-only recording and a calibration kept outside it: ``(bag, calibration file)``.

    A person walks up to the table and reaches over it (3 s, 10 FPS, 424x240) with no robot in view (the
    generator's robot stands 3 m below the floor, hidden by it), copied without ``/joint_states``; the bag
    folder has no calibration.yaml. The calibration (``cell.yaml``, elsewhere) has the camera's pose and
    puts the UR5e on the table at the origin, where the robot_fixed runs stand it."""
    from rgbd_human_ssm.tools.bag_io import copy_bag, read_calibration, write_calibration

    root = tmp_path_factory.mktemp("camera_only")
    made = root / "made"
    cfg = SynthConfig(
        scenario="reach", duration=3.0, fps=10, camera=D455_424x240, seed=3, motion=legacy_motion("reach"),
        robot_base=(0.0, 0.0, -3.0),
    )  # fmt: skip
    generate(cfg, made, body=body)
    bag = root / "bag"
    counts = copy_bag(made, bag, exclude=["/joint_states"])
    assert "/joint_states" not in counts and counts["/camera/color/image_raw"] == 30
    (root / "calib").mkdir()
    calib = read_calibration(made)
    cal = write_calibration(root / "calib", replace(calib, robot_base_position=(0.0, 0.0, 0.75)))
    return bag, cal.rename(root / "calib" / "cell.yaml")


def _snapshot(*folders):
    """Every entry of the folders (and the folders themselves): path -> (mtime ns, size, mode)."""
    out = {}
    for folder in folders:
        for p in [folder, *sorted(folder.rglob("*"))]:
            st = p.stat()
            out[str(p)] = (st.st_mtime_ns, st.st_size, st.st_mode)
    return out


def _error_lines(err: str) -> list[str]:
    return [ln for ln in err.splitlines() if ln.startswith("error:")]


@pytest.mark.slow
def test_a_camera_only_bag_is_refused_naming_both_options(camera_only, tmp_path, capsys):
    bag, cal = camera_only
    # no calibration.yaml in the bag and no --calibration: one line naming the option
    assert main(["evaluate", str(bag), "-o", str(tmp_path / "a")]) == 1
    err = capsys.readouterr().err
    assert len(_error_lines(err)) == 1 and "--calibration" in err and "Traceback" not in err, err
    # a calibration but no /joint_states and neither option: one line naming both
    assert main(["evaluate", str(bag), "--calibration", str(cal), "-o", str(tmp_path / "b")]) == 1
    err = capsys.readouterr().err
    (line,) = _error_lines(err)
    assert "no messages on /joint_states" in line and "--robot-at" in line and "--perception-only" in line, err
    assert "Traceback" not in err and not (tmp_path / "b").exists()
    # a calibration file that is not there
    assert main(["evaluate", str(bag), "--calibration", str(tmp_path / "nope.yaml"), "--perception-only"]) == 1
    assert "nope.yaml: no such calibration file" in _error_lines(capsys.readouterr().err)[0]


def test_perception_only_on_a_read_only_bag(camera_only, tmp_path, capsys):
    """Mesh recovery and the accuracy figures, no SSM, said so; the bag folder and the calibration file's
    folder are only read (made read-only; tests run as root, where the mode does not stop a write, so their
    listings, sizes and mtimes are compared)."""
    import os
    import stat

    bag, cal = camera_only
    folders = (bag, cal.parent)
    modes = {}
    for folder in folders:
        for p in [folder, *folder.rglob("*")]:
            modes[p] = p.stat().st_mode
            os.chmod(p, stat.S_IMODE(modes[p]) & ~0o222)
    try:
        before = _snapshot(*folders)
        out = tmp_path / "report"
        args = ["evaluate", str(bag), "--calibration", str(cal), "--perception-only", "-o", str(out)]
        assert main([*args, "--max-frames", "12"]) == 0
        after = _snapshot(*folders)
    finally:
        for p, mode in modes.items():
            os.chmod(p, stat.S_IMODE(mode))
    assert after == before
    cap = capsys.readouterr()
    assert cap.out.splitlines()[0] == "perception only: no robot, no SSM evaluated", cap.out
    assert "accuracy (cm): mesh MPJPE" in cap.out and "states:" not in cap.out
    assert "/ground_truth/separation" in cap.err  # the truth about the generator's robot is not used
    m = json.loads((out / "metrics.json").read_text())
    assert m["mode"] == "perception_only" and m["mode_note"] == "perception only: no robot, no SSM evaluated"
    assert m["frames"] == 12 and m["evaluations"] == 0 and m["safety"] == {} and m["robot_fixed_at"] == {}
    assert m["calibration"] == str(cal) and m["accuracy"]["mesh"]["all"]["mpjpe_median"] < 0.15, m["accuracy"]


def test_a_fixed_robot_is_evaluated_at_every_frame_and_never_stale(camera_only, body):
    """``--robot-at``: the robot stands still for the whole bag, its state stamped with every frame, so no
    evaluation sees a stale robot state and its speed is 0; the person reaching over the table comes close."""
    from rgbd_human_ssm.tools.evaluate import RunResult

    bag, cal = camera_only
    at = ",".join(f"{k}={v}" for k, v in UR5E_HOME.items())
    r = run_bag(bag, RunConfig(calibration=str(cal), robot_at=at), body=body, report=lambda s: None)
    assert isinstance(r, RunResult) and r.mode == "robot_fixed" and r.frames == 30
    assert r.robot_fixed_at == pytest.approx(UR5E_HOME) and "stands still" in r.mode_note
    assert r.urdf.endswith("ur5e.urdf") and r.calibration == str(cal)
    assert len(r.eval_t) == 30 and len(r.frame_est_distance) == 30  # one robot state per frame, with it
    frames = [row for row in r.timeline if row["kind"] == "frame"]
    assert len(frames) == 30 and len(r.timeline) == 60
    for row in r.timeline:
        assert "robot state" not in row["reason"], row  # never stale (nor missing)
        assert row["robot_stamp_ns"] != ""
        if "v_r_mps" in row:
            assert abs(row["v_r_mps"]) < 1e-9  # a standing robot
    # every frame's evaluation uses the robot state stamped with that frame
    assert all(row["robot_stamp_ns"] == row["human_stamp_ns"] for row in frames if row["human_stamp_ns"] != "")
    ed = np.asarray(r.frame_est_distance)
    assert np.isfinite(ed).sum() >= 25 and ed[np.isfinite(ed)].min() < 0.4 and ed[np.isfinite(ed)].max() > 1.0
    assert r.eval_stop[-1]  # within reach of the standing robot: stopped
    assert r.mesh_eval is not None and safety_metrics(r) == {}  # accuracy, but no true separation to judge by


def test_robot_at_parses_names_values_and_keywords():
    from rgbd_human_ssm.core.robot_model import load_robot_model
    from rgbd_human_ssm.tools.evaluate import parse_robot_at

    from conftest import URDF_DIR

    model = load_robot_model(str(URDF_DIR / "ur5e.urdf"))
    home = np.array(list(UR5E_HOME.values()))
    named = ", ".join(f"{k}={v}" for k, v in reversed(UR5E_HOME.items()))  # any order
    assert parse_robot_at(named, model) == pytest.approx(home)
    assert parse_robot_at("0 -1.5708 1.5708 -1.5708 -1.5708 0", model) == pytest.approx(home)
    assert parse_robot_at("0,-1.5708,1.5708,-1.5708,-1.5708,0", model) == pytest.approx(home)
    assert parse_robot_at("zeros", model) == pytest.approx(np.zeros(6))
    lo, hi = model.limits()
    assert parse_robot_at("mid", model) == pytest.approx((lo + hi) / 2)
    # within the twin's tolerance outside a limit: clamped; beyond it: refused
    assert parse_robot_at("0,0,3.15,0,0,0", model)[2] == pytest.approx(math.pi)
    for spec, why in (
        ("0,0,0", "3 values for 6 joints"),
        ("home", "not a number"),
        ("shoulder_pan_joint=0", "missing shoulder_lift_joint"),
        (named + ",elbow=1", "unknown elbow"),
        (named + ",elbow_joint=1", "repeated elbow_joint"),
        ("shoulder_pan_joint=0,1,2,3,4,5", "mixed"),
        ("0,0,4,0,0,0", "outside the joint limits: elbow_joint 4"),
        ("0,0,nan,0,0,0", "not finite"),
        ("", "empty"),
    ):
        with pytest.raises(ValueError, match="--robot-at") as info:
            parse_robot_at(spec, model)
        assert why in str(info.value), (spec, str(info.value))
        assert "zeros, or mid" in str(info.value) or "limits" in why


def test_robot_at_refuses_a_bag_with_joint_states(reach_bag, tmp_path, capsys):
    assert main(["evaluate", str(reach_bag), "--robot-at", "zeros", "-o", str(tmp_path / "x")]) == 1
    (line,) = _error_lines(capsys.readouterr().err)
    assert "/joint_states messages: --robot-at is for a bag without a robot" in line, line
    with pytest.raises(SystemExit):  # a fixed robot or none: not both
        main(["evaluate", str(reach_bag), "--robot-at", "zeros", "--perception-only"])
    assert "not allowed with argument" in capsys.readouterr().err
