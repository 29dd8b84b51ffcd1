# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Run ``robot_twin`` as its own process and drive it with a scripted joint trajectory over DDS.

The support of ``benchmarks/twin_demo.py`` (was ``rgbd-ssm twin-demo``), ``benchmarks/bench_robot_twin.py``
(its DDS part) and ``test/test_robot_twin_process.py``.

The trajectory is the synthetic scenes' (:func:`~rgbd_human_ssm.simulation.trajectory.scripted_trajectory`:
smooth, a sum of sines per joint, inside the joint limits) and is published at a fixed rate; each message is
stamped with its send time, so ``receive time - stamp`` of the matching ``robot/collision_poses`` message is
the twin's end-to-end latency (both ends read the same clock).
"""

from __future__ import annotations

import math
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from rgbd_human_ssm.core.robot_model import load_robot_model
from rgbd_human_ssm.simulation.trajectory import scripted_trajectory
from rgbd_human_ssm.tools.graph_env import isolated_ros_env


@dataclass
class TwinDemoResult:
    """What a run measured. Latencies in ms, rates in Hz."""

    robot: str
    sent: int
    received: int
    duration_s: float
    send_rate_hz: float
    latency_ms: list[float] = field(default_factory=list)
    tool_path_extent_m: list[float] = field(default_factory=list)
    warmup_sent: int = 0
    twin_accepted: int | None = None
    twin_coalesced: int | None = None
    twin_rejected: int | None = None
    twin_exit_code: int | None = None
    twin_log_tail: str = ""

    def percentiles(self) -> dict[str, float]:
        lat = np.asarray(self.latency_ms) if self.latency_ms else np.array([math.nan])
        return {f"p{p}": float(np.percentile(lat, p)) for p in (50, 95, 99)} | {"max": float(np.max(lat))}

    def halves(self) -> tuple[float, float]:
        """Median latency of the first and second half of the run: a queue building up shows as growth."""
        lat = np.asarray(self.latency_ms)
        if len(lat) < 4:
            return math.nan, math.nan
        h = len(lat) // 2
        return float(np.median(lat[:h])), float(np.median(lat[h:]))


def run_twin_demo(
    urdf: str = "package://rgbd_human_ssm/urdf/ur5e.urdf",
    duration: float = 10.0,
    rate: float = 500.0,
    domain_id: int | None = None,
    startup_timeout: float = 60.0,
    progress: bool = True,
) -> TwinDemoResult:
    """Start the twin, publish for ``duration`` s at ``rate`` Hz, collect its poses, stop it."""
    isolated_ros_env(domain_id)
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import PoseArray
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import QoSProfile
    from sensor_msgs.msg import JointState

    from rgbd_human_ssm.ros.conversions import stamp_to_ns
    from rgbd_human_ssm.ros.qos import JOINT_STATES_QOS

    model = load_robot_model(urdf)
    lower, upper = model.limits()
    names = list(model.actuated_joint_names)
    cmd = [
        sys.executable,
        "-m",
        "rgbd_human_ssm.nodes.robot_twin_node",
        "--ros-args",
        "-p",
        f"urdf_path:={urdf}",
        "-p",
        "marker_rate:=0.0",
        # a pose per message (the node's default merges to 100 Hz): this demo measures the twin's cost and
        # latency per joint state at the driven rate
        "-p",
        "max_rate:=0.0",
    ]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    rclpy.init()
    node = rclpy.create_node("twin_demo_driver")
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    lat: list[float] = []
    tool_pts: list[np.ndarray] = []
    received = 0

    def on_poses(msg: PoseArray) -> None:
        nonlocal received
        received += 1
        lat.append((time.time_ns() - stamp_to_ns(msg.header.stamp)) * 1e-6)
        p = msg.poses[-1].position
        tool_pts.append(np.array([p.x, p.y, p.z]))

    node.create_subscription(PoseArray, "robot/collision_poses", on_poses, QoSProfile(depth=1000))
    twin_counts: dict[str, int] = {}

    def on_diag(msg: DiagnosticArray) -> None:
        for st in msg.status:
            if st.name.startswith("robot_twin"):
                vals = {kv.key: kv.value for kv in st.values}
                twin_counts.update({k: int(vals[k]) for k in ("accepted", "coalesced", "rejected") if k in vals})

    node.create_subscription(DiagnosticArray, "/diagnostics", on_diag, 10)
    pub = node.create_publisher(JointState, "joint_states", JOINT_STATES_QOS)
    sent = 0
    warmup_sent = 0
    t_run = 0.0
    try:
        deadline = time.monotonic() + startup_timeout
        while pub.get_subscription_count() == 0 or node.count_publishers("robot/collision_poses") == 0:
            if proc.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError("robot_twin did not come up: " + (proc.stderr.read() if proc.stderr else ""))
            ex.spin_once(timeout_sec=0.05)
        # warm-up: until a pose comes back, both directions are matched (discovery is asynchronous)
        warm = JointState(name=names, position=scripted_trajectory(lower, upper, 0.0).tolist())
        while received == 0:
            if proc.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError("robot_twin did not answer: " + (proc.stderr.read() if proc.stderr else ""))
            warm.header.stamp.sec, warm.header.stamp.nanosec = divmod(time.time_ns(), 1_000_000_000)
            pub.publish(warm)
            sent += 1
            end_wait = time.monotonic() + 0.1
            while received == 0 and time.monotonic() < end_wait:
                ex.spin_once(timeout_sec=0.01)
        warmup_sent = sent
        sent, received = 0, 0
        lat.clear()
        tool_pts.clear()
        period = 1.0 / rate
        t0 = time.monotonic()
        next_t = t0
        last_print = t0
        while (now := time.monotonic()) - t0 < duration:
            if now >= next_t:
                q = scripted_trajectory(lower, upper, now - t0)
                msg = JointState(name=names, position=q.tolist())
                ns = time.time_ns()
                msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(ns, 1_000_000_000)
                pub.publish(msg)
                sent += 1
                next_t += period
            ex.spin_once(timeout_sec=max(0.0, min(next_t - time.monotonic(), 0.002)))
            if progress and now - last_print >= 1.0:
                last_print = now
                print(f"  t={now - t0:5.1f} s  sent {sent}  received {received}", flush=True)
        t_run = time.monotonic() - t0
        # wait (bounded) for the twin's diagnostics to count every message sent
        end = time.monotonic() + 3.0
        total = sent + warmup_sent
        while twin_counts.get("accepted", -1) + twin_counts.get("rejected", 0) < total and time.monotonic() < end:
            ex.spin_once(timeout_sec=0.01)
    finally:
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
        try:
            _, err = proc.communicate(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            _, err = proc.communicate()
        ex.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    pts = np.array(tool_pts) if tool_pts else np.zeros((1, 3))
    return TwinDemoResult(
        robot=model.name,
        sent=sent,
        received=received,
        duration_s=t_run,
        send_rate_hz=sent / t_run if t_run > 0 else 0.0,
        latency_ms=lat,
        tool_path_extent_m=(pts.max(0) - pts.min(0)).tolist(),
        warmup_sent=warmup_sent,
        twin_accepted=twin_counts.get("accepted"),
        twin_coalesced=twin_counts.get("coalesced"),
        twin_rejected=twin_counts.get("rejected"),
        twin_exit_code=proc.returncode,
        twin_log_tail="\n".join((err or "").strip().splitlines()[-5:]),
    )


def print_twin_demo(res: TwinDemoResult, out: Path | None = None) -> None:
    """Print a summary table (and write it as JSON to ``out`` if given)."""
    import json

    pc = res.percentiles()
    first, second = res.halves()
    rows = [
        ("robot", res.robot),
        ("joint states sent", f"{res.sent} in {res.duration_s:.1f} s ({res.send_rate_hz:.0f} Hz)"),
        (
            "accepted by the twin",
            f"{res.twin_accepted} of {res.sent + res.warmup_sent} incl. {res.warmup_sent} "
            f"warm-up (rejected {res.twin_rejected})",
        ),
        (
            "collision poses received",
            f"{res.received}; {res.twin_coalesced} messages were merged into a newer one's pose (coalesced, not lost)",
        ),
        (
            "latency joint_states -> poses",
            f"median {pc['p50']:.2f} ms, p95 {pc['p95']:.2f}, p99 {pc['p99']:.2f}, max {pc['max']:.2f}",
        ),
        ("median latency 1st / 2nd half", f"{first:.2f} / {second:.2f} ms (growth = a queue)"),
        ("flange sweep (x, y, z extent)", " ".join(f"{v:.3f}" for v in res.tool_path_extent_m) + " m"),
        ("robot_twin exit code", str(res.twin_exit_code)),
    ]
    width = max(len(k) for k, _ in rows)
    print()
    for k, v in rows:
        print(f"  {k:<{width}}  {v}")
    if out is not None:
        out.parent.mkdir(parents=True, exist_ok=True)
        data = {k: v for k, v in res.__dict__.items() if k != "latency_ms"} | {"latency_ms": pc}
        out.write_text(json.dumps(data, indent=2))
        print(f"\n  summary written to {out}")
