# rgbd_human_ssm: set-up, main job, tests.
#   make demo    set up .venv (first time only) and run the main job
#   make test    set up .venv (first time only), lint and run every test
SHELL := /bin/bash
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.deps-installed
PIP := $(BIN)/python -m pip --disable-pip-version-check -q

.PHONY: setup demo test lint bench demo-bag clean

# Re-runs only when the dependency lists change; a machine with a current .venv skips it in milliseconds.
$(STAMP): requirements.txt requirements-nodeps.txt setup.py package.xml
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(PIP) install --upgrade pip
	$(PIP) install torch==2.13.0
	$(PIP) install -r requirements.txt
	$(PIP) install --no-deps -r requirements-nodeps.txt
	$(PIP) install --no-deps -e .
	@# the body model builds its cache once per machine (~1 min the first time, then < 1 s)
	$(BIN)/python -c "from rgbd_human_ssm.core.body_model import AnnyBody; AnnyBody()"
	@touch $@

setup: $(STAMP)

demo: setup
	$(BIN)/rgbd-ssm demo

test: setup
	ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST $(BIN)/python -m pytest

lint: setup
	$(BIN)/ruff check . && $(BIN)/ruff format --check .

bench: setup
	$(BIN)/python benchmarks/bench_robot_twin.py
	$(BIN)/python benchmarks/bench_camera_ingest.py
	$(BIN)/python benchmarks/bench_mesh_recovery.py
	$(BIN)/python benchmarks/bench_separation_monitor.py
	$(BIN)/python benchmarks/bench_graph.py
	$(BIN)/python benchmarks/bench_faults.py
	$(BIN)/python benchmarks/fuzz_decoders.py --seconds 60
	$(BIN)/python benchmarks/soak.py --minutes 2 --fps 30 --record-images none

# regenerate the shipped demo bag (case study 2: a person walks past the moving UR5e, with occlusion)
demo-bag: setup
	rm -rf bags/demo_walk_past
	$(BIN)/rgbd-ssm synth --preset demo -o bags/demo_walk_past
	@# the empty cell's background, learned from the bag itself (the person walks through: the per-cell median
	@# removes them); on a real cell, record the empty cell and learn from that
	$(BIN)/rgbd-ssm background bags/demo_walk_past

clean:
	rm -rf $(VENV) build install log out *.egg-info
