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


def _monitor_defaults() -> dict[str, Any]:
    """The shipped ``separation_monitor`` parameters (``config/separation_monitor.yaml``)."""
    import yaml

    doc = yaml.safe_load((HERE.parent / "config" / "separation_monitor.yaml").read_text())
    return doc["separation_monitor"]["ros__parameters"]


def margins_table(doc: dict[str, Any]) -> str:
    """Each layer's margin beside that layer's own distance error over the scenarios (``layer_errors`` of
    ``bench_scenarios.py``'s results: the layer's distance minus the true one, positive = overestimated).

    The person layers are measured against the person they see, so ``two_people`` (whose closest person is the
    one the network does not see) counts only for unknown occupancy, and ``empty`` has no person."""
    runs = doc["results"]["runs"]
    cfg = _monitor_defaults()

    def layer(key: str, scenarios: set[str] | None = None, exclude: set[str] = frozenset()) -> list[tuple]:
        out = []
        for r in runs:
            e = r["all_layers"].get("layer_errors", {}).get(key)
            if (scenarios and r["scenario"] not in scenarios) or r["scenario"] in exclude or not e or not e["frames"]:
                continue
            out.append((r["scenario"], r["seed"], e))
        return out

    def spread(rows: list[tuple], field: str) -> str:
        v = [100 * e[field] for _, _, e in rows]
        return f"{min(v):.1f}-{max(v):.1f} cm" if v else "–"

    def worst(rows: list[tuple]) -> tuple[float, str]:
        s, seed, e = max(rows, key=lambda t: t[2]["overestimate_max_m"])
        return 100 * e["overestimate_max_m"], f"{s}, seed {seed}"

    people = {"two_people", "empty"}
    hidden = layer("mesh_hidden", exclude=people)
    seen = layer("mesh_seen", exclude=people)
    mesh_frames = sum(e["frames"] for _, _, e in layer("mesh", exclude=people))
    vis = layer("person_points_visible", exclude=people)
    hid = layer("person_points_hidden", exclude=people)
    unk = layer("unknown_points", scenarios={"two_people"})
    p95_hidden = max(100 * e["overestimate_p95_m"] for _, _, e in hidden)
    wmax, wname = worst(hidden)
    z = {k: float(cfg[k]) for k in ("Z_d", "Z_d_seen", "Z_d_points", "Z_d_unknown", "body_thickness")}
    n_seen = sum(e["frames"] for _, _, e in seen)
    seen_over = max((100 * e["overestimate_max_m"] for _, _, e in seen), default=math.nan)
    v_unknown = float(cfg["v_h_unknown"])
    T = float(cfg["T_r"]) + float(cfg["T_s"])
    lines = [
        "| margin | default | measured error of its layer | why this value |",
        "|---|---|---|---|",
        f"| `Z_d` (mesh, hidden triangles) | {z['Z_d']:g} m | overestimate p95 {spread(hidden, 'overestimate_p95_m')}, "
        f"max {wmax:.1f} cm ({wname}) | covers every scenario's p95 with {100 * z['Z_d'] - p95_hidden:.0f} cm to "
        "spare; the worst frames are covered by the measured layers where they see the body (0 unsafe evaluations "
        "is the check) |",
        f"| `Z_d_seen` (mesh, measured triangles) | {z['Z_d_seen']:g} m | the closest triangle was measured in "
        f"{n_seen} of {mesh_frames} frames"
        + (f" (overestimate at most {seen_over:.1f} cm)" if n_seen else "")
        + " | too few to measure: the support tolerance plus two sigma of the depth noise at 3 m at 424x240 "
        "(3 + 7 cm) |",
        f"| `Z_d_points` (person points, with `body_thickness` {z['body_thickness']:g} m behind each) | "
        f"{z['Z_d_points']:g} m | where the true closest point is visible: overestimate p95 "
        f"{spread(vis, 'overestimate_p95_m')}, median {spread(vis, 'median_abs_m')}; hidden: "
        f"{spread(hid, 'overestimate_p95_m')} | the depth noise (sigma 3.6 cm at 3 m at 424x240) and the grid "
        "spacing; not a bound of the layer alone: the monitor acts on the layer minimum, where the mesh's margin "
        "covers the rest |",
        f"| `Z_d_unknown` | {z['Z_d_unknown']:g} m | against the undetected second person (`two_people`): "
        f"overestimate p95 {spread(unk, 'overestimate_p95_m')} | covered by the unknown speed: S_h at "
        f"{v_unknown:g} m/s over T_r + T_s = {T:g} s is {v_unknown * T:.2f} m |",
        "",
        f"Measured {_provenance(doc['provenance'])}: the layer errors of the scenarios table above "
        "(`benchmarks/results/scenarios.json`, `python benchmarks/bench_scenarios.py`); the defaults are "
        "`config/separation_monitor.yaml`'s.",
    ]
    return "\n".join(lines)


