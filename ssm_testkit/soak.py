# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Load and soak: the four nodes as processes under a camera at 30 or 60 FPS and joint states at 1 kHz, for
minutes, over DDS on this machine.

    python benchmarks/soak.py [--minutes 10] [--fps 30|60] [--joint-rate 1000] [--bag BAG] [--out m.json]

(This module is the harness and its metrics, shared by ``benchmarks/soak.py``, ``benchmarks/bench_graph.py``
and ``test/test_soak.py``; ``benchmarks/soak.py`` is its command line.)

Without ``--bag`` it generates a short walk past the robot (``--bag-seconds``, 640x480, joint states at
``--joint-rate`` in the bag) and loops it: the player (a separate process, so that its 1 kHz timing does not
share a GIL with the recorder) replays it in real time with ``play_bag(loop=True, restamp=True)``, which
shifts every pass in time and in the header stamps, so stamps keep increasing (no clock jump). At each seam
the robot and the person jump back to their first pose (one step of the robot that the monitor reads as a
fast robot). The recorder (this process) records what the player publishes and what the nodes output; its
callbacks also time the messages. Every ``--sample-period`` s the RSS and CPU of each node process, the
player and this harness are sampled with psutil.

Printed (and written to ``--out`` as JSON): the duration and the rates achieved; RSS at the start of the
load, after the first window (warm), at the end, the maximum, the slope (a least-squares line over the
samples after the first window, MB/min) and the largest RSS of the second half minus that of the first
(after warm; a leak grows it with the run's length, settling allocator and DDS buffers do not); CPU per
process; latency camera frame -> ``/ssm/status`` (from the
player's publish of a colour frame to the first status that names its stamp in ``human_stamp_ns``) and
joint state -> ``/robot/collision_poses`` (from the player's publish of a joint state to the pose array with
its stamp; joint states merged into a newer one are not in it), median / p95 / p99 per window (``--window``
s; default 60 for runs of 5 minutes or more, else 10), first window vs last; the gaps between ``/ssm/status``
messages; messages in and out per topic (the player's published count, the recorder's received and written
counts, and the nodes' own counts from their last ``/diagnostics``); dropped camera frames with the nodes'
reason counters; node exit codes. The figures are from a shared 2-core machine: they are noisy.

By default the recorder also records the played colour and depth images, uncompressed (as ros2 bag record
does): 46 MB/s at 640x480 and 30 FPS, 92 MB/s at 60 FPS; the script refuses a run whose recording would take
more than half of the free disk. ``--record-images none`` records only their camera_info (the same rate and
QoS, so the best-effort delivery is still counted). Everything is deleted at the end unless ``--workdir``.

The 10-minute soak (documented, not run in CI; ``test/test_soak.py`` runs 30 s of it at 424x240):

    python benchmarks/soak.py --minutes 10 --fps 30 --record-images none --out out/soak30.json
    python benchmarks/soak.py --minutes 10 --fps 60 --record-images none --out out/soak60.json
"""

from __future__ import annotations

import gc
import json
import math
import os
import shutil
import signal
import struct
import subprocess
import sys
import threading
import time
from array import array
from collections import Counter
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from rgbd_human_ssm.tools.demo import RECORDED
from ssm_testkit import flame

#: the repository root: the player process imports ssm_testkit from it
REPO = Path(__file__).resolve().parents[1]

#: what the nodes output, as the demo records it, with camera_ingest's camera_info in place of its image (small;
#: the stamp and time of each frame it passed)
NODE_OUTPUTS = (*(t for t in RECORDED if t != "/camera/color/image_raw"), "/camera/color/camera_info")
#: the bag's topics the player publishes (the camera contract goes out under /input/... for camera_ingest)
PLAYED = (
    "/camera/color/image_raw",
    "/camera/aligned_depth_to_color/image_raw",
    "/camera/color/camera_info",
    "/joint_states",
)
COLOR, JOINTS = "/camera/color/image_raw", "/joint_states"
#: the graph's node processes (the CPU target is for these four together)
GRAPH_NODES = ("camera_ingest", "robot_twin", "mesh_recovery", "separation_monitor")
#: history depth of the player's reliable publishers: 0 = the bag's QoS (keep last 10), as ros2 bag play does.
#: Measured with it: a 213 ms stall of the player (then a burst of 213 joint states) lost none.
PLAYER_DEPTH = 0
#: keep-last depth of the recorder's subscriptions: 10 s of 1 kHz joint states (BagRecorder's default, 1000,
#: is 1 s: a burst after a stall of the player, or a stall of this harness, longer than that overwrote messages)
RECORDER_DEPTH = 10000


def header_stamp_ns(data: bytes) -> int:
    """The stamp of a CDR message that starts with a std_msgs/Header (no decode)."""
    sec, nsec = struct.unpack_from("<iI" if data[1] & 1 else ">iI", data, 4)
    return sec * 1_000_000_000 + nsec


# ------------------------------------------------------------------------------------------ the player
def player_child(bag: str, duration: float, result: str, wait_subs: dict[str, int], depth: int) -> int:
    """The player process: loop ``bag`` (restamped) for ``duration`` s; write its counts and the publish time
    (monotonic ns, comparable across processes) of every colour frame and joint state to ``result``."""
    from rgbd_human_ssm.tools.bag_play import play_bag
    from rgbd_human_ssm.tools.graph_run import PLAYER_REMAP

    stop = threading.Event()
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    times = {t: (array("q"), array("q")) for t in (COLOR, JOINTS)}

    def on_publish(topic: str, t_ns: int, data: bytes) -> None:
        pair = times.get(topic)
        if pair is not None:
            pair[1].append(time.monotonic_ns())
            pair[0].append(header_stamp_ns(data))

    t0 = time.monotonic_ns()
    stats = play_bag(
        bag,
        topics=list(PLAYED),
        remap=PLAYER_REMAP,
        loop=True,
        restamp=True,
        max_duration=duration,
        delay=1.0,
        should_stop=stop.is_set,
        on_publish=on_publish,
        wait_for_subscribers=wait_subs,
        wait_timeout=60.0,
        preload=True,
        history_depth=depth or None,
    )
    np.savez(
        result + ".npz",
        color_stamp=np.frombuffer(times[COLOR][0], np.int64),
        color_pub=np.frombuffer(times[COLOR][1], np.int64),
        joint_stamp=np.frombuffer(times[JOINTS][0], np.int64),
        joint_pub=np.frombuffer(times[JOINTS][1], np.int64),
    )
    Path(result + ".json").write_text(
        json.dumps(
            {
                "published": stats.published,
                "loops": stats.loops,
                "wall_s": stats.wall_s,
                "max_lateness_s": stats.max_lateness_s,
                "started_ns": t0,
                "stopped_early": stop.is_set(),
            }
        )
    )
    return 0


# ------------------------------------------------------------------------------------------ measuring
class Probe:
    """Times what the recorder receives (called in its subscription callbacks, monotonic ns)."""

    def __init__(self) -> None:
        self.pose = (array("q"), array("q"))  # stamp, receive
        self.joint_rx = array("q")  # the player's joint states as received here (is this harness keeping up?)
        self.status_rx = array("q")
        self.status_human = (array("q"), array("q"))  # the first status naming each camera stamp
        self.status_robot = (array("q"), array("q"))  # the first status naming each robot (joint-state) stamp
        self._last_rs = ""
        self.ingest = (array("q"), array("q"))  # camera_ingest's output (camera_info) stamp, receive
        self.mesh = (array("q"), array("q"))
        self.states: Counter[str] = Counter()
        self.stop_reasons: Counter[str] = Counter()
        self.diag: dict[str, dict[str, str]] = {}
        self.diag_hist: dict[str, list[tuple[int, dict[str, str]]]] = {}  # name -> (receive ns, values)
        self._last_hs = ""
        self._last_state = ""

    def on_message(self, topic: str, _t_ns: int, data: bytes) -> None:
        now = time.monotonic_ns()
        if topic == "/joint_states":
            self.joint_rx.append(now)
        elif topic == "/robot/collision_poses":
            self.pose[0].append(header_stamp_ns(data))
            self.pose[1].append(now)
        elif topic == "/ssm/status":
            from diagnostic_msgs.msg import DiagnosticArray
            from rclpy.serialization import deserialize_message

            self.status_rx.append(now)
            msg = deserialize_message(data, DiagnosticArray)
            v = {kv.key: kv.value for kv in msg.status[0].values}
            hs, state = v.get("human_stamp_ns", ""), v.get("state", "")
            rs = v.get("robot_stamp_ns", "")
            if rs and rs != self._last_rs:
                self._last_rs = rs
                self.status_robot[0].append(int(rs))
                self.status_robot[1].append(now)
            if hs and hs != self._last_hs:
                self._last_hs = hs
                self.status_human[0].append(int(hs))
                self.status_human[1].append(now)
            self.states[state] += 1
            if state == "STOP" and self._last_state != "STOP":
                self.stop_reasons[_reason_kind(v.get("reason", ""))] += 1
            self._last_state = state
        elif topic == "/human/mesh":
            self.mesh[0].append(header_stamp_ns(data))
            self.mesh[1].append(now)
        elif topic == "/camera/color/camera_info":
            self.ingest[0].append(header_stamp_ns(data))
            self.ingest[1].append(now)
        elif topic == "/diagnostics":
            from diagnostic_msgs.msg import DiagnosticArray
            from rclpy.serialization import deserialize_message

            for st in deserialize_message(data, DiagnosticArray).status:
                self.diag[st.name] = {kv.key: kv.value for kv in st.values}
                self.diag_hist.setdefault(st.name, []).append((now, self.diag[st.name]))


def _reason_kind(reason: str) -> str:
    """A stop reason without its numbers (so that the kinds can be counted)."""
    return "".join(c for c in reason if not (c.isdigit() or c == ".")).strip()[:80] or "(in the stop zone)"


class Sampler:
    """Samples RSS (MB, the process and its children) and CPU time (s) of named processes every ``period`` s."""

    def __init__(self, period: float) -> None:
        self.period = period
        self.pids: dict[str, int] = {}
        self.samples: dict[str, list[tuple[float, float, float]]] = {}  # name -> (monotonic s, rss MB, cpu s)
        self._alone: set[str] = set()
        self.machine: list[tuple[float, float, float]] = []  # (monotonic s, busy CPU s of all cores, load avg)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="sampler", daemon=True)

    def add(self, name: str, pid: int, children: bool = True) -> None:
        self.pids[name] = pid
        self.samples.setdefault(name, [])
        if not children:
            self._alone.add(name)

    def sample(self) -> None:
        import psutil

        now = time.monotonic()
        c = psutil.cpu_times()
        self.machine.append((now, c.user + c.nice + c.system + c.irq + c.softirq + getattr(c, "steal", 0.0),
                             os.getloadavg()[0]))  # fmt: skip
        for name, pid in list(self.pids.items()):
            try:
                p = psutil.Process(pid)
                if p.status() == psutil.STATUS_ZOMBIE:
                    continue
                procs = [p] if name in self._alone else [p, *p.children(recursive=True)]
                rss = cpu = 0.0
                for q in procs:
                    try:
                        rss += q.memory_info().rss
                        t = q.cpu_times()
                        cpu += t.user + t.system
                    except psutil.Error:
                        continue
                if rss > 0:
                    self.samples[name].append((now, rss / 2**20, cpu))
            except psutil.Error:  # exited
                continue

    def _run(self) -> None:
        while not self._stop.wait(self.period):
            self.sample()

    def start(self) -> None:
        self.sample()
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(timeout=5)
        self.sample()


# ------------------------------------------------------------------------------------------ the run
def make_bag(path: Path, fps: float, joint_rate: float, seconds: float, resolution: str = "640x480") -> Path:
    """A walk past the robot with joint states at ``joint_rate`` Hz in the bag, generated in a child process
    (so that the body model, torch and the renderer do not stay in the harness: its collector would scan them)."""
    code = (
        "import sys; from rgbd_human_ssm.simulation.synth import RESOLUTIONS, SynthConfig, generate, legacy_motion; "
        "generate(SynthConfig(duration=float(sys.argv[2]), fps=float(sys.argv[3]), joint_rate=float(sys.argv[4]), "
        "camera=RESOLUTIONS[sys.argv[5]], gt_mesh_every=30, motion=legacy_motion('walk_past')), sys.argv[1])"
    )
    cmd = [sys.executable, "-c", code, str(path), str(seconds), str(fps), str(joint_rate), resolution]
    subprocess.run(cmd, check=True, timeout=max(600.0, 2.0 * seconds * fps))
    return path


def recording_estimate(bag: Path, duration_s: float, record_images: bool, compress: bool) -> float:
    """Bytes the recording of the played images will take (they dominate; zstd takes the generated images to
    about a sixth, measured on a walk past at 640x480: 5 is assumed)."""
    from rgbd_human_ssm.tools.bag_io import bag_info, read_bag

    if not record_images:
        return 0.0
    info = bag_info(bag)
    size = {}
    for m in read_bag(bag, list(PLAYED[:2])):
        size.setdefault(m.topic, len(m.data))
        if len(size) == 2:
            break
    rate = info.counts.get(COLOR, 0) / max(info.duration_s, 1e-9)
    return duration_s * rate * sum(size.values()) / (5.0 if compress else 1.0)


def run_soak(
    bag: str | Path,
    duration_s: float,
    workdir: str | Path,
    window_s: float | None = None,
    sample_period: float = 1.0,
    record_images: bool = True,
    compress: bool = False,
    player_depth: int = PLAYER_DEPTH,
    recorder_depth: int = RECORDER_DEPTH,
    log: Callable[[str], None] = print,
    ready_timeout: float = 180.0,
    profile_s: float = 0.0,
) -> dict[str, Any]:
    """Loop ``bag`` through the graph for ``duration_s`` s; return the metrics (see the module docstring).

    ``profile_s`` > 0: py-spy samples every node process for that long, starting after the first window (or
    at a third of a shorter run); the flame summaries go into ``metrics["profile"]`` (see :mod:`ssm_testkit.flame`)."""
    from rgbd_human_ssm.tools.bag_io import BagError, bag_info, read_calibration
    from rgbd_human_ssm.tools.graph_env import isolated_ros_env
    from rgbd_human_ssm.tools.graph_run import PLAYER_REMAP, Graph, bag_graph

    bag, workdir = Path(bag), Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    calib = read_calibration(bag)
    if calib is None or not calib.robot_urdf:
        raise BagError(f"{bag}: needs a calibration.yaml with the camera pose and the robot urdf")
    info = bag_info(bag)
    missing = [t for t in PLAYED if t not in info.topics]
    if missing:
        raise BagError(f"{bag}: has no {missing}")
    if window_s is None:
        window_s = 60.0 if duration_s >= 300 else 10.0
    env = isolated_ros_env()
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    from rgbd_human_ssm.tools.bag_record import BackgroundSpin, BagRecorder

    node_lines: Counter[str] = Counter()
    warnings: dict[str, list[str]] = {}
    clock_jumps: Counter[str] = Counter()  # nodes' lines about stamps going back (a loop seam not restamped)

    def node_log(line: str) -> None:
        name = line[1 : line.find("]")] if line.startswith("[") else "?"
        node_lines[name] += 1
        if "jumped back" in line or "clock reset" in line or "clock jump" in line:
            clock_jumps[name] += 1
        if any(w in line for w in ("WARN", "ERROR", "Traceback", "rror")):
            w = warnings.setdefault(name, [])
            if len(w) < 200:
                w.append(line)

    graph = Graph(bag_graph(calib, calib.robot_urdf), log=node_log)
    played_names = [PLAYER_REMAP.get(t, t) for t in PLAYED]
    rec_topics = [n for n in played_names if record_images or "image_raw" not in n] + list(NODE_OUTPUTS)
    rec_path = workdir / "recording"
    if rec_path.exists():
        shutil.rmtree(rec_path)
    rclpy.init()
    probe = Probe()
    rec = BagRecorder(rec_path, rec_topics, compress=compress, on_message=probe.on_message, depth=recorder_depth)
    ex = SingleThreadedExecutor()
    ex.add_node(rec.node)

    # the objects that exist now (modules; in a test, everything the test process made) go to the collector's
    # permanent generation: its full passes during the load then scan only what the load makes (shorter pauses
    # of this harness, which times every message)
    gc.collect()
    gc.freeze()
    spinner = BackgroundSpin(ex).start()
    sampler = Sampler(sample_period)
    sampler.add("harness (recorder)", os.getpid(), children=False)  # its children are the nodes
    pending: list[tuple[float, int]] = []
    player: subprocess.Popen[bytes] | None = None
    result = str(workdir / "player")
    play: dict[str, Any] = {}
    codes: dict[str, int] = {}
    dead_early: dict[str, int] = {}
    t_ready = t_load0 = t_load1 = math.nan
    spies: dict[str, subprocess.Popen[bytes]] = {}
    try:
        log(f"starting the graph (ROS_DOMAIN_ID={env['ROS_DOMAIN_ID']}, localhost only)")
        t_start = time.monotonic()
        graph.start()
        for name, proc in graph.procs.items():
            sampler.add(name, proc.pid)
        n = rec.node

        def ready() -> bool:
            return (
                n.count_subscribers("/input/color/image_raw") >= 1
                and n.count_subscribers("/joint_states") >= 1
                and n.count_subscribers("/camera/color/image_raw") >= 1
                and n.count_publishers("/ssm/status") >= 1
                and n.count_publishers("/human/mesh") >= 1
                and n.count_publishers("/robot/collision_poses") >= 1
            )

        if not graph.wait_ready(ready, ready_timeout):
            raise RuntimeError(f"the graph did not come up within {ready_timeout} s (exited: {graph.dead()})")
        time.sleep(1.5)  # the recorder subscribes to every node output
        t_ready = time.monotonic() - t_start
        sampler.start()
        want = {JOINTS: 2, "/camera/color/camera_info": 2}  # the node and the recorder
        want[COLOR] = want["/camera/aligned_depth_to_color/image_raw"] = 2 if record_images else 1
        code = (
            "import json, sys; from ssm_testkit.soak import player_child; sys.exit(player_child(sys.argv[1], "
            "float(sys.argv[2]), sys.argv[3], json.loads(sys.argv[4]), int(sys.argv[5])))"
        )
        cmd = [sys.executable, "-c", code, str(bag), str(duration_s), result, json.dumps(want), str(player_depth)]
        player_env = os.environ.copy()
        player_env["PYTHONPATH"] = os.pathsep.join(p for p in (str(REPO), player_env.get("PYTHONPATH", "")) if p)
        log(f"looping {bag} ({info.duration_s:.1f} s a pass) for {duration_s:.0f} s")
        player = subprocess.Popen(cmd, env=player_env)
        sampler.add("player", player.pid)
        deadline = time.monotonic() + duration_s + 120.0
        next_note = time.monotonic() + 60.0
        t_profile = time.monotonic() + min(window_s, duration_s / 3) + 1.0 if profile_s > 0 else math.inf
        while player.poll() is None:
            if time.monotonic() >= t_profile:
                t_profile = math.inf
                log(f"  profiling every node with py-spy for {profile_s:.0f} s")
                for name, proc in graph.procs.items():
                    spies[name] = flame.start(proc.pid, workdir / "profile" / f"{name}.txt", profile_s)
            if graph.dead():
                log(f"a node died: {graph.dead()}; stopping the player")
                player.send_signal(signal.SIGINT)
                player.wait(timeout=30)
                break
            if time.monotonic() > deadline:
                log("the player did not finish in time; stopping it")
                player.send_signal(signal.SIGINT)
                player.wait(timeout=30)
                break
            pending.append((time.monotonic(), rec.pending))
            if time.monotonic() >= next_note:
                next_note += 60.0
                log(f"  {time.monotonic() - t_start:.0f} s: {sum(rec.received.values())} messages recorded, "
                    f"{rec.pending} waiting to be written")  # fmt: skip
            time.sleep(0.5)
        time.sleep(2.5)  # the last messages through the graph, and one more /diagnostics of every node
        sampler.stop()
        if Path(result + ".json").is_file():
            play = json.loads(Path(result + ".json").read_text())
    finally:
        dead_early = graph.dead()
        codes = graph.stop()
        if player is not None and player.poll() is None:
            player.kill()
            player.wait()
        spinner.stop()
        received = dict(rec.received)
        written = rec.close()
        ex.shutdown()
        rclpy.try_shutdown()
        gc.unfreeze()
    times = dict(np.load(result + ".npz")) if Path(result + ".npz").is_file() else {}
    if len(times.get("color_pub", [])):
        t_load0 = float(min(times["color_pub"][0], times["joint_pub"][0])) * 1e-9
        t_load1 = float(max(times["color_pub"][-1], times["joint_pub"][-1])) * 1e-9
    metrics = _metrics(
        info, play, times, probe, sampler, received, written, codes, dead_early, window_s, (t_load0, t_load1)
    )
    metrics["startup_s"] = t_ready
    metrics["player_exit_code"] = player.returncode if player is not None else None
    metrics["recorder_peak_pending"] = rec.peak_pending
    metrics["recorder_pending_end_of_load"] = pending[-1][1] if pending else 0
    w = metrics["window_s"]
    n_win = int(metrics["duration_s"] // w) + 1 if math.isfinite(metrics["duration_s"]) else 0
    metrics["recorder_pending_max_per_window"] = [
        max((q for t, q in pending if t_load0 + k * w <= t < t_load0 + (k + 1) * w), default=0) for k in range(n_win)
    ]
    metrics["recording_bytes"] = sum(p.stat().st_size for p in rec_path.rglob("*") if p.is_file())
    metrics["node_log_lines"] = dict(node_lines)
    metrics["node_warnings"] = {k: v[:10] for k, v in warnings.items()}
    metrics["nodes_stuck_at_stop"] = dict(graph.stuck)  # the Python stacks of a node killed for not exiting
    metrics["node_warning_counts"] = {k: len(v) for k, v in warnings.items()}
    metrics["node_clock_jump_lines"] = dict(clock_jumps)
    metrics["record_images"] = record_images
    metrics["bag"] = str(bag)
    if profile_s > 0:
        metrics["profile"] = {}
        for name, spy in spies.items():
            try:
                _, err = spy.communicate(timeout=profile_s + 60)
            except subprocess.TimeoutExpired:
                spy.kill()
                _, err = spy.communicate()
            path = workdir / "profile" / f"{name}.txt"
            if path.is_file():
                metrics["profile"][name] = flame.summarize(path) | {"seconds": profile_s}
            else:
                metrics["profile"][name] = {"error": err.decode(errors="replace").strip()[-300:] or "no output"}
    return metrics


# ------------------------------------------------------------------------------------------ figures
def _pct(x: np.ndarray) -> dict[str, float]:
    if len(x) == 0:
        return {"median": math.nan, "p95": math.nan, "p99": math.nan, "n": 0}
    return {
        "median": float(np.median(x)),
        "p95": float(np.percentile(x, 95)),
        "p99": float(np.percentile(x, 99)),
        "n": len(x),
    }


def _match(stamps_in: np.ndarray, t_in: np.ndarray, stamps_out: np.ndarray, t_out: np.ndarray) -> tuple:
    """(input time, output - input time in ms) for each output whose stamp is an input's stamp (first output)."""
    if len(stamps_in) == 0 or len(stamps_out) == 0:
        return np.zeros(0), np.zeros(0)
    order = np.argsort(stamps_in, kind="stable")
    s_in, ti = stamps_in[order], t_in[order]
    _, first = np.unique(stamps_out, return_index=True)
    so, to = stamps_out[first], t_out[first]
    k = np.clip(np.searchsorted(s_in, so), 0, len(s_in) - 1)
    ok = s_in[k] == so
    return ti[k[ok]], (to[ok] - ti[k[ok]]) * 1e-6


def _windows(t_in_ns: np.ndarray, lat: np.ndarray, t0: float, window: float) -> list[dict[str, float]]:
    if len(lat) == 0:
        return []
    rel = t_in_ns * 1e-9 - t0
    span = float(rel.max())
    out = []
    for k in range(int(span // window) + 1):
        sel = (rel >= k * window) & (rel < (k + 1) * window)
        if sel.sum() == 0:
            continue
        covered = min(window, span - k * window)
        if covered < window / 2 and k > 0:  # a short tail is not a window
            continue
        out.append({"start_s": k * window, **_pct(lat[sel])})
    return out


def _rss(samples: list[tuple[float, float, float]], t0: float, t1: float, window: float) -> dict[str, float]:
    s = np.array([x for x in samples if t0 - 1.5 <= x[0] <= t1 + 1.5]) if samples else np.zeros((0, 3))
    if len(s) < 2:
        return {}
    warm = s[s[:, 0] >= t0 + window]
    fit = warm if len(warm) >= 3 else s
    slope = float(np.polyfit((fit[:, 0] - fit[0, 0]) / 60.0, fit[:, 1], 1)[0]) if len(fit) >= 3 else math.nan
    wall = s[-1, 0] - s[0, 0]
    # a leak keeps growing; allocator and DDS buffers settle in steps and then stay: the maximum of the
    # run's second half minus that of its first (after the warm window) tells them apart, a slope does not
    mid = (fit[0, 0] + fit[-1, 0]) / 2
    first, second = fit[fit[:, 0] <= mid, 1], fit[fit[:, 0] > mid, 1]
    halves = float(second.max() - first.max()) if len(first) and len(second) else math.nan
    return {
        "start_mb": float(s[0, 1]),
        "warm_mb": float(warm[0, 1]) if len(warm) else math.nan,
        "end_mb": float(s[-1, 1]),
        "max_mb": float(s[:, 1].max()),
        "slope_mb_per_min": slope,
        "max_growth_second_half_mb": halves,
        "cpu_percent": float(100 * (s[-1, 2] - s[0, 2]) / wall) if wall > 0 else math.nan,
        "samples": len(s),
    }


def _machine(sampler: Sampler, t0: float, t1: float, window: float) -> dict[str, Any]:
    """The whole machine during the load: CPU busy (% of one core, all cores), the share of the processes
    sampled (the soak's), and the 1-minute load average (a shared machine: the rest is other work)."""
    s = np.array([x for x in sampler.machine if t0 - 1.5 <= x[0] <= t1 + 1.5])
    if len(s) < 2:
        return {}
    wall = s[-1, 0] - s[0, 0]
    ours = 0.0
    for samples in sampler.samples.values():
        x = [v for v in samples if s[0, 0] <= v[0] <= s[-1, 0]]
        if len(x) >= 2:
            ours += x[-1][2] - x[0][2]
    per_window = []
    for k in range(int((t1 - t0) // window) + 1):
        w = s[(s[:, 0] >= t0 + k * window) & (s[:, 0] < t0 + (k + 1) * window)]
        if len(w) >= 2:
            per_window.append(
                {"busy_percent": float(100 * (w[-1, 1] - w[0, 1]) / (w[-1, 0] - w[0, 0])), "load_avg": float(w[-1, 2])}
            )
    return {
        "per_window": per_window,
        "cpu_busy_percent": float(100 * (s[-1, 1] - s[0, 1]) / wall),
        "cpu_soak_percent": float(100 * ours / wall),
        "cores": os.cpu_count() or 0,
        "load_avg_mean": float(s[:, 2].mean()),
        "load_avg_max": float(s[:, 2].max()),
    }


def _gaps(rx_ns: np.ndarray, t0: float, t1: float, harness_rx_ns: np.ndarray) -> dict[str, float]:
    """Gaps between received messages during the load; for each gap over 100 ms, whether this harness was
    stalled itself (it received none of the player's 1 kHz joint states for more than half of that gap)."""
    t = rx_ns * 1e-9
    t = t[(t >= t0) & (t <= t1)]
    if len(t) < 2:
        return {"max_s": math.nan, "p999_s": math.nan, "over_100ms": 0, "over_100ms_harness_stalled": 0,
                "max_while_harness_received_s": math.nan, "n": len(t)}  # fmt: skip
    d = np.diff(t)
    h = np.sort(harness_rx_ns * 1e-9)
    stalled = 0
    attributable = float(d[d <= 0.1].max()) if (d <= 0.1).any() else 0.0
    for k in np.flatnonzero(d > 0.1):
        a, b = t[k], t[k + 1]
        inside = h[(h > a) & (h < b)]
        longest = float(np.diff(np.concatenate([[a], inside, [b]])).max())
        stalled += longest > 0.5 * (b - a)
        # the gap less the longest silence of this harness inside it (it receives the player's 1 kHz joint
        # states): a stall of the observer cannot be told from one of the monitor, so it is taken out
        attributable = max(attributable, (b - a) - longest)
    return {
        "max_s": float(d.max()),
        "max_at_s": float(t[int(np.argmax(d))] - t0),
        "p999_s": float(np.percentile(d, 99.9)),
        "over_100ms": int((d > 0.1).sum()),
        "over_100ms_harness_stalled": int(stalled),
        "max_while_harness_received_s": attributable,
        "n": len(t),
    }


def _metrics(
    info: Any,
    play: dict[str, Any],
    times: dict[str, np.ndarray],
    probe: Probe,
    sampler: Sampler,
    received: dict[str, int],
    written: dict[str, int],
    codes: dict[str, int],
    dead_early: dict[str, int],
    window: float,
    load: tuple[float, float],
) -> dict[str, Any]:
    from rgbd_human_ssm.tools.graph_run import PLAYER_REMAP

    t0, t1 = load
    wall = t1 - t0 if math.isfinite(t1 - t0) and t1 > t0 else math.nan
    arr = {k: np.frombuffer(v, np.int64) if len(v) else np.zeros(0, np.int64) for k, v in (
        ("pose_st", probe.pose[0]), ("pose_rx", probe.pose[1]), ("hs", probe.status_human[0]),
        ("hs_rx", probe.status_human[1]), ("ing_st", probe.ingest[0]), ("ing_rx", probe.ingest[1]),
        ("mesh_st", probe.mesh[0]), ("mesh_rx", probe.mesh[1]), ("status_rx", probe.status_rx),
        ("joint_rx", probe.joint_rx), ("rs", probe.status_robot[0]), ("rs_rx", probe.status_robot[1]))}  # fmt: skip
    cs, cp = times.get("color_stamp", np.zeros(0, np.int64)), times.get("color_pub", np.zeros(0, np.int64))
    js, jp = times.get("joint_stamp", np.zeros(0, np.int64)), times.get("joint_pub", np.zeros(0, np.int64))
    cam_t, cam_lat = _match(cs, cp, arr["hs"], arr["hs_rx"])
    js_t, js_lat = _match(js, jp, arr["pose_st"], arr["pose_rx"])
    jss_t, jss_lat = _match(js, jp, arr["rs"], arr["rs_rx"])  # (the robot states the monitor evaluated)
    ing_t, ing_lat = _match(cs, cp, arr["ing_st"], arr["ing_rx"])
    mesh_t, mesh_lat = _match(arr["ing_st"], arr["ing_rx"], arr["mesh_st"], arr["mesh_rx"])
    ssm_t, ssm_lat = _match(arr["mesh_st"], arr["mesh_rx"], arr["hs"], arr["hs_rx"])
    cam_w = _windows(cam_t, cam_lat, t0, window)
    js_w = _windows(js_t, js_lat, t0, window)
    jss_w = _windows(jss_t, jss_lat, t0, window)
    published = play.get("published", {})
    diag = probe.diag

    def dget(prefix: str, key: str) -> int | None:
        for name, v in diag.items():
            if name.startswith(prefix) and key in v:
                try:
                    return int(v[key])
                except ValueError:
                    return None
        return None

    processed = dget("mesh_recovery", "processed")
    withheld = dget("mesh_recovery", "withheld_frames") or 0  # processed, but no mesh (a person it cannot place)
    mesh_published = None if processed is None else processed - withheld
    topics = {}
    for t in PLAYED:
        name = PLAYER_REMAP.get(t, t)
        topics[name] = {"published": published.get(t), "received": received.get(name), "written": written.get(name)}
    node_counts = {
        "/robot/collision_poses": dget("robot_twin", "published"),
        "/human/mesh": mesh_published,
        "/camera/color/camera_info": dget("camera_ingest", "published"),
        "/ssm/status": None,  # timer-driven from the node's start: see monitor_count_check
    }
    for t in NODE_OUTPUTS:
        topics[t] = {"published": node_counts.get(t), "received": received.get(t), "written": written.get(t)}
    # the monitor publishes from a timer from its start, before the recorder joins: compare the statuses it
    # counts between two of its /diagnostics during the load with those received between their arrivals
    mon = next((h for k, h in probe.diag_hist.items() if k.startswith("separation_monitor")), [])
    mon = [(rx, v) for rx, v in mon if rx >= t0 * 1e9 and "evaluations" in v]
    monitor_check = {}
    if len(mon) >= 2:
        (ra, va), (rb, vb) = mon[0], mon[-1]
        rx = arr["status_rx"]
        monitor_check = {
            "evaluations between two /diagnostics": int(vb["evaluations"]) - int(va["evaluations"]),
            "statuses received between their arrivals": int(((rx > ra) & (rx <= rb)).sum()),
            "seconds apart": (rb - ra) * 1e-9,
        }
    ingest = next((v for k, v in diag.items() if k.startswith("camera_ingest")), {})
    mesh_d = next((v for k, v in diag.items() if k.startswith("mesh_recovery")), {})
    frames_played = published.get(COLOR, 0)
    ingest_pub = dget("camera_ingest", "published") or 0
    ingest_drops = {k[8:]: int(v) for k, v in ingest.items() if k.startswith("dropped_")}
    processed = processed or 0
    mesh_dropped = dget("mesh_recovery", "dropped") or 0
    return {
        "duration_s": wall,
        "player": {k: v for k, v in play.items() if k != "published"},
        "rates_hz": {
            "joint_states (played)": len(jp) / wall if wall else math.nan,
            "camera frames (played)": len(cp) / wall if wall else math.nan,
            "camera_ingest out": ingest_pub / wall if wall else math.nan,
            "mesh_recovery out": processed / wall if wall else math.nan,
            "robot/collision_poses (received)": len(arr["pose_rx"]) / wall if wall else math.nan,
            "ssm/status (received)": received.get("/ssm/status", 0) / wall if wall else math.nan,
        },
        "joint_state_publish_interval_ms": _pct(np.diff(jp) * 1e-6)
        | ({"max": float(np.diff(jp).max() * 1e-6)} if len(jp) > 1 else {}),
        "rss": {name: _rss(s, t0, t1, window) for name, s in sampler.samples.items()},
        "nodes_cpu_percent": float(
            sum(_rss(s, t0, t1, window).get("cpu_percent", 0.0) for n, s in sampler.samples.items() if n in GRAPH_NODES)
        ),
        "machine": _machine(sampler, t0, t1, window),
        "window_s": window,
        "latency_camera_to_ssm_ms": {"all": _pct(cam_lat), "windows": cam_w},
        "latency_joint_state_to_poses_ms": {"all": _pct(js_lat), "windows": js_w},
        "latency_joint_state_to_ssm_ms": {"all": _pct(jss_lat), "windows": jss_w},
        "stage_latency_ms": {
            "camera_ingest": _pct(ing_lat),
            "mesh_recovery": _pct(mesh_lat),
            "separation_monitor": _pct(ssm_lat),
        },
        "ssm_status_gaps": _gaps(arr["status_rx"], t0, t1, arr["joint_rx"]),
        "monitor_count_check": monitor_check,
        "topics": topics,
        "camera_frames": {
            "played": frames_played,
            "received by the recorder (best effort)": received.get(PLAYER_REMAP[COLOR], 0),
            "camera_ingest published": ingest_pub,
            "camera_ingest drops by reason": ingest_drops,
            "not reaching camera_ingest's callback (its keep-last 5 overwritten while busy, or lost)": max(
                0, frames_played - ingest_pub - sum(ingest_drops.values())
            ),
            "mesh_recovery processed": processed,
            "mesh_recovery withheld (processed, no mesh published)": withheld,
            "mesh_recovery dropped (behind: older pairs skipped, or invalid)": mesh_dropped,
            "mesh_recovery last_error": mesh_d.get("last_error", ""),
            "not reaching mesh_recovery's callback (keep-last 1 overwritten, or lost)": max(
                0, ingest_pub - processed - mesh_dropped
            ),
        },
        "diagnostics_last": diag,
        "states": dict(probe.states),
        "stop_events_by_reason": dict(probe.stop_reasons),
        "node_exit_codes": codes,
        "nodes_died_during_run": sorted(dead_early),
    }


def format_summary(m: dict[str, Any]) -> str:
    lines = [f"soak: {m['duration_s']:.1f} s of load (bag {m['bag']}, {m['player'].get('loops', 0)} passes); "
             f"graph up in {m['startup_s']:.1f} s; a shared 2-core machine: figures are noisy"]  # fmt: skip
    mc = m.get("machine") or {}
    if mc:
        lines.append(
            f"machine during the load: CPU busy {mc['cpu_busy_percent']:.0f} % of {100 * mc['cores']} %, of which this "
            f"soak's processes {mc['cpu_soak_percent']:.0f} %; load average {mc['load_avg_mean']:.1f} "
            f"(max {mc['load_avg_max']:.1f})"
        )
    lines.append("rates achieved: " + ", ".join(f"{k} {v:.1f} Hz" for k, v in m["rates_hz"].items()))
    ji = m["joint_state_publish_interval_ms"]
    lines.append(
        f"joint-state publish interval: median {ji['median']:.2f} ms, p99 {ji['p99']:.2f} ms, "
        f"max {ji.get('max', math.nan):.1f} ms; player max lateness {m['player'].get('max_lateness_s', 0) * 1e3:.1f} ms"
    )
    lines.append("")
    lines.append(
        f"{'process':<22}{'RSS start':>10}{'warm':>8}{'end':>8}{'max':>8}{'MB/min':>9}{'max 2nd-1st':>12}{'CPU %':>8}"
    )
    for name, r in m["rss"].items():
        if r:
            lines.append(
                f"{name:<22}{r['start_mb']:>10.0f}{r['warm_mb']:>8.0f}{r['end_mb']:>8.0f}{r['max_mb']:>8.0f}"
                f"{r['slope_mb_per_min']:>9.2f}{r.get('max_growth_second_half_mb', math.nan):>12.1f}"
                f"{r['cpu_percent']:>8.0f}"
            )
    nodes_cpu = sum(r["cpu_percent"] for name, r in m["rss"].items() if r and name in GRAPH_NODES)
    lines.append(f"{'the four nodes':<22}{'':>63}{nodes_cpu:>8.0f}")
    lines.append(
        "  (MB; warm = after the first window; MB/min = least-squares slope after it; max 2nd-1st = the largest"
        " RSS of the second half minus that of the first, after warm: a leak keeps it growing with the run's"
        " length, settling buffers do not; CPU % of one core)"
    )
    lines.append("")
    w = m["window_s"]
    for key, label in (("latency_camera_to_ssm_ms", "camera -> /ssm/status"),
                       ("latency_joint_state_to_poses_ms", "joint_states -> poses"),
                       ("latency_joint_state_to_ssm_ms", "joint_states -> /ssm")):  # fmt: skip
        d = m[key]
        a = d["all"]
        lines.append(f"{label:<24} all: {a['median']:.1f} / {a['p95']:.1f} / {a['p99']:.1f} ms (n {a['n']})")
        wins = d["windows"]
        if wins:
            for tag, x in (("first", wins[0]), ("last", wins[-1])):
                lines.append(
                    f"{'':<24} {tag} {w:g} s window (from {x['start_s']:.0f} s): "
                    f"{x['median']:.1f} / {x['p95']:.1f} / {x['p99']:.1f} ms (n {x['n']})"
                )
            meds = ", ".join(f"{x['median']:.0f}" for x in wins)
            lines.append(f"{'':<24} median per window: {meds}")
    pw = (m.get("machine") or {}).get("per_window", [])
    if pw:
        lines.append(f"{'':<24} machine load average per window: " + ", ".join(f"{x['load_avg']:.1f}" for x in pw))
    st = m["stage_latency_ms"]
    lines.append(
        "per node (median / p95 ms, one DDS hop each): "
        + ", ".join(f"{k} {v['median']:.1f} / {v['p95']:.1f}" for k, v in st.items())
    )
    g = m["ssm_status_gaps"]
    lines.append(
        f"/ssm/status gaps: max {g['max_s'] * 1e3:.1f} ms (at {g.get('max_at_s', math.nan):.1f} s), "
        f"p99.9 {g['p999_s'] * 1e3:.1f} ms, {g['over_100ms']} over 100 ms ({g['over_100ms_harness_stalled']} of them "
        f"while this harness received nothing either); longest without the harness's own silences "
        f"{g['max_while_harness_received_s'] * 1e3:.1f} ms "
        f"({g['n']} messages)"
    )
    lines.append("")
    lines.append(f"{'topic':<42}{'published':>10}{'received':>10}{'written':>10}")
    for t, c in m["topics"].items():
        pub = "-" if c["published"] is None else str(c["published"])
        rec = "-" if c["received"] is None else str(c["received"])
        wr = "-" if c["written"] is None else str(c["written"])
        lines.append(f"{t:<42}{pub:>10}{rec:>10}{wr:>10}")
    lines.append(
        "  (published: the player's count, or the node's own count in its last /diagnostics: robot_twin "
        "published, mesh_recovery processed - withheld_frames, camera_ingest published)"
    )
    if m["monitor_count_check"]:
        mc = m["monitor_count_check"]
        lines.append(
            f"separation_monitor (timer-driven, so counted between two of its /diagnostics {mc['seconds apart']:.1f} s "
            f"apart): {mc['evaluations between two /diagnostics']} evaluated, "
            f"{mc['statuses received between their arrivals']} /ssm/status received"
        )
    lines.append(
        f"recorder queue: peak {m['recorder_peak_pending']} messages waiting to be written, "
        f"{m['recorder_pending_end_of_load']} at the end of the load, the most per window "
        f"{m['recorder_pending_max_per_window']}; recording {m['recording_bytes'] / 2**20:.0f} MB"
    )
    cf = m["camera_frames"]
    lines.append("camera frames: " + "; ".join(f"{k} {v}" for k, v in cf.items() if v not in ("", {})))
    lines.append(
        "states: "
        + ", ".join(f"{k} {v}" for k, v in sorted(m["states"].items()))
        + "; stops by reason: "
        + (", ".join(f"{k!r} {v}" for k, v in m["stop_events_by_reason"].items()) or "none")
    )
    lines.append(
        f"node exit codes {m['node_exit_codes']}, the player's {m['player_exit_code']}; "
        f"died during the run: {m['nodes_died_during_run'] or 'none'}; "
        f"warning/error lines {m['node_warning_counts'] or 'none'}"
    )
    return "\n".join(lines)
