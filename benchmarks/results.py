# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Benchmark results as files: each benchmark writes its figures with the machine, the date and the commit
(``write_results``); ``readme_tables.py`` renders README tables from those files, never from memory."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from rgbd_human_ssm.tools.provenance import provenance

RESULTS_DIR = Path(__file__).resolve().parent / "results"


def write_results(name: str, results: Any, out: str | Path | None = None) -> Path:
    """Write ``{"benchmark": name, "provenance": ..., "results": results}`` as JSON (default:
    ``benchmarks/results/<name>.json``); returns the path."""
    path = Path(out) if out else RESULTS_DIR / f"{name}.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    doc = {"benchmark": name, "provenance": provenance(), "results": results}
    path.write_text(json.dumps(doc, indent=1, allow_nan=True) + "\n")
    return path
