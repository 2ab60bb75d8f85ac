# Every target installs from scratch into .venv first (idempotent), then acts.
PY ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
export MUJOCO_GL ?= egl
OUT ?= out
# numba caches compiled kernels per source file and misses edits to the kernels they call:
# key the cache on the whole source tree, so that a changed kernel never runs stale.
NUMBA_KEY := $(shell cat $$(find src -name '*.py' | LC_ALL=C sort) | sha1sum | cut -c1-12)
export NUMBA_CACHE_DIR := $(CURDIR)/.numba-cache/$(NUMBA_KEY)

.PHONY: install demo test mutants bench lint clean clean-cache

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
	@find .numba-cache -mindepth 1 -maxdepth 1 ! -name $(NUMBA_KEY) -exec rm -rf {} + 2>/dev/null || true
	$(BIN)/python -m pytest -q

# deliberate bugs (tools/mutants.yaml), each of which the fast tests must catch: prints
# "mutants: K killed of N" and fails unless every one is killed (a few minutes on 2 cores)
mutants: install
	$(BIN)/python tools/mutants.py --jobs 2

bench: install
	$(BIN)/coopmanip bench --out $(OUT)/bench.json

lint: install
	$(BIN)/ruff check src tests examples tools
	$(BIN)/ruff format --check src tests examples tools
	$(BIN)/mypy
	$(BIN)/lint-imports

clean: clean-cache
	rm -rf $(VENV) $(OUT) .pytest_cache .ruff_cache .mypy_cache .hypothesis .numba-cache

# numba's on-disk cache beside the sources (runs outside make) is keyed on each function's own
# file: after editing a kernel, compiled callers in other files keep the old code until this runs.
clean-cache:
	find src -name '*.nbi' -delete -o -name '*.nbc' -delete
