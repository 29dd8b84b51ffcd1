# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""The Foxglove bridge's cost while the demo bag plays through the graph, and what it costs the graph.

    python benchmarks/bench_foxglove_bridge.py [--bag bags/demo_walk_past] [--runs 1] [--rate 1.0]
        [--results foxglove_bridge]

Per run, three passes of the bag through the four nodes (as ``rgbd-ssm demo`` starts them), each on its own
ROS domain: without the bridge (the baseline), with the bridge and no viewer (``subscribe_on_demand``: it
should cost nothing), and with the bridge and a WebSocket client subscribed to every channel (the worst case:
a viewer watching everything). For each: every node's CPU while the bag plays (% of one core, user + system,
all threads), the meshes mesh_recovery published (counted on /human/mesh), and with a client the messages it
received per channel. The client only counts frames (no decoding), in this process.
"""

from __future__ import annotations

import argparse
import json
import signal
import subprocess
import threading
import time
from pathlib import Path
from typing import Any

from results import add_results_arguments, write_requested

REPO = Path(__file__).resolve().parents[1]


def _client(url: str, counts: dict[str, int], stop: threading.Event, ready: threading.Event) -> None:
    """A Foxglove WebSocket client subscribed to every advertised channel, counting messageData per topic."""
    from websockets.sync.client import connect

    with connect(url, subprotocols=["foxglove.sdk.v1"], max_size=None, open_timeout=30) as ws:
        topics: dict[int, str] = {}
        while not stop.is_set():
            try:
                frame = ws.recv(timeout=0.2)
            except TimeoutError:
                continue
            if isinstance(frame, str):
                msg = json.loads(frame)
                if msg["op"] == "advertise":
                    subs = [{"id": c["id"], "channelId": c["id"]} for c in msg["channels"]]
                    topics.update({c["id"]: c["topic"] for c in msg["channels"]})
                    ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
                    ready.set()
            elif frame[0] == 1:
                topic = topics[int.from_bytes(frame[1:5], "little")]
                counts[topic] = counts.get(topic, 0) + 1


def _threads(pid: int) -> dict[str, float]:
    """CPU time (s) of a process's threads, summed by thread name (``/proc/<pid>/task/<tid>/comm``)."""
    import psutil

    out: dict[str, float] = {}
    for t in psutil.Process(pid).threads():
        try:
            name = Path(f"/proc/{pid}/task/{t.id}/comm").read_text().strip()
        except OSError:
            continue
        name = name.rstrip("0123456789-") or name
        out[name] = out.get(name, 0.0) + t.user_time + t.system_time
    return out


