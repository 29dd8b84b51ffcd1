# rgbd_human_ssm: set-up, main job, tests.
#   make demo    set up .venv (first time only) and run the main job
#   make test    set up .venv (first time only), lint and run every test
#   make test-fast  the unit tier (pure tests) without its slow ones, in well under a minute
SHELL := /bin/bash
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.deps-installed
CHROMIUM_STAMP := $(VENV)/.chromium-installed
PIP := $(BIN)/python -m pip --disable-pip-version-check -q

.PHONY: setup demo test test-fast lint bench figures measure demo-bag clean

WHEELHOUSE := $(VENV)/wheelhouse
REQUIREMENTS := requirements.txt requirements-nodeps.txt requirements-optional.txt requirements-test.txt \
  requirements-dev.txt requirements-interfaces.txt
# pip warns once per package that one of this machine's file:// extra indexes (pip config) does not hold: noise
QUIET_PIP_WARNINGS := 2> >(grep -v --line-buffered "is ignored: it is neither a file nor a directory" >&2)
SETUP_START := $(shell date +%s)

# Re-runs only when the dependency lists change; a machine with a current .venv skips it in milliseconds.
# The times are this 2-core machine's, measured in a fresh venv (pip's cache stays empty here), with other work
# on the cores: about 4.5 minutes in all the first time, 2 of them the body model's cache.
$(STAMP): $(REQUIREMENTS) setup.py package.xml $(wildcard interfaces/*/*.* interfaces/*/*/*.*) interfaces/build.py
	@echo "[setup 1/10] the virtual environment $(VENV) (~5 s the first time)"
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	@echo "[setup 2/10] upgrading pip (~5 s)"
	@$(PIP) install --upgrade pip $(QUIET_PIP_WARNINGS)
	@echo "[setup 3/10] installing torch 2.13.0, CPU (~30 s the first time)"
	@$(PIP) install torch==2.13.0 $(QUIET_PIP_WARNINGS)
	@echo "[setup 4/10] fetching the runtime wheels (requirements.txt, mediapipe) into $(WHEELHOUSE) (~20 s, 700 MB)"
	@rm -rf $(WHEELHOUSE)
	@$(PIP) wheel -w $(WHEELHOUSE) -r requirements.txt $(QUIET_PIP_WARNINGS)
	@$(PIP) wheel -w $(WHEELHOUSE) --no-deps -r requirements-nodeps.txt $(QUIET_PIP_WARNINGS)
	@echo "[setup 5/10] installing the runtime dependencies from it: ROS 2 rclpy, numpy, scipy, Anny, ... (~40 s)"
	@$(PIP) install --no-index --find-links $(WHEELHOUSE) -r requirements.txt
	@echo "[setup 6/10] mediapipe 0.10.14 without its declared dependencies, and the optional runtime packages (~5 s)"
	@$(PIP) install --no-index --find-links $(WHEELHOUSE) --no-deps -r requirements-nodeps.txt
	@$(PIP) install -r requirements-optional.txt $(QUIET_PIP_WARNINGS)
	@echo "[setup 7/10] test and development tools: pytest, hypothesis, ruff, colcon, py-spy (~10 s)"
	@$(PIP) install -r requirements-test.txt -r requirements-dev.txt $(QUIET_PIP_WARNINGS)
	@echo "[setup 8/10] the controller interfaces control_msgs and ur_msgs for ssm_bridge, where they are missing:"
	@echo "            generated from interfaces/ by the ROS wheels' rosidl with CMake (~20 s the first time)"
	@$(PIP) install -r requirements-interfaces.txt $(QUIET_PIP_WARNINGS)
	@$(BIN)/python interfaces/build.py
	@echo "[setup 9/10] the package itself, editable (~5 s)"
	@# (setuptools warns on every editable install that a folder named like the package may shadow it: that
	@# folder is the package; its log is shown only if the install fails)
	@$(PIP) install --no-deps -e . 2> $(VENV)/.editable-install.log || { cat $(VENV)/.editable-install.log >&2; exit 1; }
	@echo "[setup 10/10] building the Anny body model's cache (~2 min the first time on a machine; then < 5 s) and the"
	@echo "            distance kernels' numba cache (~10 s the first time: else the monitor's first start waits for it)"
	@$(BIN)/python -c "from rgbd_human_ssm.core.body_model import AnnyBody; AnnyBody()"
	@$(BIN)/python -c "from rgbd_human_ssm.core.distance import compile_kernels; compile_kernels()"
	@touch $@
	@echo "[setup] done in $$(( $$(date +%s) - $(SETUP_START) )) s"

setup: $(STAMP)

demo: setup
	$(BIN)/rgbd-ssm demo

# Debian's Chromium, for the report's browser test (test/test_report.py); as root (CI), or say how
$(CHROMIUM_STAMP):
	@if command -v chromium >/dev/null; then :; \
	elif [ "$$(id -u)" = 0 ]; then \
	  echo "[setup] installing Debian's chromium for the report's browser test (~1 min the first time)"; \
	  apt-get install -y -q chromium >/dev/null 2>&1 || { apt-get update -q >/dev/null && apt-get install -y -q chromium >/dev/null; }; \
	else echo "the report's browser test needs Chromium: sudo apt-get install chromium" >&2; exit 1; fi
	@mkdir -p $(VENV) && touch $@

test: setup $(CHROMIUM_STAMP)
	ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST $(BIN)/python -m pytest

# the unit tier without its slow tests: pure, in well under a minute (the tiers: pyproject.toml's markers)
test-fast: setup
	ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST $(BIN)/python -m pytest -m "unit and not slow" -q

lint: setup
	$(BIN)/ruff check . && $(BIN)/ruff format --check .

bench: setup
	$(BIN)/python benchmarks/bench_robot_twin.py
	$(BIN)/python benchmarks/bench_camera_ingest.py
	$(BIN)/python benchmarks/bench_mesh_recovery.py
	$(BIN)/python benchmarks/bench_separation_monitor.py
	$(BIN)/python benchmarks/bench_graph.py
	$(BIN)/python benchmarks/bench_faults.py
	$(BIN)/python benchmarks/bench_foxglove_bridge.py --runs 3 --results foxglove_bridge
	$(BIN)/python benchmarks/fuzz_decoders.py --seconds 60
	$(BIN)/python benchmarks/soak.py --minutes 2 --fps 30 --record-images none

# the README's figure tables, rendered from benchmarks/results/*.json (no benchmark runs; `make measure` does)
figures: setup
	$(BIN)/python benchmarks/readme_tables.py

# every benchmark that feeds a README table, each writing its results file (machine, date, commit), then the
# tables; about two hours on this 2-core machine: run it with nothing else on the cores, from a clean commit
measure: setup
	$(BIN)/python benchmarks/bench_demo.py --runs 3 --results demo
	$(BIN)/python benchmarks/bench_mesh_accuracy.py --results mesh_accuracy
	$(BIN)/python benchmarks/mesh_sweep.py -o out/mesh_sweep --results mesh_sweep
	$(BIN)/python benchmarks/bench_faults.py --results faults
	$(BIN)/python benchmarks/bench_separation_monitor.py --iters 300 --dds-seconds 20 --results separation_monitor
	$(BIN)/python benchmarks/bench_robot_twin.py --iters 2000 --dds-seconds 10 --results robot_twin
	$(BIN)/python benchmarks/bench_camera_ingest.py --iters 50 --results camera_ingest
	$(BIN)/python benchmarks/bench_mesh_recovery.py --results mesh_recovery
	$(BIN)/python benchmarks/bench_monitor_startup.py --runs 10 --results monitor_startup
	$(BIN)/python benchmarks/bench_urdf_parse.py --iters 300 --results urdf_parse
	$(BIN)/python benchmarks/fuzz_decoders.py --seconds 150 --results fuzz_decoders
	$(BIN)/python benchmarks/soak.py --minutes 10 --joint-rate 500 --record-images none --results soak_500
	$(BIN)/python benchmarks/soak.py --minutes 10 --joint-rate 1000 --record-images none --results soak_1000
	$(BIN)/python benchmarks/soak.py --minutes 5 --fps 60 --joint-rate 1000 --record-images none --results soak_60fps
	$(BIN)/python benchmarks/bench_graph.py
	$(BIN)/python benchmarks/bench_scenarios.py --seeds 0 1
	$(BIN)/python benchmarks/bench_scenarios.py --seeds 0 1 --no-mesh-only --name scenarios_tuned \
	  --set mesh.velocity_trust_std=0.4 --set mesh.max_fit_residual=0.2
	$(BIN)/python benchmarks/bench_foxglove_bridge.py --runs 3 --results foxglove_bridge
	$(BIN)/python benchmarks/readme_tables.py

# regenerate the shipped demo bag (case study 2: a person walks past the moving UR5e, with occlusion)
demo-bag: setup
	rm -rf bags/demo_walk_past
	$(BIN)/rgbd-ssm synth --preset demo -o bags/demo_walk_past
	@# the empty cell's background, learned from the bag itself (the person walks through: the per-cell median
	@# removes them); on a real cell, record the empty cell and learn from that
	$(BIN)/rgbd-ssm background bags/demo_walk_past

clean:
	rm -rf $(VENV) build install log out *.egg-info
