# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""``ros.node_main.run_node``: a stop requested while a callback runs exits 0; a real error still fails.

Each case runs in a fresh interpreter (``run_node`` owns rclpy's default context), so this is the graph tier."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap

import pytest

pytestmark = pytest.mark.graph

NODE = """
import rclpy
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from std_msgs.msg import Float64
from rgbd_human_ssm.ros.node_main import run_node

class Probe(Node):
    def __init__(self):
        super().__init__("probe")
        self.pub = self.create_publisher(Float64, "probe", 10)
        self.create_timer(0.01, self.tick)

    def tick(self):
        {tick}

raise SystemExit(run_node(Probe, "probe"))
"""


def _run(tick: str) -> subprocess.CompletedProcess[str]:
    code = textwrap.dedent(NODE).replace("{tick}", tick)
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)


def test_a_publish_after_the_context_shut_down_is_a_clean_stop():
    # what SIGINT does to a node whose callback is running: the signal handler shuts the context down, and the
    # callback's publish fails with "publisher's context is invalid"
    p = _run("rclpy.shutdown(); self.pub.publish(Float64(data=1.0))")
    assert p.returncode == 0, p.stderr
    assert "context is invalid" not in p.stderr


def test_an_rcl_error_with_the_context_up_still_fails_the_node():
    p = _run('raise _rclpy.RCLError("a real failure")')
    assert p.returncode != 0
    assert "a real failure" in p.stderr


SLOW = """
import sys
import rclpy
from rclpy.node import Node
from std_msgs.msg import Float64
from rgbd_human_ssm.ros.node_main import run_node

class Slow(Node):
    def __init__(self):
        super().__init__("slow")
        self.pub = self.create_publisher(Float64, "slow", 10)
        {timer}

    def tick(self):
        print("in callback", file=sys.stderr, flush=True)
        sys.stdin.readline()  # runs until the test, having sent the signal, says go
        self.pub.publish(Float64(data=1.0))
        print("published", file=sys.stderr, flush=True)

raise SystemExit(run_node(Slow, "slow"))
"""


def _stop_when(line: str, sig: signal.Signals, timer: str = "self.create_timer(0.05, self.tick)") -> tuple[int, str]:
    """Start the slow probe, send ``sig`` once it has written ``line`` to stderr, then let its callback go on (a
    line on its stdin); its exit code and stderr."""
    code = textwrap.dedent(SLOW).replace("{timer}", timer)
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    proc = subprocess.Popen(
        [sys.executable, "-c", code], stdin=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env
    )
    seen = []
    try:
        assert proc.stderr is not None
        for text in proc.stderr:
            seen.append(text)
            if line in text:
                proc.send_signal(sig)
                break
        _, rest = proc.communicate(input="go\n", timeout=30)
    except subprocess.TimeoutExpired:
        proc.kill()
        _, rest = proc.communicate()
        pytest.fail(f"did not exit within 30 s of {sig.name}:\n{''.join(seen)}{rest}")
    return proc.returncode, "".join(seen) + rest


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=lambda s: s.name)
def test_a_stop_signal_lets_the_running_callback_finish_then_exits_0(sig):
    # rclpy's own handler shut the context down under this callback: its publish failed ("stopped while a
    # callback ran"), or the process crashed; the stop now waits for the callback
    code, err = _stop_when("in callback", sig)
    assert code == 0, err
    assert err.count("in callback") == 1 and "published" in err, err
    assert "stopped while a callback ran" not in err and "Traceback" not in err, err


def test_an_idle_node_stops_on_sigint():
    # no timer and no input: rcl_wait never returns by itself, and the stop still comes (it wakes the executor)
    code, err = _stop_when("[slow] idle", signal.SIGINT, timer='self.get_logger().info("[slow] idle")')
    assert code == 0, err
