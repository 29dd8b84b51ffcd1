# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""``rgbd-ssm play``: publish a bag's messages with their original timing (the pip-world ``ros2 bag play``).

Messages go out as the stored CDR bytes (no decode), with the QoS the bag recorded as offered (reliable,
volatile, keep last 10 when none is stored). Timing follows the bag's receive times divided by ``rate``;
``/clock`` (rosgraph_msgs/Clock) carries the bag time at ``clock_hz`` so nodes with ``use_sim_time`` run
on the bag's clock. A loop restarts at the start offset; the bag time then jumps back, as with ros2 bag.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from .bag_io import BagError, bag_info, message_class, qos_from_profile, read_bag


@dataclass
class PlayStats:
    """What a play published: per topic counts, loops done, and the wall time taken."""

    published: dict[str, int] = field(default_factory=dict)
    loops: int = 0
    wall_s: float = 0.0
    max_lateness_s: float = 0.0


def play_bag(
    bag: str | Path,
    *,
    rate: float = 1.0,
    loop: bool = False,
    start_offset: float = 0.0,
    topics: Sequence[str] | None = None,
    clock_hz: float = 100.0,
    delay: float = 0.5,
    max_loops: int | None = None,
    context: object | None = None,
    should_stop: object = None,
    remap: dict[str, str] | None = None,
) -> PlayStats:
    """Play ``bag`` once (or in a loop). Blocking; returns what was published.

    Args:
        rate: playback speed factor (2.0 = twice as fast).
        start_offset: seconds into the bag to start at.
        topics: only these topics (default all).
        clock_hz: /clock publishing rate (0: no /clock).
        delay: seconds to wait after creating the publishers (discovery) before the first message.
        max_loops: stop after this many passes when looping (None: until interrupted).
        context: an rclpy Context already initialised (default: the global one, initialised here).
        should_stop: a callable returning True to stop early.
        remap: publish a topic under another name (bag topic -> name).
    """
    import rclpy
    from rosgraph_msgs.msg import Clock

    if rate <= 0:
        raise BagError(f"rate must be > 0, got {rate}")
    info = bag_info(bag)
    selected = [t for t in info.topics if topics is None or t in topics]
    missing = sorted(set(topics or ()) - set(info.topics))
    if missing:
        raise BagError(f"{bag}: no topic {missing} in the bag (it has {sorted(info.topics)})")
    own_context = context is None and not rclpy.ok()
    if own_context:
        rclpy.init()
    node = rclpy.create_node("rgbd_ssm_player", context=context) if context else rclpy.create_node("rgbd_ssm_player")
    stats = PlayStats(published=dict.fromkeys(selected, 0))
    try:
        pubs = {
            t: node.create_publisher(
                message_class(info.topics[t]), (remap or {}).get(t, t), qos_from_profile(info.qos[t])
            )
            for t in selected
        }
        clock_pub = node.create_publisher(Clock, "/clock", 10) if clock_hz > 0 else None
        time.sleep(max(0.0, delay))
        start_ns = info.start_ns + int(start_offset * 1e9)
        wall0 = time.monotonic()
        passes = 0
        while True:
            t_wall0 = time.monotonic()
            next_clock = t_wall0
            for msg in read_bag(bag, selected, start_ns=start_ns):
                due = t_wall0 + (msg.t_ns - start_ns) * 1e-9 / rate
                while True:
                    now = time.monotonic()
                    if clock_pub is not None and now >= next_clock:
                        bag_t = start_ns + int((now - t_wall0) * rate * 1e9)
                        c = Clock()
                        c.clock.sec, c.clock.nanosec = divmod(min(bag_t, msg.t_ns), 1_000_000_000)
                        clock_pub.publish(c)
                        next_clock += 1.0 / clock_hz
                    if now >= due:
                        break
                    if callable(should_stop) and should_stop():
                        return stats
                    wake = min(due, next_clock) if clock_pub is not None else due
                    time.sleep(max(0.0, min(wake - now, 0.01)))
                stats.max_lateness_s = max(stats.max_lateness_s, time.monotonic() - due)
                pubs[msg.topic].publish(msg.data)
                stats.published[msg.topic] += 1
            passes += 1
            stats.loops = passes
            if not loop or (max_loops is not None and passes >= max_loops):
                break
        stats.wall_s = time.monotonic() - wall0
        time.sleep(0.2)  # let the last messages leave before the publishers go
        return stats
    finally:
        node.destroy_node()
        if own_context:
            rclpy.try_shutdown()
