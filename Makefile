# `make run`: set up .venv (first time) and run the main job. `make test`: set up and run the tests.
PY ?= python3.11
VENV := .venv
BIN := $(VENV)/bin

.PHONY: run rollout test test-quick lint bench setup

$(VENV)/.installed: pyproject.toml constraints.txt
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -c constraints.txt -e ".[dev]"
	touch $@

setup: $(VENV)/.installed

run: setup
	$(BIN)/python -m uav_torchrl.train $(ARGS)

rollout: setup
	$(BIN)/python -m uav_torchrl.rollout $(ARGS)

# One pytest worker per core (pytest-xdist; tests/conftest.py gives each one torch thread). No --dist loadgroup:
# with pytest 9.2 it does not keep a group on one worker, so an expensive set-up shared by tests lives in one test.
PYTEST := $(BIN)/python -m pytest -q -n auto

test: setup
	$(BIN)/python -m ruff check .
	$(PYTEST)

test-quick: setup
	$(PYTEST) -m "not slow"

lint: setup
	$(BIN)/python -m ruff check .

bench: setup
	$(BIN)/python benchmarks/env_throughput.py
