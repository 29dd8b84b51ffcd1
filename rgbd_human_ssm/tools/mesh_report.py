# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""``rgbd-ssm evaluate-mesh BAG``: the accuracy report of mesh recovery on a bag with ground truth.

Writes into the output folder:

- ``metrics.json``: every figure of :meth:`MethodErrors.summary` for the mesh method and the skeleton baseline,
  overall, for the frames with the person partly occluded, and per joint (median and p95, m), plus the
  per-frame cost beyond the network (ms) and the number of frames.
- ``pelvis_trajectory.png``: the pelvis path seen from above (truth, mesh, skeleton) and its error over time
  (the reference study's figure 5, with ground truth).
- ``right_hand_depth.png``: the right wrist's depth in the camera over time, truth vs mesh vs skeleton (its
  figure 6).
- ``joint_errors.png``: median and p95 error per joint, mesh vs skeleton.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from ..core.contracts import COCO_KEYPOINTS
from .evaluate_mesh import Evaluation, MethodErrors

__all__ = ["mesh_metrics", "write_mesh_report", "format_summary"]


def _per_joint(m: MethodErrors, rows: np.ndarray) -> dict[str, dict[str, float]]:
    J = np.array(m.joints)[rows]
    out = {}
    for j in range(J.shape[1]):
        c = J[:, j][np.isfinite(J[:, j])]
        out[COCO_KEYPOINTS[j]] = {
            "median": float(np.median(c)) if c.size else float("nan"),
            "p95": float(np.percentile(c, 95)) if c.size else float("nan"),
            "coverage": float(c.size / max(1, len(J))),
        }
    return out


def mesh_metrics(ev: Evaluation) -> dict[str, Any]:
    """All the report's numbers (metres, ms) as a JSON-able dict."""
    rows = ev.rows()
    occ = ev.rows(occluded=True)
    out: dict[str, Any] = {
        "frames": int(ev.frames),
        "frames_in_view": int(rows.sum()),
        "occluded_frames": int(occ.sum()),
    }
    for name, m in (("mesh", ev.mesh), ("skeleton", ev.skeleton)):
        ms = np.asarray(m.ms)[rows]
        ms = ms[np.isfinite(ms)]
        out[name] = {
            "all": m.summary(rows),
            "occluded": m.summary(occ) if occ.any() else {},
            "per_joint": _per_joint(m, rows),
            "ms_beyond_network_median": float(np.median(ms)) if ms.size else float("nan"),
            "ms_beyond_network_p95": float(np.percentile(ms, 95)) if ms.size else float("nan"),
        }
    return out


def format_summary(metrics: dict[str, Any]) -> str:
    """The side-by-side table printed on the terminal (cm)."""
    keys = (
        "mpjpe_median",
        "mpjpe_p95",
        "hands_median",
        "hands_p95",
        "feet_median",
        "feet_p95",
        "v2v_median",
        "pelvis_median",
        "joint_coverage",
    )
    lines = [f"{'(cm; coverage as a fraction)':<30} {'mesh':>8} {'skeleton':>9}   (occluded: mesh / skeleton)"]
    for k in keys:
        vals = []
        for part in ("all", "occluded"):
            for method in ("mesh", "skeleton"):
                v = metrics[method].get(part, {}).get(k, float("nan"))
                vals.append(v if k == "joint_coverage" else v * 100)
        fmt = "{:8.2f}" if k == "joint_coverage" else "{:8.1f}"
        lines.append(
            f"{k:<30} {fmt.format(vals[0])} {fmt.format(vals[1]):>9}   {fmt.format(vals[2])} / {fmt.format(vals[3])}"
        )
    lines.append(
        f"frames: {metrics['frames_in_view']} in view of {metrics['frames']}, {metrics['occluded_frames']} occluded; "
        f"mesh cost beyond the network {metrics['mesh']['ms_beyond_network_median']:.1f} ms median, "
        f"{metrics['mesh']['ms_beyond_network_p95']:.1f} ms p95"
    )
    return "\n".join(lines)


