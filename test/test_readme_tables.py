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


_PROV = {"date_utc": "2026-12-19T00:00:00+00:00", "commit": "abcdef123456", "dirty": False, "cpus": 2,
         "platform": "Linux"}  # fmt: skip


def _render(name: str, results: dict, command: str) -> str:
    """``name``'s table as ``readme_tables`` renders it from a results file holding ``results``."""
    doc = {"benchmark": name, "command": command, "provenance": _PROV, "results": results}
    return _module().TABLES[name][1]({name: doc})


def _row(table: str, start: str) -> str:
    return next(line for line in table.splitlines() if line.startswith(start))


def test_the_separation_monitor_table_puts_each_figure_beside_its_baseline():
    def gap(g, d, med, p95, naive):
        return {
            "gap_m": g,
            "distance_m": d,
            "median_ms": med,
            "p95_ms": p95,
            "naive": {"median_ms": naive, "p95_ms": naive + 1},
            "vs_naive": med / naive,
        }

    res = {
        "distance": {"iters": 300, "naive_iters": 60, "fcl_iters": 5, "mesh": {"vertices": 13718, "triangles": 27420},
                     "ssm_rule": {"median_ms": 0.0123, "p95_ms": 0.015},
                     "robots": {"Indy RP2": {"shapes": 15, "fcl_whole_mesh_0.5_m": {"median_ms": 88.2, "p95_ms": 101.0},
                                             "gaps": {"0.05": gap(0.05, 0.06, 1.97, 2.36, 13.4),
                                                      "0.5": gap(0.5, 0.501, 1.36, 1.6, 13.6)}}}},
        "points": {"iters": 300, "extent_m": 0.3, "runs": [
            {"robot": "Indy RP2", "gap_m": 0.2, "points": 1000, "median_ms": 0.09, "p95_ms": 0.14},
            {"robot": "Indy RP2", "gap_m": 0.2, "points": 6000, "median_ms": 0.74, "p95_ms": 0.9}]},
        "compile": {"numba": "0.68.1", "runs": 3, "first_median_s": 13.6, "first_max_s": 20.5,
                    "cached_median_s": 0.61, "cached_max_s": 0.7},
        "dds": {"seconds": 20.0, "joint_rate_hz": 100.0, "mesh_rate_hz": 33.3, "joint_states_sent": 1869,
                "answered": 1868, "latency_ms": {"median_ms": 5.3, "p95_ms": 7.6, "p99_ms": 8.6}},
    }  # fmt: skip
    cmd = "python benchmarks/bench_separation_monitor.py --results separation_monitor"
    table = _render("separation_monitor", res, cmd)
    assert "| robot, separation: ms median / p95 | 0 (contact) | 0.5 m |" in table
    assert _row(table, "| Indy RP2 (15") == "| Indy RP2 (15 shapes) | 1.97 / 2.36 (0.06 m) | 1.36 / 1.60 |"
    assert _row(table, "| Indy RP2: the naive").endswith("| 13.4 / 14.4 (0.15×) | 13.6 / 14.6 (0.10×) |")
    assert _row(table, "| Indy RP2, 0.2 m") == "| Indy RP2, 0.2 m | 0.090 / 0.14 | 0.74 / 0.90 |"
    assert _row(table, "| a python-fcl").endswith("| 88.2 / 101 ms |")
    assert _row(table, "| the SSM rule").endswith("| 0.012 / 0.015 ms |")
    assert _row(table, "| `compile_kernels()`").endswith("| 13.6 (20.5) / 0.61 (0.70) s |")
    assert _row(table, "| over DDS").endswith("| 5.30 / 7.60 / 8.60 ms; 1,868 of 1,869 joint states answered |")
    assert table.endswith(f"300 calls per figure (the naive broad phase 60, fcl 5) (`{cmd}`).")
    assert "Measured 2026-12-19 at commit `abcdef1234` on 2 CPUs (Linux)" in table


