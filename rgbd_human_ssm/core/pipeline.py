# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""A two-stage, newest-frame-only pipeline on two threads (ROS-free).

Stage 1 (the pose network) of frame n+1 runs while stage 2 (depth, fit, filters, publishing) of frame n
does: mediapipe releases the GIL while it infers, so on two cores the throughput is one frame per
``max(stage 1, stage 2)`` instead of per ``stage 1 + stage 2`` (measured: ``benchmarks/soak.py``). Each stage
has a one-slot mailbox: a frame that arrives while stage 1 is still busy replaces the one waiting there
(counted in :attr:`LatestFramePipeline.replaced`), so nothing queues. Stage 1 takes a new frame only once
stage 2 has taken its last result (backpressure): it never runs ahead on frames stage 2 would not take (CPU
spent for nothing), and a result waits for stage 2 at most one stage-2 time, so the latency is bounded by
the two stages. Frames leave stage 2 in the order they entered stage 1, each with its own stage-1 result;
stage 1 sees every frame it runs in order (the network's tracking follows its own outputs).
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Any, Generic, TypeVar

__all__ = ["LatestFramePipeline"]

F = TypeVar("F")


class _Mailbox(Generic[F]):
    """One slot: ``put`` replaces what is waiting (returns True if something was replaced); ``take`` waits."""

    def __init__(self) -> None:
        self._cv = threading.Condition()
        self._item: tuple[F] | None = None
        self._closed = False

    def put(self, item: F) -> bool:
        with self._cv:
            replaced = self._item is not None
            self._item = (item,)
            self._cv.notify()
            return replaced

    def wait_empty(self) -> bool:
        """Wait until the slot is empty; False once closed."""
        with self._cv:
            while self._item is not None and not self._closed:
                self._cv.wait()
            return not self._closed

    def take(self) -> tuple[F] | None:
        """The waiting item (in a 1-tuple), or None once closed."""
        with self._cv:
            while self._item is None and not self._closed:
                self._cv.wait()
            if self._closed:
                return None
            item, self._item = self._item, None
            self._cv.notify_all()  # (a producer waiting for the slot to empty)
            return item

    def close(self) -> None:
        with self._cv:
            self._closed = True
            self._cv.notify_all()


class LatestFramePipeline(Generic[F]):
    """``stage1(frame) -> r1`` on one thread, then ``stage2(frame, r1)`` on another (see the module docstring).

    ``on_error(stage, frame, exc)`` is called (on the stage's thread) when a stage raises; that frame goes no
    further and the pipeline goes on with the next. ``replaced``: frames dropped from a mailbox because a newer
    one came while the stage was busy, per stage (1 or 2; with the backpressure, stage 2's stays 0).
    """

    def __init__(
        self,
        stage1: Callable[[F], Any],
        stage2: Callable[[F, Any], None],
        on_error: Callable[[int, F, BaseException], None],
        name: str = "pipeline",
    ) -> None:
        self._stage1, self._stage2, self._on_error = stage1, stage2, on_error
        self._in: _Mailbox[F] = _Mailbox()
        self._mid: _Mailbox[tuple[F, Any]] = _Mailbox()
        self.replaced = {1: 0, 2: 0}
        self._lock = threading.Lock()
        self._threads = [
            threading.Thread(target=self._run1, name=f"{name}-stage1", daemon=True),
            threading.Thread(target=self._run2, name=f"{name}-stage2", daemon=True),
        ]
        for t in self._threads:
            t.start()

    def submit(self, frame: F) -> None:
        """Hand a frame to stage 1 (replacing one still waiting for it)."""
        if self._in.put(frame):
            with self._lock:
                self.replaced[1] += 1

    def _run1(self) -> None:
        while self._mid.wait_empty() and (item := self._in.take()) is not None:
            frame = item[0]
            try:
                r1 = self._stage1(frame)
            except Exception as exc:
                self._on_error(1, frame, exc)
                continue
            if self._mid.put((frame, r1)):
                with self._lock:
                    self.replaced[2] += 1

    def _run2(self) -> None:
        while (item := self._mid.take()) is not None:
            frame, r1 = item[0]
            try:
                self._stage2(frame, r1)
            except Exception as exc:
                self._on_error(2, frame, exc)

    def close(self, timeout: float = 5.0) -> None:
        """Stop both threads (a stage already running finishes its frame first, within ``timeout`` s)."""
        self._in.close()
        self._mid.close()
        for t in self._threads:
            t.join(timeout)