def write_mesh_report(ev: Evaluation, out_dir: str | Path) -> dict[str, Any]:
    """Write ``metrics.json`` and the figures into ``out_dir``; returns the metrics."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    metrics = mesh_metrics(ev)
    (out / "metrics.json").write_text(json.dumps(metrics, indent=2, allow_nan=True) + "\n")
    t = np.asarray(ev.stamps_s) - (ev.stamps_s[0] if ev.stamps_s else 0.0)
    rows = ev.rows()
    truth = np.asarray(ev.truth_pelvis)
    mesh = np.asarray(ev.mesh.pelvis_xyz)
    skel = np.asarray(ev.skeleton.pelvis_xyz)

    def masked(a: np.ndarray) -> np.ndarray:
        a = a.astype(float).copy()
        a[~rows] = np.nan
        return a

    fig, ax = plt.subplots(1, 2, figsize=(12, 4.8))
    ax[0].plot(truth[:, 0], truth[:, 1], "k-", lw=2, label="ground truth")
    ax[0].plot(masked(mesh)[:, 0], masked(mesh)[:, 1], ".-", ms=3, label="mesh (s', t' from depth)")
    ax[0].plot(masked(skel)[:, 0], masked(skel)[:, 1], ".", ms=3, alpha=0.6, label="skeleton (hip depth)")
    ax[0].set_xlabel("world x (m)")
    ax[0].set_ylabel("world y (m)")
    ax[0].set_aspect("equal", adjustable="datalim")
    ax[0].set_title("pelvis trajectory, top view")
    ax[0].legend(loc="best", fontsize=8)
    ax[1].plot(t, masked(np.linalg.norm(mesh - truth, axis=1)) * 100, label="mesh")
    ax[1].plot(t, masked(np.linalg.norm(skel - truth, axis=1)) * 100, alpha=0.7, label="skeleton")
    ax[1].set_xlabel("time (s)")
    ax[1].set_ylabel("pelvis error (cm)")
    ax[1].set_title("pelvis position error")
    ax[1].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "pelvis_trajectory.png", dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(10, 4))
    ax.plot(t, ev.truth_right_wrist_depth, "k-", lw=2, label="ground truth")
    ax.plot(t, masked(np.asarray(ev.mesh.right_wrist_depth)), label="mesh")
    ax.plot(t, masked(np.asarray(ev.skeleton.right_wrist_depth)), alpha=0.7, label="skeleton")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("right wrist depth in the camera (m)")
    ax.set_title("right hand depth over time")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "right_hand_depth.png", dpi=110)
    plt.close(fig)

    names = list(metrics["mesh"]["per_joint"])
    x = np.arange(len(names))
    fig, ax = plt.subplots(figsize=(12, 4))
    # the scale is the mesh's (the method under test): a skeleton value beyond 1.3x the mesh's largest p95 is
    # drawn at the top edge with its value written, not allowed to squash the mesh's bars
    mesh_vals = [metrics["mesh"]["per_joint"][n][k] * 100 for n in names for k in ("median", "p95")]
    finite = [v for v in mesh_vals if np.isfinite(v)]
    top = 1.3 * max(finite) if finite else 1.0
    for off, method in ((-0.2, "mesh"), (0.2, "skeleton")):
        pj = metrics[method]["per_joint"]
        med = np.array([pj[n]["median"] * 100 for n in names])
        p95 = np.array([pj[n]["p95"] * 100 for n in names])
        ax.bar(x + off, np.minimum(med, top), 0.4, label=f"{method} median")
        ax.scatter(x + off, np.minimum(p95, top), marker="_", s=200, label=f"{method} p95")
        for xi, mv, pv in zip(x + off, med, p95, strict=True):
            if pv > top:
                ax.annotate(
                    f"{'p95' if mv <= top else 'median'} {pv if mv <= top else mv:.0f}",
                    (xi, top), xytext=(0, -2), textcoords="offset points", ha="center", va="top", fontsize=6,
                    rotation=90,
                )  # fmt: skip
    ax.set_ylim(0, top)
    ax.set_xticks(x, names, rotation=60, ha="right", fontsize=8)
    ax.set_ylabel("error (cm)")
    ax.set_title(f"joint error in world (axis cut at {top:.0f} cm: larger values written at the top)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "joint_errors.png", dpi=110)
    plt.close(fig)
    return metrics
