# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Environment for tools that start nodes: DDS on this machine only, in a domain of their own."""

from __future__ import annotations

import os
import random
from pathlib import Path


def fastdds_profile() -> str | None:
    """The package's Fast DDS profile (config/fastdds.xml: large shared-memory segments for camera images,
    UDP on loopback only), from the source tree or the installed share directory; None if not found."""
    here = Path(__file__).resolve().parents[2] / "config" / "fastdds.xml"
    if here.is_file():
        return str(here)
    try:
        from ament_index_python.packages import get_package_share_directory

        shared = Path(get_package_share_directory("rgbd_human_ssm")) / "config" / "fastdds.xml"
        return str(shared) if shared.is_file() else None
    except Exception:  # no ament index (a pip install without the share files)
        return None


def isolated_ros_env(domain_id: int | None = None) -> dict[str, str]:
    """Set (in ``os.environ``, before rclpy starts) and return the variables that keep DDS local.

    ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` keeps discovery on loopback; ``ROS_DOMAIN_ID`` is
    ``domain_id``, or a random domain in 1..100 so that two runs on one machine do not see each other.
    ``FASTRTPS_DEFAULT_PROFILES_FILE`` is the package's profile (:func:`fastdds_profile`) unless already set.
    """
    if domain_id is None:
        domain_id = random.SystemRandom().randint(1, 100)
    if not 0 <= domain_id <= 101:
        raise ValueError(f"ROS_DOMAIN_ID must be in 0..101, got {domain_id}")
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    os.environ["ROS_DOMAIN_ID"] = str(domain_id)
    out = {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "ROS_DOMAIN_ID": str(domain_id)}
    profile = os.environ.get("FASTRTPS_DEFAULT_PROFILES_FILE") or fastdds_profile()
    if profile:  # a profile the user set is kept
        os.environ["FASTRTPS_DEFAULT_PROFILES_FILE"] = profile
        out["FASTRTPS_DEFAULT_PROFILES_FILE"] = profile
    return out
