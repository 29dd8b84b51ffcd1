# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""The evaluation report of a run: ``index.html`` with PNG figures, and ``metrics.json``.

Beside them ``timeline.csv``: one row per evaluation (columns: ``evaluate.TIMELINE_COLUMNS``).
Figures: ``distance.png`` (the minimum distance over time, estimate vs ground truth, with S_p and the stop
events), ``speed_scale.png`` (the speed scale and the SSM state over time), ``views.png`` (top and front views
of the human mesh and the robot at a few frames with the closest-point line), and, with ground truth, the
mesh report's ``pelvis_trajectory.png``, ``right_hand_depth.png`` and ``joint_errors.png``
(:mod:`rgbd_human_ssm.tools.mesh_report`).
"""

from __future__ import annotations

import html
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from ..core.render import primitive_mesh
from ..core.robot_model import load_robot_model
from .evaluate import RunResult, safety_metrics, write_timeline
from .mesh_report import mesh_metrics, write_mesh_report

__all__ = ["run_metrics", "write_report", "format_run_summary", "compare_metrics"]


def _stats(a: list[float]) -> dict[str, float]:
    x = np.asarray([v for v in a if math.isfinite(v)])
    if not x.size:
        return {"median": math.nan, "p95": math.nan, "p99": math.nan}
    return {k: float(np.percentile(x, q)) for k, q in (("median", 50), ("p95", 95), ("p99", 99))}


def run_metrics(r: RunResult) -> dict[str, Any]:
    """All the report's numbers as a JSON-able dict."""
    states = np.asarray(r.eval_state)
    m: dict[str, Any] = {
        "bag": r.bag,
        "frames": r.frames,
        "detection_rate": r.detected / r.frames if r.frames else math.nan,
        "tracked_fraction": float(np.mean([s.startswith("tracked") for s in r.frame_status])) if r.frames else math.nan,
        "evaluations": len(r.eval_t),
        "state_fractions": {s: float(np.mean(states == s)) for s in ("CLEAR", "WARNING", "REDUCED", "STOP")}
        if len(states)
        else {},
        "min_estimated_distance_m": float(np.min(r.eval_distance)) if r.eval_distance else math.nan,
        "timing_ms": {
            "network": _stats(r.ms_network),
            "mesh_beyond_network": _stats(r.ms_mesh),
            "ssm": _stats(r.ms_ssm),
            "depth_scene": _stats(r.ms_scene),
        },
        "throughput_fps": r.frames / r.wall_s if r.wall_s > 0 else math.nan,
        "realtime_factor": r.bag_s / r.wall_s if r.wall_s > 0 else math.nan,
        "rejected_joint_states": r.rejected_joint_states,
        "withheld_frames": sum(r.withheld_frames.values()),
        "refuted_detections": r.refuted,
        "layers": list(r.layers),
        "background": r.background,
        "closest_layer_counts": dict(r.layer_counts),
        "withheld_reasons": dict(r.withheld_frames),
        "safety": safety_metrics(r),
    }
    if r.mesh_eval is not None:
        m["accuracy"] = mesh_metrics(r.mesh_eval)
    return m


