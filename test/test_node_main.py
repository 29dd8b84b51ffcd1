# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""``ros.node_main.run_node``: a stop requested while a callback runs exits 0; a real error still fails.

Each case runs in a fresh interpreter (``run_node`` owns rclpy's default context), so this is the graph tier."""

from __future__ import annotations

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
