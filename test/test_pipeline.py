# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""core/pipeline.py: two stages on two threads, newest frame only, order kept, failures contained."""

from __future__ import annotations

import threading
from collections.abc import Callable

import pytest

from rgbd_human_ssm.core.pipeline import LatestFramePipeline

pytestmark = pytest.mark.unit


#: notified by every append of a :class:`Watched` list (the pipeline's threads append, the test waits)
_CHANGED = threading.Condition()


class Watched(list):
    """A list whose appends wake :func:`_wait` (the stages append from the pipeline's threads)."""

    def append(self, item: object) -> None:
        with _CHANGED:
            super().append(item)
            _CHANGED.notify_all()


def _wait(cond: Callable[[], bool], timeout: float = 10.0) -> bool:
    """Wait until ``cond()`` holds, woken by each append to a Watched list (no polling), at most ``timeout``."""
    with _CHANGED:
        return _CHANGED.wait_for(cond, timeout)


def test_every_frame_goes_through_both_stages_in_order_when_the_stages_keep_up() -> None:
    out: list[tuple[int, int]] = Watched()
    errors: list[object] = Watched()
    p = LatestFramePipeline(lambda f: f * 10, lambda f, r: out.append((f, r)), lambda *e: errors.append(e))
    try:
        for i in range(20):
            p.submit(i)
            assert _wait(lambda i=i: len(out) == i + 1)  # one at a time: nothing is replaced
    finally:
        p.close()
    assert out == [(i, 10 * i) for i in range(20)]
    assert p.replaced == {1: 0, 2: 0} and not errors


def test_the_network_of_the_next_frame_overlaps_the_fit_of_this_one() -> None:
    """Stage 1 of frame 1 runs while stage 2 of frame 0 is still running (the point of the pipeline)."""
    in_fit = threading.Event()
    overlapped = threading.Event()
    release = threading.Event()
    done: list[int] = Watched()

    def stage1(f: int) -> int:
        if f == 1 and in_fit.is_set():
            overlapped.set()
        return f

    def stage2(f: int, r: int) -> None:
        if f == 0:
            in_fit.set()
            release.wait(10.0)
        done.append(f)

    p = LatestFramePipeline(stage1, stage2, lambda *e: None)
    try:
        p.submit(0)
        assert in_fit.wait(10.0)
        p.submit(1)
        assert overlapped.wait(10.0), "stage 1 did not run while stage 2 was busy"
        release.set()
        assert _wait(lambda: done == [0, 1])
    finally:
        release.set()
        p.close()


def test_a_busy_stage_keeps_only_the_newest_frame_and_counts_the_others() -> None:
    release = threading.Event()
    started = threading.Event()
    out: list[int] = Watched()

    def stage1(f: int) -> int:
        if f == 0:
            started.set()
            release.wait(10.0)
        return f

    p = LatestFramePipeline(stage1, lambda f, r: out.append(f), lambda *e: None)
    try:
        p.submit(0)
        assert started.wait(10.0)
        for f in (1, 2, 3):  # stage 1 busy with 0: 1 and 2 are replaced by 3 in its mailbox
            p.submit(f)
        release.set()
        assert _wait(lambda: out == [0, 3])
    finally:
        release.set()
        p.close()
    assert p.replaced[1] == 2


def test_stage_one_waits_for_stage_two_to_take_its_result_before_the_next_frame() -> None:
    """Backpressure: while stage 2 is busy and stage 1's last result waits for it, stage 1 runs no other
    frame (CPU spent on a frame stage 2 would not take); the newest frame goes next once stage 2 takes it."""
    release = threading.Event()
    in_fit = threading.Event()
    ran_more = threading.Event()  # stage 1 took a third frame
    ran: list[int] = Watched()
    out: list[int] = Watched()

    def stage1(f: int) -> int:
        ran.append(f)
        if len(ran) > 2:
            ran_more.set()
        return f

    def stage2(f: int, r: int) -> None:
        if f == 0:
            in_fit.set()
            release.wait(10.0)
        out.append(f)

    p = LatestFramePipeline(stage1, stage2, lambda *e: None)
    try:
        p.submit(0)
        assert in_fit.wait(10.0)
        p.submit(1)
        assert _wait(lambda: ran == [0, 1])  # overlapping stage 2 of frame 0
        for f in (2, 3, 4):
            p.submit(f)
        assert not ran_more.wait(0.1)  # stage 1 must not take 2, 3 or 4 while 1's result waits
        assert ran == [0, 1]
        release.set()
        assert _wait(lambda: out == [0, 1, 4])
    finally:
        release.set()
        p.close()
    assert ran == [0, 1, 4] and p.replaced == {1: 2, 2: 0}


def test_a_failing_stage_drops_its_frame_reports_it_and_goes_on() -> None:
    errors: list[tuple[int, int, str]] = Watched()
    out: list[int] = Watched()

    def stage1(f: int) -> int:
        if f == 1:
            raise ValueError("bad frame")
        return f

    def stage2(f: int, r: int) -> None:
        if f == 2:
            raise RuntimeError("fit failed")
        out.append(f)

    p = LatestFramePipeline(stage1, stage2, lambda st, f, exc: errors.append((st, f, str(exc))))
    try:
        for f in range(4):
            p.submit(f)
            assert _wait(lambda f=f: len(out) + len(errors) == f + 1)
    finally:
        p.close()
    assert out == [0, 3]
    assert errors == [(1, 1, "bad frame"), (2, 2, "fit failed")]


def test_close_stops_both_threads() -> None:
    p = LatestFramePipeline(lambda f: f, lambda f, r: None, lambda *e: None, name="closing")
    p.close()
    assert not any(t.name.startswith("closing") and t.is_alive() for t in threading.enumerate())
