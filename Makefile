# Two commands do everything on a fresh machine with Python 3.11 and make:
#   make run   -- create .venv/, install, run the main job on built-in defaults
#   make test  -- the same set-up, then lint and the whole test suite (on both cores of
#                 the 2-core target machine: pytest-xdist, one test file per worker)
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed-stamp
# numba's cache=True does not notice edits to a kernel's callees in other files:
# one cache folder per content hash of the sources makes every edit a fresh build.
SRC_HASH := $(shell cat $$(find src -name '*.py' | LC_ALL=C sort) 2>/dev/null | sha1sum | cut -c1-12)
export NUMBA_CACHE_DIR := $(CURDIR)/$(VENV)/numba-cache/$(SRC_HASH)
export MPLBACKEND := Agg

.PHONY: run test lint bench mutants clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip==25.3
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

run: $(STAMP)
	mkdir -p runs
	$(BIN)/granular-clock simulate --overwrite --out runs/default.h5 --plot runs/default_n_left.png
	$(BIN)/granular-clock analyze runs/default.h5

test: $(STAMP)
	$(BIN)/ruff check src tests benchmarks mutation
	$(BIN)/python -m pytest -q -rs -n 2 --dist loadfile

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
	rm -rf $(VENV) runs .pytest_cache
