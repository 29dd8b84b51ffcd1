# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""The main job's figures: ``rgbd-ssm demo`` run N times on the shipped bag, its offline evaluation and its
live graph, for the README's demo table.

    python benchmarks/bench_demo.py [--runs 3] [--bag bags/demo_walk_past] [--results demo]

Each run is a separate ``rgbd-ssm demo --quiet`` process (its own ROS domain, as the demo picks one) writing
into a temporary folder; its ``report/metrics.json`` is read. The offline evaluation is deterministic (the
same bag, the same network on the CPU), so its figures come from the first run and the script checks the
others agree; the live graph varies with the machine's load, so every run's live figures are kept and the
table shows their spread. Printed: one line per run; with ``--results NAME`` also written to
``benchmarks/results/NAME.json`` with the machine, date and commit (``benchmarks/results.py``).
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from results import add_results_arguments, write_requested
from timing import cm, pct

REPO = Path(__file__).resolve().parents[1]

#: the offline figures kept from a run's metrics.json (the rest is per frame or per joint)
OFFLINE_KEYS = ("frames", "detection_rate", "safety", "timing_ms", "throughput_fps", "realtime_factor", "verdict")
#: safety figures that must agree between runs (the offline evaluation is deterministic)
DETERMINISTIC = (
    "unsafe_evaluations",
    "unsafe_raw_evaluations",
    "unsafe_between_frames",
    "stop_fraction",
    "stop_fraction_truth_fed",
    "distance_error_median_abs_m",
)


def offline_figures(metrics: dict[str, Any]) -> dict[str, Any]:
    """The offline evaluation's figures of one demo run's ``metrics.json``: safety, timing, detection, and the
    mesh / skeleton accuracy over all frames (``accuracy.<method>.all``)."""
    out = {k: metrics[k] for k in OFFLINE_KEYS if k in metrics}
    safety = dict(out.get("safety", {}))
    safety.pop("unsafe_events", None)
    out["safety"] = safety
    acc = metrics.get("accuracy") or {}
    out["accuracy"] = {m: (acc.get(m) or {}).get("all", {}) for m in ("mesh", "skeleton")}
    return out


def run_once(bag: Path, workdir: Path) -> dict[str, Any]:
    """One ``rgbd-ssm demo`` process; returns its offline figures, live figures and exit code."""
    t0 = time.monotonic()
    proc = subprocess.run(
        [sys.executable, "-m", "rgbd_human_ssm.cli", "demo", "--quiet", "--bag", str(bag), "-o", str(workdir)],
        capture_output=True,
        text=True,
        check=False,
    )
    metrics_path = workdir / "report" / "metrics.json"
    if not metrics_path.is_file():
        raise RuntimeError(f"rgbd-ssm demo exited {proc.returncode} without a report:\n{proc.stderr[-2000:]}")
    metrics = json.loads(metrics_path.read_text())
    return {
        "exit_code": proc.returncode,
        "wall_s": time.monotonic() - t0,
        "offline": offline_figures(metrics),
        "live": metrics.get("live", {}),
    }


def _check_deterministic(runs: list[dict[str, Any]]) -> list[str]:
    """Offline safety figures that differ between runs (expected: none)."""
    first = runs[0]["offline"]["safety"]
    return [
        f"{k}: {first.get(k)} vs {r['offline']['safety'].get(k)} (run {i})"
        for i, r in enumerate(runs[1:], 1)
        for k in DETERMINISTIC
        if not _same(first.get(k), r["offline"]["safety"].get(k))
    ]


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, float) and isinstance(b, float):
        return math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-12) or (math.isnan(a) and math.isnan(b))
    return a == b


