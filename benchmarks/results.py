# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Benchmark results as files: each benchmark writes its figures with the machine, the date and the commit
(``write_results``); ``readme_tables.py`` renders README tables from those files, never from memory."""

from __future__ import annotations

import argparse
import json
import shlex
import sys
from pathlib import Path
from typing import Any

from rgbd_human_ssm.tools.provenance import portable, provenance

RESULTS_DIR = Path(__file__).resolve().parent / "results"


def command() -> str:
    """The command line that is writing the results, relative to the repository (``python benchmarks/x.py ...``)."""
    script = Path(sys.argv[0]).resolve()
    try:
        script_s = str(script.relative_to(RESULTS_DIR.parents[1]))
    except ValueError:
        script_s = script.name
    return " ".join(["python", script_s, *(shlex.quote(a) for a in sys.argv[1:])])


def write_results(name: str, results: Any, out: str | Path | None = None) -> Path:
    """Write ``{"benchmark": name, "command": ..., "provenance": ..., "results": results}`` as JSON (default:
    ``benchmarks/results/<name>.json``); returns the path."""
    path = Path(out) if out else RESULTS_DIR / f"{name}.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    doc = portable({"benchmark": name, "command": command(), "provenance": provenance(), "results": results})
    path.write_text(json.dumps(doc, indent=1, allow_nan=True) + "\n")
    return path


def add_results_arguments(parser: argparse.ArgumentParser) -> None:
    """``--results NAME`` (write ``benchmarks/results/NAME.json``) and ``--results-out PATH`` (write it there
    instead): the two options every benchmark that feeds a README table takes."""
    parser.add_argument("--results", default="", metavar="NAME", help="write benchmarks/results/NAME.json")
    parser.add_argument("--results-out", default="", metavar="PATH", help="write the results file to PATH instead")


def write_requested(args: argparse.Namespace, name: str, results: Any) -> Path | None:
    """Write ``results`` when ``--results`` or ``--results-out`` asked for it (``name``: the default NAME),
    print where, and return the path (None when not asked)."""
    if not (args.results or args.results_out):
        return None
    path = write_results(args.results or name, results, args.results_out or None)
    print(f"results: {path}")
    return path
