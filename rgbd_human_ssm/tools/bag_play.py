# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""``rgbd-ssm play``: publish a bag's messages with their original timing (the pip-world ``ros2 bag play``).

Messages go out as the stored CDR bytes (no decode), with the QoS the bag recorded as offered (reliable,
volatile, keep last 10 when none is stored). Timing follows the bag's receive times divided by ``rate``;
``/clock`` (rosgraph_msgs/Clock) carries the bag time at ``clock_hz`` so nodes with ``use_sim_time`` run
on the bag's clock. A loop restarts at the start offset; the bag time then jumps back, as with ros2 bag.
With ``restamp`` a loop instead goes on in time: each pass is shifted by the bag's length (plus one period of
its densest topic), in the schedule, in ``/clock`` and in every message's leading ``std_msgs/Header`` stamp
(patched in the CDR bytes), so stamps keep increasing; a consumer sees one long recording, not a clock jump.
"""

from __future__ import annotations

import struct
import time
from collections.abc import Callable, Sequence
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
    restamp: bool = False,
    max_duration: float | None = None,
    on_publish: Callable[[str, int, bytes], None] | None = None,
    wait_for_subscribers: dict[str, int] | None = None,
    wait_timeout: float = 30.0,
    preload: bool = False,
    history_depth: int | None = None,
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
        restamp: when looping, shift pass k by k times the loop period (the bag's length from the start
            offset plus the mean period of its densest topic) in time and in each message's header stamp
            (messages whose type starts with a ``std_msgs/Header``; others go out as stored).
        max_duration: stop (cleanly, with the stats) before the first message due later than this many
            seconds after the start (None: no limit).
        on_publish: called after each publish with (bag topic, bag time ns as played, the bytes sent).
        wait_for_subscribers: before ``delay``, wait until each of these bag topics' publishers has matched at
            least this many subscriptions (at most ``wait_timeout`` s, then BagError), so that a reliable
            subscriber that must not miss the first message is there.
        preload: read the selected messages into memory once, before playing (for loops of a short bag:
            no decompression while playing and no re-opening of the bag at each pass, which stalls the
            schedule by ~25-80 ms and sends the messages due meanwhile in a burst; costs the bag's
            uncompressed size in memory).
        history_depth: the reliable publishers keep at least this many messages (default: the bag's depth,
            at least 10), so a burst of that many does not drop the oldest unsent or unacknowledged ones
            (best-effort topics keep theirs: they are never repaired).
    """
    import rclpy
    from rclpy.qos import ReliabilityPolicy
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
        pubs = {}
        for t in selected:
            qos = qos_from_profile(info.qos[t])
            if history_depth and qos.reliability == ReliabilityPolicy.RELIABLE:
                qos.depth = max(qos.depth, history_depth)
            pubs[t] = node.create_publisher(message_class(info.topics[t]), (remap or {}).get(t, t), qos)
        clock_pub = node.create_publisher(Clock, "/clock", 10) if clock_hz > 0 else None
        stamped = {t for t in selected if _leads_with_header(info.topics[t])} if restamp else set()
        if wait_for_subscribers:
            deadline = time.monotonic() + wait_timeout
            while any(pubs[t].get_subscription_count() < n for t, n in wait_for_subscribers.items() if t in pubs):
                if time.monotonic() > deadline or (callable(should_stop) and should_stop()):
                    counts = {t: pubs[t].get_subscription_count() for t in wait_for_subscribers if t in pubs}
                    raise BagError(f"subscribers {counts} after {wait_timeout} s, wanted {wait_for_subscribers}")
                time.sleep(0.05)
        time.sleep(max(0.0, delay))
        start_ns = info.start_ns + int(start_offset * 1e9)
        period_ns = loop_period_ns(info, selected, start_ns) if restamp else 0
        cached = list(read_bag(bag, selected, start_ns=start_ns)) if preload else None
        wall0 = time.monotonic()
        passes = 0
        while True:
            shift_ns = passes * period_ns  # 0 unless restamping
            t_wall0 = wall0 + shift_ns * 1e-9 / rate if restamp else time.monotonic()
            next_clock = max(t_wall0, time.monotonic())
            for msg in cached if cached is not None else read_bag(bag, selected, start_ns=start_ns):
                t_ns = msg.t_ns + shift_ns
                due = t_wall0 + (msg.t_ns - start_ns) * 1e-9 / rate
                if max_duration is not None and due - wall0 > max_duration:
                    loop = False  # the time is up: finish as after the last pass
                    break
                while True:
                    now = time.monotonic()
                    if clock_pub is not None and now >= next_clock:
                        bag_t = start_ns + shift_ns + int((now - t_wall0) * rate * 1e9)
                        c = Clock()
                        c.clock.sec, c.clock.nanosec = divmod(min(bag_t, t_ns), 1_000_000_000)
                        clock_pub.publish(c)
                        next_clock += 1.0 / clock_hz
                    if now >= due:
                        break
                    if callable(should_stop) and should_stop():
                        stats.wall_s = time.monotonic() - wall0
                        return stats
                    wake = min(due, next_clock) if clock_pub is not None else due
                    time.sleep(max(0.0, min(wake - now, 0.01)))
                stats.max_lateness_s = max(stats.max_lateness_s, time.monotonic() - due)
                data = _shift_header_stamp(msg.data, shift_ns) if shift_ns and msg.topic in stamped else msg.data
                pubs[msg.topic].publish(data)
                stats.published[msg.topic] += 1
                if on_publish is not None:
                    on_publish(msg.topic, t_ns, data)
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


def loop_period_ns(info: object, topics: Sequence[str], start_ns: int) -> int:
    """How far a restamped loop shifts each pass (ns): the bag's length from ``start_ns`` plus the mean period
    of its densest topic, so that topic goes on at its rate across the seam (a 1 kHz topic whose last message
    is at the bag's end continues 1 ms later)."""
    last_ns = info.end_ns - 1  # type: ignore[attr-defined]  # rosbags' end time is the last message's + 1 ns
    length = max(0, last_ns - start_ns)
    densest = max((info.counts.get(t, 0) for t in topics), default=0)  # type: ignore[attr-defined]
    full = max(1, last_ns - info.start_ns)  # type: ignore[attr-defined]
    gap = full // (densest - 1) if densest > 1 else 1_000_000
    return length + max(1, gap)


def _leads_with_header(msgtype: str) -> bool:
    """Whether a message type's first field is a ``std_msgs/Header`` (its stamp then opens the CDR payload)."""
    fields = list(message_class(msgtype).get_fields_and_field_types().items())
    return bool(fields) and fields[0] == ("header", "std_msgs/Header")


def _shift_header_stamp(data: bytes, shift_ns: int) -> bytes:
    """The CDR bytes of a message that starts with a ``std_msgs/Header``, its stamp moved by ``shift_ns``.

    The payload opens with the 4-byte encapsulation header (byte 1: 1 = little endian, 0 = big endian), then
    the stamp's int32 sec and uint32 nanosec at offsets 4 and 8 (4-aligned, no padding)."""
    fmt = "<iI" if data[1] & 1 else ">iI"
    sec, nsec = struct.unpack_from(fmt, data, 4)
    total = sec * 1_000_000_000 + nsec + shift_ns
    out = bytearray(data)
    struct.pack_into(fmt, out, 4, *divmod(total, 1_000_000_000))
    return bytes(out)
