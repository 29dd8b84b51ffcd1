# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Per-message cost of the robot twin, single configuration and a batch of 1000, for each shipped robot.

    python benchmarks/bench_robot_twin.py [--iters 2000] [--dds-seconds 10] [--results robot_twin]

Prints median and p95 over repeated runs, and ratios against the baseline measured in the same run
(pytorch-kinematics FK of one configuration). With --dds-seconds > 0 it also runs robot_twin as a process
and drives it at 1 kHz over DDS (the ``benchmarks/twin_demo.py`` measurement).

With --results NAME the figures go to ``benchmarks/results/NAME.json`` (with the machine, date and commit;
``readme_tables.py`` renders the README's table from it); --results-out PATH writes them to PATH instead.
"""

from __future__ import annotations

import argparse
import sys
from typing import TYPE_CHECKING, Any

import numpy as np
import repo_root  # noqa: F401  (the repository root on sys.path: ssm_testkit)
from results import add_results_arguments, write_requested
from timing import figure, measure, summary

if TYPE_CHECKING:  # (imported where used: readme_tables imports this module for format_table)
    from ssm_testkit.twin_demo import TwinDemoResult

ROBOTS = {"UR5e": "package://rgbd_human_ssm/urdf/ur5e.urdf", "Indy RP2": "package://rgbd_human_ssm/urdf/indy_rp2.urdf"}
BATCH = 1000
DDS_RATE_HZ = 1000.0

#: per message: key -> the printed label (the first is the baseline)
PER_MESSAGE = {
    "fk": "FK, pytorch-kinematics, 1 config (baseline)",
    "merge": "validate + merge joint state",
    "update": "twin update: merge + FK + shape poses + quats",
    "pose_array": "  + PoseArray built and serialised",
    "whole_path": "  + JointState deserialised (whole node path)",
}
#: a batch of 1000 configurations, per configuration
PER_CONFIG = {
    "fk_batched": "FK, batched (1000 per call)",
    "poses_batched": "shape poses + quats, batched",
    "poses_single_calls": "shape poses + quats, 1000 single calls",
}


def _fig(samples_s: np.ndarray, base_s: float, per: int = 1) -> dict[str, float]:
    """Median / p95 in µs (per item of a call of ``per``) and the median's ratio to the baseline's."""
    return {**summary(samples_s, "us", per), "vs_fk": float(np.median(samples_s) / per / base_s)}


def bench_robot(urdf: str, iters: int) -> dict[str, Any]:
    """One robot's figures: per message (µs, the ratio to one FK of the same run), per configuration of a
    batch of 1000, and the batch's whole calls (ms)."""
    from rclpy.serialization import deserialize_message, serialize_message
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Header

    from rgbd_human_ssm.core.robot_model import load_robot_model
    from rgbd_human_ssm.core.robot_twin import RobotTwin
    from rgbd_human_ssm.ros.conversions import ns_to_stamp, pose_array

    model = load_robot_model(urdf)
    twin = RobotTwin(model)
    names = list(model.actuated_joint_names)
    lo, hi = model.limits()
    rng = np.random.default_rng(0)
    Q = rng.uniform(np.maximum(lo, -np.pi), np.minimum(hi, np.pi), size=(BATCH, len(names)))
    counter = iter(range(1, 10**9))

    fk = measure(lambda: twin.kinematics.link_transforms(Q[0]), iters)
    base = float(np.median(fk))

    def merge() -> None:
        twin.merge(names, Q[0], next(counter))

    def update() -> None:
        twin.update(names, Q[0], next(counter))

    st = twin.update(names, Q[0], next(counter))
    assert st is not None
    header = Header(stamp=ns_to_stamp(1), frame_id="world")

    def full_message() -> None:
        s = twin.update(names, Q[0], next(counter))
        serialize_message(pose_array(s.positions, s.quaternions, header))

    js_bytes = serialize_message(JointState(name=names, position=Q[0].tolist()))

    def with_input_decode() -> None:
        m = deserialize_message(js_bytes, JointState)
        s = twin.update(m.name, m.position, next(counter))
        serialize_message(pose_array(s.positions, s.quaternions, header))

    batch_iters = max(20, iters // 50)
    batch_fk = measure(lambda: twin.kinematics.link_transforms(Q), batch_iters, warmup=3)
    batch_pose = measure(lambda: twin.pose(Q), batch_iters, warmup=3)
    loop = measure(lambda: [twin.pose(q) for q in Q], 5, warmup=1)
    return {
        "model": model.name, "joints": len(names), "links": len(model.links),
        "shapes": len(model.collision_shapes), "iters": iters, "batch_iters": batch_iters, "loop_iters": 5,
        "per_message": {
            "fk": _fig(fk, base), "merge": _fig(measure(merge, iters), base),
            "update": _fig(measure(update, iters), base), "pose_array": _fig(measure(full_message, iters), base),
            "whole_path": _fig(measure(with_input_decode, iters), base),
        },
        "per_config": {
            "fk_batched": _fig(batch_fk, base, BATCH), "poses_batched": _fig(batch_pose, base, BATCH),
            "poses_single_calls": _fig(loop, base, BATCH),
        },
        "batch_call": {"fk": summary(batch_fk, "ms"), "poses": summary(batch_pose, "ms")},
    }  # fmt: skip


def print_robot(r: dict[str, Any]) -> None:
    def row(label: str, f: dict[str, float]) -> str:
        return f"  {label:<46} {f['median_us']:10.1f} {f['p95_us']:10.1f} {f['vs_fk']:8.2f}x"

    print(f"\n{r['model']}: {r['joints']} joints, {r['links']} links, {r['shapes']} shapes")
    print(f"  {'per message (us)':<46} {'median':>10} {'p95':>10} {'vs FK':>9}")
    for k, label in PER_MESSAGE.items():
        print(row(label, r["per_message"][k]))
    print(f"  {'batch of 1000 configurations (us per config)':<46}")
    for k, label in PER_CONFIG.items():
        print(row(label, r["per_config"][k]))
    fk, poses = r["batch_call"]["fk"], r["batch_call"]["poses"]
    print(
        f"  batch of 1000, whole call: FK median {fk['median_ms']:.2f} ms, p95 {fk['p95_ms']:.2f} ms; poses median "
        f"{poses['median_ms']:.2f} ms"
    )


def dds_figures(res: TwinDemoResult, robot: str, rate_hz: float, seconds: float) -> dict[str, Any]:
    """The figures of a ``run_twin_demo`` run (latency joint state -> poses in ms)."""
    pc = res.percentiles()
    first, second = res.halves()
    offered = res.sent + res.warmup_sent
    return {
        "robot": robot, "rate_hz": rate_hz, "seconds": seconds, "duration_s": res.duration_s,
        "send_rate_hz": res.send_rate_hz, "sent": res.sent, "warmup_sent": res.warmup_sent,
        "accepted": res.twin_accepted, "rejected": res.twin_rejected, "received": res.received,
        "coalesced": res.twin_coalesced,
        "coalesced_fraction": res.twin_coalesced / offered if res.twin_coalesced is not None and offered else None,
        "latency_ms": {"median_ms": pc["p50"], "p95_ms": pc["p95"], "p99_ms": pc["p99"], "max_ms": pc["max"]},
        "half_medians_ms": [first, second], "exit_code": res.twin_exit_code,
    }  # fmt: skip


def format_table(doc: dict[str, Any], provenance_line: str) -> str:
    """The README's tables from ``results/robot_twin.json`` (``--results robot_twin``): per message and per
    configuration of a batch for each robot, beside one FK of the same run; then the 1 kHz DDS run."""
    res = doc["results"]
    robots = res["robots"]
    labels = {
        ("per_message", "fk"): "FK, pytorch-kinematics, 1 configuration (the baseline)",
        ("per_message", "merge"): "validate + merge a joint state",
        ("per_message", "update"): "twin update (merge + FK + shape poses + quaternions)",
        ("per_message", "pose_array"): "+ PoseArray built and serialised",
        ("per_message", "whole_path"): "+ JointState deserialised: the node's whole path",
        ("per_config", "fk_batched"): "batch of 1000 configurations, FK per configuration",
        ("per_config", "poses_batched"): "batch of 1000, shape poses per configuration",
        ("per_config", "poses_single_calls"): "1000 single calls, shape poses per configuration",
    }
    lines = [
        "| µs per message: median / p95 (median ÷ the baseline's) | "
        + " | ".join(f"{n} ({r['joints']} joints, {r['shapes']} shapes)" for n, r in robots.items())
        + " |",
        "|---|" + "---|" * len(robots),
    ]
    for (group, key), label in labels.items():
        cells = []
        for r in robots.values():
            f = r[group][key]
            cell = f"{figure(f['median_us'])} / {figure(f['p95_us'])}"
            if key != "fk":
                cell += f" ({f['vs_fk']:.2f}×)"
            if key == "poses_batched":
                cell += f"; the whole call {figure(r['batch_call']['poses']['median_ms'])} ms"
            cells.append(cell)
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    d = res.get("dds")
    if d:
        lat = d["latency_ms"]
        first, second = d["half_medians_ms"]
        offered = d["sent"] + d["warmup_sent"]
        coalesced = f"{100 * d['coalesced_fraction']:.0f} %" if d["coalesced_fraction"] is not None else "–"
        lines += [
            "",
            f"| `robot_twin` as a process, {d['robot']} driven at {d['rate_hz']:g} Hz over DDS for {d['seconds']:g} s "
            "| |",
            "|---|---|",
            f"| joint states accepted by the twin (incl. {d['warmup_sent']} warm-up) | {d['accepted']} of {offered} |",
            f"| latency joint state → poses: median / p95 / p99 | {figure(lat['median_ms'])} / "
            f"{figure(lat['p95_ms'])} / {figure(lat['p99_ms'])} ms |",
            f"| median latency, first / second half of the run (growth = a queue) | {figure(first)} / "
            f"{figure(second)} ms |",
            f"| messages merged into a newer one's pose (coalesced, not lost) | {coalesced} |",
        ]
    lines += [
        "",
        f"Measured {provenance_line}: torch {res['torch']} with {res['threads']} thread(s), {res['iters']} "
        f"iterations per figure ({next(iter(robots.values()))['batch_iters']} for a batch) (`{doc['command']}`).",
    ]
    return "\n".join(lines)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--iters", type=int, default=2000)
    ap.add_argument("--dds-seconds", type=float, default=10.0, help="1 kHz DDS run length (0: skip)")
    ap.add_argument("--threads", type=int, default=1, help="torch intra-op threads (the node uses 1)")
    ap.add_argument("--domain-id", type=int, default=None, help="ROS domain of the DDS run (default: a random one)")
    add_results_arguments(ap)
    args = ap.parse_args()
    import torch

    torch.set_num_threads(args.threads)
    print(f"torch {torch.__version__}, {torch.get_num_threads()} thread(s); {args.iters} iterations per figure")
    res: dict[str, Any] = {"torch": torch.__version__, "threads": torch.get_num_threads(), "iters": args.iters}
    res["robots"] = {}
    for name, urdf in ROBOTS.items():
        res["robots"][name] = bench_robot(urdf, args.iters)
        print_robot(res["robots"][name])
    if args.dds_seconds > 0:
        from ssm_testkit.twin_demo import print_twin_demo, run_twin_demo

        print(f"\nrobot_twin process at 1 kHz over DDS for {args.dds_seconds:g} s:")
        demo = run_twin_demo(
            ROBOTS["UR5e"], duration=args.dds_seconds, rate=DDS_RATE_HZ, domain_id=args.domain_id, progress=False
        )
        print_twin_demo(demo)
        res["dds"] = dds_figures(demo, "UR5e", DDS_RATE_HZ, args.dds_seconds)
    write_requested(args, "robot_twin", res)
    return 0


if __name__ == "__main__":
    sys.exit(main())
