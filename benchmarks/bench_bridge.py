# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""ssm_bridge between processes: how long the monitor's output takes to reach each controller, and how soon a
robot that ignores a stop is caught (issue 17's targets: latency median <= 5 ms for jtc and <= 20 ms for
ur_slider; escalation within T_s + 100 ms). Writes its figures to a file.

Each run starts, in a ROS domain of its own, ``ssm_bridge`` (the shipped config/ssm_bridge.yaml, adapters jtc
and ur_slider) and two stand-in controller processes (``ssm_testkit.controllers``): a joint_trajectory_controller
that takes SpeedScalingFactor and moves the robot by it (its joint_states feed the verified slowdown), and a
UR driver serving set_speed_slider. This process plays the monitor: it publishes ``ssm/speed_scale`` and
``ssm/protective_stop`` at 50 Hz, as the monitor does, and ``robot_description``.

- **Latency**: the scale alternates between a high and a low value (a new pair each change, so every value is
  unique), each held ``--hold`` s. The latency of a change is the time from this process's first publication
  of the value to the controller's callback that receives it (``time.time_ns()`` on both sides: one clock on
  one machine). ur_slider's decreases (the safety direction: sent at once) and increases (after the slider's
  ``slider_min_interval`` from the last call; a hold longer than it sends them at once too) are reported
  apart. **Baseline, in the same run**: the jtc stand-in also subscribes to ``ssm/speed_scale`` itself, the
  one DDS hop a controller subscribing to the monitor directly would have; the ratios are to its median.
- **Escalation**: the jtc stand-in stops obeying (``comply: false``, set on the running process) and moves at
  half its velocity limit. Each trial publishes full speed, then a stop; the escalation is the time from the
  stop's publication to this process receiving ``ssm/bridge_status`` with the fault. The bridge allows
  ``stopping_time`` + ``verify_margin`` (0.3 + 0.05 s); the joint states come at 100 Hz.

    python benchmarks/bench_bridge.py [--runs 3] [--changes 60] [--trials 15] [--results bridge]
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np
import repo_root  # noqa: F401  (the repository on sys.path)
from results import add_results_arguments, write_requested
from timing import summary

ROOT = Path(__file__).resolve().parents[1]
URDF = ROOT / "urdf" / "ur5e.urdf"
T_S, MARGIN = 0.3, 0.05  # the shipped config/ssm_bridge.yaml's stopping_time and verify_margin
TARGETS_MS = {"jtc": 5.0, "ur_slider": 20.0}