def one_pass(
    bag: Path, mode: str, rate: float, port: int, profile: str = "", params: dict[str, Any] | None = None
) -> dict[str, Any]:
    """mode: baseline | bridge (no client) | client (a client subscribed to everything)."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from sensor_msgs.msg import PointCloud2

    from rgbd_human_ssm.ros.qos import ROBOT_STATE_QOS
    from rgbd_human_ssm.tools.bag_io import bag_info, read_calibration
    from rgbd_human_ssm.tools.bag_play import play_bag
    from rgbd_human_ssm.tools.bag_record import BackgroundSpin
    from rgbd_human_ssm.tools.graph_env import isolated_ros_env
    from rgbd_human_ssm.tools.graph_run import FOXGLOVE_BRIDGE, PLAYER_REMAP, Graph, bag_graph, foxglove_spec

    calib = read_calibration(bag)
    assert calib is not None
    env = isolated_ros_env()
    bg = bag / "background.npz"
    specs = bag_graph(calib, calib.robot_urdf, background=str(bg) if bg.is_file() else "")
    if mode != "baseline":
        spec = foxglove_spec(port)
        spec.params.update(params or {})
        specs.append(spec)
    graph = Graph(specs, log=lambda s: print(s, flush=True) if s.startswith("[foxglove_bridge]") else None)
    rclpy.init()
    node = rclpy.create_node("bench_foxglove")
    meshes = [0]
    node.create_subscription(
        PointCloud2, "/human/mesh", lambda m: meshes.__setitem__(0, meshes[0] + 1), ROBOT_STATE_QOS
    )
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    spin = BackgroundSpin(ex).start()
    counts: dict[str, int] = {}
    stop, ready = threading.Event(), threading.Event()
    client = None
    try:
        graph.start()

        def up() -> bool:
            return (
                node.count_subscribers("/input/color/image_raw") >= 1
                and node.count_subscribers("/joint_states") >= 1
                and node.count_subscribers("/camera/color/image_raw") >= 1
                and node.count_publishers("/ssm/status") >= 1
                and node.count_publishers("/human/mesh") >= 1
            )

        if not graph.wait_ready(up, 180.0):
            raise RuntimeError(f"the graph did not come up (exited: {graph.dead()})")
        if mode == "client":
            client = threading.Thread(target=_client, args=(f"ws://127.0.0.1:{port}", counts, stop, ready), daemon=True)
            deadline = time.monotonic() + 30.0
            client.start()
            if not ready.wait(timeout=30.0):
                raise RuntimeError("the client got no advertise")
            # the bridge subscribes within 0.5 s of the client (nothing else here subscribes to /ssm/status)
            while node.count_subscribers("/ssm/status") < 1 and time.monotonic() < deadline:
                time.sleep(0.1)
        time.sleep(2.0)  # the first frames of warm-up are not what is measured
        play_topics = [t for t in (*PLAYER_REMAP, "/joint_states") if t in bag_info(bag).topics]
        spy = None
        if profile and mode != "baseline":  # py-spy's collapsed stacks of the bridge while the bag plays
            spy = subprocess.Popen(
                ["py-spy", "record", "--format", "raw", "-r", "200", "-o", profile,
                 "-p", str(graph.procs[FOXGLOVE_BRIDGE].pid)],
                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            )  # fmt: skip
        threads0 = _threads(graph.procs[FOXGLOVE_BRIDGE].pid) if mode != "baseline" else {}
        cpu0, t0 = graph.cpu_seconds(), time.monotonic()
        meshes[0] = 0
        play_bag(bag, topics=play_topics, remap=PLAYER_REMAP, rate=rate, should_stop=lambda: bool(graph.dead()))
        cpu1, t1 = graph.cpu_seconds(), time.monotonic()
        threads1 = _threads(graph.procs[FOXGLOVE_BRIDGE].pid) if mode != "baseline" else {}
        if spy is not None:
            spy.send_signal(signal.SIGINT)
            spy.wait(timeout=30)
        n_meshes = meshes[0]
        dead = graph.dead()
    finally:
        stop.set()
        if client is not None:
            client.join(timeout=5)
        codes = graph.stop()
        spin.stop()
        ex.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    cpu = {k: round(100 * (cpu1[k] - cpu0[k]) / (t1 - t0), 1) for k in cpu1 if k in cpu0}
    return {
        "mode": mode,
        "domain": env["ROS_DOMAIN_ID"],
        "wall_s": round(t1 - t0, 2),
        "cpu_percent_of_one_core": cpu,
        "four_nodes_cpu_percent": round(sum(v for k, v in cpu.items() if k != FOXGLOVE_BRIDGE), 1),
        "bridge_threads_cpu_percent": {
            k: round(100 * (v - threads0.get(k, 0.0)) / (t1 - t0), 1) for k, v in sorted(threads1.items())
        },
        "meshes": n_meshes,
        "received": dict(sorted(counts.items())),
        "exit_codes": codes,
        "died": sorted(dead),
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bag", default=str(REPO / "bags" / "demo_walk_past"))
    ap.add_argument("--runs", type=int, default=1)
    ap.add_argument("--rate", type=float, default=1.0, help="playback speed")
    ap.add_argument("--port", type=int, default=8765)
    ap.add_argument("--modes", nargs="*", default=["baseline", "bridge", "client"])
    ap.add_argument("--profile", default="", help="py-spy's collapsed stacks of the bridge to this file")
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE", help="a bridge parameter (numbers)")
    add_results_arguments(ap)
    args = ap.parse_args()
    params = {k: float(v) if "." in v else int(v) for k, _, v in (a.partition("=") for a in args.set)}
    out = []
    for _ in range(args.runs):
        for mode in args.modes:
            r = one_pass(Path(args.bag), mode, args.rate, args.port, args.profile, params)
            out.append(r)
            print(json.dumps(r), flush=True)
    summary = summarise(out)
    for mode, v in summary.items():
        print(
            f"{mode}: bridge CPU {v['bridge_cpu_percent']['median']} / {v['bridge_cpu_percent']['p95']} % of a core "
            f"(median / p95 over {v['passes']} passes); four nodes {v['four_nodes_cpu_percent']['median']} % "
            f"({v['four_nodes_vs_baseline']} x the baseline's); meshes {v['meshes']['median']}"
        )
    bag = Path(args.bag).resolve()  # (relative to the repository when inside it: no machine's paths)
    bag_name = str(bag.relative_to(REPO)) if bag.is_relative_to(REPO) else bag.name
    write_requested(
        args,
        "foxglove_bridge",
        {"bag": bag_name, "rate": args.rate, "params": params, "summary": summary, "passes": out},
    )
    return 0


def summarise(passes: list[dict[str, Any]]) -> dict[str, Any]:
    """Per mode: median and p95 over the passes of the bridge's CPU, the four nodes' CPU (and its ratio to the
    baseline's median, measured in the same run) and the meshes published."""
    import numpy as np

    from rgbd_human_ssm.tools.graph_run import FOXGLOVE_BRIDGE

    def stats(xs: list[float]) -> dict[str, float]:
        a = np.asarray(xs, dtype=float)
        return {"median": round(float(np.median(a)), 1), "p95": round(float(np.percentile(a, 95)), 1)} if a.size else {}

    modes = sorted({p["mode"] for p in passes})
    base = [p["four_nodes_cpu_percent"] for p in passes if p["mode"] == "baseline"]
    out = {}
    for mode in modes:
        ps = [p for p in passes if p["mode"] == mode]
        four = [p["four_nodes_cpu_percent"] for p in ps]
        out[mode] = {
            "passes": len(ps),
            "bridge_cpu_percent": stats([p["cpu_percent_of_one_core"].get(FOXGLOVE_BRIDGE, 0.0) for p in ps]),
            "four_nodes_cpu_percent": stats(four),
            "four_nodes_vs_baseline": round(float(np.median(four) / np.median(base)), 2) if base else None,
            "meshes": stats([p["meshes"] for p in ps]),
        }
    return out


if __name__ == "__main__":
    raise SystemExit(main())
