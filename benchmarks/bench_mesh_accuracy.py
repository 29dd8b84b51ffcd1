# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Mesh recovery against the skeleton baseline on a generated walk with ground truth, for the README's
accuracy table: the errors ``rgbd-ssm evaluate-mesh`` reports, with and without the hand snap.

    python benchmarks/bench_mesh_accuracy.py [--duration 10] [--seed 0] [--results mesh_accuracy]

It renders ``rgbd-ssm synth --scenario walk_past --duration 10`` (640x480 at 30 FPS, the D455 noise model,
seed 0) into a temporary bag, then runs ``evaluate-mesh``'s evaluation on it twice: the shipped
``MeshRecoveryConfig`` and the same with ``snap_hands`` off. Both methods (mesh and skeleton) see the same
BlazePose result per frame. Printed: ``evaluate-mesh``'s summary of the shipped run; with ``--results NAME``
both runs' figures (``tools/mesh_report.mesh_metrics`` without the per-joint tables) go to
``benchmarks/results/NAME.json`` with the machine, date and commit.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
import repo_root  # noqa: F401  (the repository root on sys.path: ssm_testkit)
from results import add_results_arguments, write_requested
from timing import cm, pct


def _summary(metrics: dict[str, Any]) -> dict[str, Any]:
    """``mesh_metrics`` without its per-joint tables (the README does not show them)."""
    return {
        k: ({kk: vv for kk, vv in v.items() if kk != "per_joint"} if isinstance(v, dict) else v)
        for k, v in metrics.items()
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=10.0, help="s of the walk past the robot")
    ap.add_argument("--seed", type=int, default=0)
    add_results_arguments(ap)
    args = ap.parse_args(argv)

    from rgbd_human_ssm.core.body_model import AnnyBody
    from rgbd_human_ssm.core.mesh_recovery import MeshRecoveryConfig
    from rgbd_human_ssm.simulation.synth import SynthConfig, generate
    from rgbd_human_ssm.tools.evaluate_mesh import evaluate_bag
    from rgbd_human_ssm.tools.mesh_report import format_summary, mesh_metrics
    from rgbd_human_ssm.tools.progress import ProgressBar
    from ssm_testkit.detection_check import check_bag

    body = AnnyBody()
    cfg = SynthConfig(scenario="walk_past", duration=args.duration, seed=args.seed)
    runs: dict[str, Any] = {}
    with tempfile.TemporaryDirectory(prefix="bench-mesh-accuracy-") as tmp:
        bag = Path(tmp) / "walk"
        t0 = time.monotonic()
        stats = generate(cfg, bag, progress=ProgressBar("synth"), body=body)
        synth_s = time.monotonic() - t0
        det = check_bag(bag, progress=ProgressBar("detect-check"))
        err = np.asarray(det.errors_px) if det.errors_px else np.array([np.nan])
        detection = {
            "frames": det.frames,
            "eligible": det.eligible,
            "found": det.found,
            "detected_any": det.detected_any,
            "limb_error_px_median": float(np.median(err)),
            "limb_error_px_p95": float(np.percentile(err, 95)),
            "network_ms_median": float(np.median(det.ms)) if det.ms else math.nan,
        }
        print(
            f"pose network: found in {det.found} of {det.eligible} frames with the person in view and at least half "
            f"visible; 2D limb error median {detection['limb_error_px_median']:.1f} px"
        )
        for name, mcfg in (
            ("shipped", MeshRecoveryConfig()),
            ("no_hand_snap", dataclasses.replace(MeshRecoveryConfig(), snap_hands=False)),
        ):
            t0 = time.monotonic()
            ev = evaluate_bag(bag, body=body, config=mcfg, progress=ProgressBar(f"evaluate-mesh ({name})"))
            metrics = mesh_metrics(ev)
            runs[name] = {**_summary(metrics), "wall_s": time.monotonic() - t0}
            if name == "shipped":
                print(format_summary(metrics))
    print(
        f"no hand snap: mesh MPJPE median {100 * runs['no_hand_snap']['mesh']['all']['mpjpe_median']:.1f} cm, "
        f"hands {100 * runs['no_hand_snap']['mesh']['all']['hands_median']:.1f} cm"
    )
    write_requested(
        args,
        "mesh_accuracy",
        {
            "scenario": cfg.scenario,
            "duration_s": args.duration,
            "seed": args.seed,
            "fps": cfg.fps,
            "resolution": f"{cfg.camera.width}x{cfg.camera.height}",
            "synth": {
                "frames": stats.frames,
                "wall_s": synth_s,
                "render_ms_median": float(np.median(stats.render_ms)) if stats.render_ms else math.nan,
                "bag_bytes": stats.bag_bytes,
            },
            "runs": runs,
            "detection": detection,
        },
    )
    return 0


