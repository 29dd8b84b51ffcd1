# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""The repository root on ``sys.path``, for a benchmark run as ``python benchmarks/x.py``.

``ssm_testkit/`` (the test and benchmark support) is not installed with the package; a script's own folder
(``benchmarks/``) is on ``sys.path``, so a benchmark that needs ssm_testkit imports this module first::

    import repo_root  # noqa: F401  (the repository root on sys.path: ssm_testkit)

    from ssm_testkit import soak

(ruff's isort puts ``repo_root``, a third-party name to it, before the first-party ``ssm_testkit``.)
"""

from __future__ import annotations

import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))
