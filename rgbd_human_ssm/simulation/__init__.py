# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Synthetic RGB-D work cells with exact ground truth: ``rgbd-ssm synth`` (a user feature).

``synth.py`` the scenarios and the bag writer, ``render.py`` the ray-casting RGB-D renderer, ``trajectory.py``
the robot's scripted joint trajectory. Only the command line and ``tools`` use it; ``core`` (what the nodes
run) never imports it (``test/test_package_layout.py`` checks the imports).
"""
