# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""The whole graph on this machine at a camera's full rate and a real robot's joint-state rates, and the
offline evaluation's throughput; the figures of issue 13's targets, written to a results file.

    python benchmarks/bench_graph.py [--seconds 60] [--joint-rates 500 1000] [--fps 30] [--profile 20]
                                     [--evaluate-runs 3] [--name graph]

For each joint-state rate it generates a walk past the robot (640x480 at ``--fps``, 8 s, looped) and runs
the four nodes as processes over DDS under it for ``--seconds`` with the soak harness (``ssm_testkit/soak.py``:
the player in its own process, the recorder here, both on the same two cores as the nodes). Per rate: latency
camera frame -> ``/ssm/status`` and joint state -> ``/ssm/status`` (median / p95 / p99), meshes a second,
frames mesh_recovery dropped, each node's CPU and the four together, the stage latencies and mesh_recovery's
own two stages (network, fit: its /diagnostics, the baseline of the same run), and with ``--profile`` py-spy's
flame summaries. Then ``rgbd-ssm evaluate`` runs ``--evaluate-runs`` times on the 30 FPS bag (frames a second,
median and p95, against the network alone on the same frames: the pipeline's bound).

Written to ``benchmarks/results/<name>.json`` with the machine, date and commit; ``readme_tables.py`` renders
the README's performance table from it. The 10-minute soaks are ``soak.py --minutes 10 --joint-rate R
--results soak_R``.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
import repo_root  # noqa: F401  (the repository root on sys.path: ssm_testkit)
from results import write_results

from ssm_testkit import soak

#: issue 13's targets (the README's table shows each beside its figure)
TARGETS = {
    "camera_to_ssm_median_ms": 80.0,
    "camera_to_ssm_p99_ms": 150.0,
    "meshes_per_s": 20.0,
    "joint_to_ssm_median_ms": 5.0,
    "nodes_cpu_percent": 130.0,
    "evaluate_fps": 25.0,
}


def graph_summary(m: dict[str, Any]) -> dict[str, Any]:
    """The figures of one soak run that the targets name (``soak.run_soak``'s metrics)."""
    mesh_d = next((v for k, v in (m.get("diagnostics_last") or {}).items() if k.startswith("mesh_recovery")), {})

    def f(x: Any) -> float:
        try:
            return float(x)
        except (TypeError, ValueError):
            return float("nan")

    cam, jss, jsp = (m[k]["all"] for k in ("latency_camera_to_ssm_ms", "latency_joint_state_to_ssm_ms",
                                            "latency_joint_state_to_poses_ms"))  # fmt: skip
    return {
        "duration_s": m["duration_s"],
        "camera_to_ssm_ms": cam,
        "camera_to_ssm_window_medians_ms": [w["median"] for w in m["latency_camera_to_ssm_ms"]["windows"]],
        "joint_to_ssm_ms": jss,
        "joint_to_poses_ms": jsp,
        "meshes_per_s": m["rates_hz"]["mesh_recovery out"],
        "rates_hz": m["rates_hz"],
        "camera_frames": m["camera_frames"],
        "cpu_percent": {k: r.get("cpu_percent") for k, r in m["rss"].items() if r},
        "nodes_cpu_percent": m["nodes_cpu_percent"],
        "machine_busy_percent": (m.get("machine") or {}).get("cpu_busy_percent"),
        "rss_slope_mb_per_min": {k: r.get("slope_mb_per_min") for k, r in m["rss"].items() if r},
        "stage_latency_ms": m["stage_latency_ms"],
        "mesh_recovery_stages_ms": {
            "network_median": f(mesh_d.get("network_median_ms")),
            "fit_median": f(mesh_d.get("fit_median_ms")),
        },
        "profile": m.get("profile", {}),
        "node_exit_codes": m["node_exit_codes"],
    }


def evaluate_throughput(bag: Path, runs: int) -> dict[str, Any]:
    """``rgbd-ssm evaluate`` on ``bag`` ``runs`` times: frames a second (median, p95 of the slowest runs'
    side: the 5th percentile of the rate), and the network alone on the same frames (its bound)."""
    from rgbd_human_ssm.core.pose_network import BlazePose
    from rgbd_human_ssm.tools.bag_frames import load_frames
    from rgbd_human_ssm.tools.evaluate import run_bag

    fps = []
    for k in range(runs):
        r = run_bag(bag)
        fps.append(r.frames / r.wall_s)
        print(f"  evaluate run {k + 1}/{runs}: {fps[-1]:.1f} frames/s ({r.frames} frames)", flush=True)
    _, frames = load_frames(bag, ["rgb"])
    imgs = [frames[s]["rgb"] for s in sorted(frames)]
    net = BlazePose(tracking=True)
    t = time.perf_counter()
    for im in imgs:
        net.detect(im)
    net_fps = len(imgs) / (time.perf_counter() - t)
    net.close()
    a = np.asarray(fps)
    return {
        "runs": runs,
        "fps_median": float(np.median(a)),
        "fps_p5": float(np.percentile(a, 5)),
        "fps_all": fps,
        "network_alone_fps": net_fps,
        "ratio_to_network_alone": float(np.median(a)) / net_fps,
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seconds", type=float, default=60.0, help="load per joint-state rate, s")
    ap.add_argument("--joint-rates", type=float, nargs="+", default=[500.0, 1000.0])
    ap.add_argument("--fps", type=float, default=30.0)
    ap.add_argument("--profile", type=float, default=0.0, help="py-spy every node for this long per rate, s")
    ap.add_argument("--evaluate-runs", type=int, default=3)
    ap.add_argument("--name", default="graph", help="results file: benchmarks/results/<name>.json")
    ap.add_argument("--out", default="", help="write here instead")
    args = ap.parse_args()
    work = Path(tempfile.mkdtemp(prefix="bench_graph-"))
    out: dict[str, Any] = {"fps": args.fps, "resolution": "640x480", "seconds": args.seconds, "rates": {}}
    bag = None
    for rate in args.joint_rates:
        bag = work / f"bag_{rate:g}"
        print(f"generating {bag}: walk_past, 640x480, {args.fps:g} FPS, joint states at {rate:g} Hz", flush=True)
        soak.make_bag(bag, args.fps, rate, 8.0)
        m = soak.run_soak(
            bag, args.seconds, work / f"run_{rate:g}", record_images=False, log=lambda s: print(s, flush=True),
            profile_s=args.profile,
        )  # fmt: skip
        print(soak.format_summary(m))
        out["rates"][f"{rate:g}"] = graph_summary(m)
    if args.evaluate_runs > 0 and bag is not None:
        print(f"rgbd-ssm evaluate on {bag}, {args.evaluate_runs} runs", flush=True)
        out["evaluate"] = evaluate_throughput(bag, args.evaluate_runs)
    out["targets"] = TARGETS
    path = write_results(args.name, out, args.out or None)
    print(format_table(out))
    print(f"results: {path}")
    return 0


def format_table(res: dict[str, Any]) -> str:
    """The targets beside the figures, one column per joint-state rate (also the README's table)."""
    rates = list(res["rates"])
    t = res["targets"]

    def row(label: str, target: str, vals: list[str]) -> str:
        return f"| {label} | {target} | " + " | ".join(vals) + " |"

    def ms(d: dict[str, Any], k: str) -> str:
        v = d.get(k)
        return "–" if v is None or v != v else f"{v:.0f} ms" if v >= 10 else f"{v:.1f} ms"

    R = [res["rates"][r] for r in rates]
    lines = [
        "| figure | target | " + " | ".join(f"joint states at {r} Hz" for r in rates) + " |",
        "|---|---|" + "---|" * len(rates),
        row("camera → `/ssm/status`: median / p95 / p99", f"≤ {t['camera_to_ssm_median_ms']:g} / – / "
            f"≤ {t['camera_to_ssm_p99_ms']:g} ms",
            [" / ".join(ms(x["camera_to_ssm_ms"], k) for k in ("median", "p95", "p99")) for x in R]),
        row("camera → `/ssm/status`: median per window (flat?)", "flat",
            [", ".join(f"{v:.0f}" for v in x["camera_to_ssm_window_medians_ms"]) + " ms" for x in R]),
        row("joint state → `/ssm/status`: median / p95 / p99", f"≤ {t['joint_to_ssm_median_ms']:g} ms median",
            [" / ".join(ms(x["joint_to_ssm_ms"], k) for k in ("median", "p95", "p99")) for x in R]),
        row("meshes a second (camera 30 FPS)", f"≥ {t['meshes_per_s']:g}",
            [f"{x['meshes_per_s']:.1f}" for x in R]),
        row("mesh_recovery's stages: network / fit (median)", "–",
            [f"{x['mesh_recovery_stages_ms']['network_median']:.0f} / "
             f"{x['mesh_recovery_stages_ms']['fit_median']:.0f} ms" for x in R]),
        row("CPU: the four nodes (% of one core; 2 cores = 200 %)", f"≤ {t['nodes_cpu_percent']:g} %",
            [f"{x['nodes_cpu_percent']:.0f} %" for x in R]),
        row("CPU per node: camera_ingest / robot_twin / mesh_recovery / separation_monitor", "–",
            [" / ".join(f"{x['cpu_percent'].get(n, float('nan')):.0f}" for n in soak.GRAPH_NODES) + " %"
             for x in R]),
        row("CPU: the player / the recorder", "(on the same cores)",
            [f"{x['cpu_percent'].get('player', float('nan')):.0f} / "
             f"{x['cpu_percent'].get('harness (recorder)', float('nan')):.0f} %" for x in R]),
    ]  # fmt: skip
    ev = res.get("evaluate")
    if ev:
        lines.append(
            row("`rgbd-ssm evaluate` (frames a second, median / p5 of the runs; network alone)",
                f"≥ {t['evaluate_fps']:g}",
                [f"{ev['fps_median']:.1f} / {ev['fps_p5']:.1f} ({ev['network_alone_fps']:.1f})"] * 1
                + [""] * (len(rates) - 1))
        )  # fmt: skip
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(main())
