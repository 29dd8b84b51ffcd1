# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""ros/take.py: the waiting messages taken in one callback (rclpy's private handle, pinned here: a change in
rclpy fails this test rather than robot_twin or the recorder at run time)."""

from __future__ import annotations

import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile
from rclpy.serialization import deserialize_message
from std_msgs.msg import String

from rgbd_human_ssm.ros.take import take_waiting

from conftest import spin_until

pytestmark = pytest.mark.node


@pytest.mark.parametrize("raw", [False, True], ids=["decoded", "raw"])
def test_the_waiting_messages_are_taken_in_order_with_their_info_up_to_the_limit(rclpy_context, raw):
    node = rclpy.create_node("take_test", context=rclpy_context)
    peer = rclpy.create_node("take_test_peer", context=rclpy_context)
    got: list[tuple[str, str, int]] = []  # (how, text, publication sequence number)

    def text(m) -> str:
        return deserialize_message(m, String).data if raw else m.data

    def callback(msg, info) -> None:
        got.append(("callback", text(msg), info["publication_sequence_number"]))
        for m, i in take_waiting(sub, 2):
            got.append(("taken", text(m), i["publication_sequence_number"]))

    sub = node.create_subscription(String, "take_test", callback, QoSProfile(depth=10), raw=raw)
    # a witness spun on its own: once it has all five, they wait in the node's queue too (the node is not
    # spun until then)
    seen: list[String] = []
    peer.create_subscription(String, "take_test", seen.append, QoSProfile(depth=10))
    pub = peer.create_publisher(String, "take_test", QoSProfile(depth=10))
    ex, wex = SingleThreadedExecutor(context=rclpy_context), SingleThreadedExecutor(context=rclpy_context)
    ex.add_node(node)
    wex.add_node(peer)
    try:
        assert spin_until(wex, lambda: pub.get_subscription_count() == 2)
        for k in range(5):
            pub.publish(String(data=f"m{k}"))
        assert spin_until(wex, lambda: len(seen) == 5)
        assert spin_until(ex, lambda: len(got) == 5)
    finally:
        ex.shutdown()
        wex.shutdown()
        node.destroy_node()
        peer.destroy_node()
    assert [g[1] for g in got] == [f"m{k}" for k in range(5)]
    seqs = [g[2] for g in got]
    assert seqs == list(range(seqs[0], seqs[0] + 5))  # the info of each, not of the callback's message
    # two taken in each callback (the limit), the fifth by its own callback's take
    assert [g[0] for g in got] == ["callback", "taken", "taken", "callback", "taken"]