def one_run(changes: int, trials: int, hold: float) -> dict[str, object]:
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from rcl_interfaces.msg import Parameter as ParameterMsg
    from rcl_interfaces.msg import ParameterType, ParameterValue
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter_client import AsyncParameterClient
    from std_msgs.msg import Bool, Float64, String

    from rgbd_human_ssm.ros.qos import LATCHED_QOS, ROBOT_STATE_QOS
    from rgbd_human_ssm.tools.graph_env import isolated_ros_env
    from rgbd_human_ssm.tools.graph_run import Graph, NodeSpec
    from ssm_testkit.controllers import commands

    env = {**os.environ, **isolated_ros_env()}
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")])
    specs = [
        NodeSpec("ssm_bridge", {"adapters": ["jtc", "ur_slider"], "fault_hold": 0.2}),
        NodeSpec(
            "jtc_controller",
            {"urdf_path": str(URDF), "speed": 0.5, "direct_topic": "ssm/speed_scale"},
            module="ssm_testkit.controllers jtc",
        ),
        NodeSpec("ur_driver", {}, module="ssm_testkit.controllers ur"),
    ]
    graph = Graph(specs, env=env, log=lambda line: None)
    rclpy.init()
    node = rclpy.create_node("bench_bridge_monitor")
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    pub_scale = node.create_publisher(Float64, "ssm/speed_scale", ROBOT_STATE_QOS)
    pub_stop = node.create_publisher(Bool, "ssm/protective_stop", ROBOT_STATE_QOS)
    pub_desc = node.create_publisher(String, "robot_description", LATCHED_QOS)
    pub_desc.publish(String(data=URDF.read_text()))
    statuses: list[tuple[int, str]] = []  # (receive time ns, the fault or "") of every bridge status
    node.create_subscription(
        DiagnosticArray,
        "ssm/bridge_status",
        lambda m: statuses.append((time.time_ns(), next(kv.value for kv in m.status[0].values if kv.key == "fault"))),
        ROBOT_STATE_QOS,
    )
    out = {"scale": 1.0, "stop": False}
    first_pub: dict[float, int] = {}  # value -> time.time_ns() of its first publication

    def publish() -> None:
        t = time.time_ns()
        pub_stop.publish(Bool(data=out["stop"]))
        pub_scale.publish(Float64(data=out["scale"]))
        first_pub.setdefault(out["scale"], t)

    node.create_timer(0.02, publish)  # the monitor's 50 Hz

    def spin_for(s: float) -> None:
        end = time.monotonic() + s
        while time.monotonic() < end:
            ex.spin_once(timeout_sec=0.005)

    def spin_until(pred, timeout: float) -> bool:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if pred():
                return True
            ex.spin_once(timeout_sec=0.005)
        return pred()

    def received(name: str, kind: str):
        return commands(graph.lines[name], kind)

    def set_scale(v: float) -> None:
        out["scale"] = v
        publish()  # at once, as the monitor publishes a new evaluation (the timer keeps it going)

    res: dict[str, object] = {}
    graph.start()
    try:
        ok = spin_until(
            lambda: (
                bool(received("jtc_controller", "jtc"))
                and bool(received("ur_driver", "ur"))
                and bool(received("jtc_controller", "direct"))
                and received("jtc_controller", "jtc")[-1].value == 1.0
                and received("ur_driver", "ur")[-1].value == 1.0
                or bool(graph.dead())
            ),
            60.0,
        )
        if not ok or graph.dead():
            raise RuntimeError(f"the graph did not come up: {graph.dead()} {graph.lines}")
        # latency: high and low values, each new
        sent: list[tuple[float, bool]] = []  # (value, a decrease)
        for i in range(changes):
            v = (0.999 - 0.001 * i) if i % 2 else (0.5 - 0.001 * i)
            sent.append((v, v < out["scale"]))
            set_scale(v)
            spin_for(hold)
        spin_for(0.5)
        rx = {
            "jtc": {c.value: c.t_ns for c in reversed(received("jtc_controller", "jtc"))},
            "direct": {c.value: c.t_ns for c in reversed(received("jtc_controller", "direct"))},
            "ur": {c.value: c.t_ns for c in reversed(received("ur_driver", "ur"))},
        }
        lat: dict[str, list[float]] = {"jtc": [], "direct": [], "ur_decrease": [], "ur_increase": []}
        lost = dict.fromkeys(lat, 0)
        for v, down in sent:
            for kind, key in (("jtc", "jtc"), ("direct", "direct"), ("ur", "ur_decrease" if down else "ur_increase")):
                if v in rx[kind]:
                    lat[key].append((rx[kind][v] - first_pub[v]) * 1e-6)
                else:
                    lost[key] += 1
        res["latency_ms"] = lat
        res["lost"] = lost
        res["faults_while_compliant"] = sum(1 for _, f in statuses if f)
        # escalation: each trial, the robot obeys until the bridge reports no fault, then stops obeying while
        # at full speed (moving at half its limits: allowed), and the monitor says stop
        params = AsyncParameterClient(node, "jtc_controller")

        def comply(yes: bool) -> None:
            value = ParameterValue(type=ParameterType.PARAMETER_BOOL, bool_value=yes)
            fut = params.set_parameters([ParameterMsg(name="comply", value=value)])
            if not spin_until(fut.done, 10.0) or not fut.result().results[0].successful:
                raise RuntimeError("could not set comply on the jtc stand-in")

        esc: list[float] = []
        missed = 0
        fault_text = ""
        for k in range(trials):
            comply(True)
            out["stop"] = False
            set_scale(1.0 - 0.0001 * (k + 1))
            n = len(statuses)
            if not spin_until(lambda n=n: any(not f for _, f in statuses[n:]) and not statuses[-1][1], 10.0):
                raise RuntimeError(f"the bridge's fault did not clear: {statuses[-1:]}")
            comply(False)
            spin_for(0.5)
            n = len(statuses)
            out["stop"] = True
            t0 = time.time_ns()
            set_scale(0.0)
            if spin_until(lambda n=n: any(f for _, f in statuses[n:]), 5.0):
                t, fault_text = next((t, f) for t, f in statuses[n:] if f)
                esc.append((t - t0) * 1e-9)
            else:
                missed += 1
        res["escalation_s"] = esc
        res["escalation_missed"] = missed
        res["fault_text"] = fault_text
    finally:
        codes = graph.stop()
        ex.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    res["exit_codes"] = codes
    return res


LABELS = {
    "direct": "baseline: a controller subscribing to `ssm/speed_scale` itself (one DDS hop)",
    "jtc": "`jtc`: SpeedScalingFactor at the controller",
    "ur_decrease": "`ur_slider`, a decrease: the driver's service call",
    "ur_increase": "`ur_slider`, an increase",
}