def soak_detail_table(doc: dict[str, Any]) -> str:
    """One 10-minute soak in detail (``soak.py --results NAME``): rates, memory, latency first and last window,
    status gaps, messages lost per reliable topic, camera frames, exits."""
    r, m = doc["results"], doc["results"]["metrics"]
    cmd = (
        f"python benchmarks/soak.py --minutes {r['minutes']:g} --fps {r['fps']:g} --joint-rate "
        f"{r['joint_rate_hz']:g} --record-images none --results {doc.get('benchmark', 'NAME')}"
    )
    rates = m["rates_hz"]
    rss = m["rss"]
    nodes = ("camera_ingest", "robot_twin", "mesh_recovery", "separation_monitor")

    def lat(key: str) -> str:
        w = m[key]["windows"]
        f, last = w[0], w[-1]
        return (
            f"first window {f['median']:.0f} / {f['p95']:.0f} / {f['p99']:.0f} ms, last {last['median']:.0f} / "
            f"{last['p95']:.0f} / {last['p99']:.0f} ms; window medians {min(x['median'] for x in w):.0f}-"
            f"{max(x['median'] for x in w):.0f} ms"
        )

    def lat1(key: str) -> str:
        w = m[key]["windows"]
        return (
            f"first window {w[0]['median']:.1f} / {w[0]['p95']:.1f} / {w[0]['p99']:.1f} ms, last "
            f"{w[-1]['median']:.1f} / {w[-1]['p95']:.1f} / {w[-1]['p99']:.1f} ms"
        )

    reliable = [
        (t, v)
        for t, v in m["topics"].items()
        if v.get("received") is not None and not t.startswith("/input/") and "camera_info" not in t
    ]
    lost = sum((v["published"] - v["received"]) for _, v in reliable if v.get("published") is not None) + sum(
        v["received"] - v["written"] for _, v in reliable if v.get("written") is not None
    )
    topics = "; ".join(
        f"`{t}` {v['received']:,} / {v['published'] if v['published'] is not None else v['written']:,}"
        for t, v in reliable
        if t in ("/joint_states", "/robot/collision_poses", "/human/mesh", "/ssm/status")
    )
    cf = m["camera_frames"]
    gaps = m["ssm_status_gaps"]
    mach = m["machine"]
    lines = [
        f"| | start -> end of {r['minutes']:g} min |",
        "|---|---|",
        f"| rates | joint states {rates['joint_states (played)']:.0f} Hz played; camera "
        f"{rates['camera frames (played)']:.1f} FPS played, camera_ingest {rates['camera_ingest out']:.1f} FPS out; "
        f"mesh_recovery {rates['mesh_recovery out']:.1f} FPS (newest frame only); collision poses "
        f"{rates['robot/collision_poses (received)']:.0f} Hz (waiting joint states merged into one pose); "
        f"`/ssm/status` {rates['ssm/status (received)']:.0f} Hz |",
        "| RSS, MB (after the first window -> end; slope) | "
        + "; ".join(
            f"{n} {rss[n]['warm_mb']:.0f} -> {rss[n]['end_mb']:.0f} ({rss[n]['slope_mb_per_min']:.2f} MB/min)"
            for n in nodes
            if n in rss
        )
        + " |",
        f"| camera -> `/ssm/status`, median / p95 / p99 | {lat('latency_camera_to_ssm_ms')} |",
        f"| joint state -> collision poses | {lat1('latency_joint_state_to_poses_ms')} |",
        f"| joint state -> `/ssm/status` | {lat1('latency_joint_state_to_ssm_ms')} |",
        f"| `/ssm/status` gaps | longest {1e3 * gaps['max_s']:.0f} ms, {gaps['over_100ms']} over 100 ms |",
        f"| messages lost on the reliable topics, player to recorder | **{lost}**: {topics} (received / published) |",
        f"| camera frames | {cf['played']:,} played, {cf['camera_ingest published']:,} out of camera_ingest; "
        f"mesh_recovery processed {cf['mesh_recovery processed']:,}: it skips to the newest frame by design |",
        "| exits | "
        + ", ".join(f"{n} {c}" for n, c in m["node_exit_codes"].items())
        + ("; none died" if not m.get("nodes_died_during_run") else f"; died: {m['nodes_died_during_run']}")
        + " |",
        f"| the machine | {mach['cpu_busy_percent']:.0f} % busy of {100 * mach['cores']} %, load average "
        f"{mach['load_avg_mean']:.1f} (max {mach['load_avg_max']:.1f}) |",
        "",
        f"Measured {_provenance(doc['provenance'])}: {r['resolution']} at {r['fps']:g} FPS, joint states at "
        f"{r['joint_rate_hz']:g} Hz, {r['minutes']:g} minutes (`{doc.get('command') or cmd}`).",
    ]
    return "\n".join(lines)


