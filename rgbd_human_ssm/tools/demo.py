# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""``rgbd-ssm demo``: the README's main job. The whole graph on a bag over DDS, then the report.

1. The four nodes start as processes (:mod:`rgbd_human_ssm.tools.graph_run`), set up from the bag's
   ``calibration.yaml``.
2. The bag is replayed in real time (its camera contract under ``/input/...`` for camera_ingest's ``topics``
   source, and ``/joint_states``), while the outputs (``/ssm/*``, ``/human/*``, ``/robot/collision_poses``,
   ``/diagnostics``) are recorded into ``<out>/outputs``.
3. The graph is stopped; a node that died or exited non-zero fails the run.
4. The report (``<out>/report/index.html``, ``metrics.json``): the offline evaluation of the same bag
   (deterministic, :mod:`rgbd_human_ssm.tools.evaluate`), plus the live graph's figures: latency from a
   camera frame's arrival (``/input/color/image_raw``) to the first ``/ssm/status`` that used it (its
   ``human_stamp_ns``), median / p95 / p99; throughput of each node's output; dropped camera frames; the live
   SSM state fractions and stops.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ..core.contracts import SsmState
from .bag_io import BagError, bag_info, read_calibration
from .bag_record import BackgroundSpin, BagRecorder
from .graph_env import isolated_ros_env
from .graph_run import PLAYER_REMAP, Graph, bag_graph, foxglove_spec

RECORDED = (
    "/ssm/speed_scale",
    "/ssm/protective_stop",
    "/ssm/min_distance",
    "/ssm/status",
    "/ssm/closest_points",
    "/human/mesh",
    "/human/joints",
    "/human/velocities",
    "/human/points",
    "/scene/unknown_points",
    "/robot/collision_poses",
    "/camera/color/image_raw",
    "/diagnostics",
    # latched: with them the recorded outputs hold whole scenes (``rgbd-ssm scene``)
    "/human/faces",
    "/robot_description",
)


def run_live(
    bag: str | Path,
    out: str | Path,
    log: Callable[[str], None] = print,
    ready_timeout: float = 120.0,
    rate: float = 1.0,
    foxglove_port: int | None = None,
) -> dict[str, Any]:
    """Steps 1-3 of the module docstring; returns the live figures (and ``node_exit_codes``).

    ``foxglove_port``: also start the Foxglove bridge on that port (``rgbd-ssm demo --foxglove``), to watch the
    replay in the Foxglove app; it is a viewer: the run waits for it only as for any other process.

    ``rate`` is the playback speed (0.5 = half speed): below 1 a machine slower than the bag's frame rate
    keeps up instead of dropping frames (the live latency figures then hold for that slower frame rate)."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from sensor_msgs.msg import Image

    from ..ros.conversions import stamp_to_ns
    from ..ros.qos import SENSOR_QOS
    from .bag_play import play_bag

    bag, out = Path(bag), Path(out)
    if not (math.isfinite(rate) and 0.05 <= rate <= 10.0):
        raise ValueError(f"rate must be within [0.05, 10], got {rate}")
    calib = read_calibration(bag)
    if calib is None or not calib.robot_urdf:
        raise BagError(f"{bag}: needs a calibration.yaml with the camera pose and the robot urdf")
    info = bag_info(bag)
    play_topics = [t for t in (*PLAYER_REMAP, "/joint_states") if t in info.topics]
    if len(play_topics) < 4:
        raise BagError(f"{bag}: needs {', '.join([*PLAYER_REMAP, '/joint_states'])}")
    env = isolated_ros_env()
    bg = bag / "background.npz"
    specs = bag_graph(calib, calib.robot_urdf, background=str(bg) if bg.is_file() else "")
    if foxglove_port is not None:
        specs.append(foxglove_spec(foxglove_port))
    graph = Graph(specs, log=log)
    rclpy.init()
    rec_path = out / "outputs"
    if rec_path.exists():
        import shutil

        shutil.rmtree(rec_path)
    out.mkdir(parents=True, exist_ok=True)
    rec = BagRecorder(rec_path, list(RECORDED))
    arrivals: dict[int, int] = {}  # camera frame stamp -> arrival (ns, monotonic)
    arrivals_rec: dict[int, int] = {}  # the same on the recorder's clock (the bag's receive times)

    def on_input(msg: Image) -> None:
        st = stamp_to_ns(msg.header.stamp)
        if st not in arrivals:
            arrivals[st] = time.monotonic_ns()
            arrivals_rec[st] = rec.node.get_clock().now().nanoseconds

    rec.node.create_subscription(Image, "/input/color/image_raw", on_input, SENSOR_QOS)
    statuses: list[tuple[int, dict[str, str]]] = []
    from diagnostic_msgs.msg import DiagnosticArray

    from ..ros.qos import ROBOT_STATE_QOS

    newest_used = [-1]  # the newest camera frame stamp a status has used, ns
    used = threading.Condition()

    def on_status(m: DiagnosticArray) -> None:
        values = {kv.key: kv.value for kv in m.status[0].values}
        statuses.append((time.monotonic_ns(), values))
        hs = values.get("human_stamp_ns", "")
        if hs.isdigit() and int(hs) > newest_used[0]:
            with used:
                newest_used[0] = int(hs)
                used.notify_all()

    rec.node.create_subscription(
        DiagnosticArray,
        "/ssm/status",
        on_status,
        ROBOT_STATE_QOS,
    )
    ex = SingleThreadedExecutor()
    ex.add_node(rec.node)
    spinner = BackgroundSpin(ex).start()
    codes: dict[str, int] = {}
    play_stats = None
    cpu_pct: dict[str, float] = {}
    try:
        log(f"starting the graph (ROS_DOMAIN_ID={env['ROS_DOMAIN_ID']}, localhost only)")
        graph.start()
        n = rec.node

        def ready() -> bool:
            return (
                n.count_subscribers("/input/color/image_raw") >= 2  # camera_ingest and this recorder
                and n.count_subscribers("/joint_states") >= 1
                and n.count_subscribers("/camera/color/image_raw") >= 2  # mesh_recovery and the recorder
                and n.count_publishers("/ssm/status") >= 1
                and n.count_publishers("/human/mesh") >= 1
            )

        if not graph.wait_ready(ready, ready_timeout):
            raise RuntimeError(f"the graph did not come up within {ready_timeout} s (exited: {graph.dead()})")
        time.sleep(1.0)  # let the recorder subscribe to every output
        speed = "in real time" if rate == 1.0 else f"at {rate:g}x real time"
        log(f"replaying {bag} {speed} ({info.duration_s:.1f} s of bag)")
        cpu0, own0, wall0 = graph.cpu_seconds(), _own_cpu_s(), time.monotonic()
        play_stats = play_bag(
            bag, topics=play_topics, remap=PLAYER_REMAP, rate=rate, should_stop=lambda: bool(graph.dead())
        )
        cpu1, own1, wall1 = graph.cpu_seconds(), _own_cpu_s(), time.monotonic()
        cpu_pct = {n: 100 * (cpu1[n] - cpu0[n]) / (wall1 - wall0) for n in cpu1 if n in cpu0}
        cpu_pct["player + recorder"] = 100 * (own1 - own0) / (wall1 - wall0)
        # the last frame through the graph: until a status has used it, at most 3 s (it may have been dropped,
        # which the frame account then says)
        if arrivals:
            last = max(arrivals)
            with used:
                used.wait_for(lambda: newest_used[0] >= last, timeout=3.0)
    finally:
        log("stopping the graph")
        dead_early = graph.dead()
        codes = graph.stop()
        spinner.stop()
        counts = rec.close()
        ex.shutdown()
        rclpy.try_shutdown()
    # live figures
    lat = []
    seen: set[str] = set()
    for recv, v in statuses:
        hs = v.get("human_stamp_ns", "")
        if hs and hs not in seen and int(hs) in arrivals:
            seen.add(hs)
            lat.append((recv - arrivals[int(hs)]) * 1e-6)
    states = [SsmState.parse(v.get("state", "")) for _, v in statuses]
    frames_in = len(arrivals)
    meshes = counts.get("/human/mesh", 0)
    dur = play_stats.wall_s if play_stats else math.nan

    def pct(q: float) -> float:
        return float(np.percentile(lat, q)) if lat else math.nan

    live = {
        "node_exit_codes": codes,
        "nodes_died_during_run": sorted(dead_early),
        "played": dict(play_stats.published) if play_stats else {},
        "play_wall_s": dur,
        "rate": rate,
        "recorded": counts,
        "camera_frames_in": frames_in,
        "meshes_out": meshes,
        "dropped_frames": max(0, frames_in - meshes),
        "latency_camera_to_ssm_ms": {"median": pct(50), "p95": pct(95), "p99": pct(99), "n": len(lat)},
        "stage_latency_ms": _stage_latencies(rec_path, arrivals_rec),
        "mesh_recovery_frames": _frame_accounting(rec_path),
        "cpu_percent_of_one_core": cpu_pct,
        "throughput_hz": {
            "camera_ingest (/camera/color/image_raw)": counts.get("/camera/color/image_raw", 0) / dur,
            "mesh_recovery (/human/mesh)": meshes / dur,
            "robot_twin (/robot/collision_poses)": counts.get("/robot/collision_poses", 0) / dur,
            "separation_monitor (/ssm/speed_scale)": counts.get("/ssm/speed_scale", 0) / dur,
        }
        if dur and dur > 0
        else {},
        "state_fractions": {s.value: states.count(s) / len(states) for s in SsmState} if states else {},
        "stop_events": sum(
            1 for a, b in zip(states, states[1:], strict=False) if b is SsmState.STOP and a is not SsmState.STOP
        ),
    }
    return live


def _frame_accounting(outputs: Path) -> dict[str, str]:
    """What became of the camera frames, from the last recorded ``/diagnostics`` of camera_ingest (its
    ``dropped_<reason>`` counts, as ``ingest_dropped_<reason>``) and of mesh_recovery: taken, missed
    (replaced in its keep-last-1 queue while it was busy), processed, withheld and dropped by reason."""
    from .bag_io import read_bag

    last: dict[str, dict[str, str]] = {"camera_ingest": {}, "mesh_recovery": {}}
    for m in read_bag(outputs, ["/diagnostics"]):
        for st in m.decode().status:
            for node in last:
                if st.name.startswith(node):
                    last[node] = {kv.key: kv.value for kv in st.values}
    mr, ci = last["mesh_recovery"], last["camera_ingest"]
    keys = ("frames_taken", "frames_missed", "processed", "withheld_frames")
    out = {k: mr[k] for k in keys if k in mr} | {k: v for k, v in mr.items() if k.startswith("dropped_")}
    return out | {f"ingest_{k}": v for k, v in ci.items() if k.startswith("dropped_")}


def live_series(outputs: Path, bag: Path, truth: Any | None = None) -> Any:
    """The live run's monitor outputs over time (a :class:`report_figures.Series`) from the recorded
    ``/ssm/status``, on the offline evaluation's time axis: s from the bag's first camera frame, by each
    status's robot stamp (the bag's own stamps, replayed); a status with none yet (before the first robot
    state) is placed by its receive time, shifted by the median receive-minus-stamp offset. ``truth``: a
    Series whose ground truth is copied (the same bag)."""
    from .bag_io import read_bag
    from .report_figures import Series, as_float

    t0 = next(iter(read_bag(bag, ["/camera/color/image_raw"]))).decode().header.stamp
    t0_ns = t0.sec * 1_000_000_000 + t0.nanosec
    rows: list[tuple[int, int | None, dict[str, str]]] = []
    for m in read_bag(outputs, ["/ssm/status"]):
        kv = {x.key: x.value for x in m.decode().status[0].values}
        rs = kv.get("robot_stamp_ns", "")
        rows.append((m.t_ns, int(rs) if rs else None, kv))
    offs = [recv - rs for recv, rs, _ in rows if rs is not None]
    off = int(np.median(offs)) if offs else 0

    t = np.array([((rs if rs is not None else recv - off) - t0_ns) * 1e-9 for recv, rs, _ in rows])
    # before the replay the monitor has no robot state: that wait is the set-up's, not the run's; it is shown
    # from the bag's start (the last status before it placed at t = 0)
    before = np.flatnonzero(t < 0)
    if before.size:
        t[before[np.argmax(t[before])]] = 0.0
    keep = np.flatnonzero(t >= 0)
    t, rows = t[keep], [rows[i] for i in keep]
    order = np.argsort(t, kind="stable")
    kvs = [rows[i][2] for i in order]
    s = Series(
        "live graph over DDS (recorded /ssm/status)",
        t[order],
        np.array([as_float(kv.get("min_distance_m")) for kv in kvs]),
        np.array([as_float(kv.get("S_p_m")) for kv in kvs]),
        np.array([as_float(kv.get("speed_scale")) for kv in kvs]),
        [kv.get("state", "") for kv in kvs],  # (Series parses them: SsmState)
        [kv.get("reason", "") for kv in kvs],
    )
    if truth is not None:
        s.truth_t, s.truth_distance, s.truth_safe_scale = truth.truth_t, truth.truth_distance, truth.truth_safe_scale
    return s


def _own_cpu_s() -> float:
    import psutil

    t = psutil.Process().cpu_times()
    return t.user + t.system


def _stage_latencies(outputs: Path, arrivals_rec: dict[int, int]) -> dict[str, dict[str, float]]:
    """Per node, the time a camera frame spent from its input to its output (ms, median / p95), from the
    recorder's receive times: ``/input/color/image_raw`` -> ``/camera/color/image_raw`` (camera_ingest) ->
    ``/human/mesh`` (mesh_recovery, incl. the wait for the previous frame) -> ``/ssm/status`` naming it
    (separation_monitor). Each includes one DDS hop."""
    from ..ros.conversions import stamp_to_ns
    from .bag_io import read_bag

    first: dict[str, dict[int, int]] = {"ingest": {}, "mesh": {}, "ssm": {}}
    for m in read_bag(outputs, ["/camera/color/image_raw", "/human/mesh", "/ssm/status"]):
        msg = m.decode()
        if m.topic == "/ssm/status":
            hs = {kv.key: kv.value for kv in msg.status[0].values}.get("human_stamp_ns", "")
            if hs:
                first["ssm"].setdefault(int(hs), m.t_ns)
        else:
            first["ingest" if m.topic.startswith("/camera") else "mesh"].setdefault(
                stamp_to_ns(msg.header.stamp), m.t_ns
            )
    out = {}
    for name, a, b in (
        ("camera_ingest", arrivals_rec, first["ingest"]),
        ("mesh_recovery", first["ingest"], first["mesh"]),
        ("separation_monitor", first["mesh"], first["ssm"]),
    ):
        d = np.array([(b[k] - a[k]) * 1e-6 for k in a if k in b])
        out[name] = (
            {"median": float(np.median(d)), "p95": float(np.percentile(d, 95)), "n": len(d)}
            if len(d)
            else {"median": math.nan, "p95": math.nan, "n": 0}
        )
    return out


def _drop_note(live: dict[str, Any]) -> str:
    """Where the dropped frames went, from camera_ingest's and mesh_recovery's diagnostics; what they do not
    account for is named as such (frames in flight when the graph stopped, or lost between nodes)."""
    a = live.get("mesh_recovery_frames", {})
    parts, known = [], 0

    def add(n: str, what: str) -> None:
        nonlocal known
        if n.isdigit() and int(n):
            known += int(n)
            parts.append(f"{n} {what}")

    for k, v in a.items():
        if k.startswith("ingest_dropped_"):
            add(v, f"{k[len('ingest_dropped_') :]} in camera_ingest")
    add(a.get("frames_missed", "0"), "replaced in mesh_recovery's queue while it was busy")
    for k, v in a.items():
        if k.startswith("dropped_"):
            add(v, f"{k[len('dropped_') :]} in mesh_recovery")
    add(a.get("withheld_frames", "0"), "withheld (a person not accounted for)")
    rest = live.get("dropped_frames", 0) - known
    if parts and rest > 0:
        parts.append(f"{rest} not counted by either node (in flight when the graph stopped, or lost between them)")
    return ": " + ", ".join(parts) if parts else ""


def _rate_note(live: dict[str, Any]) -> str:
    rate = live.get("rate", 1.0)
    return "" if rate == 1.0 else f" (bag played at {rate:g}x real time)"


def format_live(live: dict[str, Any]) -> str:
    lat = live["latency_camera_to_ssm_ms"]
    thr = ", ".join(f"{k.split(' ')[0]} {v:.1f} Hz" for k, v in live["throughput_hz"].items())
    return "\n".join(
        [
            f"live graph over DDS{_rate_note(live)}: {live['camera_frames_in']} camera frames in, "
            f"{live['meshes_out']} meshes out "
            f"({live['dropped_frames']} dropped{_drop_note(live)}); throughput: {thr}",
            f"latency camera frame -> /ssm/status: median {lat['median']:.1f} ms, p95 {lat['p95']:.1f} ms, "
            f"p99 {lat['p99']:.1f} ms ({lat['n']} frames)",
            "per node (input -> output, one DDS hop each): "
            + ", ".join(
                f"{k} {v['median']:.1f} / {v['p95']:.1f} ms" for k, v in live.get("stage_latency_ms", {}).items()
            )
            + " (median / p95)",
            "CPU while playing (% of one core, 2 cores = 200 %): "
            + ", ".join(f"{k} {v:.0f}" for k, v in live.get("cpu_percent_of_one_core", {}).items()),
            "live states: "
            + ", ".join(f"{k} {100 * v:.0f} %" for k, v in live["state_fractions"].items())
            + f"; {live['stop_events']} stop events; node exit codes {live['node_exit_codes']}",
        ]
    )


def run_demo(
    bag: str | Path,
    out: str | Path,
    log: Callable[[str], None] = print,
    rate: float = 1.0,
    foxglove_port: int | None = None,
) -> tuple[int, dict[str, Any]]:
    """The main job: live run (played at ``rate``; with the Foxglove bridge on ``foxglove_port``), then the
    report. Returns (exit code, metrics)."""
    from .evaluate import run_bag
    from .progress import ProgressBar
    from .report_figures import series_from_timeline
    from .ssm_report import format_run_summary, write_report

    out, bag = Path(out), Path(bag)
    t0 = time.monotonic()
    live = run_live(bag, out, log=log, rate=rate, foxglove_port=foxglove_port)
    log(f"live run done in {time.monotonic() - t0:.0f} s; evaluating the bag offline for the report")
    res = run_bag(bag, progress=ProgressBar("offline evaluation"))
    log("writing the report (figures, 3D scenes)")
    truth = series_from_timeline(res.timeline)
    metrics = write_report(
        res, out / "report", res.urdf, live=live, live_series=live_series(out / "outputs", bag, truth)
    )
    print(format_run_summary(metrics))
    print(format_live(live))
    print(f"report: {(out / 'report' / 'index.html').resolve()}; recorded outputs: {(out / 'outputs').resolve()}")
    failed = bool(live["nodes_died_during_run"]) or any(c != 0 for c in live["node_exit_codes"].values())
    return (1 if failed else 0), metrics
