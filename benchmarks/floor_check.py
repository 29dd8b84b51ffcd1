# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""The floor-plane calibration check on generated bags: does it flag a wrong calibration and only that?

    python benchmarks/floor_check.py [--scenarios walk_past empty two_people] [--seeds 0 1 2] [--fps 10]
                                     [--duration S] [--results floor_check]

Per scenario and seed a bag is generated (``rgbd-ssm synth``, 640x480, the scenario's duration unless
``--duration``, at ``--fps``); the floor is fitted in its per-pixel median depth as ``rgbd-ssm
calibrate-floor`` does (:func:`median_background`, :func:`floor_from_background`) and checked
(:class:`FloorCheck`, default tolerances) against the true calibration and against wrong ones: the camera
10 cm too high and too low, tilted by 5 deg (pitch: about the camera's x axis; roll: about the horizontal
heading of its optical axis), and turned 10 deg in yaw with x, y moved 0.3 m (which a floor cannot see: it
must not be flagged). Reported: flags raised on the wrong calibrations, false flags (the true calibration and
the yaw one), the measured camera height's and tilt's errors against the truth, and the depth noise: the
RMS distance of one frame's floor points and of the median's from the true floor, and the check on a single
frame instead of the median (the margin the median buys). Also the floor from the first person's
ground-truth feet (:class:`FeetFloor`) where there is one. Takes ~3 minutes with the defaults here.
"""

from __future__ import annotations

import argparse
import math
import tempfile
import time
from pathlib import Path

import numpy as np
from results import add_results_arguments, write_requested
from scipy.spatial.transform import Rotation

from rgbd_human_ssm.core.body_model import AnnyBody
from rgbd_human_ssm.core.depth_scene import SOURCE_LEARNED, BackgroundModel
from rgbd_human_ssm.core.floor import FeetFloor, FloorCheck, Plane, floor_from_background, up_in_camera
from rgbd_human_ssm.simulation.synth import D455_640x480, SynthConfig, generate
from rgbd_human_ssm.tools.bag_frames import load_frames
from rgbd_human_ssm.tools.bag_io import read_calibration
from rgbd_human_ssm.tools.calibrate_floor import calibrate_floor, median_background


def rotated(T: np.ndarray, axis: np.ndarray, deg: float) -> np.ndarray:
    """T with the camera turned by ``deg`` about the world ``axis`` through its centre."""
    out = T.copy()
    out[:3, :3] = Rotation.from_rotvec(math.radians(deg) * axis / np.linalg.norm(axis)).as_matrix() @ T[:3, :3]
    return out


def variants(T: np.ndarray) -> dict[str, tuple[np.ndarray, bool]]:
    """name -> (the calibration checked, whether it should be flagged)."""
    up, down = T.copy(), T.copy()
    up[2, 3] += 0.10
    down[2, 3] -= 0.10
    heading = np.r_[T[:2, 2], 0.0]
    yaw = rotated(T, np.array([0.0, 0.0, 1.0]), 10.0)
    yaw[:2, 3] += 0.3
    return {
        "correct": (T, False),
        "height +10 cm": (up, True),
        "height -10 cm": (down, True),
        "pitch 5 deg": (rotated(T, T[:3, 0], 5.0), True),
        "roll 5 deg": (rotated(T, heading, 5.0), True),
        "yaw 10 deg, x y 0.3 m": (yaw, False),
    }


def angle(a: np.ndarray, b: np.ndarray) -> float:
    return math.degrees(math.acos(min(1.0, abs(float(a @ b)) / (np.linalg.norm(a) * np.linalg.norm(b)))))


def floor_noise(bg: BackgroundModel, frame_grid: np.ndarray, truth: Plane) -> tuple[float, float, int]:
    """RMS distance (m) from the true floor of the measured cells on it (the median within 10 cm of it, and
    measured in the frame): one frame's and the median's, and their count."""
    rays = bg.grid.rays_camera().reshape(-1, 3)
    med = truth.distance(rays * bg.depth.reshape(-1, 1))
    one = truth.distance(rays * frame_grid.reshape(-1, 1).astype(np.float64))
    on = (bg.source.reshape(-1) == SOURCE_LEARNED) & (np.abs(med) < 0.10) & np.isfinite(one)
    return float(np.sqrt(np.mean(one[on] ** 2))), float(np.sqrt(np.mean(med[on] ** 2))), int(on.sum())


def feet_floor(bag: Path, T: np.ndarray) -> dict | None:
    """The floor from person0's ground-truth feet (camera frame), or None without a person."""
    try:
        _, frames = load_frames(bag, ["keypoints"])
    except Exception:
        return None
    if not any("keypoints" in f for f in frames.values()):
        return None
    ff = FeetFloor(up_in_camera(T))
    for st in sorted(frames):
        k = frames[st].get("keypoints")
        if k is not None and len(k) == 23:
            ff.add(st * 1e-9, {0: (k - T[:3, 3]) @ T[:3, :3]})
    pl = ff.plane()
    if pl is None:
        return {"ready": False, "points": ff.points_added}
    r = FloorCheck().check(pl, T, source="feet")
    return {"ready": True, "points": ff.points_added, "height_error_m": -r.height_error, "tilt_deg": r.tilt}


