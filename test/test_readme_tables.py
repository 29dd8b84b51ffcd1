# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""README tables come from the benchmark result files: the README holds exactly what
``benchmarks/readme_tables.py`` renders from ``benchmarks/results/*.json``."""

from __future__ import annotations

import importlib.util
import sys

import pytest

from conftest import REPO

pytestmark = pytest.mark.unit


def _module():
    sys.path.insert(0, str(REPO / "benchmarks"))
    spec = importlib.util.spec_from_file_location("readme_tables", REPO / "benchmarks" / "readme_tables.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_the_readme_tables_are_the_rendered_results():
    assert _module().main(["--check"]) == 0, "run: python benchmarks/readme_tables.py"


def test_the_scenario_table_counts_every_seed():
    run = {
        "unsafe_evaluations": 1, "unsafe_raw_evaluations": 2, "unsafe_between_frames": 0, "time_to_stop_max_s": 0.1,
        "stop_fraction_frames": 0.5, "stop_fraction_truth_fed": 0.25, "stop_fraction_truth_fed_causal": 0.3,
        "stop_excess": {"restart_latch": 0.1, "fault": 0.0, "speed": 0.05, "distance": 0.05, "both": 0.05},
        "closest_point_visible": {"median_abs_m": 0.02, "overestimate_p95_m": 0.03},
        "closest_point_occluded": {"median_abs_m": 0.05, "overestimate_p95_m": 0.1},
    }  # fmt: skip
    doc = {
        "provenance": {"date_utc": "2026-12-15T00:00:00+00:00", "commit": "abc", "dirty": False, "cpus": 2,
                       "platform": "Linux"},
        "results": {"fps": 15, "resolution": "424x240", "runs": [
            {"scenario": "reach", "seed": 0, "all_layers": run, "mesh_only": {"stop_fraction_frames": 0.4}},
            {"scenario": "reach", "seed": 1, "all_layers": {**run, "time_to_stop_max_s": float("inf")}},
        ]},
    }  # fmt: skip
    table = _module().scenarios_table(doc)
    row = next(line for line in table.splitlines() if line.startswith("| reach"))
    assert "| 0, 1 | 2 / 4 / 0 | – | inf s | 50 % / 40 % / 25 % / 30 % | 2.0, 3.0 | 5.0, 10.0 |" in row
    assert row.endswith("| 10 / 0 / 5 / 5 / 5 |")
