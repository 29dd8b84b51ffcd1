# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Messages a subscription never took, from the gaps in the publisher's sequence numbers.

A keep-last-N subscription whose node is busy loses the older messages in its queue without a trace (and a
best-effort one loses what the network drops). The rmw's ``MessageInfo`` of each taken message carries the
publisher's ``publication_sequence_number`` (Fast DDS and Cyclone DDS fill it in; 0 or absent where the rmw
does not): a jump of k + 1 means k messages were never taken. Subscription callbacks with two parameters get
that info from rclpy (``def cb(msg, info)``).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

__all__ = ["SequenceGaps"]


class SequenceGaps:
    """Counts the messages of one topic a subscription never took.

    Assumes one publisher on the topic (the graph has one per topic). A sequence number not after the last
    one is a new publisher (a restarted driver, a bag loop's player): counted in ``restarts`` and followed
    from there, without counting a gap. With several publishers at once the numbers interleave and the count
    means nothing: the node reports it as unknown then (``count_publishers``).

    Attributes:
        missed: messages never taken, over the node's life.
        taken: messages taken (with a sequence number).
        restarts: times the sequence started over.
        supported: False until a message with a sequence number arrives (an rmw without them).
    """

    def __init__(self) -> None:
        self.missed = 0
        self.taken = 0
        self.restarts = 0
        self.supported = False
        self._last: int | None = None

    def update(self, info: Mapping[str, Any] | None) -> int:
        """Record one taken message's info (a dict as rclpy gives it); returns the messages missed just
        before it (0 when unknown)."""
        seq = info.get("publication_sequence_number") if info is not None else None
        if not isinstance(seq, int) or seq <= 0:  # the rmw does not give one
            return 0
        self.supported = True
        self.taken += 1
        last, self._last = self._last, seq
        if last is None:
            return 0
        if seq <= last:
            self.restarts += 1
            return 0
        gap = seq - last - 1
        self.missed += gap
        return gap

    def diagnostics(self, prefix: str, publishers: int) -> dict[str, str]:
        """``{prefix}_missed`` (or "unknown" with several publishers or no sequence numbers) and
        ``{prefix}_taken``, for a /diagnostics status."""
        known = self.supported and publishers <= 1
        return {f"{prefix}_missed": str(self.missed) if known else "unknown", f"{prefix}_taken": str(self.taken)}
