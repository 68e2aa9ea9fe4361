# The two commands of README.md: `make run` and `make test`.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
PRESET ?= quick

.PHONY: setup run test bench ui lint clean

setup: $(STAMP)

# torch first, pinned to the CPU wheel, so the project's range is already satisfied and no CUDA build is pulled.
$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q torch==2.13.0
	$(BIN)/python -m pip install -q -e '.[dev]'
	touch $(STAMP)

run: $(STAMP)
	$(BIN)/tiangou run transfer --preset $(PRESET)

test: $(STAMP)
	$(BIN)/python -m pytest -q

bench: $(STAMP)
	@for f in bench/bench_*.py; do echo "== $$f"; $(BIN)/python $$f || exit 1; done

ui: $(STAMP)
	$(BIN)/tiangou ui

lint: $(STAMP)
	$(BIN)/ruff check tiangou tasks flows tests bench

clean:
	rm -rf .tiangou