#: the command that writes the results file (shown when the file does not say)
CMD = "python benchmarks/bench_mesh_accuracy.py --results mesh_accuracy"


def format_table(doc: dict[str, Any], provenance_line: str) -> str:
    """The README's accuracy table from ``results/mesh_accuracy.json``: mesh vs skeleton, and the mesh without
    the hand snap in brackets; the targets are issue C's."""
    res = doc["results"]
    on, off = res["runs"]["shipped"], res["runs"]["no_hand_snap"]
    m, s, m0 = on["mesh"]["all"], on["skeleton"]["all"], off["mesh"]["all"]
    mo, so = on["mesh"].get("occluded") or {}, on["skeleton"].get("occluded") or {}

    def pair(d: dict[str, Any], key: str) -> str:
        return f"{cm(d.get(key + '_median'))} / {cm(d.get(key + '_p95'))}"

    rows = [
        ("MPJPE median / p95 (17 body joints)", f"**{pair(m, 'mpjpe')}** ({pair(m0, 'mpjpe')} without the hand snap)",
         pair(s, "mpjpe"), "5 / 10"),
        ("hands (wrists) median / p95", f"{pair(m, 'hands')} ({pair(m0, 'hands')} without)", pair(s, "hands"),
         "beat the skeleton"),
        ("feet (ankles) median / p95", pair(m, "feet"), pair(s, "feet"), ""),
        ("pelvis median / p95", pair(m, "pelvis"), f"{pair(s, 'pelvis')} (hips on the surface)", "3"),
        ("V2V median / p95", f"{pair(m, 'v2v')} ({pair(m0, 'v2v')} without)", "–", ""),
        ("partly occluded frames: MPJPE median / p95", pair(mo, "mpjpe"), pair(so, "mpjpe"), "p95 15"),
        ("joints estimated", pct(m.get("joint_coverage")), pct(s.get("joint_coverage")), ""),
    ]  # fmt: skip
    lines = ["| | mesh | skeleton | target (mesh) |", "|---|---|---|---|"]
    lines += [f"| {a} | {b} | {c} | {d} |" for a, b, c, d in rows]
    det = res.get("detection")
    if det:
        rate = det["found"] / det["eligible"] if det["eligible"] else math.nan
        lines += [
            "",
            "| the pose network (BlazePose full, tracking mode) on the same bag | |",
            "|---|---|",
            f"| person found (frames with the person in view and at least half visible) | {det['found']} of "
            f"{det['eligible']} ({100 * rate:.1f} %) |",
            f"| 2D limb error (12 limb keypoints), median / p95 | {det['limb_error_px_median']:.1f} / "
            f"{det['limb_error_px_p95']:.1f} px |",
            f"| network time a frame, median | {det['network_ms_median']:.0f} ms |",
        ]
    syn = res.get("synth")
    if syn:
        lines += [
            f"| rendering the bag (`rgbd-ssm synth`) | {syn['frames']} frames in {syn['wall_s']:.0f} s "
            f"({1e3 * syn['wall_s'] / max(syn['frames'], 1):.0f} ms a frame, ray casting and shading "
            f"{syn['render_ms_median']:.0f} ms), a {syn['bag_bytes'] / 1e6:.0f} MB bag |"
        ]
    lines += [
        "",
        f"Errors in world, cm, over the {on['frames_in_view']} frames with the person in view "
        f"({on['occluded_frames']} of them partly occluded) of a generated {res['scenario']} "
        f"({res['resolution']} at {res['fps']:g} FPS, {res['duration_s']:g} s, seed {res['seed']}). Measured "
        f"{provenance_line} (`{doc.get('command') or CMD}`).",
    ]
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(main())
