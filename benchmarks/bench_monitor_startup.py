# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""The separation_monitor process' start-up: time to ready and memory, each run a fresh interpreter.

    python benchmarks/bench_monitor_startup.py [--runs 10] [--warmup 1] [--modes import construct console]
        [--tree DIR] [--importtime FILE] [--results monitor_startup] [--label TEXT]

Three modes, each run in a new process (nothing shared: no warm imports, the OS file cache warm after the
first run, as for any start on a machine that has run it before):

- ``import``: ``import rgbd_human_ssm.nodes.separation_monitor_node`` and nothing else. Wall clock of the
  whole process (interpreter start to exit, s), the import alone (s, measured inside), max RSS (MB).
- ``construct``: the import, then ``rclpy.init`` and ``SeparationMonitorNode`` with the repository's
  ``config/separation_monitor.yaml`` (parameters, publishers, the distance kernels loaded from numba's
  cache): time from interpreter start to the constructed node (s; the import and the construction apart),
  max RSS (MB).
- ``console``: the real console script ``separation_monitor --ros-args --params-file
  config/separation_monitor.yaml``, from ``Popen`` to its ``distance kernels ready`` log line (the ready mark
  the graph tests wait on: what follows it in the constructor is creating publishers and timers), then
  SIGINT; its max RSS (MB, ``wait4``) and exit code.

