# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""``rgbd-ssm record``: subscribe and write a bag (the pip-world ``ros2 bag record``).

Each topic is subscribed raw (CDR bytes, no decode) with the QoS its publishers offer (best effort if any
of them is, transient local if all are) and a deep keep-last history, and the bytes go to a writer thread
through an unbounded queue, so a slow disk delays writing but never drops a message in the callback.
Messages are stamped with their receive time on the node clock (bag time), as ros2 bag record does.
``received`` counts what the subscriptions delivered, ``writer.counts`` what was written, ``peak_pending``
the longest the writer queue got.
"""

from __future__ import annotations

import queue
import threading
import time
from collections.abc import Callable, Sequence
from pathlib import Path

from ..ros.take import take_waiting
from .bag_io import BagWriter


class BagRecorder:
    """Records ``topics`` (or every topic seen, when ``topics`` is None) into a new bag directory."""

    def __init__(
        self,
        path: str | Path,
        topics: Sequence[str] | None = None,
        storage: str = "mcap",
        context: object | None = None,
        depth: int = 1000,
        discovery_period: float = 0.5,
        compress: bool = False,
        on_message: Callable[[str, int, bytes], None] | None = None,
    ) -> None:
        """``compress``: zstd per message (as the generated bags); ``on_message(topic, receive time ns on the
        node clock, bytes)`` is called in the subscription callback after the message is queued."""
        import rclpy

        self.writer = BagWriter(path, storage, compress=compress)
        self.on_message = on_message
        self.peak_pending = 0
        self.topics = list(topics) if topics is not None else None
        self.node = (
            rclpy.create_node("rgbd_ssm_recorder", context=context)
            if context
            else rclpy.create_node("rgbd_ssm_recorder")
        )
        self.depth = depth
        self.received: dict[str, int] = {}
        self._subs: dict[str, object] = {}
        self._queue: queue.Queue[tuple[str, int, bytes] | None] = queue.Queue()
        self._thread = threading.Thread(target=self._write_loop, name="bag-writer", daemon=True)
        self._thread.start()
        self.node.create_timer(discovery_period, self._discover)
        self._discover()

    def _qos_for(self, topic: str) -> object:
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

        infos = self.node.get_publishers_info_by_topic(topic)
        best_effort = any(i.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT for i in infos)
        latched = bool(infos) and all(i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for i in infos)
        return QoSProfile(
            depth=self.depth,
            reliability=ReliabilityPolicy.BEST_EFFORT if best_effort else ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
        )

    def _discover(self) -> None:
        from .bag_io import message_class

        for topic, types in self.node.get_topic_names_and_types():
            if topic in self._subs or (self.topics is not None and topic not in self.topics):
                continue
            if self.topics is None and topic in ("/rosout", "/parameter_events"):
                continue
            if not self.node.get_publishers_info_by_topic(topic):
                continue
            msgtype = types[0]
            qos = self._qos_for(topic)
            self.writer.add_topic(topic, msgtype, qos)
            self.received[topic] = 0

            def callback(data: bytes, topic: str = topic) -> None:
                self._take(topic, data)
                # rclpy's executor hands a subscription one message per wait of the whole node: at 1 kHz on a
                # busy machine that falls behind until the keep-last history overwrites messages (measured:
                # 3,109 of 30,000 joint states lost in 30 s at depth 1,000; 20-37 k of 60 k in the 1 kHz soak
                # at depth 10,000, ros/take.py). So the messages already waiting are taken here.
                for waiting, _ in take_waiting(self._subs[topic], self.depth):
                    self._take(topic, waiting)

            self._subs[topic] = self.node.create_subscription(message_class(msgtype), topic, callback, qos, raw=True)

    def _take(self, topic: str, data: bytes) -> None:
        self.received[topic] += 1
        t_ns = self.node.get_clock().now().nanoseconds
        self._queue.put((topic, t_ns, data))
        self.peak_pending = max(self.peak_pending, self._queue.qsize())
        if self.on_message is not None:
            self.on_message(topic, t_ns, data)

    def _write_loop(self) -> None:
        while True:
            item = self._queue.get()
            if item is None:
                return
            topic, t_ns, data = item
            self.writer.write(topic, t_ns, data)

    @property
    def pending(self) -> int:
        return self._queue.qsize()

    def close(self) -> dict[str, int]:
        """Stop, write what is queued, close the bag; return the per-topic counts written."""
        self._queue.put(None)
        self._thread.join()
        self.writer.close()
        self.node.destroy_node()
        return dict(self.writer.counts)


def record(
    path: str | Path,
    topics: Sequence[str] | None,
    duration: float | None = None,
    storage: str = "mcap",
    progress: bool = True,
) -> dict[str, int]:
    """Record until ``duration`` s pass or Ctrl-C; return the per-topic counts written."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    rclpy.init()
    rec = BagRecorder(path, topics, storage)
    ex = SingleThreadedExecutor()
    ex.add_node(rec.node)
    t0 = time.monotonic()
    last = t0
    try:
        while duration is None or time.monotonic() - t0 < duration:
            ex.spin_once(timeout_sec=0.05)
            if progress and time.monotonic() - last >= 1.0:
                last = time.monotonic()
                total = sum(rec.received.values())
                print(
                    f"  {last - t0:6.1f} s  {total} messages on {len(rec.received)} topics, "
                    f"{rec.pending} waiting to be written",
                    flush=True,
                )
    except KeyboardInterrupt:
        pass
    finally:
        counts = rec.close()
        ex.shutdown()
        rclpy.try_shutdown()
    return counts


class BackgroundSpin:
    """Spins ``executor`` in a daemon thread (the tools' recorder and probes) until :meth:`stop`."""

    def __init__(self, executor: object, period_s: float = 0.02) -> None:
        self._stop = threading.Event()

        def spin() -> None:
            while not self._stop.is_set():
                executor.spin_once(timeout_sec=period_s)  # type: ignore[attr-defined]

        self._thread = threading.Thread(target=spin, name="spin", daemon=True)

    def start(self) -> BackgroundSpin:
        self._thread.start()
        return self

    def stop(self, timeout: float = 5.0) -> None:
        self._stop.set()
        self._thread.join(timeout=timeout)