def _summary_line(i: int, r: dict[str, Any]) -> str:
    live, s = r["live"], r["offline"]["safety"]
    lat = live.get("latency_camera_to_ssm_ms", {})
    return (
        f"run {i}: exit {r['exit_code']}, {r['wall_s']:.0f} s; offline unsafe {s.get('unsafe_evaluations')}, "
        f"stopped {pct(s.get('stop_fraction'))} (truth-fed {pct(s.get('stop_fraction_truth_fed'))}); "
        f"live {live.get('camera_frames_in')} frames in / {live.get('meshes_out')} meshes out, camera -> "
        f"/ssm/status median {lat.get('median', math.nan):.0f} ms, p95 {lat.get('p95', math.nan):.0f} ms"
    )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=3, help="demo runs (the live figures vary between them)")
    ap.add_argument("--bag", default=str(REPO / "bags" / "demo_walk_past"))
    add_results_arguments(ap)
    args = ap.parse_args(argv)
    if args.runs < 1:
        ap.error("--runs must be at least 1")
    bag = Path(args.bag).resolve()
    runs = []
    with tempfile.TemporaryDirectory(prefix="bench-demo-") as tmp:
        for i in range(args.runs):
            runs.append(run_once(bag, Path(tmp) / f"run{i}"))
            print(_summary_line(i, runs[-1]), flush=True)
    differ = _check_deterministic(runs)
    if differ:
        print("the offline evaluation differed between runs: " + "; ".join(differ))
    bag_name = str(bag.relative_to(REPO)) if bag.is_relative_to(REPO) else bag.name  # (no machine's paths)
    write_requested(args, "demo", {"bag": bag_name, "runs": runs, "offline_differs": differ})
    return 1 if any(r["exit_code"] != 0 for r in runs) else 0


def _spread(xs: list[float], fmt: str = "{:.0f}") -> str:
    xs = [x for x in xs if isinstance(x, (int, float)) and math.isfinite(x)]
    if not xs:
        return "–"
    lo, hi = min(xs), max(xs)
    return fmt.format(lo) if fmt.format(lo) == fmt.format(hi) else f"{fmt.format(lo)}-{fmt.format(hi)}"


#: the command that writes the results file (shown when the file does not say)
CMD = "python benchmarks/bench_demo.py --runs 3 --results demo"


