# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Take the messages already waiting in a subscription's queue, in one callback: the one place the package
uses rclpy's private subscription handle (``Subscription.handle.take_message``).

rclpy (Jazzy, 7.1) has no public way to take a message: its executors hand a callback one message per wait
of the whole node, and each wait costs a rebuild of the wait set in Python. Measured with the public way
(a plain callback per message, SingleThreadedExecutor), against taking the waiting ones here:

* robot_twin, in-process, 100 joint states queued: 505 us of CPU a message against 100 us (a node with a
  single subscription and an empty callback alone costs 155 us a message);
* the soak at 1 kHz joint states (``ssm_testkit/soak.py --minutes 1 --joint-rate 1000 --record-images none``,
  three runs each, alternated, on the shared 2-core machine at a load average of 7-14): the twin lost
  25,795 / 41,162 / 33,864 of 60,001 joint states in its keep-last-100 queue (taken here: 1,108 / 15,007 /
  2,453), joint state -> pose latency was 106 / 123 / 116 ms median (11 / 14 / 17), and the recorder,
  10,000 deep, lost 20,148 / 36,804 / 36,062 (0 / 1,267 / 0).

``rclpy.experimental.EventsExecutor`` dispatches without the Python wait set, but fails on a callback that
takes the message info (``SystemError: null argument to internal routine``), which the sequence-gap counts
(``ros/sequence.py``) need. So the private call stays, here only, and ``test/test_take.py`` pins its
behaviour: a change in rclpy fails that test, not a node at run time.
"""

from __future__ import annotations

from typing import Any


def take_waiting(sub: Any, limit: int) -> list[tuple[Any, dict[str, Any]]]:
    """Up to ``limit`` messages waiting in ``sub``'s queue, oldest first, each with its message info (the
    dict a two-argument callback gets: ``publication_sequence_number`` etc.); raw bytes for a raw
    subscription. Empty when none waits. Call it from ``sub``'s own callback (the executor's thread)."""
    out: list[tuple[Any, dict[str, Any]]] = []
    handle = sub.handle
    for _ in range(limit):
        with handle:
            taken = handle.take_message(sub.msg_type, sub.raw)
        if taken is None:
            break
        out.append((taken[0], taken[1]))
    return out
