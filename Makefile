# The two commands of the README, each setting up what it needs on first use:
#   make compare   the main job: the comparison on the built-in suite (results/)
#   make test      the tests
# Both create .venv with torch 2.13.0 first (from TORCH_INDEX when set: an open torch requirement
# would pull a multi-GB CUDA build), then the project with the extras they need (compare: train;
# test: all of them); the install is redone when pyproject.toml changes.

PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
COMPARE_STAMP := $(VENV)/.installed-compare
TORCH := torch==2.13.0
# Where torch comes from: empty = pip's configured index. PyPI's Linux wheels of torch are CUDA builds
# (several GB); TORCH_INDEX=https://download.pytorch.org/whl/cpu takes PyTorch's CPU build instead.
TORCH_INDEX ?=
TORCH_FROM := $(if $(TORCH_INDEX),--index-url $(TORCH_INDEX))
EXTRAS := train,dev,video,zoo,docs,datasets

RAY_VENV := .venv-ray
RAY_STAMP := $(RAY_VENV)/.installed

.PHONY: compare test test-integration lint check test-ray docs docs-serve

# The main job needs the train extra only: its stamp comes first, so a fresh `make compare` installs no
# more than it runs; the other extras (tests, docs, video, RL Zoo, Minari) follow on the first `make test`.
$(COMPARE_STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet $(TORCH_FROM) $(TORCH)
	$(BIN)/python -m pip install --quiet -e ".[train]"
	touch $(COMPARE_STAMP)

$(STAMP): $(COMPARE_STAMP)
	$(BIN)/python -m pip install --quiet -e ".[$(EXTRAS)]"
	touch $(STAMP)

compare: $(COMPARE_STAMP)
	$(BIN)/python -m training.comparison $(ARGS)

test: $(STAMP)
	$(BIN)/python -m pytest $(ARGS)

# The long tests (subprocesses, trainings and the learnability run, the wheel, RL Zoo): apart from the
# default run, which stays short. CI runs them; `slow` (too long for CI) stays out even when integration.
test-integration: $(STAMP)
	$(BIN)/python -m pytest -m "integration and not ray and not slow" $(ARGS)

# Lint, format check and types.
lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/mypy

# The documentation site (docs/ -> site/): strict, so a broken link or a bad docstring fails.
docs: $(STAMP)
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict

docs-serve: $(STAMP)
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs serve

# All of it, then the tests.
check: lint test

# The Ray tests (the Tune sweep, RLlib, the comparison on a local cluster), in their own environment:
# RLlib pins gymnasium==1.2.2, and the main environment keeps the newest Gymnasium the project supports.
$(RAY_STAMP): pyproject.toml
	$(PYTHON) -m venv $(RAY_VENV)
	$(RAY_VENV)/bin/python -m pip install --quiet --upgrade pip
	$(RAY_VENV)/bin/python -m pip install --quiet $(TORCH_FROM) $(TORCH)
	$(RAY_VENV)/bin/python -m pip install --quiet -e ".[train,dev,zoo,ray]"
	touch $(RAY_STAMP)

test-ray: $(RAY_STAMP)
	$(RAY_VENV)/bin/python -m pytest -m "ray and not slow" $(ARGS)
	$(RAY_VENV)/bin/python -m pytest -m "" docs/training.md  # its RLlib example, skipped where ray is missing