def measured_index(readme: str) -> str:
    """When and where every generated table was measured: one row per results file a README table uses."""
    used = [(n, files) for n, (files, _) in TABLES.items() if f"<!-- table:{n} -->" in readme]
    lines = [
        "| README table | results file | measured (UTC) | commit | machine | command |",
        "|---|---|---|---|---|---|",
    ]
    for name, files in used:
        for f in files:
            path = HERE / "results" / f"{f}.json"
            if not path.is_file():
                continue
            doc = json.loads(path.read_text())
            prov = doc["provenance"]
            machine = f"{prov['cpus']} CPUs, {prov.get('memory_gib', '?')} GiB, {prov['platform']}"
            cmd = doc.get("command") or "–"
            lines.append(
                f"| `{name}` | `benchmarks/results/{f}.json` | {prov['date_utc'][:16].replace('T', ' ')} | "
                f"`{prov['commit'][:10]}`{' (uncommitted changes)' if prov['dirty'] else ''} | {machine} | "
                f"{'`' + cmd + '`' if cmd != '–' else cmd} |"
            )
    return "\n".join(lines)


def fuzz_table(doc: dict[str, Any]) -> str:
    """The fuzzing summary (``fuzz_decoders.py --results fuzz_decoders``): inputs per kind, rejections, and the
    unexpected exceptions (must be 0)."""
    res = doc["results"]
    runs = res["runs"]
    hyp = [r for r in runs if r["mode"] == "hypothesis"]
    cdr = [r for r in runs if r["mode"] == "cdr"]
    unexpected = sum(r.get("unexpected", 0) for r in runs)
    budget = f"--seconds {res['seconds']:g}" if res.get("seconds") is not None else f"--examples {res['examples']}"
    lines = [
        "| inputs | decoders | tried | accepted | rejected with the documented error | rejected by rclpy's "
        "deserializer | unexpected exceptions |",
        "|---|---|---|---|---|---|---|",
        f"| hypothesis-generated messages and files | {len({r['decoder'] for r in hyp})} | "
        f"{sum(r['tried'] for r in hyp):,} | {sum(r.get('accepted', 0) for r in hyp):,} | "
        f"{sum(r.get('rejected', 0) for r in hyp):,} | – | {sum(r.get('unexpected', 0) for r in hyp)} |",
        f"| random byte mutations of valid serialized messages | {len({r['decoder'] for r in cdr})} | "
        f"{sum(r['tried'] for r in cdr):,} | {sum(r.get('accepted', 0) for r in cdr):,} | "
        f"{sum(r.get('rejected', 0) for r in cdr):,} | {sum(r.get('cdr-rejected', 0) for r in cdr):,} | "
        f"{sum(r.get('unexpected', 0) for r in cdr)} |",
        "",
        f"**Unexpected exceptions: {unexpected}** (each decoder returns a well-formed result or raises its "
        f"documented error). Measured {_provenance(doc['provenance'])}: {res['wall_s']:.0f} s, cdr seed "
        f"{res['cdr_seed']} "
        f"(`python benchmarks/fuzz_decoders.py {budget} --results fuzz_decoders`).",
    ]
    return "\n".join(lines)


