# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""What the controller interfaces add to a fresh set-up (issue 17's target: at most 30 s), to a file.

Each run makes a fresh venv with what the set-up has installed before its interface step (rclpy, the common
interfaces, numpy: not timed), then times the step itself as ``make setup`` runs it: ``pip install -r
requirements-interfaces.txt`` and ``python interfaces/build.py`` (control_msgs and ur_msgs built and
installed). pip takes the wheels from its cache after the first run, as the set-up does on a machine that
fetched them before; the first run's figure is reported on its own.

    python benchmarks/bench_interfaces_setup.py [--runs 3] [--results interfaces_setup]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import repo_root  # noqa: F401  (the repository on sys.path)
from results import add_results_arguments, write_requested
from timing import summary

ROOT = Path(__file__).resolve().parents[1]
BEFORE = ["ros-jazzy-rclpy[fastrtps]==7.1.6", "ros-jazzy-common-interfaces==5.3.6", "numpy==2.4.6"]


def one_run(work: Path) -> float:
    venv = work / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    pip = [str(venv / "bin" / "python"), "-m", "pip", "--disable-pip-version-check", "-q"]
    subprocess.run([*pip, "install", *BEFORE], check=True, capture_output=True)
    t0 = time.perf_counter()
    subprocess.run([*pip, "install", "-r", str(ROOT / "requirements-interfaces.txt")], check=True, capture_output=True)
    subprocess.run(
        [str(venv / "bin" / "python"), str(ROOT / "interfaces" / "build.py")], check=True, capture_output=True
    )
    return time.perf_counter() - t0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=3)
    add_results_arguments(ap)
    args = ap.parse_args(argv)
    times = []
    for k in range(args.runs):
        with tempfile.TemporaryDirectory() as d:
            times.append(one_run(Path(d)))
        print(f"run {k + 1}: the interface step took {times[-1]:.1f} s", flush=True)
    res = {"runs": args.runs, "first_run_s": times[0], **summary(np.asarray(times), unit="s"), "target_s": 30.0}
    print(f"median {res['median_s']:.1f} s, p95 {res['p95_s']:.1f} s (target <= 30 s)")
    write_requested(args, "interfaces_setup", res)
    return 0


if __name__ == "__main__":
    sys.exit(main())
