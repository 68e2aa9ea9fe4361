# The two commands of README.md: `make run` and `make test`.
#
# Installs go through the committed lock (requirements.lock, a pip constraints file written by pip-compile
# from pyproject.toml), so a fresh machine gets exactly the versions the suite passed with. `make lock`
# regenerates it; `make test-latest` runs the suite against the newest releases the ranges allow and lists
# what differs from the lock.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
LOCK := requirements.lock
PRESET ?= quick
# the optional extras installed by setup (pyproject.toml); EXTRAS=dev,warp adds MuJoCo Warp (env.backend: mujoco_warp)
EXTRAS ?= dev
# torch is installed first, so the project's range (torch>=2.6,<2.15) is already met and pip never pulls a
# multi-GB CUDA build through another package. Its version is pinned here; TORCH_INDEX is where it comes from
# when no local wheel of that version is configured for pip (pip's find-links): PyTorch's CPU-only index by
# default. A GPU machine sets e.g. TORCH_INDEX=https://download.pytorch.org/whl/cu128.
TORCH_VERSION ?= 2.13.0
TORCH_INDEX ?= https://download.pytorch.org/whl/cpu
LATEST_VENV ?= .tiangou/venv-latest
# the suite runs on this many pytest-xdist workers (0: in pytest's own process): one a core, at most 4. Each
# file's tests run on one worker, and each folder whose files share a server (tests/conftest.py: SHARED) on one
TEST_WORKERS ?= $(shell n=$$(nproc 2>/dev/null || echo 1); echo $$(( n < 4 ? n : 4 )))
PYTEST_ARGS := -q -n $(TEST_WORKERS) --dist loadgroup
LOCK_TOOLS := .tiangou/venv-lock

.PHONY: setup run test test-latest lock lcm-types bench ui lint clean services services-down

setup: $(STAMP)

# $(1): a venv's bin folder. A local wheel first (pip's find-links, no index asked; its dependencies come with the
# project's install, through the lock), else TORCH_INDEX as an extra index (its +cpu/+cuXXX build wins over PyPI's).
define install_torch
	$(1)/python -c "import torch, sys; sys.exit(torch.__version__.split('+')[0] != '$(TORCH_VERSION)')" 2>/dev/null \
	|| $(1)/python -m pip install -q --no-index --no-deps torch==$(TORCH_VERSION) 2>/dev/null \
	|| $(1)/python -m pip install -q --extra-index-url $(TORCH_INDEX) torch==$(TORCH_VERSION)
endef

$(STAMP): pyproject.toml $(LOCK)
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/python tools/check_lock_python.py $(LOCK)
	$(BIN)/python -m pip install -q -c $(LOCK) pip setuptools
	$(call install_torch,$(BIN))
	$(BIN)/python -m pip install -q -c $(LOCK) --no-build-isolation -e '.[$(EXTRAS)]'
	touch $(STAMP)

run: $(STAMP)
	$(BIN)/tiangou run transfer --preset $(PRESET)

test: $(STAMP)
	$(BIN)/python -m pytest $(PYTEST_ARGS)

# The lock, for the Python of $(PY) (the one the venv is made with). pip-compile runs in a venv of its own so
# the project's venv holds only what the lock lists; torch is held at TORCH_VERSION and written without its
# local build label (+cpu, +cu128), so whichever build TORCH_INDEX gives satisfies the lock.
lock:
	test -x $(LOCK_TOOLS)/bin/pip-compile || ($(PY) -m venv $(LOCK_TOOLS) && $(LOCK_TOOLS)/bin/python -m pip install -q pip-tools)
	echo "torch==$(TORCH_VERSION)" > $(LOCK_TOOLS)/torch.txt
	CUSTOM_COMPILE_COMMAND="make lock" $(LOCK_TOOLS)/bin/pip-compile -q --extra dev --extra warp --strip-extras --allow-unsafe \
		--no-emit-index-url --no-emit-find-links --newline lf -c $(LOCK_TOOLS)/torch.txt -o $(LOCK) pyproject.toml tools/setup.in
	sed -i -E 's/^(torch==[^+ ]+)\+[A-Za-z0-9.]+/\1/' $(LOCK)
	@echo "$(LOCK): $$(grep -c '==' $(LOCK)) pinned packages"

# A throw-away venv with the newest releases the ranges allow (torch stays at TORCH_VERSION), the differences
# from the lock, then the whole suite in it.
test-latest:
	rm -rf $(LATEST_VENV)
	$(PY) -m venv $(LATEST_VENV)
	$(LATEST_VENV)/bin/python -m pip install -q --upgrade pip
	$(call install_torch,$(LATEST_VENV)/bin)
	echo "torch==$(TORCH_VERSION)" > $(LATEST_VENV)/torch.txt
	$(LATEST_VENV)/bin/python -m pip install -q --upgrade --upgrade-strategy eager -c $(LATEST_VENV)/torch.txt -e '.[dev]'
	$(LATEST_VENV)/bin/python tools/lock_drift.py $(LOCK)
	TIANGOU_LATEST=1 $(LATEST_VENV)/bin/python -m pytest $(PYTEST_ARGS)

# The lab's service stack on this machine (tasks/services.py): MLflow and Prefect servers on PostgreSQL, a Prefect
# worker, a Dask scheduler and two workers, on 127.0.0.1; `eval "$$(.venv/bin/tiangou services env)"` to use it.
services: $(STAMP)
	$(BIN)/tiangou services up

services-down: $(STAMP)
	$(BIN)/tiangou services down

bench: $(STAMP)
	@for f in bench/bench_*.py; do echo "== $$f"; $(BIN)/python $$f || exit 1; done

ui: $(STAMP)
	$(BIN)/tiangou ui

# ruff (line length 110, pyproject.toml) and mypy with the pydantic plugin on the library, the tasks and the flows
lint: $(STAMP)
	$(BIN)/ruff check tiangou tasks flows tests bench tools
	$(BIN)/mypy tiangou tasks flows

clean:
	rm -rf .tiangou

# Regenerate tiangou/deploy/lcm_types/*.py from the .lcm files with lcm-gen (from the lcm wheel).
lcm-types: $(STAMP)
	$(BIN)/python tools/gen_lcm_types.py
