# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Where and when a figure was made: machine, OS, Python, CPU count, memory, UTC date, the package's version,
and the git commit of the source tree (when it runs from a clone; "" from an installed package)."""

from __future__ import annotations

import datetime
import os
import platform
import subprocess
import tempfile
from importlib import metadata
from pathlib import Path
from typing import Any

__all__ = ["portable", "provenance"]


def _git(repo: Path, *args: str) -> str:
    try:
        return subprocess.run(
            ["git", *args], cwd=repo, capture_output=True, text=True, check=True, timeout=10
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return ""


def provenance() -> dict[str, Any]:
    """The fields of the module docstring. ``dirty``: tracked files differ from the commit (results files
    under ``benchmarks/results`` do not count: a benchmark writes one while the next runs)."""
    repo = Path(__file__).resolve().parents[2]
    mem_gib = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 2**30 if hasattr(os, "sysconf") else 0.0
    try:
        version = metadata.version("rgbd_human_ssm")
    except metadata.PackageNotFoundError:
        version = "unknown"
    in_clone = (repo / ".git").exists()
    return {
        "machine": platform.machine(),
        "platform": platform.platform(),
        "python": platform.python_version(),
        "cpus": os.cpu_count(),
        "memory_gib": round(mem_gib, 1),
        "date_utc": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "version": version,
        "commit": _git(repo, "rev-parse", "HEAD") if in_clone else "",
        "dirty": bool(_git(repo, "status", "--porcelain", "--untracked-files=no", "--", ".", ":!benchmarks/results"))
        if in_clone
        else False,
    }


def portable(x: Any) -> Any:
    """``x`` (JSON-able) without this machine's paths: the repository's own become relative, a temporary
    folder's ``<tmp>/...``, the home folder's ``~/...`` (a results file is committed; topic names such as
    ``/joint_states`` are left alone)."""
    if isinstance(x, dict):
        return {portable(k): portable(v) for k, v in x.items()}
    if isinstance(x, list):
        return [portable(v) for v in x]
    if not isinstance(x, str):
        return x
    for prefix, repl in _PREFIXES:
        if len(prefix) > 1:  # (a home folder of "/" is no prefix)
            x = x.replace(prefix + "/", repl).replace(prefix, repl.rstrip("/") or ".")
    return x


_PREFIXES = [
    (str(Path(__file__).resolve().parents[2]), ""),
    (os.path.realpath(tempfile.gettempdir()), "<tmp>/"),
    (tempfile.gettempdir(), "<tmp>/"),
    (str(Path.home()), "~/"),
]
