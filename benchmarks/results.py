# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Benchmark results as files: each benchmark writes its figures with the machine, the date and the commit
(``write_results``); ``readme_tables.py`` renders README tables from those files, never from memory."""

from __future__ import annotations

import datetime
import json
import os
import platform
import subprocess
from pathlib import Path
from typing import Any

RESULTS_DIR = Path(__file__).resolve().parent / "results"


def provenance() -> dict[str, Any]:
    """Where and when a figure was measured: machine, OS, Python, CPU count, memory, UTC date, git commit."""
    repo = Path(__file__).resolve().parents[1]

    def git(*args: str) -> str:
        try:
            return subprocess.run(["git", *args], cwd=repo, capture_output=True, text=True, check=True).stdout.strip()
        except (OSError, subprocess.CalledProcessError):
            return ""

    mem_gib = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 2**30 if hasattr(os, "sysconf") else 0.0
    return {
        "machine": platform.machine(),
        "platform": platform.platform(),
        "python": platform.python_version(),
        "cpus": os.cpu_count(),
        "memory_gib": round(mem_gib, 1),
        "date_utc": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "commit": git("rev-parse", "HEAD"),
        # (the results files themselves do not make the code dirty: a run writes one while the next runs)
        "dirty": bool(git("status", "--porcelain", "--untracked-files=no", "--", ".", ":!benchmarks/results")),
    }


def write_results(name: str, results: Any, out: str | Path | None = None) -> Path:
    """Write ``{"benchmark": name, "provenance": ..., "results": results}`` as JSON (default:
    ``benchmarks/results/<name>.json``); returns the path."""
    path = Path(out) if out else RESULTS_DIR / f"{name}.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    doc = {"benchmark": name, "provenance": provenance(), "results": results}
    path.write_text(json.dumps(doc, indent=1, allow_nan=True) + "\n")
    return path
