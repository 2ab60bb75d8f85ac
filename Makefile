# Every target installs from scratch into .venv first (idempotent), then acts.
PY ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
export MUJOCO_GL ?= egl
OUT ?= out
# numba's on-disk cache is keyed per module by `import coopmanip` itself (coopmanip.kernelcache:
# ~/.cache/coopmanip/kernels/<module>/<hash of the sources it imports>), so that an edit
# recompiles exactly the kernels that can see it and a changed kernel never runs stale, from
# make, scripts, the CLI, campaign workers and the mutants alike.

.PHONY: install demo test mutants docs bench lint wheel clean clean-cache

$(BIN)/python:
	@command -v $(PY) >/dev/null 2>&1 || { echo "need $(PY) on PATH (set PY=...)"; exit 1; }
	$(PY) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install --quiet -e ".[test,dev,docs]"
	@touch $(STAMP)

# the system Chromium that the report's browser test drives (Playwright, no browser download):
# Debian's package, installed when missing and we may (root); otherwise that test is skipped
# (and fails under CI=true)
BROWSER_STAMP := $(VENV)/.browser
$(BROWSER_STAMP): $(BIN)/python
	@command -v chromium >/dev/null 2>&1 || { [ "$$(id -u)" = 0 ] && \
	  { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null; } \
	  || echo "no system chromium: tests/test_report.py's browser test will be skipped"; }
	@touch $(BROWSER_STAMP)

# (the packages and the browser side by side: pip and apt wait on different things)
install:
	@$(MAKE) --no-print-directory -j2 $(STAMP) $(BROWSER_STAMP)

demo: install
	$(BIN)/coopmanip demo --out $(OUT)/demo

# the suite in TEST_WORKERS processes (pytest-xdist; 0 runs it in this one): on a cold machine most
# of its time is numba compiling the kernels, which two processes share between them
TEST_WORKERS ?= 2
test: install
	$(BIN)/python -m pytest -q -n $(TEST_WORKERS) --dist worksteal

# deliberate bugs (tools/mutants.yaml), each of which the fast tests must catch: prints
# "mutants: K killed of N" and fails unless every one is killed (about 15 minutes on 2 cores
# after `make test`, whose kernels they share: each mutant compiles only what its edit touches)
mutants: install
	$(BIN)/python tools/mutants.py --jobs 2

# the documentation site from docs/ (MkDocs, strict: a broken link is an error): out/site
docs: install
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict --site-dir $(OUT)/site

bench: install
	$(BIN)/coopmanip bench --out $(OUT)/bench.json

# a wheel in dist/ that ships the kernels of the built-in runs (tools/kernel_pack.py compiles
# them, about 5 minutes on 2 cores): a fresh install's first `coopmanip run` loads them instead
# of compiling, on a machine of the same CPU and versions (elsewhere they compile, as without)
wheel: install
	$(BIN)/python tools/kernel_pack.py
	$(BIN)/python -m pip wheel --quiet --no-deps --wheel-dir dist .

lint: install
	$(BIN)/ruff check src tests examples tools
	$(BIN)/ruff format --check src tests examples tools
	$(BIN)/mypy
	$(BIN)/lint-imports

clean: clean-cache
	rm -rf $(VENV) $(OUT) .pytest_cache .ruff_cache .mypy_cache .hypothesis .numba-cache

# the compiled kernels of every version of the sources run here so far
clean-cache:
	rm -rf $${XDG_CACHE_HOME:-$$HOME/.cache}/coopmanip/numba $${XDG_CACHE_HOME:-$$HOME/.cache}/coopmanip/kernels .numba-cache
	find src -name '*.nbi' -delete -o -name '*.nbc' -delete
	rm -rf src/coopmanip/_kernels