def format_table(doc: dict, prov: str) -> str:
    """The README's table (``<!-- table:floor_check -->``): per calibration, the bags flagged, and the errors."""
    res = doc["results"]
    runs, summ = res["runs"], res["summary"]
    names = list(dict.fromkeys(k for r in runs for k in r["checks"]))
    rows = [
        "| calibration given to the check | should flag | flagged (bags) | reported height error, max abs | "
        "reported tilt, max |",
        "|---|---|---|---|---|",
    ]
    for n in names:
        cs = [r["checks"][n] for r in runs if n in r["checks"]]
        flagged = sum(bool(c["flagged"]) for c in cs)
        h = max(abs(c["reported_height_error_m"]) for c in cs)
        t = max(c["reported_tilt_deg"] for c in cs)
        rows.append(
            f"| {n} | {'yes' if cs[0]['should_flag'] else 'no'} | {flagged} of {len(cs)} | {100 * h:.1f} cm | "
            f"{t:.2f} deg |"
        )
    scen = ", ".join(dict.fromkeys(r["scenario"] for r in runs))
    seeds = ", ".join(str(s) for s in dict.fromkeys(r["seed"] for r in runs))
    rows += [
        "",
        f"{summ['bags']} generated bags ({scen}; seeds {seeds}): the floor in the depth background against the "
        f"true camera pose: camera height error at most {100 * summ['measured_height_error_max_abs_m']:.2f} cm, "
        f"tilt at most {summ['measured_tilt_error_max_deg']:.3f} deg; the floor points' depth noise "
        f"{100 * summ['floor_noise_one_frame_rms_m']:.1f} cm RMS in one frame; tolerances "
        f"{100 * summ['height_tolerance_m']:.0f} cm and {summ['tilt_tolerance_deg']:.0f} deg; `rgbd-ssm "
        f"calibrate-floor` {summ['calibrate_floor_s_median']:.1f} s a bag (median). The people's feet "
        f"(ground-truth keypoints) gave a floor in {summ['feet_ready']} bags with people, within "
        f"{100 * summ['feet_height_error_max_abs_m']:.1f} cm and {summ['feet_tilt_max_deg']:.2f} deg.",
        "",
        f"*{prov}*",
    ]
    return "\n".join(rows)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenarios", nargs="+", default=["walk_past", "empty", "two_people"])
    ap.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    ap.add_argument("--fps", type=float, default=10.0)
    ap.add_argument("--duration", type=float, default=None, help="s (default: the scenario's)")
    add_results_arguments(ap)
    args = ap.parse_args()

    check = FloorCheck()
    body = AnnyBody()
    runs = []
    t_all = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        for scenario in args.scenarios:
            for seed in args.seeds:
                cfg = SynthConfig(
                    scenario=scenario, seed=seed, fps=args.fps, duration=args.duration, camera=D455_640x480
                )
                bag = Path(tmp) / f"{scenario}_{seed}"
                t0 = time.perf_counter()
                generate(cfg, bag, body=body)
                gen_s = time.perf_counter() - t0
                calib = read_calibration(bag)
                assert calib is not None
                T = calib.T_world_camera
                truth = Plane(np.array([0.0, 0.0, 1.0]), 0.0).transformed(np.linalg.inv(T)).oriented(np.zeros(3))
                t0 = time.perf_counter()
                tool = calibrate_floor(bag)  # the command's own path, on the true calibration
                tool_s = time.perf_counter() - t0
                bg = median_background(bag, T)
                cam, frames = load_frames(bag, ["depth"])
                first = bg.grid.sample(frames[min(frames)]["depth"])
                single = BackgroundModel.learn([first], cam, T, bg.decimation)
                noise_one, noise_med, n_floor = floor_noise(bg, first, truth)
                run = {
                    "scenario": scenario,
                    "seed": seed,
                    "frames": bg.frames,
                    "camera_height_m": float(T[2, 3]),
                    "generate_s": round(gen_s, 2),
                    "calibrate_floor_s": round(tool_s, 3),
                    "floor_cells": n_floor,
                    "floor_noise_one_frame_rms_m": noise_one,
                    "floor_noise_median_rms_m": noise_med,
                    "checks": {},
                }
                for name, (Tv, should) in variants(T).items():
                    plane = floor_from_background(bg, Tv)
                    r = check.check(plane, Tv)
                    run["checks"][name] = {
                        "should_flag": should,
                        "flagged": r.flagged,
                        "reported_height_error_m": r.height_error,
                        "reported_tilt_deg": r.tilt,
                        "measured_height_error_m": r.measured_height - float(T[2, 3]),  # vs the truth
                        "measured_tilt_deg": angle(r.plane.normal, truth.normal),
                    }
                r1 = check.check(floor_from_background(single, T), T)
                run["single_frame"] = {
                    "flagged": r1.flagged,
                    "measured_height_error_m": r1.measured_height - float(T[2, 3]),
                    "measured_tilt_deg": angle(r1.plane.normal, truth.normal),
                }
                run["tool"] = {"flagged": tool.result.flagged, "measured_height_m": tool.result.measured_height}
                run["feet"] = feet_floor(bag, T)
                runs.append(run)
                c = run["checks"]["correct"]
                print(
                    f"{scenario:<11} seed {seed}: {bg.frames} frames; height error "
                    f"{c['measured_height_error_m'] * 100:+.2f} cm, tilt {c['measured_tilt_deg']:.3f} deg; flags "
                    + ", ".join(f"{k}: {int(v['flagged'])}" for k, v in run["checks"].items())
                    + f"; floor noise one frame {noise_one * 100:.2f} cm, median {noise_med * 100:.2f} cm; "
                    f"single frame {run['single_frame']['measured_height_error_m'] * 100:+.2f} cm "
                    f"{run['single_frame']['measured_tilt_deg']:.3f} deg; tool {tool_s:.2f} s"
                )

    checks = [c for r in runs for c in r["checks"].values()]
    wrong = [c for c in checks if c["should_flag"]]
    right = [c for c in checks if not c["should_flag"]]
    meas_h = np.array([r["checks"]["correct"]["measured_height_error_m"] for r in runs])
    meas_t = np.array([c["measured_tilt_deg"] for c in checks])
    meas_h_all = np.array([c["measured_height_error_m"] for c in checks])
    one_h = np.array([r["single_frame"]["measured_height_error_m"] for r in runs])
    one_t = np.array([r["single_frame"]["measured_tilt_deg"] for r in runs])

    def rep_err(kind: str, key: str, target: float) -> float:
        return float(max(abs(abs(r["checks"][kind][key]) - target) for r in runs))

    summary = {
        "bags": len(runs),
        "flags_raised": sum(c["flagged"] for c in wrong),
        "flags_expected": len(wrong),
        "false_flags": sum(c["flagged"] for c in right),
        "unflagged_checks": len(right),
        "height_tolerance_m": check.height_tolerance,
        "tilt_tolerance_deg": check.tilt_tolerance,
        "measured_height_error_max_abs_m": float(np.max(np.abs(meas_h_all))),
        "measured_height_error_correct_mean_m": float(np.mean(meas_h)),
        "measured_tilt_error_max_deg": float(np.max(meas_t)),
        "reported_height_error_off_max_m": max(
            rep_err("height +10 cm", "reported_height_error_m", 0.10),
            rep_err("height -10 cm", "reported_height_error_m", 0.10),
        ),
        "reported_tilt_off_max_deg": max(
            rep_err("pitch 5 deg", "reported_tilt_deg", 5.0), rep_err("roll 5 deg", "reported_tilt_deg", 5.0)
        ),
        "floor_noise_one_frame_rms_m": float(np.mean([r["floor_noise_one_frame_rms_m"] for r in runs])),
        "floor_noise_median_rms_m": float(np.mean([r["floor_noise_median_rms_m"] for r in runs])),
        "single_frame_height_error_max_abs_m": float(np.max(np.abs(one_h))),
        "single_frame_tilt_error_max_deg": float(np.max(one_t)),
        "single_frame_false_flags": sum(r["single_frame"]["flagged"] for r in runs),
        "calibrate_floor_s_median": float(np.median([r["calibrate_floor_s"] for r in runs])),
        "total_s": round(time.perf_counter() - t_all, 1),
    }
    feet = [r["feet"] for r in runs if r["feet"] and r["feet"]["ready"]]
    if feet:
        summary["feet_height_error_max_abs_m"] = float(max(abs(f["height_error_m"]) for f in feet))
        summary["feet_tilt_max_deg"] = float(max(f["tilt_deg"] for f in feet))
    summary["feet_ready"] = f"{len(feet)} of {sum(r['feet'] is not None for r in runs)}"
    print()
    for k, v in summary.items():
        print(f"  {k:<40} {v:.4g}" if isinstance(v, float) else f"  {k:<40} {v}")
    write_requested(args, "floor_check", {"summary": summary, "runs": runs})


if __name__ == "__main__":
    main()
