#!/usr/bin/env bash
# irlbench as a user installs it: the built wheel in a fresh venv outside the checkout, run from an empty folder.
# Checks that the suites are package data (`sweep --suite demo --dry-run` lists its runs), that one short run
# writes its folder under the working directory, and that nothing is written into the install.
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
PYTHON="${PYTHON:-python3}"
TMP="$(mktemp -d)"
trap 'rm -rf "$TMP"' EXIT
"$ROOT/.venv/bin/pip" wheel --quiet --no-deps --wheel-dir "$TMP/dist" "$ROOT"
"$PYTHON" -m venv "$TMP/venv"
"$TMP/venv/bin/pip" install --quiet --upgrade pip
"$TMP/venv/bin/pip" install --quiet torch==2.13.0  # first and pinned: an unpinned torch pulls a CUDA build
"$TMP/venv/bin/pip" install --quiet "$TMP"/dist/irlbench-*.whl
SITE="$("$TMP/venv/bin/python" -c 'import irlbench, pathlib; print(pathlib.Path(irlbench.__file__).parent)')"
before="$(find "$SITE" -type f ! -name '*.pyc' | sort | md5sum)"
mkdir "$TMP/work" && cd "$TMP/work"
export OMP_NUM_THREADS=1 MPLBACKEND=Agg
"$TMP/venv/bin/irlbench" --version
"$TMP/venv/bin/irlbench" sweep --suite demo --dry-run | tail -n 1 | grep -q "suite demo: " \
  || { echo "wheel check: the installed package does not know the demo suite"; exit 1; }
"$TMP/venv/bin/irlbench" run --algo bc --env Pendulum-v1 --steps 200 --no-progress
grep -q '"complete"' results/runs/bc/Pendulum-v1/seed0/status.json \
  || { echo "wheel check: the short run left no complete run folder under the working directory"; exit 1; }
after="$(find "$SITE" -type f ! -name '*.pyc' | sort | md5sum)"
[ "$before" = "$after" ] || { echo "wheel check: the run wrote into the install ($SITE)"; exit 1; }
echo "wheel check: installed from the wheel, demo suite found, one run complete under $TMP/work, install untouched"
