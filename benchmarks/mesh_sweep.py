# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Mesh-recovery accuracy over camera distance, height, tilt and depth quality, on generated clips (was
``rgbd-ssm mesh-sweep``; the README's robustness table).

    python benchmarks/mesh_sweep.py [-o mesh_sweep] [--only distance|height|tilt|depth] [--fps 15] [--duration 5]

One row per condition as it finishes, and every figure in ``OUT/sweep.json``. The conditions and the
evaluation: ``ssm_testkit/mesh_sweep.py``.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

import repo_root  # noqa: F401  (the repository root on sys.path: ssm_testkit)
from results import add_results_arguments, write_requested
from timing import cm


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("-o", "--out", default="mesh_sweep", help="folder for sweep.json")
    ap.add_argument("--only", choices=["distance", "height", "tilt", "depth"], default=None)
    ap.add_argument("--fps", type=float, default=15.0)
    ap.add_argument("--duration", type=float, default=5.0, help="s per clip")
    add_results_arguments(ap)
    args = ap.parse_args(argv)
    from ssm_testkit.mesh_sweep import HEADER, run_sweep

    print(HEADER)
    t0 = time.monotonic()
    try:
        rows = run_sweep(args.out, args.only, args.fps, args.duration)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    print(f"sweep: {Path(args.out).resolve() / 'sweep.json'}")
    write_requested(
        args,
        "mesh_sweep",
        {"fps": args.fps, "duration_s": args.duration, "only": args.only, "rows": rows,
         "wall_s": time.monotonic() - t0},
    )  # fmt: skip
    return 0


#: the command that writes the results file (shown when the file does not say)
CMD = "python benchmarks/mesh_sweep.py --results mesh_sweep"


def format_table(doc: dict[str, Any], provenance_line: str) -> str:
    """The README's robustness table from ``results/mesh_sweep.json``: one row per condition, errors in cm."""
    res = doc["results"]

    lines = [
        "| sweep | condition | tilt (deg) | frames in view | mesh MPJPE med / p95 | mesh hands med | pelvis med | "
        "V2V med | skeleton med / p95 | skeleton hands med |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    last = None
    for r in res["rows"]:
        m, s = r["mesh"], r["skeleton"]
        sweep = r["sweep"] if r["sweep"] != last else ""
        last = r["sweep"]
        lines.append(
            f"| {sweep} | {r['condition']} | {r['tilt_deg']:g} | {r['frames_in_view']} / {r['frames']} | "
            f"{cm(m.get('mpjpe_median'))} / {cm(m.get('mpjpe_p95'))} | {cm(m.get('hands_median'))} | "
            f"{cm(m.get('pelvis_median'))} | {cm(m.get('v2v_median'))} | "
            f"{cm(s.get('mpjpe_median'))} / {cm(s.get('mpjpe_p95'))} | {cm(s.get('hands_median'))} |"
        )
    n = len(res["rows"])
    lines += [
        "",
        f"{n} clips of {res['duration_s']:g} s at {res['fps']:g} FPS, {res['wall_s'] / 60:.1f} minutes in all. "
        f"Measured {provenance_line} (`{doc.get('command') or CMD}`).",
    ]
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(main())
