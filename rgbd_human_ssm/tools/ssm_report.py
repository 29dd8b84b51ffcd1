# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""The evaluation report of a run: ``index.html``, ``metrics.json``, ``timeline.csv``, figures and 3D scenes.

``index.html`` leads with the verdict (:func:`verdict`: kept safe or not by the strict rule, the stop
fraction against the true-geometry baseline, the worst moment with its body part and link), then the run
over time (``timeline.png``, :mod:`.report_figures`; offline and live side by side when the live graph's
recorded series is given), the stop episodes with their causes, an interactive 3D view of chosen frames
(plotly inline, offline) with one ``scene_<k>_t<time>.glb`` each (:mod:`.scene_export`), ``views.png`` (top
and front views, m), the mesh report's figures with ground truth (:mod:`.mesh_report`), the context
(parameters, version, commit, date, machine) and every figure with its unit. Units: positions in m;
distances, S_p and errors in cm. ``timeline.csv``: one row per evaluation (``evaluate.TIMELINE_COLUMNS``).
"""

from __future__ import annotations

import html
import json
import math
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np

from ..core.contracts import SsmState
from ..core.robot_model import RobotModel, load_robot_model
from .evaluate import RunResult, safety_metrics, write_timeline
from .mesh_report import mesh_metrics, write_mesh_report
from .report_figures import as_float

__all__ = ["run_metrics", "write_report", "format_run_summary", "compare_metrics", "verdict"]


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
        "mode": r.mode,  # evaluate.MODES: ssm, robot_fixed, perception_only (no robot, no SSM evaluated)
        "mode_note": r.mode_note,  # the mode in one line (evaluate.MODE_NOTES)
        "robot_fixed_at": dict(r.robot_fixed_at),  # robot_fixed: joint -> position, rad or m
        "calibration": r.calibration,  # the calibration file used
        "frames": r.frames,
        "detection_rate": r.detected / r.frames if r.frames else math.nan,
        "tracked_fraction": float(np.mean([s.startswith("tracked") for s in r.frame_status])) if r.frames else math.nan,
        "evaluations": len(r.eval_t),
        "state_fractions": {s.value: float(np.mean(states == s.value)) for s in SsmState} if len(states) else {},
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
        # every person tracked (core/multi_recovery.py): frames by the people placed in them, the tracks started
        "people": {
            "frames_by_count": {str(n): int(c) for n, c in sorted(Counter(r.people).items())},
            "max_in_a_frame": max(r.people, default=0),
            "tracks": r.tracks_born,
        },
        "floor": r.floor,  # the floor check against the calibration (core/floor.py)
        "safety": safety_metrics(r),
    }
    if r.mesh_eval is not None:
        m["accuracy"] = mesh_metrics(r.mesh_eval)
    if m["safety"]:
        m["safety"]["closest_true_approach"] = _closest_true_approach(r.timeline)
    return m


def _closest_true_approach(timeline: list[dict[str, Any]]) -> dict[str, Any] | None:
    """The judged camera frame with the smallest true distance: its time, true and estimated distance (m),
    true body part and link, and what the monitor did (state, scale, the scale the truth allows)."""
    rows = [r for r in timeline if r.get("kind") == "frame" and "true_safe_scale" in r]
    rows = [r for r in rows if isinstance(r.get("true_distance_m"), float) and math.isfinite(r["true_distance_m"])]
    if not rows:
        return None
    w = min(rows, key=lambda r: r["true_distance_m"])
    est = w.get("est_distance_m")
    return {
        "t_s": float(w["t_s"]),
        "true_distance_m": float(w["true_distance_m"]),
        "est_distance_m": float(est) if isinstance(est, (int, float)) else math.nan,
        "true_part": str(w.get("true_part") or ""),
        "true_link": str(w.get("true_link") or ""),
        "state": str(w.get("state", "")),
        "scale": float(w["scale"]),
        "true_safe_scale": float(w["true_safe_scale"]),
    }


def format_run_summary(m: dict[str, Any]) -> str:
    """The terminal table."""
    s = m.get("safety", {})
    t = m["timing_ms"]
    lines = [
        f"frames {m['frames']}, detection rate {100 * m['detection_rate']:.1f} %, "
        f"{m['throughput_fps']:.1f} frames/s ({m['realtime_factor']:.2f}x real time)",
        "states: " + ", ".join(f"{k} {100 * v:.0f} %" for k, v in m["state_fractions"].items()),
        _approach_line(m),
        "layers: "
        + ", ".join(m.get("layers", []))
        + (f" (background {m['background']})" if m.get("background") else "")
        + "; closest: "
        + (", ".join(f"{k} {v}" for k, v in m.get("closest_layer_counts", {}).items()) or "none"),
    ]
    if m.get("mode", "ssm") != "ssm":  # a camera-only run says so first; perception only has no SSM lines
        ssm_lines = ("states:", "closest approach", "layers:")
        lines = [m["mode_note"]] + [
            ln for ln in lines if m["mode"] != "perception_only" or not ln.startswith(ssm_lines)
        ]
    if m.get("withheld_frames"):
        lines.append(
            f"no human/mesh for {m['withheld_frames']} frames (a person in view not accounted for; the monitor "
            "stops once its human data is older than human_timeout): "
            + "; ".join(f"{n} x {why}" for why, n in m.get("withheld_reasons", {}).items())
        )
    ppl = m.get("people", {})
    if ppl.get("tracks"):
        lines.append(
            f"people: {ppl['tracks']} track(s), at most {ppl['max_in_a_frame']} in a frame; frames by people placed: "
            + ", ".join(f"{n}: {c}" for n, c in ppl.get("frames_by_count", {}).items())
        )
    for src in ("background", "feet"):
        f = (m.get("floor") or {}).get(src) or {}
        if f.get("floor_found"):
            lines.append(
                f"floor check ({f['source']}): camera height {f['camera_height_measured_m']:.3f} m measured, "
                f"{f['camera_height_calibrated_m']:.3f} m calibrated ({100 * f['height_error_m']:+.1f} cm), tilt "
                f"{f['tilt_deg']:.2f} deg: "
                + ("FLAGGED: " + "; ".join(f["reasons"]) if f["flagged"] else "agrees with the calibration")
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


def _approach_line(m: dict[str, Any]) -> str:
    """The closest approach, estimated and (with ground truth) true, in cm."""
    est = m["min_estimated_distance_m"]
    true = m.get("safety", {}).get("min_true_distance_m")
    line = f"closest approach: estimated {_cm(est)}"
    return line + (f", true {_cm(true)}" if true is not None else " (no ground truth)")


def _cm(v: float | None, nd: int = 1) -> str:
    """A length in m as "12.3 cm"; inf as "nobody in view", nan/None as "n/a"."""
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "n/a"
    if math.isinf(v):
        return "nobody in view"
    return f"{100 * v:.{nd}f} cm"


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


def verdict(m: dict[str, Any]) -> dict[str, Any]:
    """The report's first answer, from :func:`run_metrics`'s dict: ``status`` "safe" | "unsafe" |
    "not judged", a one-line ``headline``, and ``lines`` (unsafe evaluations by the strict rule, stop
    fraction against the true-geometry baseline, the worst moment with its body part and link)."""
    s = m.get("safety", {})
    if m.get("mode") == "perception_only":
        return {
            "status": "not judged",
            "headline": "Perception only: no robot, so no speed-and-separation monitoring was evaluated",
            "lines": [],
        }
    if not s:
        return {
            "status": "not judged",
            "headline": "Not judged: the bag has no ground truth, so the monitor's speed cannot be checked against "
            "the true distance. The figures below show what the monitor did.",
            "lines": [f"Stopped {_pct(m.get('state_fractions', {}).get(SsmState.STOP.value))} of the evaluations."],
        }
    n_bad = s["unsafe_evaluations"] + s["unsafe_between_frames"]
    lines = [
        f"Unsafe evaluations: <b>{s['unsafe_evaluations']}</b> of {s['evaluations_judged']} camera frames judged, and "
        f"<b>{s['unsafe_between_frames']}</b> robot-state evaluations between frames (unsafe: the published speed "
        "scale exceeds the largest scale the true distance and the true human speed allow, at any speed, not "
        "only at full speed).",
        f"Productivity: the robot was stopped <b>{_pct(s['stop_fraction_frames'])}</b> of the time; the same "
        f"monitor fed the true geometry (Z_d = 0) {_pct(s['stop_fraction_truth_fed'])} (with the true speed "
        f"of the past 0.3 s, as a causal monitor: {_pct(s.get('stop_fraction_truth_fed_causal'))}). The extra stops by "
        "cause, % of the time: "
        + ", ".join(f"{k.replace('_', ' ')} {100 * v:.0f}" for k, v in s.get("stop_excess", {}).items())
        + ".",
    ]
    if n_bad:
        first = s["unsafe_events"][0] if s["unsafe_events"] else None
        worst = max(s["unsafe_events"], key=lambda e: e["scale"] - e["true_safe_scale"]) if s["unsafe_events"] else None
        for name, e in (("First", first), ("Worst", worst)):
            if e is not None:
                lines.append(
                    f"{name} unsafe moment: t = {e['t_s']:.2f} s, scale {e['scale']:.2f} where the true distance "
                    f"{_cm(as_float(e['true_distance_m']))} allows {e['true_safe_scale']:.2f}; closest "
                    f"{html.escape(str(e['true_part'] or '?'))} to {html.escape(str(e['true_link'] or '?'))} (the "
                    f"monitor estimated {_cm(as_float(e['est_distance_m']))}, "
                    f"{html.escape(str(e['layer'] or '?'))} layer)."
                )
    w = s.get("closest_true_approach")
    if w:
        lines.append(
            f"Closest true approach: {_cm(w['true_distance_m'])} at t = {w['t_s']:.2f} s, "
            f"{html.escape(w['true_part'] or '?')} to {html.escape(w['true_link'] or '?')}; the monitor estimated "
            f"{_cm(w['est_distance_m'])} and was in {html.escape(w['state'])} (scale {w['scale']:.2f}, allowed "
            f"{w['true_safe_scale']:.2f})."
        )
    ok = n_bad == 0
    return {
        "status": "safe" if ok else "unsafe",
        "headline": "The person was kept safe" if ok else "The person was NOT kept safe",
        "lines": lines,
    }


def _pct(v: float | None) -> str:
    return "n/a" if v is None or not math.isfinite(v) else f"{100 * v:.0f} %"


def _table(head: list[str], rows: list[list[str]]) -> str:
    th = "".join(f"<th>{html.escape(h)}</th>" for h in head)
    body = "".join("<tr>" + "".join(f"<td>{c}</td>" for c in r) + "</tr>" for r in rows)
    return f"<table><thead><tr>{th}</tr></thead><tbody>{body}</tbody></table>"


def _all_figures_rows(m: dict[str, Any]) -> list[list[str]]:
    """Every numeric figure, lengths (keys ending in ``_m``) in cm as in the text, each with its unit."""
    rows = []
    for k, v in _flatten(m).items():
        if "per_joint" in k or k.startswith("live.series"):
            continue
        leaf = k.rsplit(".", 1)[-1]
        if leaf.endswith("_m") and math.isfinite(v):
            rows.append([html.escape(k[:-2]), f"{100 * v:.4g}", "cm"])
        elif leaf.endswith("_m"):
            rows.append([html.escape(k[:-2]), "nobody in view" if math.isinf(v) else "n/a", "cm"])
        else:
            unit = next((u for suf, u in _UNITS if leaf.endswith(suf)), "")
            rows.append([html.escape(k), f"{v:.4g}" if math.isfinite(v) else "n/a", unit])
    return rows


#: the files a report writes (beside the scenes ``scene_<k>_t<time>.glb``), and those older releases wrote
REPORT_FILES = (
    "index.html", "metrics.json", "timeline.csv", "timeline.png", "views.png", "pelvis_trajectory.png",
    "right_hand_depth.png", "joint_errors.png", "distance.png", "speed_scale.png",
)  # fmt: skip

_UNITS = (("_ms", "ms"), ("_s", "s"), ("_mps", "m/s"), ("_hz", "Hz"), ("fraction", "0..1"), ("_fps", "frames/s"))

_CSS = """
body{font-family:system-ui,sans-serif;max-width:1200px;margin:1em auto;padding:0 1em;color:#222}
.verdict{border-radius:8px;padding:0.6em 1.2em;margin:1em 0}
.verdict.safe{background:#e6f4ea;border:2px solid #2ca02c}
.verdict.unsafe{background:#fde8e8;border:2px solid #d62728}
.verdict.not-judged{background:#f1f1f1;border:2px solid #888}
.verdict h2{margin:0.3em 0}
table{border-collapse:collapse;font-size:0.9em;margin:0.5em 0}
td,th{border:1px solid #ccc;padding:2px 8px;text-align:left}
.sxs{display:flex;gap:1em;flex-wrap:wrap}.sxs>div{flex:1;min-width:420px}
img{max-width:100%}pre{background:#f7f7f7;padding:0.5em;overflow-x:auto}
.small{font-size:0.85em;color:#555}
"""


def _context_rows(m: dict[str, Any], r: RunResult) -> list[list[str]]:
    from dataclasses import asdict

    from .provenance import provenance

    prov = provenance()
    m["provenance"] = prov
    rows = [
        ["bag", html.escape(r.bag)],
        ["rgbd_human_ssm version", html.escape(str(prov["version"]))],
        ["commit", html.escape((prov["commit"] or "not a git clone") + (" (modified)" if prov["dirty"] else ""))],
        ["date (UTC)", html.escape(prov["date_utc"])],
        [
            "machine",
            html.escape(f"{prov['machine']}, {prov['cpus']} CPUs, {prov['memory_gib']} GiB, {prov['platform']}"),
        ],
        ["run mode", html.escape(str(m.get("mode", "ssm")))],
        [
            "layers",
            html.escape(
                ", ".join(m.get("layers", [])) + (f" (background {m['background']})" if m.get("background") else "")
            ),
        ],
    ]
    cfg = r.config
    if cfg is not None:
        p = asdict(cfg.ssm)
        units = {"T_r": "s", "T_s": "s", "a_max": "m/s²", "v_max": "m/s", "a_h": "m/s²", "v_h_floor": "m/s",
                 "v_h_unknown": "m/s", "ramp_up": "1/s", "restart_clear_time": "s", "restart_mode": ""}  # fmt: skip
        for k, v in p.items():
            u = units.get(k, "m")
            val = f"{v}" if isinstance(v, str) else (f"{100 * v:.3g} cm" if u == "m" else f"{v:g} {u}".strip())
            rows.append([f"SSM {html.escape(k)}", html.escape(val)])
        rows += [
            ["monitor human_timeout", f"{cfg.human_timeout:g} s"],
            ["monitor robot_timeout", f"{cfg.robot_timeout:g} s"],
            ["monitor max_rate", f"{cfg.max_rate:g} Hz"],
            [
                "part padding",
                html.escape(", ".join(f"{k} {100 * v:.3g} cm" for k, v in cfg.part_padding.items()) or "none"),
            ],
            [
                "link padding",
                html.escape(", ".join(f"{k} {100 * v:.3g} cm" for k, v in cfg.link_padding.items()) or "none"),
            ],
        ]
    return rows


def _episodes_html(series: Any) -> str:
    from .report_figures import cause_fractions, stop_episodes

    eps = stop_episodes(series)
    if not eps:
        return "<p>The robot never stopped.</p>"
    rows = []
    for e in eps[:40]:
        held = ", ".join(f"{k} {v:.2f} s" for k, v in sorted(e["held_s"].items(), key=lambda kv: -kv[1]))
        rows.append(
            [f"{e['start_s']:.2f}", f"{e['end_s']:.2f}" + (" (end of run)" if e["ends_run"] else ""),
             f"{e['duration_s']:.2f}", html.escape(e["cause"]), html.escape(e["reason"]), html.escape(held)]
        )  # fmt: skip
    more = f"<p class='small'>{len(eps) - 40} more in timeline.csv.</p>" if len(eps) > 40 else ""
    fr = cause_fractions(series)
    share = ", ".join(f"{html.escape(k)} {100 * v:.0f} %" for k, v in fr.items())
    first = eps[0]
    lead = ""
    if first["start_s"] <= (series.t[0] if len(series.t) else 0) + 1e-9:
        lead = (
            f"<p>The robot is stopped from the start: <i>{html.escape(first['reason'])}</i>. The monitor stops "
            "until it has human data (it cannot tell an empty cell from a person it has not seen yet), and once "
            "stopped the restart rule holds the stop until the cause has been clear for restart_clear_time "
            f"(automatic restart) or until the restart service is called (manual).</p>"
        )
    return (
        lead
        + f"<p>Time in each state (stops by cause): {share}.</p>"
        + _table(["from (s)", "to (s)", "duration (s)", "cause at the start", "reason at the start", "held by"], rows)
        + more
    )


def _views_png(r: RunResult, model: RobotModel | None, path: Path) -> bool:
    """Top and front views (axes in m) of the sampled frames, with the closest-point line."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import PolyCollection

    views = [v for v in r.views if v.get("why", "sampled") == "sampled"]
    if not views or model is None:
        return False
    from .scene_export import robot_triangles

    fig, axes = plt.subplots(2, len(views), figsize=(3.6 * len(views), 7), squeeze=False)
    for j, v in enumerate(views):
        tris = np.concatenate([V[F] for V, F in robot_triangles(model, v["shape_poses"])])
        for row, (a, b, name) in enumerate(((0, 1, "top"), (0, 2, "front"))):
            ax = axes[row, j]
            ax.add_collection(
                PolyCollection(tris[:, :, [a, b]], facecolors="tab:orange", edgecolors="none", alpha=0.25)
            )
            ax.plot([], [], "s", color="tab:orange", alpha=0.5, ms=6, label="robot")
            if v["vertices"] is not None:
                P = v["vertices"][::7]
                ax.scatter(P[:, a], P[:, b], s=0.3, c="tab:blue", label="human mesh")
            if v["line"] is not None:
                ph, pr = v["line"]
                ax.plot([ph[a], pr[a]], [ph[b], pr[b]], "r-", lw=2, label="closest points")
            ax.set_aspect("equal", adjustable="datalim")
            ax.set_xlabel("x (m)", fontsize=7)
            ax.set_ylabel(("y" if b == 1 else "z") + " (m)", fontsize=7)
            ax.set_title(
                f"t = {v['t']:.1f} s, {name}\nestimated {_cm(v['distance'])}, true {_cm(v['true_distance'])}",
                fontsize=8,
            )
            ax.tick_params(labelsize=7)
    axes[0, 0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return True


def _scenes(r: RunResult, model: RobotModel | None, out: Path) -> tuple[str, list[str]]:
    """The interactive 3D view (a plotly div, the library inline: it works offline) of the kept views, and
    one ``scene_<k>.glb`` each. Returns (html, glb file names)."""
    if not r.views or model is None:
        return "", []
    from .scene_export import Scene, robot_triangles, scene_glb, scenes_figure

    scenes, files = [], []
    for k, v in enumerate(sorted(r.views, key=lambda v: v["t"])):
        label = (
            f"t = {v['t']:.2f} s ({v.get('why', 'sampled')}): estimated {_cm(v['distance'])}, "
            f"true {_cm(v['true_distance'])}"
        )
        V = v["vertices"]
        faces = None
        if V is not None and r.faces is not None:  # every person's block indexed by the body's triangles
            nv = int(r.faces.max()) + 1
            faces = np.concatenate([r.faces + j * nv for j in range(max(1, len(V) // nv))])
        sc = Scene(label, V, faces, robot_triangles(model, v["shape_poses"]), dict(v.get("points") or {}), v["line"])
        scenes.append(sc)
        name = f"scene_{k}_t{v['t']:.2f}.glb"
        (out / name).write_bytes(scene_glb(sc))
        files.append(name)
    import plotly.io as pio

    fig = scenes_figure(scenes)
    div = pio.to_html(fig, full_html=False, include_plotlyjs=True, div_id="scene3d", config={"displaylogo": False})
    return div, files


def write_report(
    r: RunResult,
    out_dir: str | Path,
    urdf: str,
    live: dict[str, Any] | None = None,
    live_series: Any | None = None,
) -> dict[str, Any]:
    """Write ``metrics.json``, ``timeline.csv``, the figures, the 3D scenes and ``index.html`` into ``out_dir``;
    returns the metrics. ``live``: the live graph's figures (``rgbd-ssm demo``), shown beside the offline
    evaluation, with ``live_series`` (a :class:`report_figures.Series` of its recorded ``/ssm/status``)."""
    from .report_figures import series_from_timeline, timeline_figure

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    # what an earlier report wrote into the same folder (the 3D scenes are named by their times, and older
    # releases wrote distance.png and speed_scale.png): gone, so that the folder holds this run only
    for old in [*out.glob("scene_*_t*.glb"), *(out / f for f in REPORT_FILES)]:
        old.unlink(missing_ok=True)
    m = run_metrics(r)
    if live is not None:
        m["live"] = live
    v = verdict(m)
    m["verdict"] = {"status": v["status"], "headline": v["headline"]}
    figs: list[tuple[str, str]] = []
    if r.mesh_eval is not None:  # its figures (and its metrics.json, replaced below by the run's)
        write_mesh_report(r.mesh_eval, out)
        figs += [
            ("pelvis_trajectory.png", "Pelvis trajectory: mesh, skeleton baseline, ground truth"),
            ("right_hand_depth.png", "Right hand depth in the camera: mesh vs skeleton vs ground truth"),
            ("joint_errors.png", "Joint error per joint, mesh vs skeleton"),
        ]
    write_timeline(r, out / "timeline.csv")
    offline = series_from_timeline(r.timeline, "offline evaluation (deterministic, the bag's clock)")
    runs = [offline] + ([live_series] if live_series is not None else [])
    sections = []
    if offline.t.size:
        timeline_figure(runs, out / "timeline.png")
        sections.append(
            "<h2>Over time</h2><p>Distance and S_p (cm), the speed scale (and, with ground truth, the largest "
            "scale the true distance allows: the published scale above that line is unsafe), and the state with "
            "the cause of each stop."
            + (
                " Left: the offline evaluation; right: the live graph over DDS, from its recorded outputs."
                if live_series is not None
                else ""
            )
            + "</p><img src='timeline.png' alt='distance, S_p, scale and state over time'>"
            + "<h2>Why the robot stopped</h2>"
            + (
                (
                    "<div class='sxs'><div><h3>Offline</h3>"
                    + _episodes_html(offline)
                    + "</div><div><h3>Live</h3>"
                    + _episodes_html(live_series)
                    + "</div></div>"
                )
                if live_series is not None
                else _episodes_html(offline)
            )  # fmt: skip
        )
    model = load_robot_model(urdf) if r.views else None  # (the views' robot: parsed once for both figures)
    scene_div, glbs = _scenes(r, model, out)
    if scene_div:
        links = ", ".join(f"<a href='{f}'>{f}</a>" for f in glbs)
        sections.append(
            "<h2>3D scenes</h2><p>Drag to rotate, scroll to zoom, the menu picks the frame (positions in m, world "
            "frame). The same scenes as glTF for any 3D viewer: " + links + ". Any frame of a recorded run: "
            "<code>rgbd-ssm scene OUTPUTS_BAG --at T -o scene.glb</code>.</p>" + scene_div
        )
    if _views_png(r, model, out / "views.png"):
        figs.append(
            ("views.png", "Top and front views (m) of the human mesh and the robot with the closest-point line")
        )
    if live is not None:
        from .demo import format_live

        sections.append(f"<h2>Live graph over DDS</h2><pre>{html.escape(format_live(live))}</pre>")
    sections += [f"<h3>{html.escape(c)}</h3><img src='{f}' alt='{html.escape(c)}'>" for f, c in figs]
    sections.append(f"<h2>Summary (as printed)</h2><pre>{html.escape(format_run_summary(m))}</pre>")
    sections.append("<h2>Context</h2>" + _table(["", ""], _context_rows(m, r)))
    sections.append(
        "<h2>All figures</h2><p class='small'>Lengths in cm; speeds m/s; times s (ms where named).</p>"
        + _table(["figure", "value", "unit"], _all_figures_rows(m))
    )
    (out / "metrics.json").write_text(json.dumps(m, indent=2, allow_nan=True, default=str) + "\n")
    cls = v["status"].replace(" ", "-")
    items = "".join(f"<li>{line}</li>" for line in v["lines"])
    (out / "index.html").write_text(
        "<!doctype html><html lang='en'><head><meta charset='utf-8'><title>rgbd_human_ssm evaluation: "
        f"{html.escape(v['headline'])}</title><style>{_CSS}</style></head><body>"
        f"<h1>Evaluation of {html.escape(Path(r.bag).name)}</h1>"
        f"<div class='verdict {cls}' id='verdict' data-status='{html.escape(v['status'])}'>"
        f"<h2>{html.escape(v['headline'])}</h2>"
        f"<ul>{items}</ul></div>"
        "<p class='small'>Units: positions in m; distances, S_p and errors in cm; times in s from the first camera "
        "frame.</p>" + "".join(sections) + "</body></html>\n"
    )
    return m
