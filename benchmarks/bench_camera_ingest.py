# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Cost of camera_ingest's per-frame steps at 640x480, and what the optional depth filters buy.

    python benchmarks/bench_camera_ingest.py [--iters 50] [--results camera_ingest]

Median and p95 over repeated runs; ratios against the baseline measured in the same run (decoding one
16UC1 depth image). The filters are scored on a static scene (a plane at 2.5 m and a box at 1.5 m) with the
stereo noise model: depth RMS error against the exact depth, and edge blur (error within 2 px of the box edge).

With --results NAME the figures go to ``benchmarks/results/NAME.json`` (with the machine, date and commit;
``readme_tables.py`` renders the README's table from it); --results-out PATH writes them to PATH instead.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

import numpy as np
from results import add_results_arguments, write_requested
from timing import figure, measure, summary

WIDTH, HEIGHT = 640, 480
FRAMES = 8  # the filters' scores: after this many frames of the static scene

#: key -> the printed label (the first is the baseline)
STEPS = {
    "decode_depth": "decode 16UC1 depth (baseline)",
    "decode_color": "decode rgb8 colour",
    "encode": "encode depth + colour messages",
    "register": "register depth to colour (5 cm baseline)",
}
#: filter name -> DepthFilter's arguments
FILTERS: dict[str, dict[str, Any]] = {
    "none": {},
    "temporal 4": {"temporal_window": 4},
    "temporal 8": {"temporal_window": 8},
    "median 5": {"spatial": "median", "kernel": 5},
    "gaussian 5": {"spatial": "gaussian", "kernel": 5},
}


def bench(iters: int) -> dict[str, Any]:
    """Each step's cost (ms) and each filter's cost and scores (mm, % valid) beside the baseline's cost."""
    from std_msgs.msg import Header

    from rgbd_human_ssm.core.camera import CameraIntrinsics, DepthFilter, decode_depth, register_depth
    from rgbd_human_ssm.core.depth_noise import StereoDepthNoise
    from rgbd_human_ssm.ros.conversions import color_msg, decode_color_msg, depth_msg

    cam = CameraIntrinsics(WIDTH, HEIGHT, 385.0, 385.0, 319.5, 239.5)
    rng = np.random.default_rng(0)
    truth = np.full((HEIGHT, WIDTH), 2.5)
    truth[150:330, 220:420] = 1.5
    noise = StereoDepthNoise()
    frames = [noise.apply(truth, cam.fx, rng) for _ in range(FRAMES)]
    rgb = rng.integers(0, 255, (HEIGHT, WIDTH, 3), np.uint8)
    dmsg = depth_msg(frames[0], Header())
    cmsg = color_msg(rgb, Header())
    data = bytes(dmsg.data)
    base = measure(lambda: decode_depth("16UC1", HEIGHT, WIDTH, dmsg.step, data), iters)
    b = float(np.median(base))
    T = np.eye(4)
    T[0, 3] = 0.05

    def fig(samples: np.ndarray) -> dict[str, float]:
        return {**summary(samples, "ms"), "vs_baseline": float(np.median(samples) / b)}

    steps = {
        "decode_depth": fig(base),
        "decode_color": fig(measure(lambda: decode_color_msg(cmsg), iters)),
        "encode": fig(measure(lambda: (depth_msg(frames[0], Header()), color_msg(rgb, Header())), iters)),
        "register": fig(measure(lambda: register_depth(frames[0], cam, cam, T), iters)),
    }
    edge = np.zeros_like(truth, bool)
    edge[148:152, 218:422] = edge[328:332, 218:422] = True
    edge[148:332, 218:222] = edge[148:332, 418:422] = True
    filter_iters = max(5, iters // 5)
    filters: dict[str, Any] = {}
    for name, kw in FILTERS.items():
        flt = DepthFilter(**kw)
        out = None
        for f in frames:
            out = flt(f)
        err = out - truth
        filters[name] = {
            "rms_error_mm": float(np.sqrt(np.nanmean(err[~edge] ** 2))) * 1e3,
            "edge_error_mm": float(np.nanmean(np.abs(err[edge]))) * 1e3,
            "valid_percent": float(np.isfinite(out).mean()) * 100,
        }
        if name != "none":
            filters[name]["cost"] = fig(measure(lambda flt=flt: flt(frames[0]), filter_iters))
    return {
        "iters": iters, "filter_iters": filter_iters, "resolution": f"{WIDTH}x{HEIGHT}", "frames": FRAMES,
        "scene": "a plane at 2.5 m and a box at 1.5 m, D455 stereo noise", "steps": steps, "filters": filters,
    }  # fmt: skip


def print_results(res: dict[str, Any]) -> None:
    print(f"camera_ingest steps at {res['resolution']} (ms; {res['iters']} runs)")
    print(f"  {'step':<44} {'median':>8} {'p95':>8} {'vs base':>8}")
    rows = [(label, res["steps"][k]) for k, label in STEPS.items()]
    rows += [(f"filter: {n}", f["cost"]) for n, f in res["filters"].items() if "cost" in f]
    for name, s in rows:
        print(f"  {name:<44} {s['median_ms']:8.2f} {s['p95_ms']:8.2f} {s['vs_baseline']:7.1f}x")
    print(f"\ndepth filters on a static plane (2.5 m) + box (1.5 m), D455 noise model, after {res['frames']} frames")
    print(f"  {'filter':<14} {'RMS error (mm)':>15} {'edge error (mm)':>16} {'valid (%)':>10}")
    for name, f in res["filters"].items():
        print(f"  {name:<14} {f['rms_error_mm']:15.1f} {f['edge_error_mm']:16.1f} {f['valid_percent']:10.1f}")


def format_table(doc: dict[str, Any], provenance_line: str) -> str:
    """The README's tables from ``results/camera_ingest.json`` (``--results camera_ingest``): each step's cost
    beside the baseline's, then each depth filter's cost and what it buys."""
    res = doc["results"]
    labels = {
        "decode_depth": "decode a 16UC1 depth image (the baseline)",
        "decode_color": "decode an rgb8 colour image",
        "encode": "build both output messages (depth + colour)",
        "register": "register an unregistered depth stream to colour (5 cm apart; only the `topics` source with a "
        "depth camera_info pays it)",
    }
    lines = [
        f"| camera_ingest step at {res['resolution']} | ms: median / p95 | median ÷ the baseline's |",
        "|---|---|---|",
    ]
    for key, label in labels.items():
        s = res["steps"][key]
        ratio = "1" if key == "decode_depth" else f"{figure(s['vs_baseline'])}×"
        if key == "register":
            ratio += f" (at most {1e3 / s['median_ms']:.0f} frames a second)"
        lines.append(f"| {label} | {figure(s['median_ms'])} / {figure(s['p95_ms'])} | {ratio} |")
    lines += [
        "",
        "| depth filter | ms a frame: median / p95 (÷ the baseline) | depth RMS error, mm | error within 2 px of "
        "the box's edge, mm | valid pixels |",
        "|---|---|---|---|---|",
    ]
    for name, f in res["filters"].items():
        c = f.get("cost")
        cost = f"{figure(c['median_ms'])} / {figure(c['p95_ms'])} ({c['vs_baseline']:.0f}×)" if c else "–"
        lines.append(
            f"| {'none (unfiltered)' if name == 'none' else name} | {cost} | {f['rms_error_mm']:.1f} | "
            f"{f['edge_error_mm']:.0f} | {f['valid_percent']:.1f} % |"
        )
    lines += [
        "",
        f"Measured {provenance_line}: the filters on {res['scene']}, scored after {res['frames']} frames against the "
        f"exact depth; {res['iters']} runs per step, {res['filter_iters']} per filter (`{doc['command']}`).",
    ]
    return "\n".join(lines)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--iters", type=int, default=50)
    add_results_arguments(ap)
    args = ap.parse_args()
    res = bench(args.iters)
    print_results(res)
    write_requested(args, "camera_ingest", res)
    return 0


if __name__ == "__main__":
    sys.exit(main())
