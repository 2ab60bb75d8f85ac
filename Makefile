# Every target installs from scratch into .venv first (idempotent), then acts.
PY ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
export MUJOCO_GL ?= egl
OUT ?= out

.PHONY: install demo test test-all bench lint clean clean-cache

$(BIN)/python:
	@command -v $(PY) >/dev/null 2>&1 || { echo "need $(PY) on PATH (set PY=...)"; exit 1; }
	$(PY) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install --quiet -e ".[test,dev]"
	@touch $(STAMP)

install: $(STAMP)

demo: install
	$(BIN)/coopmanip demo --out $(OUT)/demo

test: install
	$(BIN)/python -m pytest -q -m "not slow"

test-all: install
	$(BIN)/python -m pytest -q

bench: install
	$(BIN)/coopmanip bench --out $(OUT)/bench.json

lint: install
	$(BIN)/ruff check src tests examples
	$(BIN)/ruff format --check src tests examples

clean: clean-cache
	rm -rf $(VENV) $(OUT) .pytest_cache .ruff_cache .hypothesis

# numba's on-disk cache is keyed on each function's own source file: after editing a kernel,
# the compiled callers in other files keep the old code until this runs.
clean-cache:
	find src -name '*.nbi' -delete -o -name '*.nbc' -delete