def status_summary(docs: dict[str, dict[str, Any]]) -> str:
    """The README's headline figures (its Status paragraph), each from the results file of its section's
    table: mesh accuracy, safety and stops over the scenarios, the live graph, faults, soak and fuzzing. A
    file that is missing leaves its line out."""
    out = []
    if "mesh_accuracy" in docs:
        m = docs["mesh_accuracy"]["results"]["runs"]["shipped"]["mesh"]["all"]
        meets = m["mpjpe_median"] <= 0.05 and m["mpjpe_p95"] <= 0.10
        out.append(
            f"- **Mesh recovery {'meets' if meets else 'misses'} its accuracy targets** (walk past the robot: joint "
            f"error median {_cm(m['mpjpe_median'])} cm, p95 {_cm(m['mpjpe_p95'])} cm; hands median "
            f"{_cm(m['hands_median'])} cm; targets 5 and 10 cm: [its section](#mesh_recovery)), so the monitor's "
            "`Z_d` for the mesh covers that p95 (0.3 m)."
        )
    if "scenarios" in docs:
        res = docs["scenarios"]["results"]
        runs = res["runs"]
        people = [r for r in runs if r["scenario"] != "empty"]
        empty = [r for r in runs if r["scenario"] == "empty"]
        unsafe = sum(
            r["all_layers"][k]
            for r in runs
            for k in ("unsafe_evaluations", "unsafe_raw_evaluations", "unsafe_between_frames")
        )
        mesh_only = sum(r.get("mesh_only", {}).get("unsafe_evaluations", 0) for r in runs)
        n_scen, seeds = len({r["scenario"] for r in runs}), sorted({r["seed"] for r in runs})

        def by_scenario(rs: list[dict[str, Any]], key: str) -> list[float]:
            groups: dict[str, list[float]] = {}
            for r in rs:
                groups.setdefault(r["scenario"], []).append(r["all_layers"][key])
            return [sum(v) / len(v) for v in groups.values()]

        stop, truth = by_scenario(people, "stop_fraction_frames"), by_scenario(people, "stop_fraction_truth_fed")
        line = (
            f"- **Safety, counted strictly** (any published scale above what the true distance allows is unsafe), "
            f"over {n_scen} generated scenarios with {len(seeds)} seeds each: **{unsafe} unsafe evaluations** "
            "(published, raw and between frames)"
            + (f", where the mesh alone let {mesh_only} through" if mesh_only else "")
            + f". With people in the cell the robot is stopped {100 * min(stop):.0f}-{_pct(max(stop))} of the time, "
            f"against {100 * min(truth):.0f}-{_pct(max(truth))} for the same monitor fed the true geometry"
        )
        if empty:
            line += (
                f" (the empty cell {_pct(by_scenario(empty, 'stop_fraction_frames')[0])}, truth-fed "
                f"{_pct(by_scenario(empty, 'stop_fraction_truth_fed')[0])})"
            )
        out.append(line + " ([the table](#safety-over-the-scenarios-python-benchmarksbench_scenariospy)).")
    if "graph" in docs:
        res = docs["graph"]["results"]
        rates = list(res["rates"])
        R = [res["rates"][r] for r in rates]
        t = res["targets"]

        def each(key: str, sub: str | None = None, digits: int = 0) -> str:
            return " / ".join(f"{(x[key][sub] if sub else x[key]):.{digits}f}" for x in R)

        line = (
            f"- **The live graph** at {res['fps']:g} FPS ({res['resolution']}) with joint states at "
            f"{' / '.join(rates)} Hz on this 2-core machine: camera to `/ssm` {each('camera_to_ssm_ms', 'median')} "
            f"ms median, joint state to `/ssm` {each('joint_to_ssm_ms', 'median')} ms, "
            f"{each('meshes_per_s', digits=1)} meshes a second, the four nodes {each('nodes_cpu_percent')} % of "
            f"200 % (targets {t['camera_to_ssm_median_ms']:g} ms, {t['joint_to_ssm_median_ms']:g} ms, "
            f"{t['meshes_per_s']:g}, {t['nodes_cpu_percent']:g} %; [Performance](#performance-the-whole-graph-on-"
            "two-cores-python-benchmarksbench_graphpy))"
        )
        ev = res.get("evaluate")
        if ev:
            line += (
                f"; `rgbd-ssm evaluate` {ev['fps_median']:.1f} frames/s on a {res['fps']:g} FPS bag (target "
                f"{t['evaluate_fps']:g})"
            )
        out.append(line + ".")
    rel = []
    if "faults" in docs:
        runs = docs["faults"]["results"]["runs"]
        n = sum(len(v) for v in runs.values())
        false_safe = sum(r["false_safe"] for v in runs.values() for r in v if isinstance(r, dict))
        ok = sum(1 for v in runs.values() for r in v if isinstance(r, dict) and r["survived"])
        rel.append(
            f"survives {ok} of {n} injected faults (killed nodes, a frozen or blind camera, a hidden person, clock "
            f"jumps, a dead monitor) with {false_safe} false SAFE"
        )
    if "soak_1000" in docs:
        r = docs["soak_1000"]["results"]
        m = r["metrics"]
        lost = sum(
            v["published"] - v["received"]
            for t, v in m["topics"].items()
            if v.get("published") is not None and v.get("received") is not None and not t.startswith("/input/")
        )
        rel.append(
            f"holds a {r['minutes']:g}-minute soak at {r['fps']:g} FPS and {r['joint_rate_hz']:g} Hz joint states "
            f"with {lost} reliable messages lost"
        )
    if "fuzz_decoders" in docs:
        runs = docs["fuzz_decoders"]["results"]["runs"]
        rel.append(
            f"its decoders took {sum(r['tried'] for r in runs):,} malformed inputs with "
            f"{sum(r.get('unexpected', 0) for r in runs)} unexpected exceptions"
        )
    if rel:
        out.append(
            "- **Reliability:** the graph " + "; ".join(rel) + " ([Reliability](#reliability-faults-load-bad-input))."
        )
    return "\n".join(out)


