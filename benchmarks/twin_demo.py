# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""robot_twin alone as a process, driven by a scripted joint trajectory over DDS, with a report (was
``rgbd-ssm twin-demo``).

    python benchmarks/twin_demo.py [--urdf URDF] [--duration 10] [--rate 500] [--domain-id N] [--out JSON]

Prints the joint states sent and accepted, the poses received, the latency joint_states -> poses (median,
p95, p99, max; first half against second half: a queue would grow it) and the flange's sweep, and writes them
as JSON to ``--out``. The driver: ``ssm_testkit/twin_demo.py``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import repo_root  # noqa: F401  (the repository root on sys.path: ssm_testkit)

from ssm_testkit.twin_demo import print_twin_demo, run_twin_demo

DEFAULT_URDF = "package://rgbd_human_ssm/urdf/ur5e.urdf"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--urdf", default=DEFAULT_URDF)
    ap.add_argument("--duration", type=float, default=10.0, help="seconds of joint states")
    ap.add_argument("--rate", type=float, default=500.0, help="joint-state rate, Hz")
    ap.add_argument("--domain-id", type=int, default=None, help="ROS_DOMAIN_ID (default: a random one)")
    ap.add_argument("--out", default="out/twin_demo/summary.json", help="summary JSON ('' for none)")
    args = ap.parse_args(argv)
    print(f"robot_twin demo: {args.urdf}, {args.duration:g} s of joint states at {args.rate:g} Hz over DDS")
    res = run_twin_demo(args.urdf, args.duration, args.rate, args.domain_id)
    print_twin_demo(res, Path(args.out) if args.out else None)
    if res.twin_exit_code not in (0, None) or res.received == 0:
        print(f"\nerror: the twin failed (exit {res.twin_exit_code}):\n{res.twin_log_tail}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
