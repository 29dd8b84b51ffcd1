# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""The whole graph on this machine at a camera's full rate: the four nodes as processes over DDS.

    python benchmarks/bench_graph.py [--bag BAG] [--fps 30] [--seconds 10]

Without --bag it generates a walk past the robot at 640x480 and ``--fps`` (D455-like), then replays it in
real time through ``rgbd-ssm demo``'s live run and prints per-node throughput, dropped camera frames, the
latency from a camera frame's arrival to the first ``/ssm/status`` that used it (median / p95 / p99; the
target is no backlog and a median <= 80 ms), each node's share of it, and each process's CPU. The
mesh-recovery node's own processing time (its /diagnostics) is printed beside it, as the baseline of the
same run.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from rgbd_human_ssm.tools.bag_io import read_bag
from rgbd_human_ssm.tools.demo import format_live, run_live


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--bag", default="")
    ap.add_argument("--fps", type=float, default=30.0)
    ap.add_argument("--seconds", type=float, default=10.0)
    args = ap.parse_args()
    tmp = Path(tempfile.mkdtemp())
    bag = Path(args.bag) if args.bag else tmp / "walk"
    if not args.bag:
        from rgbd_human_ssm.tools.synth import SynthConfig, generate, legacy_motion

        print(f"generating {bag}: walk_past, 640x480, {args.fps:g} FPS, {args.seconds:g} s")
        cfg = SynthConfig(duration=args.seconds, fps=args.fps, gt_mesh_every=30, motion=legacy_motion("walk_past"))
        generate(cfg, bag)
    live = run_live(bag, tmp / "run", log=lambda s: None)
    print(format_live(live))
    diag = {}
    for m in read_bag(tmp / "run" / "outputs", ["/diagnostics"]):
        for st in m.decode().status:
            diag[st.name] = {kv.key: kv.value for kv in st.values}
    for name, v in diag.items():
        keys = {k: v[k] for k in v if k.endswith("_ms") or k in ("processed", "dropped", "evaluations")}
        if keys:
            print(f"  {name}: {keys}")


if __name__ == "__main__":
    main()