def format_table(doc: dict[str, Any], provenance_line: str) -> str:
    """The README's demo table from ``results/demo.json``: the offline figures of the first run, the live
    figures as the spread over the runs."""
    res = doc["results"]
    runs = res["runs"]
    off = runs[0]["offline"]
    s, t = off["safety"], off.get("timing_ms", {})
    acc = off.get("accuracy", {})
    mesh, skel = acc.get("mesh", {}), acc.get("skeleton", {})
    le = s.get("layer_errors", {})
    ex = s.get("stop_excess") or {}
    vis, hid = s.get("closest_point_visible") or {}, s.get("closest_point_occluded") or {}
    entries = s.get("stop_zone_entries") or []
    n = len(runs)
    lives = [r["live"] for r in runs]

    def live_lat(q: str) -> str:
        return _spread([lv.get("latency_camera_to_ssm_ms", {}).get(q, math.nan) for lv in lives])

    def thr(prefix: str) -> str:
        return _spread(
            [
                next((v for k, v in lv.get("throughput_hz", {}).items() if k.startswith(prefix)), math.nan)
                for lv in lives
            ],
            "{:.1f}",
        )

    def stage(name: str) -> str:
        return _spread([lv.get("stage_latency_ms", {}).get(name, {}).get("median", math.nan) for lv in lives])

    layer = "; ".join(
        f"{name} {cm(le[k]['overestimate_p95_m'])} / {cm(le[k]['overestimate_max_m'])} cm"
        for k, name in (
            ("mesh", "mesh"),
            ("person_points", "person points"),
            ("person_points_visible", "person points where the closest point is visible"),
        )
        if (le.get(k) or {}).get("frames")
    )
    codes = sorted({c for lv in lives for c in lv.get("node_exit_codes", {}).values()})
    died = sorted({d for lv in lives for d in lv.get("nodes_died_during_run", [])})

    def ms(name: str, digits: int = 1) -> str:
        d = t.get(name, {})
        return f"{d.get('median', math.nan):.{digits}f} / {d.get('p95', math.nan):.{digits}f} ms"

    same = (
        " (the others agree)"
        if not res.get("offline_differs")
        else " (they differed between runs: " + "; ".join(res["offline_differs"]) + ")"
    )
    rows = [
        ("detection rate", f"{100 * off['detection_rate']:.1f} % of {off['frames']} frames"),
        (
            "unsafe evaluations (strict: published scale above what the true distance allows, at any speed)",
            f"**{s['unsafe_evaluations']}** of {s['evaluations_judged']} frames; raw scale (before the latch) "
            f"{s['unsafe_raw_evaluations']}; robot-state evaluations between frames {s['unsafe_between_frames']}",
        ),
        (
            "stops due / given",
            f"{len(entries)} entr{'y' if len(entries) == 1 else 'ies'} into the true stop zone; longest time to "
            f"stop {s.get('time_to_stop_max_s', math.nan):.2f} s",
        ),
        (
            "stop fraction",
            f"**{pct(s['stop_fraction'])}** of the time; the same monitor fed the true geometry with `Z_d` = 0: "
            f"{pct(s['stop_fraction_truth_fed'])} (causal: {pct(s.get('stop_fraction_truth_fed_causal'))}); "
            f"fed the estimated separation with the true speed {pct(s.get('stop_fraction_true_speed'))}, the true "
            f"distance with the estimated speed {pct(s.get('stop_fraction_true_geometry'))}; the stops the "
            "truth-fed monitor does not make, in points of the time: restart latch "
            f"{100 * ex.get('restart_latch', 0):.0f}, fault {100 * ex.get('fault', 0):.0f}, speed "
            f"{100 * ex.get('speed', 0):.0f}, distance {100 * ex.get('distance', 0):.0f}, both "
            f"{100 * ex.get('both', 0):.0f}",
        ),
        (
            "min-distance error",
            f"median {cm(s['distance_error_median_abs_m'])} cm, p95 {cm(s['distance_error_p95_abs_m'])} cm, bias "
            f"{cm(s['distance_error_bias_m'])} cm (overestimated in {pct(s['distance_overestimated_fraction'])} of "
            f"frames); where the true closest point is visible: median {cm(vis.get('median_abs_m'))} cm, "
            f"overestimate p95 {cm(vis.get('overestimate_p95_m'))} cm ({vis.get('frames', 0)} frames); hidden: "
            f"{cm(hid.get('median_abs_m'))} / {cm(hid.get('overestimate_p95_m'))} cm ({hid.get('frames', 0)} frames)",
        ),
        ("each layer's own distance error (overestimate p95 / max)", layer or "–"),
        (
            "mesh MPJPE / hands (median)",
            f"{cm(mesh.get('mpjpe_median'))} / {cm(mesh.get('hands_median'))} cm (skeleton "
            f"{cm(skel.get('mpjpe_median'))} / {cm(skel.get('hands_median'))} cm; p95 {cm(mesh.get('mpjpe_p95'))} "
            f"vs {cm(skel.get('mpjpe_p95'))} cm)",
        ),
        (
            "offline throughput (median / p95 per frame)",
            f"{off.get('throughput_fps', math.nan):.1f} frames a second; network {ms('network')}, the mesh beyond "
            f"it {ms('mesh_beyond_network')} (of which the depth scene {ms('depth_scene')}), SSM {ms('ssm', 2)} per "
            "evaluation",
        ),
        (
            "live: frames in / meshes out",
            ", ".join(f"{lv.get('camera_frames_in')} / {lv.get('meshes_out')}" for lv in lives),
        ),
        (
            "live throughput, Hz",
            f"camera_ingest {thr('camera_ingest')}, mesh_recovery {thr('mesh_recovery')}, robot_twin "
            f"{thr('robot_twin')}, separation_monitor {thr('separation_monitor')}",
        ),
        (
            "live latency camera frame → `/ssm/status`",
            f"median {live_lat('median')} ms, p95 {live_lat('p95')} ms, p99 {live_lat('p99')} ms; per node (median): "
            f"camera_ingest {stage('camera_ingest')}, mesh_recovery {stage('mesh_recovery')}, separation_monitor "
            f"{stage('separation_monitor')} ms",
        ),
        (
            "node exits",
            ("all 0" if codes == [0] else "exit codes " + ", ".join(map(str, codes)))
            + (f"; died during a run: {', '.join(died)}" if died else ""),
        ),
    ]
    lines = ["| | |", "|---|---|", *(f"| {a} | {b} |" for a, b in rows), ""]
    spread = f"the live figures as the range over {n} runs" if n > 1 else "one run"
    lines.append(
        f"Measured {provenance_line}: `rgbd-ssm demo` on `{res['bag']}`, {spread}; the offline figures are those "
        f"of the first run{same} (`{doc.get('command') or CMD}`)."
    )
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(main())