def format_run_summary(m: dict[str, Any]) -> str:
    """The terminal table."""
    s = m.get("safety", {})
    t = m["timing_ms"]
    lines = [
        f"frames {m['frames']}, detection rate {100 * m['detection_rate']:.1f} %, "
        f"{m['throughput_fps']:.1f} frames/s ({m['realtime_factor']:.2f}x real time)",
        "states: " + ", ".join(f"{k} {100 * v:.0f} %" for k, v in m["state_fractions"].items()),
        f"closest estimated approach {m['min_estimated_distance_m']:.3f} m",
        "layers: "
        + ", ".join(m.get("layers", []))
        + (f" (background {m['background']})" if m.get("background") else "")
        + "; closest: "
        + (", ".join(f"{k} {v}" for k, v in m.get("closest_layer_counts", {}).items()) or "none"),
    ]
    if m.get("withheld_frames"):
        lines.append(
            f"no human/mesh for {m['withheld_frames']} frames (a person in view not accounted for; the monitor "
            "stops once its human data is older than human_timeout): "
            + "; ".join(f"{n} x {why}" for why, n in m.get("withheld_reasons", {}).items())
        )
    if m.get("refuted_detections"):
        lines.append(
            f"detections refuted by the depth: {m['refuted_detections']} (every measured keypoint on the empty "
            "cell or the robot: nobody)"
        )
    if s:
        first = s["unsafe_events"][0] if s["unsafe_events"] else None
        where = (
            f" (first at t = {first['t_s']:.2f} s: scale {first['scale']:.2f} > safe {first['true_safe_scale']:.2f}, "
            f"{first['true_part'] or '?'} - {first['true_link'] or '?'})"
            if first
            else ""
        )
        lines += [
            f"safety: unsafe evaluations {s['unsafe_evaluations']} of {s['evaluations_judged']} (published scale "
            f"above what the true distance allows, at any speed){where}; raw scale {s['unsafe_raw_evaluations']}; "
            f"between frames {s['unsafe_between_frames']}",
            f"stop zone: {s['crossings']} entries, longest time to stop {s['time_to_stop_max_s']:.3f} s, "
            f"{s['frames_stop_due_but_moving']} frames moving while a stop was due",
            f"productivity: stopped {100 * s['stop_fraction_frames']:.0f} % of the time; the same monitor fed the "
            f"true geometry (Z_d = 0) {100 * s['stop_fraction_truth_fed']:.0f} % (with the true speed of the past "
            f"0.3 s, as a causal monitor measures it: {100 * s.get('stop_fraction_truth_fed_causal', math.nan):.0f} %)"
            f"; with the true human speed "
            f"alone {100 * s['stop_fraction_true_speed']:.0f} %, the true distance alone "
            f"{100 * s['stop_fraction_true_geometry']:.0f} %",
            "stops the truth-fed monitor does not make, % of the time: "
            + ", ".join(f"{k.replace('_', ' ')} {100 * v:.0f}" for k, v in s.get("stop_excess", {}).items()),
            f"min-distance error: median |e| {s['distance_error_median_abs_m'] * 100:.1f} cm, p95 "
            f"{s['distance_error_p95_abs_m'] * 100:.1f} cm, bias {s['distance_error_bias_m'] * 100:+.1f} cm "
            f"(overestimated in {100 * s['distance_overestimated_fraction']:.0f} % of {s['distance_error_frames']})",
            _visible_line(s),
        ]
    if "accuracy" in m:
        me, sk = m["accuracy"]["mesh"]["all"], m["accuracy"]["skeleton"]["all"]
        lines.append(
            f"accuracy (cm): mesh MPJPE {me['mpjpe_median'] * 100:.1f} / {me['mpjpe_p95'] * 100:.1f} (median / p95), "
            f"hands {me['hands_median'] * 100:.1f}; skeleton {sk['mpjpe_median'] * 100:.1f} / "
            f"{sk['mpjpe_p95'] * 100:.1f}, hands {sk['hands_median'] * 100:.1f}"
        )
    lines.append(
        f"per frame (ms, median / p95): network {t['network']['median']:.1f} / {t['network']['p95']:.1f}, "
        f"mesh beyond it {t['mesh_beyond_network']['median']:.1f} / {t['mesh_beyond_network']['p95']:.1f}, "
        f"SSM evaluation {t['ssm']['median']:.2f} / {t['ssm']['p95']:.2f}"
    )
    return "\n".join(lines)


def _visible_line(s: dict[str, Any]) -> str:
    """The distance error where the true closest point is visible, and where it is hidden."""
    parts = []
    for key, name in (("closest_point_visible", "visible"), ("closest_point_occluded", "hidden")):
        e = s[key]
        parts.append(
            f"{name}: median |e| {100 * e['median_abs_m']:.1f} cm, overestimate p95 "
            f"{100 * e['overestimate_p95_m']:.1f} cm ({e['frames']} frames)"
        )
    return "closest point " + "; ".join(parts)


def _flatten(d: dict[str, Any], prefix: str = "") -> dict[str, float]:
    out: dict[str, float] = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out |= _flatten(v, key + ".")
        elif isinstance(v, (int, float)) and not isinstance(v, bool):
            out[key] = float(v)
    return out


def compare_metrics(a: dict[str, Any], b: dict[str, Any], names: tuple[str, str] = ("A", "B")) -> str:
    """Two runs' numbers side by side (every numeric figure both have)."""
    fa, fb = _flatten(a), _flatten(b)
    keys = [k for k in fa if k in fb and "per_joint" not in k]
    w = max(len(k) for k in keys) if keys else 10
    lines = [f"{'figure':<{w}} {names[0]:>14} {names[1]:>14}"]
    lines += [f"{k:<{w}} {fa[k]:14.4f} {fb[k]:14.4f}" for k in keys]
    return "\n".join(lines)


