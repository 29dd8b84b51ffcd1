# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Load and soak, the command line: the four nodes as processes under a camera at 30 or 60 FPS and joint states
at 1 kHz, for minutes, over DDS on this machine.

    python benchmarks/soak.py [--minutes 10] [--fps 30|60] [--joint-rate 1000] [--bag BAG] [--out m.json]

The harness and what it measures (``--help`` prints it): ``ssm_testkit/soak.py``, which ``test/test_soak.py``
runs for 30 s in CI.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import tempfile
import time
from pathlib import Path

import repo_root  # noqa: F401  (the repository root on sys.path: ssm_testkit)

from ssm_testkit import flame, soak


def main() -> int:
    ap = argparse.ArgumentParser(description=soak.__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--minutes", type=float, default=10.0)
    ap.add_argument("--fps", type=float, default=30.0, help="camera rate of the generated bag")
    ap.add_argument("--joint-rate", type=float, default=1000.0, help="joint-state rate of the generated bag, Hz")
    ap.add_argument("--bag", default="", help="loop this bag instead of generating one")
    ap.add_argument("--bag-seconds", type=float, default=8.0, help="length of the generated bag (it is looped)")
    ap.add_argument("--resolution", default="640x480", choices=("640x480", "424x240"))
    ap.add_argument("--window", type=float, default=None, help="latency window, s (default 60, or 10 under 5 min)")
    ap.add_argument("--sample-period", type=float, default=1.0, help="RSS/CPU sampling period, s")
    ap.add_argument(
        "--record-images",
        default="all",
        choices=("all", "none"),
        help="record the played colour and depth images (all) or only their camera_info (none: for long 60 FPS "
        "runs, ~90 MB/s uncompressed)",
    )
    ap.add_argument(
        "--compress",
        action="store_true",
        help="record with zstd per message (measured: 6 ms per 640x480 image on the loaded machine, so the "
        "recorder's writer fell behind 30 FPS and its queue grew by ~5,000 messages per 10 s)",
    )
    ap.add_argument(
        "--recorder-depth",
        type=int,
        default=soak.RECORDER_DEPTH,
        help="keep-last depth of the recorder's subscriptions (memory is used only while it is behind)",
    )
    ap.add_argument(
        "--player-depth",
        type=int,
        default=soak.PLAYER_DEPTH,
        help="history depth of the player's reliable publishers (0: the bag's QoS, keep last 10)",
    )
    ap.add_argument(
        "--profile", type=float, default=0.0, help="py-spy samples every node for this long, s (flame summaries)"
    )
    ap.add_argument("--workdir", default="", help="keep the bag, the recording and the player's times here")
    ap.add_argument("--out", default="", help="write the metrics as JSON")
    ap.add_argument(
        "--results", default="", help="also write them to benchmarks/results/<NAME>.json with machine, date, commit"
    )
    args = ap.parse_args()
    workdir = Path(args.workdir) if args.workdir else Path(tempfile.mkdtemp(prefix="soak-"))
    workdir.mkdir(parents=True, exist_ok=True)
    try:
        bag = Path(args.bag) if args.bag else workdir / "bag"
        if not args.bag:
            if bag.exists():
                shutil.rmtree(bag)
            print(f"generating {bag}: walk_past, {args.resolution}, {args.fps:g} FPS, joint states at "
                  f"{args.joint_rate:g} Hz, {args.bag_seconds:g} s (looped)", flush=True)  # fmt: skip
            t = time.monotonic()
            soak.make_bag(bag, args.fps, args.joint_rate, args.bag_seconds, args.resolution)
            print(f"generated in {time.monotonic() - t:.0f} s", flush=True)
        free = shutil.disk_usage(workdir).free
        need = soak.recording_estimate(bag, args.minutes * 60.0, args.record_images == "all", args.compress)
        print(f"recording estimate {need / 2**30:.1f} GB, {free / 2**30:.1f} GB free", flush=True)
        if need > 0.5 * free:
            print("not enough free disk for the recording: use --record-images none (or --minutes less)")
            return 2
        m = soak.run_soak(
            bag,
            args.minutes * 60.0,
            workdir,
            window_s=args.window,
            sample_period=args.sample_period,
            record_images=args.record_images == "all",
            compress=args.compress,
            player_depth=args.player_depth,
            recorder_depth=args.recorder_depth,
            log=lambda s: print(s, flush=True),
            profile_s=args.profile,
        )
        m["disk_free_before_gb"] = free / 2**30
        print(soak.format_summary(m))
        if m.get("profile"):
            print(f"flame summaries (py-spy, {args.profile:g} s per node; stacks in {workdir / 'profile'}):")
            print(flame.format_summary(m["profile"]))
        if args.out:
            Path(args.out).parent.mkdir(parents=True, exist_ok=True)
            Path(args.out).write_text(json.dumps(m, indent=2, default=str) + "\n")
            print(f"metrics: {args.out}")
        if args.results:
            from results import write_results

            run = {"minutes": args.minutes, "fps": args.fps, "joint_rate_hz": args.joint_rate,
                   "resolution": args.resolution, "metrics": json.loads(json.dumps(m, default=str))}  # fmt: skip
            print(f"results: {write_results(args.results, run)}")
        failed = bool(m["nodes_died_during_run"]) or any(c != 0 for c in m["node_exit_codes"].values())
        return 1 if failed else 0
    finally:
        if not args.workdir:
            shutil.rmtree(workdir, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
