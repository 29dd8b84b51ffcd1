# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Lint as part of the tests: ruff (flake8/isort equivalent), formatting, and ament-style copyright headers."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import REPO

PY_DIRS = ["rgbd_human_ssm", "test", "benchmarks", "launch"]


def _ruff() -> list[str]:
    exe = Path(sys.executable).parent / "ruff"
    if exe.is_file():
        return [str(exe)]
    found = shutil.which("ruff")
    if not found:
        pytest.fail("ruff is not installed (it is in requirements.txt)")
    return [found]


@pytest.mark.graph
def test_ruff_check():
    res = subprocess.run([*_ruff(), "check", "."], cwd=REPO, capture_output=True, text=True)
    assert res.returncode == 0, res.stdout + res.stderr


@pytest.mark.graph
def test_ruff_format():
    res = subprocess.run([*_ruff(), "format", "--check", "."], cwd=REPO, capture_output=True, text=True)
    assert res.returncode == 0, "run `ruff format .`:\n" + res.stdout + res.stderr


@pytest.mark.unit
def test_copyright_and_license_headers():
    files = [REPO / "setup.py"] + [p for d in PY_DIRS for p in (REPO / d).rglob("*.py")]
    assert len(files) > 10
    missing = []
    for path in files:
        head = path.read_text(encoding="utf-8").splitlines()[:3]
        if not (
            any(line.startswith("# Copyright") for line in head) and "# SPDX-License-Identifier: Apache-2.0" in head
        ):
            missing.append(str(path.relative_to(REPO)))
    assert not missing, f"files without the copyright/SPDX header: {missing}"
