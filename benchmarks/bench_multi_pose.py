# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Per-frame cost of the multi-person BlazePose (``BlazePoseMulti``) with 1, 2 and 3 people in view, its
detector on the whole image and on tiles, against mediapipe's single-person ``solutions.pose`` (``BlazePose``)
on the same frames in the same run.

    python benchmarks/bench_multi_pose.py [--frames 5] [--repeats 20] [--threads 1] [--resolution 640x480]
        [--tiles tiles] [--results multi_pose]

Frames are rendered in-process at ``--resolution`` (640x480, the D455 colour stream, or 424x240, the mesh
pipeline's): 1 person from ``walk_past`` (waiting in view), 2 from ``two_people`` (both standing in full view),
3 from the same ``two_people`` frames with ``person1``'s rendered pixels copied 140 px (at 640 px wide) to the
left. The detector's threshold is 0.2 (:data:`MIN_DETECTION`). Each frame is run ``repeats`` times without
tracking (the detector and one landmark pass per person every time), after a warm-up, the people counts, the
two detector settings and the baselines round robin: ``detector_tiles="full"`` (mediapipe's input: the whole
image letterboxed, one detector pass; the figures under ``people``) and ``--tiles`` (default ``"tiles"``:
squares of the image height, 2 at 424x240 and 640x480; the figures under ``tiled``). Without tracking every
frame runs every tile; in the pipeline (tracking, ``detector_cycle``) one tile a frame runs while someone is
tracked, so the detector costs what the whole image's does there, and the tiled figures here bound it. Median
and p95 in ms: the detector (all its regions), each landmark pass, the total, the cost of each extra person (the
median total's difference to the set with one person fewer), and the baseline, mediapipe's ``BlazePose``, in
static mode (the detector and the landmarks every frame, as here) and in tracking mode (the landmarks alone on
a repeated frame; smoothing included).
"""

from __future__ import annotations

import argparse
import time
from typing import Any

import numpy as np
from results import add_results_arguments, write_requested

from rgbd_human_ssm.core.body_model import AnnyBody
from rgbd_human_ssm.core.multi_pose import BlazePoseMulti, detector_regions
from rgbd_human_ssm.core.pose_network import BlazePose
from rgbd_human_ssm.simulation.synth import LABEL_PERSON1, RESOLUTIONS, SynthConfig, _FrameRenderer

SHIFT_PX = -140  # the copied person1 of the 3-person frames: onto the free floor right of the robot's table
#: the detector's threshold here: the graph's own 0.2 (mediapipe's pbtxt; the solution passes 0.5), as at 0.5
#: the detector misses the copied person (~60 px tall in its 224 px input) in most frames
MIN_DETECTION = 0.2


def frames(n: int, resolution: str = "640x480") -> dict[int, list[np.ndarray]]:
    """``n`` rendered RGB frames (H, W, 3) with 1, 2 and 3 people."""
    body = AnnyBody(threads=1)
    cam = RESOLUTIONS[resolution]
    shift = round(SHIFT_PX * cam.width / 640)
    one = _FrameRenderer(SynthConfig(scenario="walk_past", camera=cam, seed=0), body)
    two = _FrameRenderer(SynthConfig(scenario="two_people", camera=cam, seed=0), body)
    out: dict[int, list[np.ndarray]] = {1: [], 2: [], 3: []}
    for t in np.linspace(0.2, 2.2, n):
        out[1].append(one.render(float(t))[0].color)
        res = two.render(float(t))[0]
        out[2].append(res.color)
        three = res.color.copy()
        ys, xs = np.nonzero(res.label == LABEL_PERSON1)
        keep = (xs + shift >= 0) & (xs + shift < three.shape[1])
        three[ys[keep], xs[keep] + shift] = res.color[ys[keep], xs[keep]]
        out[3].append(three)
    return out


def stats(v: list[float]) -> dict[str, float]:
    a = np.asarray(v, float)
    if a.size == 0:  # (no landmark pass: nobody found)
        return {"median_ms": float("nan"), "p95_ms": float("nan"), "n": 0}
    return {"median_ms": float(np.median(a)), "p95_ms": float(np.percentile(a, 95)), "n": int(a.size)}


class Samples:
    """The timings of one people count."""

    def __init__(self) -> None:
        self.det: list[float] = []
        self.total: list[float] = []
        self.found: list[int] = []
        self.passes: dict[int, list[float]] = {}
        self.static: list[float] = []
        self.track: list[float] = []

    def multi(self, net: BlazePoseMulti, img: np.ndarray) -> None:
        people = net.detect_all(img)
        tm = net.timings_ms
        self.det.append(tm["detector"])
        self.total.append(tm["total"])
        self.found.append(len(people))
        for k, ms in enumerate(tm["landmarks"]):
            self.passes.setdefault(k, []).append(ms)

    @staticmethod
    def single(net: BlazePose, img: np.ndarray, into: list[float]) -> None:
        t = time.perf_counter()
        net.detect(img)
        into.append((time.perf_counter() - t) * 1e3)

    def figures(self) -> dict[str, Any]:
        return {
            "found_median": float(np.median(self.found)),
            "found_min": int(min(self.found)),
            "detector": stats(self.det),
            "landmark_pass": {f"pass{k}": stats(v) for k, v in sorted(self.passes.items())},
            "landmarks_all": stats([x for v in self.passes.values() for x in v]),
            "total": stats(self.total),
            "baseline_static": stats(self.static),
            "baseline_tracking": stats(self.track),
        }


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--frames", type=int, default=5, help="rendered frames per people count")
    ap.add_argument("--repeats", type=int, default=20, help="runs of each frame")
    ap.add_argument("--threads", type=int, default=1, help="TFLite threads of BlazePoseMulti")
    ap.add_argument("--resolution", default="640x480", choices=sorted(RESOLUTIONS))
    ap.add_argument("--tiles", default="tiles", help="detector_tiles of the tiled setting (see BlazePoseMulti)")
    add_results_arguments(ap)
    args = ap.parse_args()
    print(f"rendering {args.frames} frames each with 1, 2 and 3 people ({args.resolution})")
    sets = frames(args.frames, args.resolution)
    w, h = RESOLUTIONS[args.resolution].width, RESOLUTIONS[args.resolution].height
    samples = {n: Samples() for n in sets}
    tiled_samples = {n: Samples() for n in sets}
    multi = BlazePoseMulti(
        tracking=False, min_detection_confidence=MIN_DETECTION, threads=args.threads, detector_tiles="full"
    )
    tiled = BlazePoseMulti(
        tracking=False, min_detection_confidence=MIN_DETECTION, threads=args.threads, detector_tiles=args.tiles
    )
    regions = detector_regions(w, h, args.tiles, tiled.tile_overlap).tolist()
    static = BlazePose(tracking=False)
    tracking = {n: BlazePose(tracking=True) for n in sets}  # one each: a track stays on its own frames
    print(f"timing: {args.frames} frames x {args.repeats} runs per people count, interleaved")
    print(f"  tiled detector ({args.tiles}): {len(regions)} regions {regions}")
    for f in range(args.frames):
        for n in sets:  # warm-up on the frame
            multi.detect_all(sets[n][f])
            tiled.detect_all(sets[n][f])
            static.detect(sets[n][f])
            tracking[n].detect(sets[n][f])
        for _ in range(args.repeats):
            for n, s in samples.items():  # round robin, so that the load of the machine falls on all alike
                img = sets[n][f]
                s.multi(multi, img)
                tiled_samples[n].multi(tiled, img)
                s.single(static, img, s.static)
                s.single(tracking[n], img, s.track)
    multi.close()
    tiled.close()
    static.close()
    for net in tracking.values():
        net.close()
    res: dict[str, Any] = {
        "frames": args.frames,
        "repeats": args.repeats,
        "threads": args.threads,
        "image": args.resolution,
        "min_detection_confidence": MIN_DETECTION,
        "people": {str(n): s.figures() for n, s in samples.items()},
        "tiled": {
            "detector_tiles": args.tiles,
            "regions": regions,
            "people": {str(n): {k: v for k, v in s.figures().items() if not k.startswith("baseline")}
                       for n, s in tiled_samples.items()},
        },
    }  # fmt: skip
    totals = {n: res["people"][str(n)]["total"]["median_ms"] for n in sets}
    res["extra_person_ms"] = {f"{n - 1}->{n}": totals[n] - totals[n - 1] for n in sets if n > 1}

    print(f"per frame, ms (median / p95), {args.frames} frames x {args.repeats} runs, threads={args.threads}")
    print(f"  {'people':<8}{'detector':<12}{'found':>6}{'detector':>16}{'landmark pass':>16}{'total':>16}"
          f"{'BlazePose static':>19}{'BlazePose track':>18}")  # fmt: skip
    for n in sets:
        for label, r in (("full", res["people"][str(n)]), (args.tiles, res["tiled"]["people"][str(n)])):
            la = r["landmarks_all"]
            base = ""
            if "baseline_static" in r:
                bs, bt = r["baseline_static"], r["baseline_tracking"]
                base = f"{bs['median_ms']:>12.1f} / {bs['p95_ms']:<5.1f}{bt['median_ms']:>11.1f} / {bt['p95_ms']:<5.1f}"
            print(
                f"  {n:<8}{label:<12}{r['found_min']:>3}-{r['found_median']:<2.0f}"
                f"{r['detector']['median_ms']:>9.1f} / {r['detector']['p95_ms']:<5.1f}"
                f"{la['median_ms']:>9.1f} / {la['p95_ms']:<5.1f}"
                f"{r['total']['median_ms']:>9.1f} / {r['total']['p95_ms']:<5.1f}" + base
            )
    for k, v in res["extra_person_ms"].items():
        print(f"  extra person {k}: {v:+.1f} ms (median total, whole-image detector)")
    for n in sets:
        per = res["people"][str(n)]["landmark_pass"]
        print(
            f"  {n} people, each pass: "
            + ", ".join(f"{k} {v['median_ms']:.1f} / {v['p95_ms']:.1f}" for k, v in per.items())
        )
    write_requested(args, "multi_pose", res)


if __name__ == "__main__":
    main()
