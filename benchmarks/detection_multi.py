# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Who the multi-person BlazePose (``BlazePoseMulti``) finds, frame by frame, for several detector settings.

For each generated bag (``rgbd-ssm synth``: scenario, seed, resolution), the frames run in order through one
``BlazePoseMulti`` per setting (``max_people`` 4, tracking on: as the mesh_recovery node runs it), the settings
interleaved frame by frame so that the machine's load falls on all alike. A setting is
``MODE[/cycle]@THRESHOLD``: ``detector_tiles`` (``full``: the whole image letterboxed, mediapipe's; ``tiles``;
``full+tiles``; ``auto``), ``detector_cycle`` (``/cycle``: one region a frame while someone is tracked; without
it every region every frame) and ``min_detection_confidence``. The figures, per bag and setting:

* per true person, over the frames it is in view (``/ground_truth/entities/separation``: ``in_view_fraction``
  >= 0.9 and ``visible_fraction`` >= 0.5): the fraction with a detection on it (one-to-one Hungarian matching
  of the detections to the people on the median image distance of the 17 COCO body keypoints, the truth
  projected with the bag's calibration, gated at ``--gate`` px, 15) and the seconds from its first such frame to
  its first detection;
* false detections per frame: detections farther than the gate from every person (in view or not), of them
  those on nobody (farther than 3 gates: not a poor fit of a person), and duplicates (near a person matched to
  another detection);
* the cost per frame (ms, median and p95): the detector (all its regions) and the total (detector, landmark
  passes, merging), and the detector's regions per frame.

    python benchmarks/detection_multi.py [--scenarios two_people crossing three_people side_by_side]
        [--seeds 0 1 2] [--resolution 424x240] [--settings full@0.5 tiles@0.5 tiles/cycle@0.5 ...]
        [--work out/detection_multi] [--results detection_multi]

Bags missing from ``--work`` are generated there (``SCENARIO_sSEED_WIDTH``, e.g. ``two_people_s0_424``, 15 FPS)
and kept for reuse.
"""

from __future__ import annotations

import argparse
import math
import shutil
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import repo_root  # noqa: F401  (the repository on sys.path)
from multi_person import truth_people
from results import add_results_arguments, write_requested
from scipy.optimize import linear_sum_assignment
from timing import summary

SCENARIOS = ("two_people", "crossing", "three_people", "side_by_side")
SETTINGS = ("full@0.5", "full+tiles@0.5", "tiles@0.5", "tiles@0.4", "tiles@0.3", "tiles/cycle@0.5")
IN_VIEW, VISIBLE = 0.9, 0.5
#: a false detection farther than this many gates from every person is on nobody (not a poor fit of one)
FAR = 3.0
N_BODY = 17  # the COCO body keypoints (nose .. ankles), the same names in BlazePose's landmarks


def parse_setting(s: str) -> tuple[str, bool, float]:
    """``MODE[/cycle]@THRESHOLD`` -> (detector_tiles, detector_cycle, min_detection_confidence)."""
    mode, _, thr = s.partition("@")
    mode, _, cycle = mode.partition("/")
    return mode, cycle == "cycle", float(thr or 0.5)


def bag_for(scenario: str, seed: int, resolution: str, work: Path, fps: float, body: Any) -> Path:
    from rgbd_human_ssm.simulation.synth import RESOLUTIONS, SynthConfig, generate

    bag = work / f"{scenario}_s{seed}_{resolution.split('x')[0]}"
    if (bag / "metadata.yaml").is_file():
        return bag
    if bag.exists():
        shutil.rmtree(bag)
    generate(SynthConfig(scenario=scenario, seed=seed, fps=fps, camera=RESOLUTIONS[resolution]), bag, body=body)
    return bag


def body_indices() -> tuple[list[int], list[int]]:
    """The 17 COCO body keypoints' rows in the truth (``COCO_KEYPOINTS``) and in BlazePose's landmarks."""
    from rgbd_human_ssm.core.contracts import COCO_KEYPOINTS
    from rgbd_human_ssm.core.pose_network import BLAZEPOSE_LANDMARKS

    names = COCO_KEYPOINTS[:N_BODY]
    return list(range(N_BODY)), [BLAZEPOSE_LANDMARKS.index(n) for n in names]


class Tally:
    """One setting's figures on one bag."""

    def __init__(self, names: list[str], gate: float) -> None:
        self.gate = gate
        self.in_view = dict.fromkeys(names, 0)
        self.found = dict.fromkeys(names, 0)
        self.first_eligible: dict[str, float] = {}
        self.first_found: dict[str, float] = {}
        self.errors: dict[str, list[float]] = {n: [] for n in names}
        self.false = 0
        self.false_px: list[float] = []  # each false detection's median distance to the nearest person
        self.duplicates = 0
        self.frames = 0
        self.det_ms: list[float] = []
        self.total_ms: list[float] = []
        self.regions: list[int] = []
        self.found_count: list[int] = []

    def figures(self) -> dict[str, Any]:
        people = {}
        for n in self.in_view:
            t0, t1 = self.first_eligible.get(n), self.first_found.get(n)
            people[n] = {
                "frames_in_view": self.in_view[n],
                "detected_fraction": self.found[n] / self.in_view[n] if self.in_view[n] else math.nan,
                "first_detection_s": (t1 - t0) if t0 is not None and t1 is not None else math.nan,
                "median_error_px": float(np.median(self.errors[n])) if self.errors[n] else math.nan,
            }
        return {
            "frames": self.frames,
            "people": people,
            "false_per_frame": self.false / max(self.frames, 1),
            "false_total": self.false,
            "false_off_people_per_frame": sum(d > FAR * self.gate for d in self.false_px) / max(self.frames, 1),
            "duplicates_per_frame": self.duplicates / max(self.frames, 1),
            "detector_ms": summary(np.asarray(self.det_ms) * 1e-3),
            "total_ms": summary(np.asarray(self.total_ms) * 1e-3),
            "regions_per_frame": float(np.median(self.regions)) if self.regions else 0.0,
        }


def score_frame(
    tally: Tally, t_s: float, people: dict[str, tuple[np.ndarray | None, float, float]], est: list[np.ndarray],
    project: Any, gate: float,
) -> None:  # fmt: skip
    """Match one frame's detections ``est`` ((17, 2) px each) to the people's truth and count."""
    names = [n for n, (kp, _, _) in people.items() if kp is not None]
    truth = {n: project(people[n][0]) for n in names}
    cost = np.full((len(names), len(est)), np.inf)
    for a, n in enumerate(names):
        uv = truth[n]
        for b, e in enumerate(est):
            d = np.linalg.norm(e - uv, axis=1)
            d = d[np.isfinite(d)]
            if len(d) >= 6:
                cost[a, b] = float(np.median(d))
    matched: dict[str, float] = {}
    used: set[int] = set()
    if cost.size:
        rows, cols = linear_sum_assignment(np.where(np.isfinite(cost), cost, 1e9))
        for a, b in zip(rows, cols, strict=True):
            if cost[a, b] < gate:
                matched[names[a]] = float(cost[a, b])
                used.add(int(b))
    for b in range(len(est)):
        if b in used:
            continue
        if cost.size and np.nanmin(np.where(np.isfinite(cost[:, b]), cost[:, b], np.inf)) < gate:
            tally.duplicates += 1
        else:
            tally.false += 1
            col = cost[:, b] if cost.size else np.zeros(0)
            tally.false_px.append(float(col[np.isfinite(col)].min()) if np.isfinite(col).any() else math.inf)
    tally.frames += 1
    tally.found_count.append(len(est))
    for n, (_, vf, iv) in people.items():
        if iv >= IN_VIEW and vf >= VISIBLE:
            tally.in_view[n] += 1
            tally.first_eligible.setdefault(n, t_s)
            if n in matched:
                tally.found[n] += 1
                tally.errors[n].append(matched[n])
                tally.first_found.setdefault(n, t_s)


def run_bag(bag: Path, settings: list[str], gate: float, threads: int) -> dict[str, dict[str, Any]]:
    from rgbd_human_ssm.core.multi_pose import BlazePoseMulti
    from rgbd_human_ssm.tools.bag_frames import load_frames
    from rgbd_human_ssm.tools.bag_io import read_calibration

    cam, frames = load_frames(bag, ["rgb"])
    calib = read_calibration(bag)
    if calib is None:
        raise SystemExit(f"{bag}: no calibration.yaml")
    T = calib.T_world_camera
    names, truth = truth_people(bag)
    rows_truth, rows_bp = body_indices()

    def project(kp_world: np.ndarray) -> np.ndarray:
        kc = (kp_world[rows_truth] - T[:3, 3]) @ T[:3, :3]
        uv = cam.project(kc)
        uv[kc[:, 2] <= 0.05] = np.nan
        return uv

    nets = {}
    for s in settings:
        mode, cycle, thr = parse_setting(s)
        nets[s] = BlazePoseMulti(
            max_people=4,
            tracking=True,
            min_detection_confidence=thr,
            detector_tiles=mode,
            detector_cycle=cycle,
            threads=threads,
        )
    tallies = {s: Tally(names, gate) for s in settings}
    stamps = sorted(st for st, f in frames.items() if "rgb" in f)
    t_first = stamps[0]
    for st in stamps:
        rgb = frames[st]["rgb"]
        people = truth.get(st, {})
        for s, net in nets.items():
            found = net.detect_all(rgb)
            tm = net.timings_ms
            ta = tallies[s]
            ta.det_ms.append(tm["detector"])
            ta.total_ms.append(tm["total"])
            ta.regions.append(tm.get("regions", 1))
            score_frame(ta, (st - t_first) * 1e-9, people, [d.keypoints_2d[rows_bp] for d in found], project, gate)
    for net in nets.values():
        net.close()
    return {s: t.figures() for s, t in tallies.items()}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scenarios", nargs="+", default=list(SCENARIOS))
    ap.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    ap.add_argument("--resolution", default="424x240", choices=("424x240", "640x480"))
    ap.add_argument("--fps", type=float, default=15.0)
    ap.add_argument("--settings", nargs="+", default=list(SETTINGS), help="MODE@THRESHOLD (detector_tiles@score)")
    ap.add_argument("--gate", type=float, default=15.0, help="px, median keypoint distance of a detection")
    ap.add_argument("--threads", type=int, default=1, help="TFLite threads")
    ap.add_argument("--work", default="out/detection_multi", help="folder of the bags (generated when missing)")
    add_results_arguments(ap)
    args = ap.parse_args(argv)
    work = Path(args.work)
    work.mkdir(parents=True, exist_ok=True)
    body = None
    runs: list[dict[str, Any]] = []
    for name in args.scenarios:
        for seed in args.seeds:
            bag = work / f"{name}_s{seed}_{args.resolution.split('x')[0]}"
            if not (bag / "metadata.yaml").is_file():
                from rgbd_human_ssm.core.body_model import AnnyBody

                body = body or AnnyBody()
                bag = bag_for(name, seed, args.resolution, work, args.fps, body)
            t0 = time.monotonic()
            figs = run_bag(bag, args.settings, args.gate, args.threads)
            for s, f in figs.items():
                runs.append({"scenario": name, "seed": seed, "resolution": args.resolution, "setting": s, **f})
                ppl = ", ".join(
                    f"{n} {100 * p['detected_fraction']:.0f} % (first {p['first_detection_s']:.1f} s)"
                    for n, p in f["people"].items()
                )
                print(
                    f"{name} s{seed} {s:<15} {ppl}; false {f['false_per_frame']:.3f}/frame "
                    f"(off people {f['false_off_people_per_frame']:.3f}, dup {f['duplicates_per_frame']:.3f}); "
                    f"detector {f['detector_ms']['median_ms']:.1f} / "
                    f"{f['detector_ms']['p95_ms']:.1f} ms, total {f['total_ms']['median_ms']:.1f} / "
                    f"{f['total_ms']['p95_ms']:.1f} ms",
                    flush=True,
                )
            print(f"  [{time.monotonic() - t0:.0f} s]", flush=True)
            write_requested(args, "detection_multi", {"gate_px": args.gate, "settings": args.settings, "runs": runs})
    return 0


if __name__ == "__main__":
    sys.exit(main())
