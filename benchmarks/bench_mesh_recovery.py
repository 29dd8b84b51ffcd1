# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Per-frame cost of mesh recovery, stage by stage, on a generated scenario (or a given bag).

    python benchmarks/bench_mesh_recovery.py [--bag BAG] [--frames 150] [--results mesh_recovery]

Median and p95 per stage in ms, and each stage against the network (the baseline of the same run); the
budget is the network plus at most 15 ms, for a 30 FPS camera.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
from results import add_results_arguments, write_requested

from rgbd_human_ssm.core.mesh_recovery import MeshRecovery
from rgbd_human_ssm.core.pose_network import BlazePose
from rgbd_human_ssm.tools.bag_frames import load_frames
from rgbd_human_ssm.tools.bag_io import read_calibration

#: the stages in the order of the pipeline (``MeshEstimate.timings_ms``), then the sums
STAGES = ("network", "depth", "fit", "align", "hands", "beyond network", "total")
BUDGET_MS = 15.0  # beyond the network, for a 30 FPS camera


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--bag", default="", help="a bag with the camera contract and calibration.yaml")
    ap.add_argument("--frames", type=int, default=150)
    add_results_arguments(ap)
    args = ap.parse_args()
    bag = Path(args.bag) if args.bag else None
    if bag is None:
        from rgbd_human_ssm.simulation.synth import SynthConfig, generate, legacy_motion

        bag = Path(tempfile.mkdtemp()) / "walk"
        print(f"generating {bag} (walk_past, 640x480, 30 FPS, {args.frames / 30:.1f} s)")
        generate(SynthConfig(duration=args.frames / 30, motion=legacy_motion("walk_past")), bag)  # (the README's)
    calib = read_calibration(bag)
    assert calib is not None, "the bag needs a calibration.yaml"
    cam, frames = load_frames(bag, ["rgb", "depth"])
    net = BlazePose(tracking=True)
    mr = MeshRecovery(cam, calib.T_world_camera, net)
    stages: dict[str, list[float]] = {}
    for i, st in enumerate(sorted(frames)[: args.frames]):
        d = frames[st]
        if len(d) < 2:
            continue
        est = mr.process(d["rgb"], d["depth"], st)
        if i < 5 or est.status != "tracked":  # warm-up, and frames without a full fit
            continue
        for k, v in est.timings_ms.items():
            stages.setdefault(k, []).append(v)
        stages.setdefault("beyond network", []).append(est.timings_ms["total"] - est.timings_ms["network"])
    base = float(np.median(stages["network"]))
    print(f"mesh recovery per frame, {len(stages['total'])} tracked frames (ms)")
    print(f"  {'stage':<18} {'median':>8} {'p95':>8} {'vs network':>11}")
    figures = {}
    for k in STAGES:
        v = np.asarray(stages.get(k, [np.nan]))
        figures[k] = {"median_ms": float(np.median(v)), "p95_ms": float(np.percentile(v, 95)),
                      "vs_network": float(np.median(v) / base)}  # fmt: skip
        print(f"  {k:<18} {np.median(v):8.2f} {np.percentile(v, 95):8.2f} {np.median(v) / base:10.2f}x")
    over = figures["beyond network"]["median_ms"] - BUDGET_MS
    print(f"budget: network + 15 ms; the rest is {'over' if over > 0 else 'under'} it by {abs(over):.1f} ms (median)")
    write_requested(
        args,
        "mesh_recovery",
        {"bag": "generated walk_past, 640x480, 30 FPS" if not args.bag else bag.name, "frames": args.frames,
         "tracked_frames": len(stages["total"]), "stages": figures, "budget_ms": BUDGET_MS},
    )  # fmt: skip


#: the command that writes the results file (shown when the file does not say)
CMD = "python benchmarks/bench_mesh_recovery.py --results mesh_recovery"


def format_table(doc: dict[str, Any], provenance_line: str) -> str:
    """The README's stage table from ``results/mesh_recovery.json``."""
    res = doc["results"]
    names = {"network": "network (BlazePose, the baseline)", "depth": "depth sampling at the keypoints",
             "fit": "fit (lifting, IK, Anny forward)", "align": "alignment and surface correction",
             "hands": "the hand snap", "beyond network": f"**beyond the network** (budget {res['budget_ms']:g})",
             "total": "total"}  # fmt: skip
    lines = ["| stage | median / p95, ms | median ÷ the network's |", "|---|---|---|"]
    for k, v in res["stages"].items():
        lines.append(f"| {names.get(k, k)} | {v['median_ms']:.1f} / {v['p95_ms']:.1f} | {v['vs_network']:.2f} |")
    lines += [
        "",
        f"{res['tracked_frames']} tracked frames of {res['bag']} (the first five and frames without a full fit left "
        f"out). Measured {provenance_line} (`{doc.get('command') or CMD}`).",
    ]
    return "\n".join(lines)


if __name__ == "__main__":
    main()