def monitor_startup_table(docs: dict[str, dict[str, Any]]) -> str:
    """The monitor process' start-up and memory, before and after the torch-free contracts (issue 15), from
    ``bench_monitor_startup.py --results monitor_startup`` and its ``--tree BEFORE --results
    monitor_startup_before`` run of the same sitting."""
    cols = [(n, docs[n]) for n in ("monitor_startup_before", "monitor_startup") if n in docs]

    def cell(doc: dict[str, Any], mode: str, key: str, unit: str, digits: int) -> str:
        d = doc["results"]["summary"].get(mode, {}).get(key)
        return "–" if not d else f"{d['median']:.{digits}f} / {d['p95']:.{digits}f} {unit}"

    def heavy(doc: dict[str, Any]) -> str:
        h = doc["results"]["summary"]["console"].get("heavy_imported") or doc["results"]["summary"]["import"].get(
            "heavy_imported", {}
        )
        return ", ".join(k for k, v in h.items() if v) or "none"

    rows = [
        ("the console script `separation_monitor` with `config/separation_monitor.yaml`: start to its ready line",
         "console", "ready_s", "s", 2),
        ("its peak memory (max RSS)", "console", "max_rss_mb", "MB", 0),
        ("`import rgbd_human_ssm.nodes.separation_monitor_node` alone", "import", "import_s", "s", 2),
        ("import + rclpy + the node built, whole process", "construct", "wall_s", "s", 2),
    ]  # fmt: skip
    names = {"monitor_startup_before": "before", "monitor_startup": "after"}
    lines = [
        "| median / p95 over fresh processes | " + " | ".join(names[n] for n, _ in cols) + " |",
        "|---|" + "---|" * len(cols),
    ]
    lines += [f"| {label} | " + " | ".join(cell(d, m, k, u, g) for _, d in cols) + " |" for label, m, k, u, g in rows]
    lines.append("| torch, pytorch_kinematics, mediapipe loaded | " + " | ".join(heavy(d) for _, d in cols) + " |")
    lines.append("")
    lines.append(
        "Measured "
        + "; ".join(
            f"{d['results'].get('label') or names[n]}, {_provenance(d['provenance'])}, "
            f"{d['results']['summary']['console']['runs']} runs"
            for n, d in cols
        )
        + " (`python benchmarks/bench_monitor_startup.py --runs 10 --results monitor_startup`; before: the same with "
        "`--tree` an unpacked `git archive` of the commit before)."
    )
    return "\n".join(lines)