def write_report(r: RunResult, out_dir: str | Path, urdf: str) -> dict[str, Any]:
    """Write ``metrics.json``, the figures and ``index.html`` into ``out_dir``; returns the metrics."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import PolyCollection

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    m = run_metrics(r)
    figs = []
    if r.mesh_eval is not None:  # its figures (and its metrics.json, replaced below by the run's)
        write_mesh_report(r.mesh_eval, out)
        figs += [
            ("pelvis_trajectory.png", "Pelvis trajectory: mesh, skeleton baseline, ground truth"),
            ("right_hand_depth.png", "Right hand depth in the camera: mesh vs skeleton vs ground truth"),
            ("joint_errors.png", "Joint error per joint, mesh vs skeleton"),
        ]
    (out / "metrics.json").write_text(json.dumps(m, indent=2, allow_nan=True) + "\n")
    write_timeline(r, out / "timeline.csv")
    # distance over time
    fig, ax = plt.subplots(figsize=(11, 4))
    et = np.asarray(r.eval_t)
    ed = np.asarray(r.eval_distance, dtype=float)
    ax.plot(et, np.where(np.isfinite(ed), ed, np.nan), lw=1, label="estimated min distance")
    if r.has_truth:
        ax.plot(r.frame_t, r.frame_true_distance, "k-", lw=1.5, label="true min distance")
        ax.plot(r.frame_t, r.frame_true_sp, "r--", lw=1, label="true S_p")
    ax.plot(et, r.eval_sp, "m:", lw=1, label="S_p used by the monitor")
    stop = np.asarray(r.eval_stop, dtype=bool)
    if stop.any():
        ax.fill_between(et, 0, 1, where=stop, transform=ax.get_xaxis_transform(), color="red", alpha=0.12, label="stop")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("m")
    ax.set_ylim(bottom=0)
    ax.set_title("minimum human-robot distance")
    ax.legend(fontsize=8, loc="upper right")
    fig.tight_layout()
    fig.savefig(out / "distance.png", dpi=110)
    plt.close(fig)
    figs.append(("distance.png", "Minimum distance over time: estimate, ground truth, S_p, stop events"))
    # speed scale and state
    fig, ax = plt.subplots(figsize=(11, 3))
    ax.plot(et, r.eval_scale, label="speed scale")
    code = {"CLEAR": 3, "WARNING": 2, "REDUCED": 1, "STOP": 0}
    ax2 = ax.twinx()
    ax2.plot(et, [code[s] for s in r.eval_state], "k.", ms=1.5, alpha=0.5)
    ax2.set_yticks(list(code.values()), list(code))
    ax.set_xlabel("time (s)")
    ax.set_ylabel("speed scale")
    ax.set_ylim(-0.05, 1.05)
    ax.set_title("speed scale (line) and SSM state (dots)")
    fig.tight_layout()
    fig.savefig(out / "speed_scale.png", dpi=110)
    plt.close(fig)
    figs.append(("speed_scale.png", "Speed scale and SSM state over time"))
    # views
    if r.views:
        model = load_robot_model(urdf)
        shapes = model.collision_shapes
        fig, axes = plt.subplots(2, len(r.views), figsize=(3.6 * len(r.views), 7), squeeze=False)
        for j, v in enumerate(r.views):
            polys = []  # the robot's collision shapes as triangles, in world
            for k, s in enumerate(shapes):
                V, Fs = primitive_mesh(s.kind, s.size, s.radius, s.length, s.vertices, s.faces)
                Tk = v["shape_poses"][k]  # T_world_shape
                polys.append((np.asarray(V) @ Tk[:3, :3].T + Tk[:3, 3])[np.asarray(Fs)])
            tris = np.concatenate(polys)  # (n, 3, 3)
            for row, (a, b, name) in enumerate(((0, 1, "top (x-y)"), (0, 2, "front (x-z)"))):
                ax = axes[row, j]
                ax.add_collection(
                    PolyCollection(tris[:, :, [a, b]], facecolors="tab:orange", edgecolors="none", alpha=0.25)
                )
                ax.plot([], [], "s", color="tab:orange", alpha=0.5, ms=6, label="robot")
                if v["vertices"] is not None:
                    ax.scatter(v["vertices"][:, a], v["vertices"][:, b], s=0.3, c="tab:blue", label="human mesh")
                if v["line"] is not None:
                    ph, pr = v["line"]
                    ax.plot([ph[a], pr[a]], [ph[b], pr[b]], "r-", lw=2, label="closest points")
                ax.set_aspect("equal", adjustable="datalim")
                ax.set_title(
                    f"t = {v['t']:.1f} s, {name}\nd = {v['distance']:.2f} m (true {v['true_distance']:.2f})", fontsize=8
                )
                ax.tick_params(labelsize=7)
        axes[0, 0].legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(out / "views.png", dpi=100)
        plt.close(fig)
        figs.append(("views.png", "Top and front views of the human mesh and the robot with the closest-point line"))
    rows = "".join(
        f"<tr><td>{html.escape(k)}</td><td>{v:.4g}</td></tr>" for k, v in _flatten(m).items() if "per_joint" not in k
    )
    body = "".join(f"<h3>{html.escape(c)}</h3><img src='{f}' style='max-width:100%'>" for f, c in figs)
    summary = html.escape(format_run_summary(m))
    (out / "index.html").write_text(
        "<!doctype html><html><head><meta charset='utf-8'><title>rgbd_human_ssm evaluation</title></head><body>"
        f"<h1>Evaluation of {html.escape(r.bag)}</h1><pre>{summary}</pre>{body}"
        f"<h2>All figures</h2><table border='1' cellpadding='3'>{rows}</table></body></html>\n"
    )
    return m
