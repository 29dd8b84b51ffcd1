# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""``rgbd-ssm run``: the four nodes as separate processes (the pip-world equivalent of
``launch/ssm.launch.py``).

Each node is its console script with ``--ros-args --params-file config/<node>.yaml`` (or a given folder),
then ``-p name:=value`` overrides and ``-r from:=to`` remappings; ``use_sim_time`` is passed to all of them.
Their stdout/stderr lines are forwarded with the node's name in front. :meth:`Graph.stop` sends SIGINT to all
and waits (then kills); :meth:`Graph.wait` returns when a node exits, and a node that dies makes the run
fail (non-zero exit).
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from .graph_env import fastdds_profile

NODES = ("camera_ingest", "robot_twin", "mesh_recovery", "separation_monitor")
CONFIG_DIR = Path(__file__).resolve().parents[2] / "config"


def console_script(name: str) -> list[str]:
    """The command of an installed console script (beside this Python, else on PATH)."""
    exe = Path(sys.executable).parent / name
    if exe.is_file():
        return [str(exe)]
    found = shutil.which(name)
    if found:
        return [found]
    raise FileNotFoundError(f"console script {name!r} not found (pip install -e . creates it)")


def _ros_value(v: object) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (list, tuple)):
        return "[" + ",".join(_ros_value(x) if not isinstance(x, str) else f"'{x}'" for x in v) + "]"
    return str(v)


@dataclass
class NodeSpec:
    """One node: its name, parameter overrides and remappings; ``module``: run as ``python -m module`` when its
    console script is not installed (an optional node, e.g. :func:`foxglove_spec`; words after the module's
    name are its arguments, e.g. ``ssm_testkit.controllers jtc``)."""

    name: str
    params: dict[str, object] = field(default_factory=dict)
    remap: dict[str, str] = field(default_factory=dict)
    module: str = ""


