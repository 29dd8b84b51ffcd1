# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Offline and demo tools behind the ``rgbd-ssm`` command (product code only).

Bags (``bag_io``, ``bag_play``, ``bag_record``, ``bag_frames``), the graph as processes (``graph_run``,
``graph_env``, ``demo``), the offline evaluation and its reports (``evaluate``, ``ssm_report``,
``report_figures``, ``scene_export``, ``evaluate_mesh``, ``mesh_report``, ``background``), ``progress`` and
``provenance``. ``rgbd-ssm synth`` lives in :mod:`rgbd_human_ssm.simulation`; the fault rig, the soak harness
and the other test and benchmark support live in the repository's ``ssm_testkit/`` (not installed).
"""
