# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Load and soak, the short CI run of ``benchmarks/soak.py``'s harness (``ssm_testkit/soak.py``): 30 s of a
30 FPS camera (424x240, a 3 s walk past the robot looped and restamped) and joint states at 1 kHz through the
four node processes, with the recorder.

What must hold whatever the machine's speed (speed itself is reported by the benchmark, not asserted here):
every node stays up and exits 0; nothing reliable is lost between the player, the nodes and the recorder; no
node's memory grows after the first window; latency does not grow over the run (a queue would make it grow);
the monitor's outputs never stop for longer than its own human-data deadline. Plus the loop itself: a
restamped loop has increasing stamps, so no node sees a clock jump.
"""

from __future__ import annotations

import struct
import threading

import numpy as np
import pytest
import yaml
from rclpy.executors import SingleThreadedExecutor
from sensor_msgs.msg import JointState

from rgbd_human_ssm.ros.conversions import ns_to_stamp
from rgbd_human_ssm.tools.bag_io import BagWriter, read_bag
from rgbd_human_ssm.tools.bag_play import play_bag
from rgbd_human_ssm.tools.bag_record import BagRecorder
from ssm_testkit import soak

from conftest import REPO, spin_until

LOAD_S = 30.0
WINDOW_S = 10.0
NODES = ("camera_ingest", "robot_twin", "mesh_recovery", "separation_monitor")
#: RSS growth allowed after the first window, MB. Measured 0-4 MB (mesh_recovery; the others < 1 MB) over 20 s.
#: A node that kept every camera frame (0.5 MB at 30 FPS: 300 MB in those 20 s), every mesh (0.22 MB at ~10 Hz:
#: 44 MB) or 1 kB of every 1 kHz joint state (20 MB) exceeds or reaches it.
RSS_GROWTH_AFTER_WARMUP_MB = 20.0
#: RSS growth allowed from the start of the load, MB: the first frames allocate, once (mesh_recovery 72 MB here
#: on 2026-12-24: the network's buffers and the body model's caches; 97-123 MB while detect_in's own landmark
#: model was loaded at its first search, mid-run: it is loaded at start since).
RSS_GROWTH_FROM_START_MB = 120.0


def _stamps(bag, topic):
    return np.array([sum(a * b for a, b in zip(struct.unpack_from("<iI", m.data, 4), (10**9, 1), strict=True))
                     for m in read_bag(bag, [topic])])  # fmt: skip


# --------------------------------------------------------------------------- the player's loop, small and fast
@pytest.mark.node
def test_restamped_loop_keeps_stamps_increasing(tmp_path, rclpy_context):
    """Three passes of a 1 kHz bag: every message arrives (reliable, recorder drains its queue), stamps and bag
    times go on increasing across the seams by one period, and ``max_duration`` stops on time."""
    bag = tmp_path / "js"
    with BagWriter(bag) as w:
        for i in range(201):  # 0.2 s at 1 kHz, the last one at the bag's end
            js = JointState(name=["a"], position=[0.001 * i])
            js.header.stamp = ns_to_stamp(10**9 + i * 10**6)
            w.write("/joint_states", 10**9 + i * 10**6, js)
    rec = BagRecorder(tmp_path / "rec", ["/joint_states"], context=rclpy_context)
    ex = SingleThreadedExecutor(context=rclpy_context)
    ex.add_node(rec.node)
    played: list[int] = []
    out = {}

    def player():
        out["stats"] = play_bag(bag, loop=True, restamp=True, max_loops=3, context=rclpy_context, clock_hz=0,
                                on_publish=lambda t, t_ns, d: played.append(t_ns),
                                wait_for_subscribers={"/joint_states": 1}, wait_timeout=20.0)  # fmt: skip

    th = threading.Thread(target=player)
    th.start()
    assert spin_until(ex, lambda: not th.is_alive() and rec.pending == 0, timeout=30.0)
    th.join(timeout=5)
    spin_until(ex, lambda: rec.received.get("/joint_states", 0) >= 603, timeout=5.0)
    counts = rec.close()
    ex.shutdown()
    assert out["stats"].published == {"/joint_states": 603} and out["stats"].loops == 3
    assert counts == {"/joint_states": 603}
    st = _stamps(tmp_path / "rec", "/joint_states")
    assert np.array_equal(st, 10**9 + np.arange(603) * 10**6), "one 1 ms period across each seam, none lost"
    assert np.array_equal(np.diff(played), np.full(602, 10**6))  # the bag times played, too

    # max_duration: stops before the first message due later than it (0.3505 s: 351 messages, in the 2nd pass)
    stats = play_bag(bag, loop=True, restamp=True, max_duration=0.3505, context=rclpy_context, clock_hz=0, delay=0)
    assert stats.published == {"/joint_states": 351} and stats.loops == 2


# --------------------------------------------------------------------------- the soak
@pytest.fixture(scope="module")
def soak_run(tmp_path_factory):
    d = tmp_path_factory.mktemp("soak")
    bag = soak.make_bag(d / "bag", fps=30, joint_rate=1000, seconds=3.0, resolution="424x240")
    m = soak.run_soak(bag, LOAD_S, d / "run", window_s=WINDOW_S, log=lambda s: None)
    print(soak.format_summary(m))  # shown with -s, and on a failure
    return m, d / "run" / "recording"


@pytest.mark.graph
def test_every_node_stays_up_and_exits_0(soak_run):
    m, _ = soak_run
    for name, stacks in (m["nodes_stuck_at_stop"] or {}).items():  # whole (an assertion message is cut short)
        print(f"{name} did not exit after SIGINT; its Python stacks:\n{stacks}")
    assert m["nodes_died_during_run"] == [], m["node_warnings"]
    assert m["node_exit_codes"] == dict.fromkeys(NODES, 0), (m["node_warnings"], m["nodes_stuck_at_stop"])
    assert m["player_exit_code"] == 0 and m["player"]["stopped_early"] is False


@pytest.mark.graph
def test_nothing_reliable_is_lost(soak_run):
    m, rec = soak_run
    topics = m["topics"]
    for t, c in topics.items():  # the recorder writes whatever it received (best effort too)
        assert c["written"] == c["received"], (t, c)
    # the player's joint states (reliable): every one it published was received and written
    js = topics["/joint_states"]
    assert js["published"] == js["received"] == js["written"] > 0.98 * 1000 * LOAD_S, js
    # the schedule is kept by count (not by speed): 30 FPS x 30 s, 1 kHz x 30 s, whatever the lateness
    assert abs(topics["/input/color/image_raw"]["published"] - 30 * LOAD_S) <= 1
    assert abs(js["published"] - 1000 * LOAD_S) <= 2
    # the nodes' reliable outputs: what each node counts as published (its last /diagnostics, taken after the
    # load, when its counts no longer change) is what the recorder received. Their writers keep the last 10
    # (the package's QoS, so a slow subscriber never blocks a node): a message is repaired after a transport
    # drop only while it is among them: 1.2 s of meshes but ~80 ms of poses. A starved harness has missed
    # poses (once, at a load average of 12 on 2 cores: 28 of 11,471). So meshes exactly, poses within 1 %.
    mesh = topics["/human/mesh"]
    assert mesh["published"] is not None and mesh["published"] == mesh["received"] > 0, mesh
    poses = topics["/robot/collision_poses"]
    assert poses["published"] is not None, poses
    assert 0.99 * poses["published"] <= poses["received"] <= poses["published"], poses
    # the monitor publishes from a timer from its start (before the recorder joins): counted between two of its
    # /diagnostics during the load; a status sent just before one of them may arrive just after it (other
    # topics' order is not kept across writers), so a few either way
    mc = m["monitor_count_check"]
    ev, rx = mc["evaluations between two /diagnostics"], mc["statuses received between their arrivals"]
    assert ev > 0 and abs(ev - rx) <= max(5, 0.01 * ev), mc
    # the loop seams are not clock jumps: stamps increase through the whole recording, and no node saw a jump
    st = _stamps(rec, "/joint_states")
    assert m["player"]["loops"] >= 9 and np.all(np.diff(st) > 0)
    assert not any("jump" in r for r in m["stop_events_by_reason"]), m["stop_events_by_reason"]
    assert m["node_clock_jump_lines"] == {}, m["node_warnings"]


@pytest.mark.graph
def test_memory_is_flat(soak_run):
    m, _ = soak_run
    for name in NODES:
        r = m["rss"][name]
        assert r["samples"] >= 0.8 * LOAD_S, r  # sampled every second through the load
        assert r["end_mb"] - r["warm_mb"] <= RSS_GROWTH_AFTER_WARMUP_MB, (name, r)
        assert r["end_mb"] - r["start_mb"] <= RSS_GROWTH_FROM_START_MB, (name, r)


@pytest.mark.graph
def test_latency_does_not_grow(soak_run):
    """Nothing in the graph may queue without bound: the DDS queues are keep-last (the twin's input 10, the
    camera's 5, mesh recovery's 1) and must stay so. A queue that grows (a node slower than its input that
    handles every message in order) adds its backlog to every message: a node 10 % too slow for 1 kHz joint
    states or a 30 FPS camera adds 100 ms per second of load, 2 s by the last window. The bounds are generous
    for this shared machine, whose load moves the windows' medians by itself (measured: camera -> status
    160-820 ms, joint state -> poses 6-78 ms, the highest in a window when other work started), and still far
    below what a backlog gives."""
    m, _ = soak_run
    for key, factor, extra_ms in (("latency_camera_to_ssm_ms", 3.0, 600.0),
                                  ("latency_joint_state_to_poses_ms", 3.0, 250.0)):  # fmt: skip
        wins = m[key]["windows"]
        assert len(wins) >= 3, (key, wins)
        first, last = wins[0]["median"], wins[-1]["median"]
        assert last <= factor * first + extra_ms, (key, [w["median"] for w in wins], m["machine"])
        assert wins[-1]["n"] > 0.2 * wins[0]["n"], (key, wins)  # outputs kept coming in the last window


@pytest.mark.graph
def test_ssm_outputs_keep_coming(soak_run):
    """The monitor publishes at >= its rate whatever happens; a controller that sees nothing for its deadline
    takes it as gone. The deadline asserted is the monitor's own for its human input (``human_timeout``,
    0.5 s). The gaps are measured where the recorder receives, so a stall of this harness (starved on a
    loaded machine) looks the same: the gap asserted is the longest less the harness's own silence inside it
    (it receives the player's 1 kHz joint states); the raw gap is reported and must stay below 5 s."""
    m, _ = soak_run
    cfg = yaml.safe_load((REPO / "config" / "separation_monitor.yaml").read_text())
    deadline = cfg["separation_monitor"]["ros__parameters"]["human_timeout"]
    g = m["ssm_status_gaps"]
    assert g["n"] > 10 * LOAD_S, g
    assert g["max_while_harness_received_s"] < deadline, g
    assert g["max_s"] < 5.0, g


@pytest.mark.unit
def test_rss_figures_tell_a_leak_from_settling():
    """``soak._rss`` on made-up samples (1 s apart, 10 minutes, 60 s warm window): a steady 3 MB/min leak grows
    the second half's maximum by ~15 MB; a step that settles in minute 3 has the same order of slope early on
    but no second-half growth."""
    t = np.arange(0.0, 600.0, 1.0)
    leak = [(x, 700.0 + 3.0 * x / 60.0, 0.0) for x in t]
    step = [(x, 700.0 + (20.0 if x > 150 else 0.0), 0.0) for x in t]
    r_leak, r_step = soak._rss(leak, 0.0, 599.0, 60.0), soak._rss(step, 0.0, 599.0, 60.0)
    assert r_leak["slope_mb_per_min"] == pytest.approx(3.0, rel=1e-6)
    assert r_leak["max_growth_second_half_mb"] == pytest.approx(13.5, abs=0.1)  # 270 s at 3 MB/min
    assert r_step["slope_mb_per_min"] > 0.5 and r_step["max_growth_second_half_mb"] == 0.0