class Graph:
    """Start, watch and stop the node processes."""

    def __init__(
        self,
        specs: Sequence[NodeSpec],
        config_dir: str | Path | None = None,
        use_sim_time: bool = False,
        env: Mapping[str, str] | None = None,
        log: Callable[[str], None] = print,
    ) -> None:
        self.specs = list(specs)
        self.config_dir = Path(config_dir) if config_dir else CONFIG_DIR
        self.use_sim_time = use_sim_time
        self.env = dict(os.environ if env is None else env)
        profile = fastdds_profile()
        if profile and not self.env.get("FASTRTPS_DEFAULT_PROFILES_FILE"):
            self.env["FASTRTPS_DEFAULT_PROFILES_FILE"] = profile  # large images over shared memory
        self.log = log
        self.procs: dict[str, subprocess.Popen[str]] = {}
        self.lines: dict[str, list[str]] = {}
        self.stuck: dict[str, str] = {}  # node -> its Python stacks when it was killed for not exiting on SIGINT
        self._threads: dict[str, threading.Thread] = {}  # node -> the thread forwarding its output
        self._lock = threading.Lock()

    def command(self, spec: NodeSpec) -> list[str]:
        # each node in its SROS2 enclave (config/sros2/policy.xml): inert unless ROS_SECURITY_ENABLE=true
        try:
            exe = console_script(spec.name)
        except FileNotFoundError:
            if not spec.module:
                raise
            exe = [sys.executable, "-m", *spec.module.split()]
        cmd = [*exe, "--ros-args", "--enclave", f"/rgbd_human_ssm/{spec.name}"]
        params_file = self.config_dir / f"{spec.name}.yaml"
        if params_file.is_file():
            cmd += ["--params-file", str(params_file)]
        cmd += ["-p", f"use_sim_time:={_ros_value(self.use_sim_time)}"]
        for k, v in spec.params.items():
            cmd += ["-p", f"{k}:={_ros_value(v)}"]
        for a, b in spec.remap.items():
            cmd += ["-r", f"{a}:={b}"]
        return cmd

    def start(self) -> None:
        for spec in self.specs:
            self._spawn(spec)

    def _spawn(self, spec: NodeSpec) -> None:
        proc = subprocess.Popen(
            self.command(spec),
            env=self.env,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            bufsize=1,
        )
        self.procs[spec.name] = proc
        self.lines.setdefault(spec.name, [])  # a restarted node's lines follow its earlier ones
        t = threading.Thread(target=self._forward, args=(spec.name, proc), daemon=True)
        t.start()
        self._threads[spec.name] = t

    def kill(self, name: str, sig: int = signal.SIGKILL, timeout: float = 10.0) -> int:
        """Send ``sig`` (default SIGKILL: no clean-up, as a crash) to the running node ``name`` and wait up to
        ``timeout`` s for it to exit; return its exit code (-9 for SIGKILL)."""
        proc = self.procs[name]
        if proc.poll() is None:
            proc.send_signal(sig)
        try:
            return proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            return proc.wait()

    def restart(self, name: str) -> None:
        """Start node ``name`` again with its spec (after it exited or was killed); a running node is an error."""
        proc = self.procs.get(name)
        if proc is not None and proc.poll() is None:
            raise RuntimeError(f"{name} is still running (pid {proc.pid})")
        spec = next((s for s in self.specs if s.name == name), None)
        if spec is None:
            raise KeyError(f"no node {name!r} in this graph")
        self._spawn(spec)

    def _forward(self, name: str, proc: subprocess.Popen[str]) -> None:
        assert proc.stdout is not None
        for line in proc.stdout:
            line = line.rstrip()
            with self._lock:
                self.lines[name].append(line)
                self.lines[name] = self.lines[name][-2000:]
            self.log(f"[{name}] {line}")

    def dead(self) -> dict[str, int]:
        """Nodes that have exited, with their exit codes."""
        return {n: p.returncode for n, p in self.procs.items() if p.poll() is not None}

    def cpu_seconds(self) -> dict[str, float]:
        """CPU time (user + system, s, all threads) each running node has used so far."""
        import psutil

        out = {}
        for n, p in self.procs.items():
            try:
                t = psutil.Process(p.pid).cpu_times()
                out[n] = t.user + t.system
            except psutil.Error:  # exited
                continue
        return out

    def wait_ready(self, predicate: Callable[[], bool], timeout: float) -> bool:
        """Wait until ``predicate()`` (e.g. the nodes' topics are matched) or a node dies or ``timeout``."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self.dead():
                return False
            if predicate():
                return True
            time.sleep(0.1)
        return False

    def stop(self, timeout: float = 15.0) -> dict[str, int]:
        """SIGINT to every node, wait up to ``timeout`` s, kill what is left; return the exit codes."""
        for p in self.procs.values():
            if p.poll() is None:
                p.send_signal(signal.SIGINT)
        t0 = time.monotonic()
        codes = {}
        for n, p in self.procs.items():  # each node gets the full timeout from the SIGINT
            try:
                codes[n] = p.wait(timeout=max(0.1, timeout - (time.monotonic() - t0)))
            except subprocess.TimeoutExpired:
                with self._lock:
                    seen = len(self.lines.get(n, []))
                p.send_signal(signal.SIGUSR1)  # the node's Python stacks (faulthandler, see node_main)
                try:
                    p.wait(timeout=2.0)
                except subprocess.TimeoutExpired:
                    p.kill()
                    p.wait()
                codes[n] = -9
                self._threads[n].join(timeout=2.0)  # it has read the rest of the node's output
                with self._lock:
                    dump = self.lines.get(n, [])[seen:]
                self.stuck[n] = "\n".join(dump[-200:])
                tail = " | ".join(self.lines.get(n, [])[max(0, seen - 5) : seen])
                self.log(
                    f"[{n}] did not exit within {timeout} s of SIGINT: killed (last lines: {tail}); its stacks "
                    f"when killed: {len(dump)} lines, in Graph.stuck"
                )
        for t in self._threads.values():
            t.join(timeout=2.0)
        return codes


def bag_graph(calib: object, urdf: str, use_sim_time: bool = False, background: str = "") -> list[NodeSpec]:
    """The four nodes set up for a bag with the camera contract and a calibration.yaml: camera_ingest passes
    the bag's camera topics through (the player publishes them under ``/input/...``), robot_twin and
    camera_ingest take the robot base and camera poses from the calibration; mesh_recovery the empty cell's
    ``background`` (a background.npz, e.g. the bag's own: ``rgbd-ssm background``)."""
    return [
        NodeSpec(
            "camera_ingest",
            {
                "source": "topics",
                "input_color_topic": "/input/color/image_raw",
                "input_color_info_topic": "/input/color/camera_info",
                "input_depth_topic": "/input/depth/image_raw",
                "camera_position": list(calib.camera_position),  # type: ignore[attr-defined]
                "camera_orientation": list(calib.camera_orientation),  # type: ignore[attr-defined]
            },
        ),
        NodeSpec(
            "robot_twin",
            {
                "urdf_path": urdf,
                "base_position": list(calib.robot_base_position),  # type: ignore[attr-defined]
                "base_orientation": list(calib.robot_base_orientation),  # type: ignore[attr-defined]
            },
        ),
        NodeSpec("mesh_recovery", {"background_path": background} if background else {}),
        NodeSpec("separation_monitor"),
    ]


#: the optional Foxglove bridge (``rgbd-ssm run --foxglove``): not one of NODES, the graph runs without it
FOXGLOVE_BRIDGE = "foxglove_bridge"


def foxglove_spec(port: int | None = None) -> NodeSpec:
    """The Foxglove bridge (``nodes/foxglove_bridge_node.py``, parameters ``config/foxglove_bridge.yaml``), on
    ``port`` (default: the YAML's, 8765), as its console script or ``python -m`` its module."""
    return NodeSpec(
        FOXGLOVE_BRIDGE, {} if port is None else {"port": int(port)}, module="rgbd_human_ssm.nodes.foxglove_bridge_node"
    )


#: how the player renames the bag's camera contract for camera_ingest's ``topics`` source
PLAYER_REMAP = {
    "/camera/color/image_raw": "/input/color/image_raw",
    "/camera/color/camera_info": "/input/color/camera_info",
    "/camera/aligned_depth_to_color/image_raw": "/input/depth/image_raw",
}
