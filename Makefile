# Two commands do everything on a fresh machine with Python 3.11 and make:
#   make run   -- create .venv/, install, run the main job on built-in defaults
#   make test  -- the same set-up, then lint, type check, the whole test suite (on both
#                 cores of the 2-core target machine: pytest-xdist, one test file per worker),
#                 the reference docs (warnings as errors) and, where Python 3.12 or 3.13 is
#                 installed, the quick subset on each (make smoke)
# More: make docs (reference docs, warnings as errors), make typecheck,
#   make tutorial (runs docs/tutorial.py at full length, about a minute, and writes
#   docs/tutorial.md and its figures docs/figures/tutorial_*.png),
#   make smoke PY=3.12 (a venv of that Python with the package alone, and the
#   quick subset SMOKE_TESTS; docs/install.md)
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed-stamp
# numba's cache=True does not notice edits to a kernel's callees in other files:
# one cache folder per content hash of the sources makes every edit a fresh build.
# The granular-clock command defaults NUMBA_CACHE_DIR to the same folder
# (<venv>/numba-cache/<hash>, src/granular_clock/md/warmup.py), so that a plain
# .venv/bin/granular-clock run uses the cache `make warmup` wrote (docs/install.md).
SRC_HASH := $(shell cat $$(find src -name '*.py' | LC_ALL=C sort) 2>/dev/null | sha1sum | cut -c1-12)
export NUMBA_CACHE_DIR := $(CURDIR)/$(VENV)/numba-cache/$(SRC_HASH)
export MPLBACKEND := Agg

.PHONY: run warmup tutorial test lint typecheck docs smoke smoke-python bench mutants clean

# every install is pinned by constraints.txt (pyproject.toml holds the ranges)
$(STAMP): pyproject.toml constraints.txt
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip==25.3
	$(BIN)/python -m pip install --quiet -c constraints.txt -e '.[dev]'
	touch $(STAMP)

# compile the kernels into numba's cache once (about a minute; a second when warm)
warmup: $(STAMP)
	$(BIN)/granular-clock warmup

run: warmup
	mkdir -p runs
	$(BIN)/granular-clock simulate --overwrite --out runs/default.h5 --plot runs/default_n_left.png
	$(BIN)/granular-clock analyze runs/default.h5

# docs/tutorial.py at full length, rendered into docs/tutorial.md with its figures
# (docs/render_tutorial.py; tests/test_tutorial.py checks the page is in step)
tutorial: warmup
	$(BIN)/python docs/render_tutorial.py

test: warmup
	$(BIN)/ruff check src tests benchmarks mutation
	$(BIN)/mypy
	$(BIN)/python -m pytest -q -rs -n 2 --dist loadfile
	$(BIN)/mkdocs build --strict --quiet --site-dir runs/site
	@for v in 3.12 3.13; do \
	  if $(MAKE) -s smoke-python PY=$$v >/dev/null 2>&1; then $(MAKE) --no-print-directory smoke PY=$$v; \
	  else echo "make test: no Python $$v here: its quick subset (make smoke PY=$$v) skipped"; fi; \
	done

typecheck: $(STAMP)
	$(BIN)/mypy

docs: $(STAMP)
	$(BIN)/mkdocs build --strict --site-dir runs/site

# The quick subset run on the other supported Pythons (.ci/run): the public
# API (with a real run, so the kernels compile), the configuration, the run
# file and the XYZ export.
SMOKE_TESTS := tests/test_public_api.py tests/test_config.py tests/io/test_runfile.py \
	tests/io/test_xyz.py
PY ?= 3.12
SMOKE_PYTHON ?= $(shell for p in python$(PY) $(HOME)/.pyenv/versions/$(PY)*/bin/python$(PY); do \
	$$p -c '' 2>/dev/null && { echo $$p; break; }; done)
SMOKE_VENV := .venv-$(PY)
smoke-python:
	@test -n "$(SMOKE_PYTHON)"

smoke:
	@test -n "$(SMOKE_PYTHON)" || { echo "no working python$(PY) found"; exit 1; }
	test -x $(SMOKE_VENV)/bin/python || $(SMOKE_PYTHON) -m venv $(SMOKE_VENV)
	$(SMOKE_VENV)/bin/python -m pip install --quiet -c constraints.txt -e . pytest
	NUMBA_CACHE_DIR=$(CURDIR)/$(SMOKE_VENV)/numba-cache/$(SRC_HASH) \
		$(SMOKE_VENV)/bin/python -m pytest -q -p no:cacheprovider $(SMOKE_TESTS)

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks mutation

bench: $(STAMP)
	$(BIN)/python benchmarks/engine.py

# not part of `make test`: every deliberate bug of mutation/mutants/*.toml against the tests
# meant to catch it (docs/testing.md); about half an hour on 2 cores
mutants: $(STAMP)
	mkdir -p runs
	$(BIN)/python mutation/run.py --markdown runs/mutants.md --json runs/mutants.json

clean:
	rm -rf $(VENV) .venv-3.* runs .pytest_cache
