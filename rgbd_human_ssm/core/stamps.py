# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""The one rule for input stamps that every node applies: newer, out of order, or a clock reset."""

from __future__ import annotations

from typing import Literal

__all__ = ["stamp_step"]


def stamp_step(last_ns: int | None, stamp_ns: int, reset_ns: int) -> Literal["new", "old", "reset"]:
    """Classify ``stamp_ns`` against the last accepted stamp (ns).

    ``reset``: more than ``reset_ns`` before it (a bag loop, a restarted driver or simulation): the caller
    logs it and starts its stamp history over; ``reset_ns`` <= 0 never resets. ``old``: not after it (out of
    order or a repeat): dropped. ``new``: after it, or nothing accepted yet.
    """
    if last_ns is None:
        return "new"
    if reset_ns > 0 and last_ns - stamp_ns > reset_ns:
        return "reset"
    return "new" if stamp_ns > last_ns else "old"