def test_the_robot_twin_table_has_a_column_per_robot_and_the_dds_run():
    def fig(med, p95, ratio):
        return {"median_us": med, "p95_us": p95, "vs_fk": ratio}

    robot = {
        "joints": 6, "shapes": 9, "batch_iters": 40,
        "per_message": {"fk": fig(329, 507, 1.0), "merge": fig(20.4, 20.9, 0.06), "update": fig(415, 686, 1.26),
                        "pose_array": fig(609, 946, 1.85), "whole_path": fig(612, 848, 1.86)},
        "per_config": {"fk_batched": fig(5.4, 6.4, 0.016), "poses_batched": fig(10.3, 12.4, 0.031),
                       "poses_single_calls": fig(700, 800, 2.13)},
        "batch_call": {"fk": {"median_ms": 5.4, "p95_ms": 6.4}, "poses": {"median_ms": 10.3, "p95_ms": 12.4}},
    }  # fmt: skip
    res = {
        "torch": "2.13.0+cpu", "threads": 1, "iters": 2000,
        "robots": {"UR5e": robot, "Indy RP2": {**robot, "joints": 7, "shapes": 15}},
        "dds": {"robot": "UR5e", "rate_hz": 1000.0, "seconds": 10.0, "sent": 10000, "warmup_sent": 1,
                "accepted": 10001, "coalesced_fraction": 0.19, "half_medians_ms": [1.9, 1.92],
                "latency_ms": {"median_ms": 1.91, "p95_ms": 2.6, "p99_ms": 2.89, "max_ms": 4.0}},
    }  # fmt: skip
    table = _render("robot_twin", res, "python benchmarks/bench_robot_twin.py --results robot_twin")
    assert table.startswith("| µs per message: median / p95 (median ÷ the baseline's) | UR5e (6 joints, 9 shapes) | "
                            "Indy RP2 (7 joints, 15 shapes) |")  # fmt: skip
    fk = "| FK, pytorch-kinematics, 1 configuration (the baseline) | 329 / 507 | 329 / 507 |"
    assert _row(table, "| FK, pytorch") == fk
    assert _row(table, "| twin update").endswith("| 415 / 686 (1.26×) | 415 / 686 (1.26×) |")
    assert _row(table, "| batch of 1000, shape").endswith("| 10.3 / 12.4 (0.03×); the whole call 10.3 ms |")
    assert (
        _row(table, "| joint states accepted")
        == "| joint states accepted by the twin (incl. 1 warm-up) | 10001 of 10001 |"
    )
    assert (
        _row(table, "| latency joint state")
        == "| latency joint state → poses: median / p95 / p99 | 1.91 / 2.60 / 2.89 ms |"
    )
    assert _row(table, "| messages merged").endswith("| 19 % |")
    assert "torch 2.13.0+cpu with 1 thread(s), 2000 iterations per figure (40 for a batch)" in table


def test_the_camera_ingest_table_gives_each_filter_its_cost_and_its_error():
    def fig(med, p95, ratio):
        return {"median_ms": med, "p95_ms": p95, "vs_baseline": ratio}

    res = {
        "iters": 50, "filter_iters": 10, "resolution": "640x480", "frames": 8, "scene": "a plane and a box",
        "steps": {"decode_depth": fig(0.32, 0.43, 1.0), "decode_color": fig(0.03, 0.04, 0.094),
                  "encode": fig(0.76, 0.9, 2.4), "register": fig(62.0, 104.0, 195.0)},
        "filters": {"none": {"rms_error_mm": 13.04, "edge_error_mm": 56.4, "valid_percent": 99.5},
                    "median 5": {"rms_error_mm": 3.4, "edge_error_mm": 47.2, "valid_percent": 99.5,
                                 "cost": fig(2.6, 3.0, 8.1)}},
    }  # fmt: skip
    table = _render("camera_ingest", res, "python benchmarks/bench_camera_ingest.py --results camera_ingest")
    assert _row(table, "| decode a 16UC1").endswith("| 0.32 / 0.43 | 1 |")
    assert _row(table, "| register").endswith("| 62.0 / 104 | 195× (at most 16 frames a second) |")
    assert _row(table, "| none") == "| none (unfiltered) | – | 13.0 | 56 | 99.5 % |"
    assert _row(table, "| median 5") == "| median 5 | 2.60 / 3.00 (8×) | 3.4 | 47 | 99.5 % |"
    assert "scored after 8 frames against the exact depth; 50 runs per step, 10 per filter" in table


def test_results_files_hold_no_machine_paths():
    # a results file is committed: this machine's repository, temporary and home folders must not be in it
    # (``results.portable`` rewrites them when a benchmark writes one)
    import tempfile
    from pathlib import Path

    machine = [str(REPO), tempfile.gettempdir(), str(Path.home())]
    for f in sorted((REPO / "benchmarks" / "results").glob("*.json")):
        text = f.read_text()
        assert not [m for m in machine if m and m in text], f"{f.name} holds a machine path"


def test_portable_rewrites_machine_paths_but_not_topic_names():
    import tempfile

    from rgbd_human_ssm.tools.provenance import portable

    tmp = tempfile.gettempdir()
    doc = {"bag": f"{tmp}/soak-1/bag", "out": f"{REPO}/out/x", "topic": "/joint_states", "n": 3,
           "cmd": [f"--tree {tmp}/base"]}  # fmt: skip
    assert portable(doc) == {"bag": "<tmp>/soak-1/bag", "out": "out/x", "topic": "/joint_states", "n": 3,
                             "cmd": ["--tree <tmp>/base"]}  # fmt: skip