Each mode also says whether torch, pytorch_kinematics or mediapipe were in ``sys.modules`` (the console
mode cannot look inside: it reports the construct mode's answer for the same code). Median and p95 over the
runs. ``--importtime FILE``: one extra ``python -X importtime`` run of the import, its output to FILE.
DDS stays on this machine in a random domain (``tools.graph_env.isolated_ros_env``). ``--warmup`` runs per
mode are made first and not counted (numba's kernel cache and the file cache filled). ``--tree DIR``
measures another checkout of the package with this interpreter (e.g. ``git archive`` of the baseline commit
unpacked in DIR: its ``rgbd_human_ssm`` first on ``PYTHONPATH``, its config), so before and after can be
measured in one sitting, under the same load.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

from results import add_results_arguments, write_requested

REPO = Path(__file__).resolve().parents[1]
CONFIG = REPO / "config" / "separation_monitor.yaml"
MODULE = "rgbd_human_ssm.nodes.separation_monitor_node"
HEAVY = ("torch", "pytorch_kinematics", "mediapipe")
READY = "distance kernels ready"

#: The child of the import and construct modes: prints one JSON line (times from its own start, s).
CHILD = r"""
import json, resource, sys, time
t0 = time.perf_counter()
import importlib
mod = importlib.import_module(MODULE)
t1 = time.perf_counter()
out = {"import_s": t1 - t0}
if CONSTRUCT:
    import rclpy
    rclpy.init(args=["--ros-args", "--params-file", CONFIG])
    node = mod.SeparationMonitorNode()
    out["construct_s"] = time.perf_counter() - t1
    node.destroy_node()
    rclpy.try_shutdown()
out["heavy"] = {m: m in sys.modules for m in HEAVY}
out["modules"] = len(sys.modules)
out["module_file"] = mod.__file__
print("RESULT " + json.dumps(out), flush=True)
"""


def _child_code(construct: bool, config: Path) -> str:
    return f"MODULE = {MODULE!r}\nCONFIG = {str(config)!r}\nHEAVY = {HEAVY!r}\nCONSTRUCT = {construct}\n" + CHILD


def _wait_rss(proc: subprocess.Popen[Any]) -> tuple[int, float]:
    """Reap ``proc``: (exit code, max RSS MB of the process, from ``wait4``)."""
    _, status, usage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    return proc.returncode, usage.ru_maxrss / 1024.0  # Linux: KiB


def _reader(pipe: Any, lines: list[str], on_line: Any = None) -> threading.Thread:
    """A started thread that appends ``pipe``'s lines to ``lines`` (and calls ``on_line`` with each)."""

    def read() -> None:
        for ln in pipe:
            lines.append(ln.rstrip())
            if on_line is not None:
                on_line(ln)

    t = threading.Thread(target=read, daemon=True)
    t.start()
    return t


def run_child(construct: bool, env: dict[str, str], tree: Path = REPO) -> dict[str, Any]:
    """One import (``construct``: and construction) in a fresh interpreter, of the package in ``tree``."""
    t0 = time.perf_counter()
    proc = subprocess.Popen(
        [sys.executable, "-c", _child_code(construct, tree / CONFIG.relative_to(REPO))],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        cwd=tree,
    )
    out: list[str] = []
    err: list[str] = []
    readers = [_reader(proc.stdout, out), _reader(proc.stderr, err)]
    for t in readers:
        t.join()  # (the pipes read to their end, then the process reaped by wait4: its rusage)
    rc, rss = _wait_rss(proc)
    wall = time.perf_counter() - t0
    line = next((ln for ln in out if ln.startswith("RESULT ")), None)
    if line is None:
        raise RuntimeError(f"child failed (exit {rc}): {err[-20:]}")
    r = json.loads(line[len("RESULT ") :])
    r |= {"wall_s": wall, "max_rss_mb": rss, "exit": rc}
    return r


def run_console(env: dict[str, str], tree: Path = REPO, timeout: float = 120.0) -> dict[str, Any]:
    """The console script to its ready line, then SIGINT; both pipes read while it runs."""
    exe = Path(sys.executable).parent / "separation_monitor"
    t0 = time.perf_counter()
    proc = subprocess.Popen(
        [str(exe), "--ros-args", "--params-file", str(tree / CONFIG.relative_to(REPO))],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        cwd=tree,
    )
    ready = threading.Event()
    t_ready: list[float] = []
    lines: list[str] = []

    def on_line(ln: str) -> None:
        if READY in ln and not ready.is_set():
            t_ready.append(time.perf_counter() - t0)
            ready.set()

    readers = [_reader(p, lines, on_line) for p in (proc.stdout, proc.stderr)]
    ok = ready.wait(timeout)
    proc.send_signal(signal.SIGINT)
    for t in readers:
        t.join(30.0)  # (to the pipes' end: the process has exited)
    rc, rss = _wait_rss(proc)
    if not ok:
        raise RuntimeError(f"separation_monitor not ready within {timeout} s (exit {rc}): {lines[-10:]}")
    return {"ready_s": t_ready[0], "max_rss_mb": rss, "exit": rc}


def stats(values: list[float]) -> dict[str, float]:
    """Median and p95 (linear interpolation) of ``values``, rounded to 4 digits."""
    import numpy as np

    a = np.asarray(values, dtype=np.float64)
    return {"median": round(float(np.median(a)), 4), "p95": round(float(np.percentile(a, 95)), 4)}


def summarise(mode: str, runs: list[dict[str, Any]]) -> dict[str, Any]:
    """Median / p95 of each number of the mode's runs, and which heavy modules were imported."""
    keys = [k for k in runs[0] if isinstance(runs[0][k], float)]
    s: dict[str, Any] = {"runs": len(runs)} | {k: stats([r[k] for r in runs]) for k in keys}
    if "heavy" in runs[0]:
        s["heavy_imported"] = {m: any(r["heavy"][m] for r in runs) for m in HEAVY}
        s["modules"] = runs[0]["modules"]
    s["exit_codes"] = sorted({r["exit"] for r in runs})
    return s


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=10)
    ap.add_argument("--warmup", type=int, default=1, help="runs per mode made first and not counted")
    ap.add_argument("--tree", default="", metavar="DIR", help="measure the package in this checkout")
    ap.add_argument("--modes", nargs="*", default=["import", "construct", "console"])
    ap.add_argument("--importtime", default="", metavar="FILE", help="python -X importtime of one import, to FILE")
    add_results_arguments(ap)
    ap.add_argument("--label", default="", help="a note stored with the results (e.g. before / after)")
    args = ap.parse_args()
    sys.path.insert(0, str(REPO))
    from rgbd_human_ssm.tools.graph_env import isolated_ros_env

    env = {**os.environ, **isolated_ros_env()}
    tree = Path(args.tree).resolve() if args.tree else REPO
    if args.tree:
        env["PYTHONPATH"] = os.pathsep.join([str(tree), *filter(None, [env.get("PYTHONPATH")])])
    summary: dict[str, Any] = {}
    all_runs: dict[str, list[dict[str, Any]]] = {}
    for mode in args.modes:
        runs = []
        for i in range(args.warmup + args.runs):
            r = run_console(env, tree) if mode == "console" else run_child(mode == "construct", env, tree)
            print(json.dumps({"mode": mode, "warmup": i < args.warmup, **r}), flush=True)
            if i >= args.warmup:
                runs.append(r)
        all_runs[mode] = runs
        summary[mode] = summarise(mode, runs)
    if "console" in summary and "construct" in summary:
        summary["console"]["heavy_imported"] = summary["construct"]["heavy_imported"]
    for mode, s in summary.items():
        figs = ", ".join(f"{k} {v['median']} / {v['p95']}" for k, v in s.items() if isinstance(v, dict) and "p95" in v)
        print(f"{mode}: {figs} (median / p95 over {s['runs']} runs; s, MB); heavy: {s.get('heavy_imported')}")
    if args.importtime:
        p = subprocess.run(
            [sys.executable, "-X", "importtime", "-c", f"import {MODULE}"],
            capture_output=True,
            text=True,
            env=env,
            cwd=tree,
        )
        Path(args.importtime).write_text(p.stderr)
        print(f"importtime: {args.importtime}")
    write_requested(
        args,
        "monitor_startup",
        {
            "label": args.label,
            "tree": "." if tree == REPO else tree.name,
            "config": str(CONFIG.relative_to(REPO)),
            "warmup": args.warmup,
            "summary": summary,
            "runs": all_runs,
        },
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