def urdf_parse_table(doc: dict[str, Any]) -> str:
    """Why the package parses URDF itself (``bench_urdf_parse.py --results urdf_parse``): single edits that
    break the UR5e, refused or not and whether the message names the element, and the parse times."""
    res = doc["results"]
    c = res["counts"]
    lines = [
        f"| {c['ours']['of']} single edits that break the UR5e | this parser (`load_robot_model`) | yourdfpy "
        f"{res['yourdfpy']} (`URDF.load` + `validate()`) |",
        "|---|---|---|",
        f"| refused | {c['ours']['refused']} | {c['yourdfpy']['refused']} |",
        f"| refused, the message naming the joint or link | {c['ours']['refused_naming_the_element']} | "
        f"{c['yourdfpy']['refused_naming_the_element']} |",
        f"| accepted without a word | {c['ours']['accepted']} | {c['yourdfpy']['accepted']} |",
        "",
        "| parse, ms median / p95 | " + " | ".join(res["timing"]) + " |",
        "|---|" + "---|" * len(res["timing"]),
    ]
    labels = list(next(iter(res["timing"].values())))
    for label in labels:
        lines.append(
            f"| {label} | "
            + " | ".join(f"{t[label]['median_ms']:.2f} / {t[label]['p95_ms']:.2f}" for t in res["timing"].values())
            + " |"
        )
    lines += [
        "",
        f"Measured {_provenance(doc['provenance'])}, {res['iters']} parses per figure "
        f"(`{doc.get('command') or 'python benchmarks/bench_urdf_parse.py --results urdf_parse'}`; every edit "
        "and both messages are in the results file).",
    ]
    return "\n".join(lines)


def _from_benchmark(module: str, doc: dict[str, Any]) -> str:
    """A table rendered by its benchmark's own ``format_table(doc, provenance_line)`` (``benchmarks/<module>.py``;
    importing it costs nothing: a benchmark imports its heavy parts in ``main``)."""
    sys.path.insert(0, str(HERE))
    import importlib

    return importlib.import_module(module).format_table(doc, _provenance(doc["provenance"]))


