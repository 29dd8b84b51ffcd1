# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""The report's figures over time, as PNG (matplotlib, no screen needed).

Units, the same in every figure and table of the report: positions (the axes of a view, a trajectory) in m;
distances, S_p, margins and errors in cm; speeds in m/s; times in s from the first camera frame.

- :func:`stop_cause`: the cause of a stop, from the monitor's ``reason`` text (one of :data:`STOP_CAUSES`).
- :func:`stop_episodes`: contiguous stops, each with the cause it began with and the causes that held it.
- :func:`timeline_figure`: for one or two runs side by side (offline evaluation, live graph), three panels
  on a shared time axis: the distance with S_p (and the truth), the speed scale (and the largest scale the
  true distance allows), and a band of the SSM state and the stop cause.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..core.contracts import SsmState, as_float

__all__ = [
    "STOP_CAUSES", "Series", "as_float", "cause_fractions", "series_from_timeline", "stop_cause", "stop_episodes",
    "timeline_figure",
]  # fmt: skip

#: stop causes, judged in this order from the reason text, with the band's colour
STOP_CAUSES: dict[str, str] = {
    "no data yet": "#7f7f7f",
    "restart latch": "#ff9f1c",
    "contact": "#7b0000",
    "separation below S_p": "#d62728",
    "input fault": "#9467bd",
}
#: the band's colour of a state while the robot moves
STATE_COLOURS = {SsmState.CLEAR: "#2ca02c", SsmState.WARNING: "#ffdd57", SsmState.REDUCED: "#bcbd22"}


def stop_cause(reason: str) -> str:
    """The cause (a key of :data:`STOP_CAUSES`) of a stop whose ``ssm/status`` reason is ``reason``.

    The latch's own reason names the cause it holds ("stopped, awaiting restart (<cause>)"): it is the restart
    latch either way, the held cause is in the episode's detail."""
    r = reason.strip()
    if r.startswith("stopped, awaiting restart") or r.startswith("refused"):
        return "restart latch"
    if r.startswith(("no human data yet", "starting", "no robot state")):
        return "no data yet"
    if r.startswith("contact"):
        return "contact"
    if r.startswith("separation"):
        return "separation below S_p"
    return "input fault"


@dataclass
class Series:
    """One run's monitor outputs over time (s from the first camera frame; distances in m, inf = nobody,
    nan = a fault). ``truth_*`` only with ground truth."""

    name: str
    t: np.ndarray
    distance: np.ndarray
    sp: np.ndarray
    scale: np.ndarray
    state: list[SsmState]  # (given as SsmState or its text: parsed, an unknown state reads as STOP)
    reason: list[str]
    truth_t: np.ndarray = field(default_factory=lambda: np.zeros(0))
    truth_distance: np.ndarray = field(default_factory=lambda: np.zeros(0))
    truth_safe_scale: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def __post_init__(self) -> None:
        self.state = [SsmState.parse(v) for v in self.state]


def series_from_timeline(timeline: list[dict[str, Any]], name: str = "offline evaluation") -> Series:
    """A :class:`Series` of every evaluation of ``rgbd-ssm evaluate``'s timeline (``timeline.csv``'s rows);
    the truth from its frame rows."""
    frames = [r for r in timeline if r.get("kind") == "frame" and "true_safe_scale" in r]
    return Series(
        name,
        np.array([as_float(r["t_s"]) for r in timeline]),
        np.array([as_float(r.get("est_distance_m")) for r in timeline]),
        np.array([as_float(r.get("S_p_m")) for r in timeline]),
        np.array([as_float(r.get("scale")) for r in timeline]),
        [r.get("state", "") for r in timeline],
        [str(r.get("reason", "")) for r in timeline],
        np.array([as_float(r["t_s"]) for r in frames]),
        np.array([as_float(r.get("true_distance_m")) for r in frames]),
        np.array([as_float(r.get("true_safe_scale")) for r in frames]),
    )


def stop_episodes(s: Series) -> list[dict[str, Any]]:
    """Each contiguous run of STOP: start and end (s; the end is the first evaluation that is not a stop, or
    the last one), its cause at the start, the reason text at the start, and the time (s) of each cause while
    it lasted."""
    out: list[dict[str, Any]] = []
    n = len(s.t)
    i = 0
    while i < n:
        if s.state[i] is not SsmState.STOP:
            i += 1
            continue
        j = i
        while j + 1 < n and s.state[j + 1] is SsmState.STOP:
            j += 1
        end = s.t[j + 1] if j + 1 < n else s.t[j]
        per: dict[str, float] = {}
        for k in range(i, j + 1):
            dt = (s.t[k + 1] if k + 1 < n else s.t[k]) - s.t[k]
            c = stop_cause(s.reason[k])
            per[c] = per.get(c, 0.0) + float(dt)
        out.append(
            {
                "start_s": float(s.t[i]),
                "end_s": float(end),
                "duration_s": float(end - s.t[i]),
                "cause": stop_cause(s.reason[i]),
                "reason": s.reason[i],
                "held_s": per,
                "ends_run": j + 1 >= n,
            }
        )
        i = j + 1
    return out


