# irlbench: every target sets itself up (venv, torch CPU wheel first, then the package).
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
SCALE  ?= smoke
export OMP_NUM_THREADS ?= 1
export MPLBACKEND ?= Agg

.PHONY: setup demo test test-all clean

setup: $(STAMP)

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	# torch first and pinned: an unpinned torch pulls a multi-GB CUDA build
	$(BIN)/pip install --quiet torch==2.13.0
	$(BIN)/pip install --quiet -e ".[test]"
	touch $(STAMP)

# BC (and every algorithm in tables/demo.yaml) on cheap tasks from committed demos,
# then a table and a reward-curve figure. A second call reuses finished runs.
demo: $(STAMP)
	$(BIN)/irlbench sweep --suite demo --workers 2
	$(BIN)/irlbench table demo
	$(BIN)/irlbench plot curves --suite demo

# The default test run (what CI runs): unit, smoke and fast learning tests.
test: $(STAMP)
	$(BIN)/python -m pytest -q -m "not slow"

# Everything, slow learning tests included.
test-all: $(STAMP)
	$(BIN)/python -m pytest -q

clean:
	rm -rf results/runs results/demo tables/demo.md tables/demo_curves.*