#: table name -> (results files, renderer); a table renders when its first file exists
TABLES: dict[str, tuple[tuple[str, ...], Any]] = {
    "scenarios": (("scenarios",), lambda d: scenarios_table(d["scenarios"])),
    "scenarios_tuned": (("scenarios_tuned",), lambda d: scenarios_table(d["scenarios_tuned"])),
    "graph": (("graph",), lambda d: graph_table(d["graph"])),
    "soak": (("soak_500", "soak_1000"), soak_table),
    "foxglove_bridge": (("foxglove_bridge",), lambda d: foxglove_table(d["foxglove_bridge"])),
    "margins": (("scenarios",), lambda d: margins_table(d["scenarios"])),
    "soak_detail": (("soak_1000",), lambda d: soak_detail_table(d["soak_1000"])),
    "soak_detail_60fps": (("soak_60fps",), lambda d: soak_detail_table(d["soak_60fps"])),
    "demo": (("demo",), lambda d: _from_benchmark("bench_demo", d["demo"])),
    "faults": (("faults",), lambda d: _from_benchmark("bench_faults", d["faults"])),
    "mesh_accuracy": (("mesh_accuracy",), lambda d: _from_benchmark("bench_mesh_accuracy", d["mesh_accuracy"])),
    "mesh_sweep": (("mesh_sweep",), lambda d: _from_benchmark("mesh_sweep", d["mesh_sweep"])),
    "urdf_parse": (("urdf_parse",), lambda d: urdf_parse_table(d["urdf_parse"])),
    "mesh_recovery": (("mesh_recovery",), lambda d: _from_benchmark("bench_mesh_recovery", d["mesh_recovery"])),
    "monitor_startup": (("monitor_startup", "monitor_startup_before"), monitor_startup_table),
    # the headline figures: rendered when any of these files exists (the first is only the trigger)
    "status": (
        ("scenarios", "mesh_accuracy", "graph", "faults", "soak_1000", "fuzz_decoders"),
        status_summary,
    ),
    "fuzz_decoders": (("fuzz_decoders",), lambda d: fuzz_table(d["fuzz_decoders"])),
    "separation_monitor": (
        ("separation_monitor",),
        lambda d: _from_benchmark("bench_separation_monitor", d["separation_monitor"]),
    ),
    "robot_twin": (("robot_twin",), lambda d: _from_benchmark("bench_robot_twin", d["robot_twin"])),
    "camera_ingest": (("camera_ingest",), lambda d: _from_benchmark("bench_camera_ingest", d["camera_ingest"])),
    "multi_person": (("multi_person",), lambda d: _from_benchmark("multi_person", d["multi_person"])),
    "floor_check": (("floor_check",), lambda d: _from_benchmark("floor_check", d["floor_check"])),
    "bridge": (("bridge",), lambda d: _from_benchmark("bench_bridge", d["bridge"])),
}
#: rendered last, from the README the other tables were written into (no results file of its own)
INDEX = "measured"


def render(readme: str) -> str:
    for name, (files, fn) in TABLES.items():
        paths = {f: HERE / "results" / f"{f}.json" for f in files}
        pat = re.compile(rf"(<!-- table:{name} -->\n)(.*?)(<!-- /table:{name} -->)", re.S)
        if not paths[files[0]].is_file() or not pat.search(readme):
            continue
        table = fn({f: json.loads(p.read_text()) for f, p in paths.items() if p.is_file()})
        readme = _put(readme, name, table)
    return _put(readme, INDEX, measured_index(readme))


def _put(readme: str, name: str, table: str) -> str:
    """``readme`` with the block ``<!-- table:name -->`` ... ``<!-- /table:name -->`` holding ``table``."""
    pat = re.compile(rf"(<!-- table:{name} -->\n)(.*?)(<!-- /table:{name} -->)", re.S)
    return pat.sub(lambda m: m.group(1) + table + "\n" + m.group(3), readme)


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
