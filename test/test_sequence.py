# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""SequenceGaps: messages never taken, from publisher sequence numbers (the oracle: the numbers sent)."""

from __future__ import annotations

import pytest

from rgbd_human_ssm.ros.sequence import SequenceGaps

pytestmark = pytest.mark.unit


def info(seq):
    return {"source_timestamp": 1, "received_timestamp": 2, "publication_sequence_number": seq}


def test_gaps_are_the_numbers_skipped():
    g = SequenceGaps()
    taken = [1, 2, 5, 6, 10]
    assert [g.update(info(s)) for s in taken] == [0, 0, 2, 0, 3]
    assert (g.missed, g.taken, g.restarts, g.supported) == (5, 5, 0, True)
    assert g.diagnostics("frames", publishers=1) == {"frames_missed": "5", "frames_taken": "5"}


def test_a_new_publisher_restarts_the_count_without_a_gap():
    g = SequenceGaps()
    for s in (7, 8, 9):
        g.update(info(s))
    assert g.update(info(1)) == 0 and g.update(info(3)) == 1  # a restarted driver starts at 1
    assert (g.missed, g.restarts) == (1, 1)


def test_unknown_without_sequence_numbers_or_with_several_publishers():
    g = SequenceGaps()
    assert g.update(info(0)) == 0 and g.update({}) == 0 and g.update(None) == 0  # an rmw without them
    assert not g.supported and g.diagnostics("x", 1)["x_missed"] == "unknown"
    g.update(info(1))
    g.update(info(4))
    assert g.diagnostics("x", 1)["x_missed"] == "2"
    assert g.diagnostics("x", 2)["x_missed"] == "unknown"
