# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Every person: multi-person mesh recovery and tracking on generated scenes (issue 16's targets), to a file.

For each scenario and seed, ``rgbd-ssm synth`` renders the bag (424x240, 15 FPS) and an empty cell from which
``rgbd-ssm background`` learns its ``background.npz``; then ``rgbd-ssm evaluate``'s core runs it as the live
graph does (every separation layer, ``max_people`` 4: every person tracked and meshed). The figures:

* per true person (matched to the estimates frame by frame: Hungarian on the mean distance of the 17 COCO body
  keypoints, gated at ``--match-gate``): the frames *in view* (``in_view_fraction`` >= 0.9 and
  ``visible_fraction`` >= 0.5, the bag's own per-person truth) with a mesh on that person (target >= 95 %), its
  MPJPE over them, and its id swaps (the matched track id changing between matched frames);
* the same person alone in the same scene (``SynthConfig.people``) through the single-person pipeline
  (``max_people`` 1, mediapipe's solution): its MPJPE, and the ratio (target <= 1.2);
* the safety figures of the multi-person run (issue 12's strict rule: any evaluation whose published scale
  exceeds what the true distance and speed permit is unsafe), its stop fraction beside the truth-fed monitor's,
  and for ``two_people`` (the second person stays 2.2 m away) the stop fraction with only the near person;
* the cost per extra person: the mesh stage's ms per frame (fit, scene, all people) and the network's, by the
  number of people placed in the frame (median, p95).

    python benchmarks/multi_person.py [--seeds 0 1 2] [--scenarios crossing three_people side_by_side two_people]
    python benchmarks/readme_tables.py     # the README's table from benchmarks/results/multi_person.json
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import repo_root  # noqa: F401  (the repository on sys.path)
from bench_scenarios import generate_with_background
from results import add_results_arguments, write_requested
from scipy.optimize import linear_sum_assignment
from timing import summary

SCENARIOS = ("crossing", "three_people", "side_by_side", "two_people")
LAYERS_ALL = ("mesh", "person_points", "unknown_points")
IN_VIEW, VISIBLE = 0.9, 0.5


def bag_for(name: str, seed: int, people: tuple[int, ...] | None, work: Path, body: Any, fps: float) -> Path:
    """The scenario's bag (only ``people`` of it, None: all) with the empty cell's background beside it."""
    from rgbd_human_ssm.simulation.synth import RESOLUTIONS, SynthConfig

    tag = "all" if people is None else "p" + "".join(map(str, people))
    bag = work / f"{name}_s{seed}_{tag}"
    if (bag / "metadata.yaml").is_file() and (bag / "background.npz").is_file():
        return bag
    cfg = SynthConfig(scenario=name, seed=seed, fps=fps, camera=RESOLUTIONS["424x240"], people=people)
    return generate_with_background(cfg, bag, body)


def truth_people(bag: Path) -> tuple[list[str], dict[int, dict[str, tuple[np.ndarray | None, float, float]]]]:
    """The bag's people and, per frame stamp, each one's (23, 3) keypoints (world, m; None: not written),
    visible fraction and in-view fraction (``/ground_truth/entities/separation``; a one-person bag:
    ``/ground_truth/separation``'s, and ``/ground_truth/human/keypoints``)."""
    from rgbd_human_ssm.ros.conversions import points_from_cloud, stamp_to_ns
    from rgbd_human_ssm.tools.bag_io import read_bag

    per: dict[int, dict[str, list[Any]]] = {}
    kp_topic: dict[str, str] = {}
    names: list[str] = []
    ent = "/ground_truth/entities/separation"
    topics = [ent, "/ground_truth/separation", "/ground_truth/human/keypoints"]
    topics += [f"/ground_truth/person{k}/keypoints" for k in range(1, 10)]
    first_kp: dict[int, np.ndarray] = {}
    own_kp: dict[tuple[int, str], np.ndarray] = {}
    single: dict[int, tuple[float, float]] = {}
    for m in read_bag(bag, topics):
        msg = m.decode()
        st = stamp_to_ns(msg.header.stamp)
        if m.topic == ent:
            for s in msg.status:
                if s.message != "person":
                    continue
                v = {kv.key: kv.value for kv in s.values}
                if s.name not in names:
                    names.append(s.name)
                per.setdefault(st, {})[s.name] = [None, float(v["visible_fraction"]), float(v["in_view_fraction"])]
        elif m.topic == "/ground_truth/separation":
            v = {kv.key: kv.value for kv in msg.status[0].values}
            if "visible_fraction" in v:
                single[st] = (float(v["visible_fraction"]), float(v["in_view_fraction"]))
        elif m.topic == "/ground_truth/human/keypoints":
            first_kp[st] = points_from_cloud(msg).astype(np.float64)
        else:
            who = m.topic.split("/")[2]
            own_kp[(st, who)] = points_from_cloud(msg).astype(np.float64)
            kp_topic[who] = m.topic
    if not names:  # one person: /ground_truth/separation holds its fractions
        names = ["human"]
        per = {st: {"human": [None, vf, iv]} for st, (vf, iv) in single.items()}
    out: dict[int, dict[str, tuple[np.ndarray | None, float, float]]] = {}
    for st, d in per.items():
        out[st] = {}
        for i, name in enumerate(names):
            if name not in d:
                continue
            kp = own_kp.get((st, name))
            if kp is None and (i == 0 or name not in kp_topic):  # the first person: /ground_truth/human
                kp = first_kp.get(st)
            out[st][name] = (kp, d[name][1], d[name][2])
    return names, out


def person_figures(res: Any, bag: Path, gate: float) -> dict[str, Any]:
    """Per true person: frames in view, with a mesh, MPJPE (m, 17 body keypoints) and id swaps."""
    names, truth = truth_people(bag)
    figs: dict[str, dict[str, Any]] = {n: {"in_view": 0, "meshed": 0, "errors": [], "ids": []} for n in names}
    for st, est in zip(res.frame_stamp_ns, res.person_keypoints, strict=True):
        gt = truth.get(st, {})
        people = [(n, kp) for n, (kp, _, _) in gt.items() if kp is not None]
        ids = sorted(est)
        cost = np.full((len(people), len(ids)), 1e6)
        for a, (_, kp) in enumerate(people):
            for b, i in enumerate(ids):
                d = np.linalg.norm(est[i][:17] - kp[:17], axis=1)
                if np.isfinite(d).sum() >= 6:
                    cost[a, b] = float(np.nanmean(d))
        match: dict[str, tuple[int, float]] = {}
        if cost.size:
            for a, b in zip(*linear_sum_assignment(cost), strict=True):
                if cost[a, b] <= gate:
                    match[people[a][0]] = (ids[b], float(cost[a, b]))
        for n, (_, vf, iv) in gt.items():
            f = figs[n]
            if n in match:
                f["ids"].append(match[n][0])
            if iv >= IN_VIEW and vf >= VISIBLE:
                f["in_view"] += 1
                if n in match:
                    f["meshed"] += 1
                    f["errors"].append(match[n][1])
    out = {}
    for n, f in figs.items():
        swaps = sum(a != b for a, b in zip(f["ids"][:-1], f["ids"][1:], strict=True))
        out[n] = {
            "frames_in_view": f["in_view"],
            "meshed_fraction": f["meshed"] / f["in_view"] if f["in_view"] else math.nan,
            "mpjpe_m": float(np.mean(f["errors"])) if f["errors"] else math.nan,
            "id_swaps": int(swaps),
            "ids": sorted(set(f["ids"])),
        }
    return out


def cost_by_people(res: Any) -> dict[str, Any]:
    """The mesh stage's and the network's ms per frame, by the number of people placed in the frame."""
    out = {}
    people = np.asarray(res.people)
    for n in sorted(set(people.tolist())):
        sel = people == n
        out[str(n)] = {
            "frames": int(sel.sum()),
            "mesh_ms": summary(np.asarray(res.ms_mesh)[sel] * 1e-3),  # (summary takes seconds)
            "network_ms": summary(np.asarray(res.ms_network)[sel] * 1e-3),
        }
    return out


def run(bag: Path, body: Any, max_people: int, perception_only: bool = False) -> Any:
    from rgbd_human_ssm.tools.evaluate import RunConfig, run_bag

    cfg = RunConfig(layers=LAYERS_ALL, max_people=max_people, perception_only=perception_only)
    return run_bag(bag, cfg, body=body, report=lambda s: None)


def _nanmin(xs: list[Any]) -> float:
    v = [float(x) for x in xs if x is not None and math.isfinite(float(x))]
    return min(v) if v else math.nan


def _nanmax(xs: list[Any]) -> float:
    v = [float(x) for x in xs if x is not None and math.isfinite(float(x))]
    return max(v) if v else math.nan


def format_table(doc: dict[str, Any], prov: str) -> str:
    """The README's table (``<!-- table:multi_person -->``) from the results file: per scenario over its seeds."""
    runs = doc["results"]["runs"]
    head = (
        "| scenario (seeds) | people | meshed in view, worst person | MPJPE, per person (x single-person) | "
        "id swaps, most per person | unsafe evaluations (raw) | stopped / truth-fed | withheld frames |\n"
        "|---|---|---|---|---|---|---|---|"
    )
    rows = [head]
    for name in dict.fromkeys(r["scenario"] for r in runs):
        rs = [r for r in runs if r["scenario"] == name]
        people = sorted({n for r in rs for n in r["people"]})
        meshed = _nanmin([p["meshed_fraction"] for r in rs for p in r["people"].values()])
        mpjpe = []
        for n in people:
            m = [r["people"][n]["mpjpe_m"] for r in rs if n in r["people"]]
            ratio = _nanmax([r["people"][n].get("mpjpe_ratio_to_single") for r in rs if n in r["people"]])
            mm = [x for x in m if math.isfinite(x)]
            cm = f"{100 * float(np.mean(mm)):.1f} cm" if mm else "-"
            mpjpe.append(f"{n} {cm}" + (f" (x{ratio:.2f})" if math.isfinite(ratio) else ""))
        swaps = max((p["id_swaps"] for r in rs for p in r["people"].values()), default=0)
        unsafe = sum(int(r["unsafe_evaluations"] or 0) for r in rs)
        raw = sum(int(r["unsafe_raw_evaluations"] or 0) for r in rs)
        stop = float(np.mean([r["stop_fraction_frames"] for r in rs]))
        truth = float(np.mean([r["stop_fraction_truth_fed"] for r in rs]))
        stop_s = f"{100 * stop:.0f} % / {100 * truth:.0f} %"
        near = [r["near_person_alone"] for r in rs if "near_person_alone" in r]
        if near:
            alone = float(np.mean([x["stop_fraction_frames"] for x in near]))
            stop_s += f" (near person alone: {100 * alone:.0f} %)"
        withheld = sum(int(r["withheld_frames"]) for r in rs)
        frames = sum(int(r["frames"]) for r in rs)
        seeds = ", ".join(str(r["seed"]) for r in rs)
        rows.append(
            f"| {name} ({seeds}) | {len(people)} | {100 * meshed:.0f} % | {'; '.join(mpjpe)} | {swaps} | "
            f"{unsafe} ({raw}) | {stop_s} | {withheld} of {frames} |"
        )
    # the mesh stage's cost by the people placed in a frame, pooled over the runs (medians of the runs' medians)
    cost: dict[str, list[tuple[float, float, float, float]]] = {}
    for r in runs:
        for n, c in r["cost_by_people"].items():
            if c["frames"] >= 10:
                cost.setdefault(n, []).append(
                    (
                        c["mesh_ms"]["median_ms"],
                        c["mesh_ms"]["p95_ms"],
                        c["network_ms"]["median_ms"],
                        c["network_ms"]["p95_ms"],
                    )
                )
    parts = []
    for n in sorted(cost, key=int):
        a = np.median(np.array(cost[n]), axis=0)
        parts.append(f"{n} people: fit {a[0]:.0f} / {a[1]:.0f} ms, network {a[2]:.0f} / {a[3]:.0f} ms")
    rows.append("")
    rows.append(f"Per frame by the people placed in it (median / p95, medians over the runs): {'; '.join(parts)}.")
    rows.append("")
    rows.append(f"*{prov}*")
    return "\n".join(rows)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scenarios", nargs="+", default=list(SCENARIOS))
    ap.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    ap.add_argument("--fps", type=float, default=15.0)
    ap.add_argument("--match-gate", type=float, default=0.5, help="m, mean keypoint distance of a match")
    ap.add_argument("--work", default="out/multi_person", help="folder for the generated bags (kept for reuse)")
    ap.add_argument("--no-single", action="store_true", help="skip the single-person comparison runs")
    add_results_arguments(ap)
    args = ap.parse_args(argv)
    from rgbd_human_ssm.core.body_model import AnnyBody
    from rgbd_human_ssm.simulation.synth import SynthConfig
    from rgbd_human_ssm.tools.evaluate import safety_metrics

    body = AnnyBody()
    work = Path(args.work)
    work.mkdir(parents=True, exist_ok=True)
    runs = []
    for name in args.scenarios:
        n_people = len(SynthConfig(scenario=name).resolved_scene().people)
        for seed in args.seeds:
            t0 = time.monotonic()
            bag = bag_for(name, seed, None, work, body, args.fps)
            r = run(bag, body, 4)
            s = safety_metrics(r)
            row: dict[str, Any] = {
                "scenario": name,
                "seed": seed,
                "frames": r.frames,
                "people": person_figures(r, bag, args.match_gate),
                "unsafe_evaluations": s.get("unsafe_evaluations"),
                "unsafe_raw_evaluations": s.get("unsafe_raw_evaluations"),
                "evaluations_judged": s.get("evaluations_judged"),
                "stop_fraction_frames": s.get("stop_fraction_frames"),
                "stop_fraction_truth_fed": s.get("stop_fraction_truth_fed"),
                "withheld_frames": int(sum(r.withheld_frames.values())),
                "cost_by_people": cost_by_people(r),
            }
            if not args.no_single:
                single = {}
                for k in range(n_people):
                    one = bag_for(name, seed, (k,), work, body, args.fps)
                    r1 = run(one, body, 1, perception_only=True)
                    f1 = person_figures(r1, one, args.match_gate)
                    single[f"person{k}"] = next(iter(f1.values()))
                row["single_person"] = single
                for k in range(n_people):
                    m = row["people"].get(f"person{k}", {}).get("mpjpe_m", math.nan)
                    m1 = single[f"person{k}"]["mpjpe_m"]
                    row["people"].setdefault(f"person{k}", {})["mpjpe_ratio_to_single"] = (
                        m / m1 if m1 and math.isfinite(m1) else math.nan
                    )
            if name == "two_people":  # person0 stays 2.2 m away: the stop fraction with the near one alone
                near = bag_for(name, seed, (1,), work, body, args.fps)
                s1 = safety_metrics(run(near, body, 4))
                row["near_person_alone"] = {
                    k: s1.get(k) for k in ("unsafe_evaluations", "stop_fraction_frames", "stop_fraction_truth_fed")
                }
            ppl = ", ".join(
                f"{n}: {100 * p['meshed_fraction']:.0f} % meshed, MPJPE {100 * p['mpjpe_m']:.1f} cm"
                f" (x{p.get('mpjpe_ratio_to_single', math.nan):.2f}), {p['id_swaps']} swaps"
                for n, p in row["people"].items()
            )
            print(
                f"{name} seed {seed}: unsafe {row['unsafe_evaluations']} (raw {row['unsafe_raw_evaluations']}), "
                f"stopped {100 * (row['stop_fraction_frames'] or 0):.0f} % vs truth-fed "
                f"{100 * (row['stop_fraction_truth_fed'] or 0):.0f} %; {ppl}  [{time.monotonic() - t0:.0f} s]",
                flush=True,
            )
            runs.append(row)
            write_requested(args, "multi_person", {"fps": args.fps, "resolution": "424x240", "runs": runs})
    return 0


if __name__ == "__main__":
    sys.exit(main())
