# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Shared fixtures. DDS stays on this machine: every test process uses LOCALHOST discovery and its own
ROS_DOMAIN_ID (set before rclpy is imported anywhere)."""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Iterator
from pathlib import Path

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("ROS_DOMAIN_ID", str(1 + os.getpid() % 100))
# the package's Fast DDS profile (shared memory for camera images, UDP on loopback), as the tools use it
os.environ.setdefault(
    "FASTRTPS_DEFAULT_PROFILES_FILE", str(Path(__file__).resolve().parents[1] / "config" / "fastdds.xml")
)

import pytest

REPO = Path(__file__).resolve().parents[1]
URDF_DIR = REPO / "urdf"

#: the test tiers (pyproject.toml's markers): each test has exactly one
TIERS = ("unit", "node", "graph")


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Refuse to run a test that is not in exactly one tier: a new test says what it needs."""
    wrong = [
        f"{item.nodeid} ({', '.join(t) or 'none'})"
        for item in items
        if len(t := [m.name for m in item.iter_markers() if m.name in TIERS]) != 1
    ]
    if wrong:
        raise pytest.UsageError(
            "every test needs exactly one tier marker ("
            + ", ".join(f"pytest.mark.{t}" for t in TIERS)
            + "): "
            + "; ".join(wrong)
        )


@pytest.fixture(scope="module")
def rclpy_context() -> Iterator[object]:
    """An initialised rclpy context for the module's in-process node tests."""
    import rclpy
    from rclpy.context import Context

    ctx = Context()
    rclpy.init(context=ctx)
    yield ctx
    rclpy.shutdown(context=ctx)


def spin_until(executor: object, predicate: Callable[[], bool], timeout: float = 5.0) -> bool:
    """Spin ``executor`` until ``predicate()`` holds or ``timeout`` seconds pass; return the predicate."""
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            return False
        executor.spin_once(timeout_sec=0.02)  # type: ignore[attr-defined]
    return True
