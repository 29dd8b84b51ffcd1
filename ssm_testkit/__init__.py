# Copyright 2026 The rgbd_human_ssm authors
# SPDX-License-Identifier: Apache-2.0
"""Test and benchmark support for rgbd_human_ssm: shared by ``test/`` and ``benchmarks/``, never shipped.

setup.py packages only ``rgbd_human_ssm*`` (a wheel or a colcon install holds none of this), and the package
never imports it (``test/test_package_layout.py`` checks the imports of every file). Neither ``test/`` nor
``benchmarks/`` imports the other: what both need lives here.

========================= ==================================================================================
module                    what
========================= ==================================================================================
``faults``                the fault rig on the live graph (``test/test_faults_graph.py``,
                          ``test/test_unknown_occupancy_graph.py``, ``benchmarks/bench_faults.py``)
``soak``                  the load and soak harness and its metrics (``test/test_soak.py``,
                          ``benchmarks/soak.py``, ``benchmarks/bench_graph.py``)
``flame``                 py-spy profiles of the node processes during a soak (``soak.py --profile``)
``decoder_properties``    the decoders' contracts and the hypothesis strategies
                          (``test/test_decoders_property.py``, ``benchmarks/fuzz_decoders.py``)
``twin_demo``             robot_twin as a process driven over DDS (``benchmarks/twin_demo.py``,
                          ``benchmarks/bench_robot_twin.py``, ``test/test_robot_twin_process.py``)
``detection_check``       BlazePose's detection rate on generated bags (``benchmarks/detection_check.py``,
                          ``test/test_synth.py``)
``mesh_sweep``            mesh-recovery accuracy over viewing conditions (``benchmarks/mesh_sweep.py``,
                          ``test/test_mesh_report.py``)
``dh_oracle``             an independent DH forward kinematics of the shipped robots
                          (``test/test_kinematics_dh.py``; for a benchmark that checks FK too)
``controllers``           stand-in joint_trajectory_controller and UR driver processes for ssm_bridge
                          (``test/test_ssm_bridge_graph.py``, ``benchmarks/bench_bridge.py``)
``scripted_person``       a capsule person in lock step with a live separation_monitor
                          (``test/test_ssm_graph_process.py``, ``test/test_ssm_bridge_graph.py``)
========================= ==================================================================================

How it is found: the tests through pyproject.toml's ``[tool.pytest.ini_options] pythonpath = ["."]`` (the
repository root); a benchmark, run as ``python benchmarks/x.py``, with ``import repo_root`` before its
``ssm_testkit`` imports (``benchmarks/repo_root.py`` puts the repository root on ``sys.path``).
"""
