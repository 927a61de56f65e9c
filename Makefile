# irlbench: every target sets itself up (venv, torch CPU wheel first, then the package).
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
SCALE  ?= full
# sweep processes: one per core
WORKERS ?= $(shell nproc 2>/dev/null || echo 1)
export OMP_NUM_THREADS ?= 1
export MPLBACKEND ?= Agg

.PHONY: setup demo test test-all lint typecheck docs wheel-check mutations table1 bench clean

setup: $(STAMP)

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	# torch first and pinned: an unpinned torch pulls a multi-GB CUDA build
	$(BIN)/pip install --quiet torch==2.13.0
	$(BIN)/pip install --quiet -e ".[test]"
	touch $(STAMP)

# Six imitation methods (tables/demo.yaml) on Pendulum-v1 from committed demos at the pins' budgets, then the
# table, a reward-curve figure and the HTML report (its path is the last line). A second call reuses finished runs.
demo: $(STAMP)
	$(BIN)/irlbench sweep --suite demo --workers 2
	$(BIN)/irlbench table demo
	$(BIN)/irlbench plot curves --suite demo
	$(BIN)/irlbench report --suite demo

# Table 1: the sweep at SCALE (full by default: prints its cost and asks unless YES=1; small: a few
# hours; smoke: minutes), then the table (tables/table1*.md|.tex|.csv), reward curves and the HTML report.
table1: $(STAMP)
	$(BIN)/irlbench sweep --suite table1 --scale $(SCALE) --workers $(WORKERS) --dry-run | tail -n 2
	@if [ "$(SCALE)" = "full" ] && [ "$(YES)" != "1" ]; then \
	  printf 'Run the full sweep? [y/N] '; read ans; case "$$ans" in y|Y|yes) ;; *) echo "not started (YES=1 skips this question)"; exit 1;; esac; fi
	$(BIN)/irlbench sweep --suite table1 --scale $(SCALE) --workers $(WORKERS) --keep-going
	$(BIN)/irlbench table table1 --scale $(SCALE)
	$(BIN)/irlbench plot curves --suite table1 --scale $(SCALE)
	$(BIN)/irlbench report --suite table1 --scale $(SCALE)
	@# the cpu scale's ceiling (SAC on the true reward on the tasks the scale leaves out) and its table
	@if [ "$(SCALE)" = "cpu" ]; then \
	  $(BIN)/irlbench sweep --suite table1 --scale cpu-ceiling --workers $(WORKERS) --keep-going && \
	  $(BIN)/irlbench table table1 --scale cpu-ceiling; fi

# irlbench's SAC beside stable-baselines3's (same run), the matmul floor, peak memory -> results/bench/
bench: $(STAMP)
	$(BIN)/irlbench bench

# The default test run (what CI runs): unit, smoke, and the pins at learning budgets, in TEST_WORKERS processes.
TEST_WORKERS ?= 2
test: $(STAMP)
	$(BIN)/python -m pytest -q -m "not slow" -n $(TEST_WORKERS)

# ruff (pyflakes, pycodestyle, bugbear, pyupgrade; settings in pyproject.toml) over the package, tests and examples,
# then the wings' import contracts (.importlinter; every import counts, inside functions too).
lint: $(STAMP)
	$(BIN)/ruff check irlbench algorithms envs tests examples tools
	$(BIN)/python tools/staged.py lint-imports

# mypy over the package as it installs (irlbench/, algorithms/ and envs/; settings in pyproject.toml).
typecheck: $(STAMP)
	$(BIN)/python tools/staged.py mypy

# The manual (docs/, mkdocs-material) into build/site; --strict: a broken link or anchor fails it.
docs: $(STAMP)
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict --quiet

# The built wheel in a fresh venv outside the checkout: the demo suite found, one short run, the install untouched.
wheel-check: $(STAMP)
	bash tools/wheel_check.sh

# Everything, slow learning tests and slow pins included.
test-all: $(STAMP)
	$(BIN)/python -m pytest -q -n $(TEST_WORKERS)

# Break one loss term per family in a scratch worktree and check that `make test` fails (results/mutations.md).
mutations: $(STAMP)
	$(BIN)/python tests/mutations.py --workers $(TEST_WORKERS)

clean:
	rm -rf results/runs results/demo tables/demo.md tables/demo_curves.* tables/demo.html
