# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""The whole graph as processes: ``rgbd-ssm demo`` on a short generated bag (outputs on every topic, the stop
where the scenario requires it, every process exits cleanly), and ``rgbd-ssm run`` failing when a node dies."""

from __future__ import annotations

import json

import pytest

from rgbd_human_ssm.cli import main
from rgbd_human_ssm.simulation.synth import D455_424x240, SynthConfig, generate, legacy_motion
from rgbd_human_ssm.tools.bag_io import read_bag
from rgbd_human_ssm.tools.demo import run_demo

pytestmark = [pytest.mark.graph, pytest.mark.slow]  # each starts the node processes: seconds


@pytest.fixture(scope="module")
def reach_bag(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo") / "reach"
    generate(
        SynthConfig(scenario="reach", duration=4.0, fps=10, camera=D455_424x240, seed=4, motion=legacy_motion("reach")),
        out,
    )
    return out


def _stamps(bag, topic: str) -> list[tuple[int, int]]:
    return [(s.sec, s.nanosec) for s in (m.decode().header.stamp for m in read_bag(bag, [topic]))]


def test_demo_on_a_short_bag(reach_bag, tmp_path):
    # half speed: a loaded 2-core CI machine kept up with only 27 of 40 frames at 10 FPS; the graph is meant to
    # drop frames it cannot keep up with, which is not what this test checks (bench_graph.py measures that)
    code, m = run_demo(reach_bag, tmp_path / "out", log=lambda s: None, rate=0.5)
    live = m["live"]
    assert code == 0, live
    assert all(c == 0 for c in live["node_exit_codes"].values()), live["node_exit_codes"]
    for topic in ("/ssm/speed_scale", "/ssm/protective_stop", "/ssm/min_distance", "/ssm/status", "/human/mesh",
                  "/human/joints", "/robot/collision_poses"):  # fmt: skip
        assert live["recorded"].get(topic, 0) > 0, topic
    # the player's count is exact; what reaches the graph and comes out of it depends on the machine's load
    # (the graph drops the frames it cannot keep up with: bench_graph.py measures that), so bounds and a
    # ledger here: each mesh is one played frame's, none twice, and the latency is over the frames seen
    assert live["rate"] == 0.5 and live["played"]["/camera/color/image_raw"] == 40
    assert 0 < live["meshes_out"] <= 40 and live["camera_frames_in"] <= 40
    meshes = _stamps(tmp_path / "out" / "outputs", "/human/mesh")
    assert len(meshes) == live["meshes_out"] == len(set(meshes))
    assert set(meshes) <= set(_stamps(reach_bag, "/camera/color/image_raw"))
    assert 0 < live["latency_camera_to_ssm_ms"]["n"] <= live["camera_frames_in"]  # once per frame seen
    # the person reaches toward the robot: the live monitor stops, as the offline evaluation of the truth says
    assert live["state_fractions"]["STOP"] > 0.1
    assert m["safety"]["unsafe_evaluations"] == 0
    report = tmp_path / "out" / "report"
    text = (report / "index.html").read_text()
    assert "Live graph over DDS" in text and "id='verdict'" in text and "right: the live graph" in text
    assert (report / "timeline.png").stat().st_size > 0  # offline and live side by side
    assert json.loads((report / "metrics.json").read_text())["live"]["meshes_out"] == live["meshes_out"]
    # any frame of the recorded run as a glTF scene
    glb = tmp_path / "scene.glb"
    assert main(["scene", str(tmp_path / "out" / "outputs"), "--at", "2.0", "-o", str(glb)]) == 0
    import trimesh

    assert {"human", "robot"} <= set(trimesh.load(glb).geometry)


def test_run_fails_when_a_node_dies(reach_bag, capsys):
    code = main(["run", "--isolated", "--calibration-from", str(reach_bag), "--urdf", "/nonexistent.urdf",
                 "--without", "mesh_recovery", "--without", "camera_ingest", "--duration", "30"])  # fmt: skip
    out = capsys.readouterr().out
    assert code == 1
    assert "robot_twin: exit 1 (died during the run)" in out
    assert "separation_monitor: exit 0" in out


def test_a_node_that_does_not_exit_on_sigint_is_killed_with_its_stacks():
    import signal

    from rgbd_human_ssm.tools.graph_run import Graph, NodeSpec

    logs: list[str] = []
    g = Graph([NodeSpec("separation_monitor", {})], log=logs.append)
    g.start()
    try:
        assert g.wait_ready(lambda: any("distance kernels ready" in s for s in logs), 60.0), logs[-5:]
        proc = g.procs["separation_monitor"]
        send = proc.send_signal
        proc.send_signal = lambda sig: None if sig == signal.SIGINT else send(sig)  # the node never sees SIGINT
        codes = g.stop(timeout=1.0)
    finally:
        for p in g.procs.values():
            if p.poll() is None:
                p.kill()
    assert codes == {"separation_monitor": -9}
    assert "run_node" in g.stuck["separation_monitor"] and "rclpy" in g.stuck["separation_monitor"]
    assert any("did not exit within 1.0 s of SIGINT: killed" in s for s in logs)
