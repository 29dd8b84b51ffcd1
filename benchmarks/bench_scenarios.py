# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""The safety evaluation over generated scenarios and seeds (issue 12's targets), written to a file.

For each scenario and seed: ``rgbd-ssm synth`` renders the bag (424x240, 15 FPS by default) and an empty
cell with the same camera and robot, from which ``rgbd-ssm background`` learns the bag's ``background.npz``;
then ``rgbd-ssm evaluate``'s core runs it twice, with every separation layer (as the live graph) and with the
mesh alone (as before the measured layers). The figures per run: unsafe evaluations (published, raw, between
frames), stop-zone entries and the longest time to stop, the stop fraction beside the truth-fed monitor's,
the distance error where the true closest point is visible and where it is hidden, each layer's own error,
and the depth scene's cost per frame.

    python benchmarks/bench_scenarios.py [--seeds 0 1 2] [--scenarios walk_past reach ...] [--work out/scenarios]
    python benchmarks/readme_tables.py            # the README's scenario table from the results file

Results: ``benchmarks/results/scenarios.json`` (with the machine, date and commit).
"""

from __future__ import annotations

import argparse
import math
import shutil
import sys
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from results import write_results

#: The scenarios of the targets; ``reach`` is the reach from above with the Indy RP2.
SCENARIOS = ("walk_past", "reach", "head_on", "occluded", "swing_arms", "two_people", "carry_box", "empty")

KEYS = (
    "evaluations_judged",
    "unsafe_evaluations",
    "unsafe_raw_evaluations",
    "unsafe_between_frames",
    "unsafe_max_excess_scale",
    "crossings",
    "time_to_stop_max_s",
    "frames_stop_due_but_moving",
    "stop_fraction_frames",
    "stop_fraction_truth_fed",
    "stop_fraction_truth_fed_causal",
    "stop_fraction_true_speed",
    "stop_fraction_true_geometry",
    "stop_excess",
    "distance_error_median_abs_m",
    "distance_overestimate_p95_m",
    "closest_point_visible",
    "closest_point_occluded",
    "layer_errors",
    "min_true_distance_m",
)


def scenario_config(name: str, seed: int, fps: float, resolution: str) -> Any:
    from rgbd_human_ssm.simulation.synth import RESOLUTIONS, SynthConfig, camera_from_height_tilt

    cfg = SynthConfig(scenario=name, seed=seed, fps=fps, camera=RESOLUTIONS[resolution])
    if name == "reach":  # from above, with the Indy RP2 (the README's reach scenario)
        pos, tgt = camera_from_height_tilt(2.2, 35.0, 3.2)
        cfg = replace(cfg, camera_position=pos, camera_target=tgt, urdf="package://rgbd_human_ssm/urdf/indy_rp2.urdf")
    return cfg


def prepare(name: str, seed: int, fps: float, resolution: str, work: Path, body: Any) -> Path:
    """The scenario's bag with the empty cell's background.npz beside it (generated once)."""
    bag = work / f"{name}_s{seed}"
    if (bag / "metadata.yaml").is_file() and (bag / "background.npz").is_file():
        return bag
    return generate_with_background(scenario_config(name, seed, fps, resolution), bag, body)


def generate_with_background(cfg: Any, bag: Path, body: Any) -> Path:
    """``cfg``'s bag at ``bag``, with ``background.npz`` beside it learned from the same cell empty, over the
    scenario's whole duration (at least 3 s): the robot runs the same trajectory, so every cell it stands in
    front of during the scenario is seen past it at some time, as an integrator records the empty cell while the
    robot runs through its whole program (3 s left the cells behind where the robot was then unknown: unknown
    occupancy next to the robot for the rest of the run, three_people stopped 100 % of the time)."""
    from rgbd_human_ssm.simulation.synth import generate
    from rgbd_human_ssm.tools.background import learn_from_bag

    if bag.exists():
        shutil.rmtree(bag)
    generate(cfg, bag, body=body)
    empty = bag.with_name(bag.name + "_empty")
    if empty.exists():
        shutil.rmtree(empty)
    generate(replace(cfg, scenario="empty", duration=max(3.0, float(cfg.duration)), people=None), empty, body=body)
    learn_from_bag(empty, out=bag / "background.npz")
    shutil.rmtree(empty)
    return bag


def evaluate(bag: Path, layers: tuple[str, ...], body: Any, settings: list[str] | None = None) -> dict[str, Any]:
    from rgbd_human_ssm.cli import _apply_settings
    from rgbd_human_ssm.tools.evaluate import RunConfig, run_bag, safety_metrics

    cfg = _apply_settings(RunConfig(layers=layers), settings or [])
    r = run_bag(bag, cfg, body=body, report=lambda s: None)
    s = safety_metrics(r)
    out = {k: s.get(k) for k in KEYS}
    out["layers"] = list(r.layers)
    out["closest_layer_counts"] = dict(r.layer_counts)
    out["frames"] = r.frames
    out["detected"] = r.detected
    sc = np.asarray([v for v in r.ms_scene if math.isfinite(v)])
    out["scene_ms_median"] = float(np.median(sc)) if sc.size else math.nan
    out["scene_ms_p95"] = float(np.percentile(sc, 95)) if sc.size else math.nan
    out["unsafe_first"] = s.get("unsafe_events", [])[:3]
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scenarios", nargs="+", default=list(SCENARIOS))
    ap.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    ap.add_argument("--fps", type=float, default=15.0)
    ap.add_argument("--resolution", default="424x240")
    ap.add_argument("--work", default="out/scenarios", help="folder for the generated bags (kept for reuse)")
    ap.add_argument("--out", default=None, help="results file (default benchmarks/results/scenarios.json)")
    ap.add_argument("--no-mesh-only", action="store_true", help="skip the mesh-only comparison run")
    ap.add_argument("--set", action="append", default=[], help="as rgbd-ssm evaluate's, e.g. ssm.Z_d=0.15")
    ap.add_argument("--name", default="scenarios", help="results name (benchmarks/results/NAME.json)")
    args = ap.parse_args(argv)
    from rgbd_human_ssm.core.body_model import AnnyBody

    body = AnnyBody()
    work = Path(args.work)
    work.mkdir(parents=True, exist_ok=True)
    runs = []
    for name in args.scenarios:
        for seed in args.seeds:
            t0 = time.monotonic()
            bag = prepare(name, seed, args.fps, args.resolution, work, body)
            row = {"scenario": name, "seed": seed, "bag": str(bag)}
            row["all_layers"] = evaluate(bag, LAYERS_ALL, body, args.set)
            if not args.no_mesh_only:
                row["mesh_only"] = evaluate(bag, ("mesh",), body, args.set)
            a = row["all_layers"]
            print(
                f"{name} seed {seed}: unsafe {a['unsafe_evaluations']} (raw {a['unsafe_raw_evaluations']}, between "
                f"{a['unsafe_between_frames']}), stopped {100 * (a['stop_fraction_frames'] or 0):.0f} % vs truth-fed "
                f"{100 * (a['stop_fraction_truth_fed'] or 0):.0f} %  [{time.monotonic() - t0:.0f} s]",
                flush=True,
            )
            runs.append(row)
            res = {"fps": args.fps, "resolution": args.resolution, "settings": args.set, "runs": runs}
            path = write_results(args.name, res, args.out)
    print(f"wrote {path}")
    return 0


LAYERS_ALL = ("mesh", "person_points", "unknown_points")

if __name__ == "__main__":
    sys.exit(main())
