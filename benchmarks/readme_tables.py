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


TABLES = {"scenarios": scenarios_table, "scenarios_tuned": scenarios_table}


def render(readme: str) -> str:
    for name, fn in TABLES.items():
        path = HERE / "results" / f"{name}.json"
        pat = re.compile(rf"(<!-- table:{name} -->\n)(.*?)(<!-- /table:{name} -->)", re.S)
        if not path.is_file() or not pat.search(readme):
            continue
        table = fn(json.loads(path.read_text()))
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
            n for n in TABLES if f"<!-- table:{n} -->" in text and not (HERE / "results" / f"{n}.json").is_file()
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