def format_table(doc: dict[str, object], provenance_line: str) -> str:
    """The README's table (``readme_tables.py``): latency per path beside its target, then the escalation."""
    res = doc["results"]
    lines = [
        "| path: monitor output to controller input | samples | median | p95 | x baseline | target (median) | lost |",
        "|---|---|---|---|---|---|---|",
    ]
    targets = {"jtc": TARGETS_MS["jtc"], "ur_decrease": TARGETS_MS["ur_slider"], "ur_increase": TARGETS_MS["ur_slider"]}
    for key in ("direct", "jtc", "ur_decrease", "ur_increase"):
        d = res["latency"][key]
        t = targets.get(key)
        goal = "–" if t is None else f"<= {t:g} ms: {'met' if d['median_ms'] <= t else 'missed'}"
        lines.append(
            f"| {LABELS[key]} | {d['samples']} | {d['median_ms']:.2f} ms | {d['p95_ms']:.2f} ms | "
            f"{d['ratio_to_direct']:.2f} | {goal} | {d['lost']} |"
        )
    e = res["escalation"]
    met = "met" if e["max_s"] <= e["target_s"] else "missed"
    lines += [
        "",
        "| escalation: the stop's publication to the bridge's fault received, robot ignoring it | trials | "
        "median | p95 | max | target |",
        "|---|---|---|---|---|---|",
        f"| stopping_time {e['stopping_time_s']:g} s + verify_margin {e['verify_margin_s']:g} s, joint states at "
        f"100 Hz | {e['trials']} ({e['missed']} missed) | {e['median_s']:.3f} s | {e['p95_s']:.3f} s | "
        f"{e['max_s']:.3f} s | <= T_s + 0.1 s = {e['target_s']:.2f} s: {met} (max) |",
        "",
        f"Measured {provenance_line}: {res['runs']} runs of {res['changes_per_run']} scale changes (each held "
        f"{res['hold_s']:g} s) and {e['trials'] // res['runs']} escalation trials, each run in its own ROS domain; "
        f"{res['faults_while_compliant']} faults raised while the robot complied (`{doc['command']}`).",
    ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--changes", type=int, default=60, help="scale changes per run")
    ap.add_argument("--trials", type=int, default=15, help="escalation trials per run")
    ap.add_argument("--hold", type=float, default=0.3, help="s each scale is held")
    add_results_arguments(ap)
    args = ap.parse_args(argv)
    runs = []
    for k in range(args.runs):
        r = one_run(args.changes, args.trials, args.hold)
        runs.append(r)
        lat = r["latency_ms"]
        print(
            f"run {k + 1}: jtc {np.median(lat['jtc']):.2f} ms, direct {np.median(lat['direct']):.2f} ms, "
            f"ur decrease {np.median(lat['ur_decrease']):.2f} ms, ur increase {np.median(lat['ur_increase']):.2f} ms"
            f" (medians); escalation {np.median(r['escalation_s']):.3f} s; lost {r['lost']}, "
            f"faults while compliant {r['faults_while_compliant']}, exits {r['exit_codes']}",
            flush=True,
        )
    pooled = {key: np.concatenate([r["latency_ms"][key] for r in runs]) * 1e-3 for key in runs[0]["latency_ms"]}
    base = float(np.median(pooled["direct"]))
    latency = {}
    for key, a in pooled.items():
        latency[key] = {
            "samples": len(a),
            **summary(a, unit="ms"),
            "per_run_median_ms": [float(f"{np.median(r['latency_ms'][key]):.6g}") for r in runs],
            "ratio_to_direct": float(f"{np.median(a) / base:.4g}"),
            "lost": sum(r["lost"][key] for r in runs),
        }
    esc = np.concatenate([r["escalation_s"] for r in runs])
    escalation = {
        "trials": len(esc) + sum(r["escalation_missed"] for r in runs),
        "missed": sum(r["escalation_missed"] for r in runs),
        **summary(esc, unit="s"),
        "max_s": float(f"{esc.max():.6g}"),
        "stopping_time_s": T_S,
        "verify_margin_s": MARGIN,
        "target_s": T_S + 0.1,
        "per_run_median_s": [float(f"{np.median(r['escalation_s']):.6g}") for r in runs],
        "fault_text": runs[-1]["fault_text"],
    }
    res = {
        "runs": args.runs,
        "changes_per_run": args.changes,
        "hold_s": args.hold,
        "latency": latency,
        "targets_ms": TARGETS_MS,
        "escalation": escalation,
        "faults_while_compliant": sum(r["faults_while_compliant"] for r in runs),
        "exit_codes": [r["exit_codes"] for r in runs],
    }
    for key, d in latency.items():
        print(f"{key}: median {d['median_ms']:.2f} ms, p95 {d['p95_ms']:.2f} ms (x{d['ratio_to_direct']:.2f})")
    print(
        f"escalation: median {escalation['median_s']:.3f} s, p95 {escalation['p95_s']:.3f} s, "
        f"max {escalation['max_s']:.3f} s (target <= {escalation['target_s']:.2f} s), missed {escalation['missed']}"
    )
    write_requested(args, "bridge", res)
    return 0


if __name__ == "__main__":
    sys.exit(main())
