# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""README tables generated from the benchmark result files (``benchmarks/results/*.json``), never by hand.

A table lives in the README between ``<!-- table:NAME -->`` and ``<!-- /table:NAME -->``; this command
rewrites it from ``results/NAME.json`` (``--check``: exit 1 if the README differs, as the tests do).

    python benchmarks/readme_tables.py [--check]
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
README = HERE.parent / "README.md"


def _pct(v: Any) -> str:
    return "–" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{100 * v:.0f} %"


def _cm(v: Any) -> str:
    return "–" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{100 * v:.1f}"


def _mean(xs: list[Any]) -> float:
    xs = [x for x in xs if isinstance(x, (int, float)) and math.isfinite(x)]
    return sum(xs) / len(xs) if xs else math.nan


def _max(xs: list[Any]) -> float:
    xs = [x for x in xs if isinstance(x, (int, float)) and not math.isnan(x)]
    return max(xs) if xs else math.nan


def scenarios_table(doc: dict[str, Any]) -> str:
    """One row per scenario, over its seeds: strict safety counts, stop fractions, the closest point's error."""
    res, prov = doc["results"], doc["provenance"]
    by: dict[str, list[dict[str, Any]]] = {}
    for run in res["runs"]:
        by.setdefault(run["scenario"], []).append(run)
    lines = [
        "| scenario | seeds | unsafe: published / raw / between frames | mesh only: unsafe published | longest "
        "time to stop | stopped: all layers / mesh only / truth-fed / truth-fed with the past speed | closest "
        "point visible: median, overestimate p95 (cm) | hidden: median, overestimate p95 (cm) | measured points "
        "where the closest point is visible: median, overestimate p95 (cm) | stopped with the true speed / with "
        "the true distance | stops the truth-fed monitor does not make: restart latch / fault / speed / distance "
        "/ both (points) |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name, runs in by.items():
        a = [r["all_layers"] for r in runs]
        m = [r.get("mesh_only", {}) for r in runs]
        tts = _max([x.get("time_to_stop_max_s") for x in a])
        vis = [x.get("closest_point_visible") or {} for x in a]
        hid = [x.get("closest_point_occluded") or {} for x in a]
        pts = [(x.get("layer_errors") or {}).get("person_points_visible") or {} for x in a]

        def excess(a: list[dict[str, Any]]) -> str:
            ex = [x.get("stop_excess") or {} for x in a]
            if not any(ex):
                return "–"
            causes = ("restart_latch", "fault", "speed", "distance", "both")
            return " / ".join(f"{100 * _mean([e.get(c) for e in ex]):.0f}" for c in causes)

        def err(e: list[dict[str, Any]]) -> str:
            med = _mean([v.get("median_abs_m") for v in e])
            return f"{_cm(med)}, {_cm(_max([v.get('overestimate_p95_m') for v in e]))}"

        lines.append(
            f"| {name} | {', '.join(str(r['seed']) for r in runs)} | "
            f"{sum(x['unsafe_evaluations'] or 0 for x in a)} / {sum(x['unsafe_raw_evaluations'] or 0 for x in a)} / "
            f"{sum(x['unsafe_between_frames'] or 0 for x in a)} | "
            f"{sum(x.get('unsafe_evaluations') or 0 for x in m) if all(m) else '–'} | "
            f"{'–' if math.isnan(tts) else f'{tts:.2f} s'} | "
            f"{_pct(_mean([x['stop_fraction_frames'] for x in a]))} / "
            f"{_pct(_mean([x.get('stop_fraction_frames') for x in m]))} / "
            f"{_pct(_mean([x['stop_fraction_truth_fed'] for x in a]))} / "
            f"{_pct(_mean([x.get('stop_fraction_truth_fed_causal') for x in a]))} | "
            f"{err(vis)} | {err(hid)} | {err(pts)} | "
            f"{_pct(_mean([x.get('stop_fraction_true_speed') for x in a]))} / "
            f"{_pct(_mean([x.get('stop_fraction_true_geometry') for x in a]))} | {excess(a)} |"
        )
    lines.append("")
    lines.append(
        f"Measured {prov['date_utc'][:10]} at commit `{prov['commit'][:10]}`"
        f"{' (uncommitted changes)' if prov['dirty'] else ''} on {prov['cpus']} CPUs ({prov['platform']}), "
        f"{res['resolution']} at {res['fps']:g} FPS"
        f"{' with ' + ', '.join(res['settings']) if res.get('settings') else ', shipped parameters'}; medians are "
        "means over the seeds, p95 and times the worst seed, counts summed."
    )
    return "\n".join(lines)


def _provenance(prov: dict[str, Any]) -> str:
    return (
        f"{prov['date_utc'][:10]} at commit `{prov['commit'][:10]}`"
        f"{' (uncommitted changes)' if prov['dirty'] else ''} on {prov['cpus']} CPUs ({prov['platform']})"
    )


def graph_table(doc: dict[str, Any]) -> str:
    """issue 13's targets beside the figures of ``bench_graph.py`` (one column per joint-state rate)."""
    sys.path.insert(0, str(HERE))
    from bench_graph import format_table

    res = doc["results"]
    return (
        format_table(res)
        + f"\n\nMeasured {_provenance(doc['provenance'])}: {res['resolution']} at {res['fps']:g} FPS, "
        f"{res['seconds']:g} s of load per rate, the player and the recorder on the same cores "
        "(`python benchmarks/bench_graph.py`)."
    )


def soak_table(docs: dict[str, dict[str, Any]]) -> str:
    """The 10-minute soaks (``soak.py --results soak_R``): latency per window and memory over time."""
    lines = [
        "| joint states | minutes | camera → `/ssm/status` median: first / last window (all windows) | "
        "joint state → `/ssm/status` median: first / last window | meshes a second | the four nodes' CPU | "
        "RSS slope after the first window, MB/min: camera_ingest / robot_twin / mesh_recovery / "
        "separation_monitor | exit codes |",
        "|---|---|---|---|---|---|---|---|",
    ]
    provs = []
    for name, doc in docs.items():
        r, m = doc["results"], doc["results"]["metrics"]
        cw = m["latency_camera_to_ssm_ms"]["windows"]
        jw = (m.get("latency_joint_state_to_ssm_ms") or {}).get("windows", [])
        slopes = " / ".join(
            f"{(m['rss'].get(n) or {}).get('slope_mb_per_min', math.nan):.2f}"
            for n in ("camera_ingest", "robot_twin", "mesh_recovery", "separation_monitor")
        )
        cam_all = ", ".join(f"{w['median']:.0f}" for w in cw)
        jss = f"{jw[0]['median']:.1f} / {jw[-1]['median']:.1f} ms" if jw else "–"
        codes = " ".join(str(c) for c in m["node_exit_codes"].values())
        lines.append(
            f"| {r['joint_rate_hz']:g} Hz | {r['minutes']:g} | "
            f"{cw[0]['median']:.0f} / {cw[-1]['median']:.0f} ms ({cam_all}) | {jss} | "
            f"{m['rates_hz']['mesh_recovery out']:.1f} | {m.get('nodes_cpu_percent', math.nan):.0f} % | {slopes} | "
            f"{codes} |"
        )
        provs.append(f"{name}: {_provenance(doc['provenance'])}")
    lines.append("")
    lines.append("Measured " + "; ".join(provs) + ".")
    return "\n".join(lines)


def foxglove_table(doc: dict[str, Any]) -> str:
    """The bridge's cost (``bench_foxglove_bridge.py --results foxglove_bridge``), per mode, over the passes."""
    res = doc["results"]
    names = {
        "baseline": "the four nodes alone (the baseline)",
        "bridge": "with the bridge, no client",
        "client": "with the bridge and a client on every channel",
    }
    lines = [
        "| pass | passes | the bridge's CPU, % of one core: median / p95 | the four nodes' CPU: median / p95 "
        "(ratio to the baseline's median) | meshes published: median / p95 |",
        "|---|---|---|---|---|",
    ]
    for mode, v in res["summary"].items():
        b, f, m = v["bridge_cpu_percent"], v["four_nodes_cpu_percent"], v["meshes"]
        lines.append(
            f"| {names.get(mode, mode)} | {v['passes']} | {b['median']:.1f} / {b['p95']:.1f} | "
            f"{f['median']:.0f} / {f['p95']:.0f} % ({v['four_nodes_vs_baseline']:.2f}) | "
            f"{m['median']:.0f} / {m['p95']:.0f} |"
        )
    lines.append("")
    lines.append(
        f"Measured {_provenance(doc['provenance'])}: the demo bag played at {res['rate']:g}x real time through the "
        f"four nodes, each pass on its own ROS domain (`python benchmarks/bench_foxglove_bridge.py --runs 3 "
        f"--results foxglove_bridge`)."
    )
    return "\n".join(lines)


#: table name -> (results files, renderer); a table renders when its first file exists
TABLES: dict[str, tuple[tuple[str, ...], Any]] = {
    "scenarios": (("scenarios",), lambda d: scenarios_table(d["scenarios"])),
    "scenarios_tuned": (("scenarios_tuned",), lambda d: scenarios_table(d["scenarios_tuned"])),
    "graph": (("graph",), lambda d: graph_table(d["graph"])),
    "soak": (("soak_500", "soak_1000"), soak_table),
    "foxglove_bridge": (("foxglove_bridge",), lambda d: foxglove_table(d["foxglove_bridge"])),
}


def render(readme: str) -> str:
    for name, (files, fn) in TABLES.items():
        paths = {f: HERE / "results" / f"{f}.json" for f in files}
        pat = re.compile(rf"(<!-- table:{name} -->\n)(.*?)(<!-- /table:{name} -->)", re.S)
        if not paths[files[0]].is_file() or not pat.search(readme):
            continue
        table = fn({f: json.loads(p.read_text()) for f, p in paths.items() if p.is_file()})
        readme = pat.sub(lambda m, t=table: m.group(1) + t + "\n" + m.group(3), readme)
    return readme


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--check", action="store_true", help="exit 1 if the README's tables differ from the results")
    args = ap.parse_args(argv)
    text = README.read_text()
    new = render(text)
    if args.check:
        missing = [
            n
            for n, (files, _) in TABLES.items()
            if f"<!-- table:{n} -->" in text and not (HERE / "results" / f"{files[0]}.json").is_file()
        ]
        if missing:
            print(f"README tables without a results file: {', '.join(missing)} (benchmarks/results/NAME.json)")
            return 1
        if new != text:
            print("README tables differ from benchmarks/results: run python benchmarks/readme_tables.py")
            return 1
        return 0
    README.write_text(new)
    return 0


if __name__ == "__main__":
    sys.exit(main())