def cause_fractions(s: Series) -> dict[str, float]:
    """The fraction of the run's time (evaluation to evaluation) in each state that moves, and in STOP by
    cause (keys ``STOP: <cause>``)."""
    if len(s.t) < 2:
        return {}
    dt = np.diff(s.t, append=s.t[-1])
    total = float(dt.sum()) or 1.0
    out: dict[str, float] = {}
    for k in range(len(s.t)):
        key = f"STOP: {stop_cause(s.reason[k])}" if s.state[k] is SsmState.STOP else s.state[k].value
        out[key] = out.get(key, 0.0) + float(dt[k]) / total
    return dict(sorted(out.items(), key=lambda kv: -kv[1]))


def _band(ax: Any, s: Series) -> None:
    """The state / stop-cause band: one coloured bar per evaluation interval."""
    n = len(s.t)
    if not n:
        return
    ends = np.append(s.t[1:], s.t[-1])
    colours = [
        STOP_CAUSES[stop_cause(s.reason[k])] if s.state[k] is SsmState.STOP else STATE_COLOURS[s.state[k]]
        for k in range(n)
    ]
    k = 0
    while k < n:  # merge equal neighbours: far fewer patches
        j = k
        while j + 1 < n and colours[j + 1] == colours[k]:
            j += 1
        ax.broken_barh([(s.t[k], ends[j] - s.t[k])], (0, 1), facecolors=colours[k])
        k = j + 1
    ax.set_yticks([])
    ax.set_ylim(0, 1)


def timeline_figure(runs: list[Series], path: str | Path, title: str = "") -> Path:
    """The three panels (distance with S_p in cm, speed scale, state / stop-cause band) for each run, side by
    side in columns with shared axes, written to ``path`` (PNG). inf (nobody) and nan (a fault) are gaps."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch

    fig, axes = plt.subplots(
        3, len(runs), figsize=(6.5 * len(runs), 7.5), squeeze=False, sharex=True,
        gridspec_kw={"height_ratios": [3, 2, 0.5]},
    )  # fmt: skip
    finite = [x for s in runs for x in (s.distance, s.sp, s.truth_distance) if x.size]
    top = max(
        (float(np.nanmax(np.where(np.isfinite(x), x, np.nan))) for x in finite if np.isfinite(x).any()), default=3.0
    )
    top = 100 * min(max(top, 0.5), 10.0) * 1.08
    for c, s in enumerate(runs):
        ax = axes[0, c]
        d = np.where(np.isfinite(s.distance), s.distance, np.nan) * 100
        ax.plot(s.t, d, lw=1, label="estimated distance")
        ax.plot(s.t, np.where(np.isfinite(s.sp), s.sp, np.nan) * 100, "m:", lw=1.2, label="S_p used")
        if s.truth_t.size:
            ax.plot(
                s.truth_t,
                np.where(np.isfinite(s.truth_distance), s.truth_distance, np.nan) * 100,
                "k-",
                lw=1.5,
                label="true distance",
            )
        ax.set_ylim(0, top)
        ax.set_ylabel("distance (cm)")
        ax.set_title(s.name, fontsize=10)
        ax.legend(fontsize=7, loc="upper right")
        ax.grid(alpha=0.3)
        ax = axes[1, c]
        ax.plot(s.t, s.scale, lw=1, label="speed scale published")
        if s.truth_t.size:
            ax.plot(s.truth_t, s.truth_safe_scale, "k--", lw=1, label="largest safe scale (true distance)")
        ax.set_ylim(-0.05, 1.05)
        ax.set_ylabel("speed scale")
        ax.legend(fontsize=7, loc="upper right")
        ax.grid(alpha=0.3)
        _band(axes[2, c], s)
        axes[2, c].set_xlabel("time (s) from the first camera frame")
    axes[2, 0].set_ylabel("state", rotation=0, ha="right", va="center")
    handles = [Patch(color=v, label=f"STOP: {k}") for k, v in STOP_CAUSES.items()]
    handles += [Patch(color=v, label=k) for k, v in STATE_COLOURS.items()]
    fig.legend(handles=handles, loc="lower center", ncol=4, fontsize=7, frameon=False)
    if title:
        fig.suptitle(title, fontsize=11)
    fig.tight_layout(rect=(0, 0.06, 1, 1))
    path = Path(path)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
