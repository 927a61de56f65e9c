#!/usr/bin/env bash
# Issue 50's published runs (Table 1, cpu scale, then the cpu-ceiling rows) from a frozen worktree of one code
# version, into a results folder outside the work tree; resumable (finished runs are reused, interrupted ones
# resume from their checkpoints). Run it in the background and again after every stop:
#   FROZEN=/work/frozen-acb5fea RESULTS=/work/irlbench-runs/results nohup setsid tools/published_runs.sh run > queue.log 2>&1 &
# `collect` copies the small files of every finished run into this checkout's results/ (commit them with their
# finals; never half-runs); `commit` collects and commits each new finished run with its final in the message
# (then regenerate the tables: `irlbench table table1 --scale cpu`, `irlbench plot curves --suite table1 --scale
# cpu`, `irlbench report --suite table1 --scale cpu`; tests/test_published.py fails until they are). On a fresh
# machine run `setup` first: it makes the frozen worktree at $FROZEN_COMMIT (default acb5fea, the published runs'
# code) with its venv, and copies into $RESULTS every committed run of results/table1-cpu* it lacks (no overwrite).
# While `run` goes on, change this file only by replacing it (write a copy, mv it over): bash reads a running
# script from its file as it goes, so an in-place edit changes what the queue runs when its sweeps end.
set -u
FROZEN="${FROZEN:?the frozen worktree (git worktree add --detach <dir> <commit>; make setup there)}"
RESULTS="${RESULTS:?a results folder outside the work tree}"
HERE="$(cd "$(dirname "$0")/.." && pwd)"
ORDER="sac piro gail dac ml_irl iq_learn bc hype piro_released airl f_irl mm filter rank_pal rank_ral sqil dagger"
# CSIL measured here beside a second worker: 69-80 s per 1k env steps (~3.5 h a run) with the two workers alone on
# the cores, ~84 ms an update (~4.4 h) while other work shares them; P2IL ~1.6-1.9 h by the bench's 28-35 ms a step,
# rank-game, SQIL and DAgger under 40 min by it. So the runs a session can finish go first, then
# the ceiling's two SAC runs, then these two: P2IL first, since a P2IL run ends within one session, while a CSIL
# run (~3.5 h) spans two and resumes only where the machine kept $RESULTS (a fresh machine on 2026-12-25 had lost
# CSIL seeds 2-3's 25k checkpoints).
SLOW="p2il csil"
sweep_in_order() {  # scale, methods: one sweep, so both workers stay busy across methods (a sweep per method
                    # left one core idle while each method's last seed ran alone)
  local scale=$1; shift
  local only=(); for a in "$@"; do only+=(--only "$a"); done
  echo "== $(date -u +%FT%T) table1 $scale: $*"
  .venv/bin/irlbench sweep --suite table1 --scale "$scale" "${only[@]}" --results "$RESULTS" --workers 2 --keep-going
}
FROZEN_COMMIT="${FROZEN_COMMIT:-acb5fea}"
case "${1:-}" in
  setup)
    # idempotent: what exists is kept (a worktree at another commit is refused, a run folder already in $RESULTS,
    # finished or resumable, is not touched)
    if [ ! -d "$FROZEN" ]; then git -C "$HERE" worktree add --detach "$FROZEN" "$FROZEN_COMMIT" || exit 1; fi
    have=$(git -C "$FROZEN" rev-parse HEAD) want=$(git -C "$HERE" rev-parse "$FROZEN_COMMIT^{commit}") || exit 1
    [ "$have" = "$want" ] || { echo "setup: $FROZEN is at ${have:0:7}, not $FROZEN_COMMIT"; exit 1; }
    [ -x "$FROZEN/.venv/bin/irlbench" ] || (cd "$FROZEN" && make setup) || exit 1
    mkdir -p "$RESULTS" || exit 1
    for d in "$HERE"/results/table1-cpu/*/*/seed* "$HERE"/results/table1-cpu-ceiling/*/*/seed*; do
      rel=${d#"$HERE"/results/}
      [ -d "$d" ] && [ ! -e "$RESULTS/$rel" ] || continue
      mkdir -p "$RESULTS/$(dirname "$rel")" && cp -r "$d" "$RESULTS/$rel" && echo "seeded $rel"
    done
    echo "setup: $FROZEN at ${want:0:7}; $RESULTS holds $(find "$RESULTS" -name status.json | xargs grep -l complete | wc -l) finished runs" ;;
  run)
    cd "$FROZEN" || exit 1
    export OMP_NUM_THREADS=1 MPLBACKEND=Agg
    # shellcheck disable=SC2086  # the method lists split into words on purpose
    sweep_in_order cpu $ORDER
    echo "== $(date -u +%FT%T) table1 cpu-ceiling"
    .venv/bin/irlbench sweep --suite table1 --scale cpu-ceiling --results "$RESULTS" --workers 2 --keep-going
    # shellcheck disable=SC2086
    sweep_in_order cpu $SLOW
    echo "== $(date -u +%FT%T) done" ;;
  collect)
    cd "$RESULTS" || exit 1
    for st in $(find table1-cpu table1-cpu-ceiling -name status.json 2>/dev/null); do
      grep -q '"complete"' "$st" || continue
      d=$(dirname "$st"); mkdir -p "$HERE/results/$d"
      for f in config.yaml evals.csv meta.json metrics.jsonl status.json; do
        if [ -f "$d/$f" ] && ! cmp -s "$d/$f" "$HERE/results/$d/$f"; then
          cp "$d/$f" "$HERE/results/$d/$f" && echo "copied $d/$f" || exit 1
        fi
      done
    done ;;
  commit)
    # collect, then one commit per finished run that is new or changed here, its final read from its evals.csv;
    # a run made by other code than the frozen worktree's is named and left uncommitted
    "$0" collect > /dev/null || exit 1
    cd "$HERE" || exit 1
    frozen_commit=$(git -C "$FROZEN" rev-parse HEAD)
    for d in $(git status --porcelain --untracked-files=all -- results/table1-cpu results/table1-cpu-ceiling \
               | awk '{print $2}' | xargs -r -n1 dirname | sort -u); do
      line=$(.venv/bin/python - "$d" "$frozen_commit" <<'PY'
import json, sys
from pathlib import Path
import pandas as pd
run, frozen = Path(sys.argv[1]), sys.argv[2]
meta, status = json.loads((run / "meta.json").read_text()), json.loads((run / "status.json").read_text())
if meta.get("commit") != frozen:
    sys.exit(f"{run}: made by {meta.get('commit')}, not the frozen {frozen[:7]}: left uncommitted")
final = pd.read_csv(run / "evals.csv")["normalised"].iloc[-1]
suite, algo, task, seed = run.parts[-4:]
print(f"Issue 50: {suite} {algo} {task} {seed.replace('seed', 'seed ')} (code {frozen[:7]}): final {final:.3f} "
      f"(wall_s {status['wall_s']:.0f}, {status['env_steps']} env steps)")
PY
) || continue
      git add "$d" && git commit -q -m "$line" && echo "committed: $line"
    done ;;
  pause|resume)
    # SIGSTOP / SIGCONT the workers (e.g. for a fresh-clone CI on the same cores); a run's wall_s keeps counting
    # while it is stopped, so each window is logged in $RESULTS/pauses.csv (UTC, the pids) to be read beside it
    pids=$(pgrep -f "$FROZEN/.venv/bin/python3 -B -c" | tr '\n' ' ')
    [ -n "$pids" ] || { echo "no worker of $FROZEN is running"; exit 1; }
    [ -f "$RESULTS/pauses.csv" ] || echo "event,utc,pids" > "$RESULTS/pauses.csv"
    # shellcheck disable=SC2086
    if [ "$1" = pause ]; then kill -STOP $pids; else kill -CONT $pids; fi
    echo "$1,$(date -u +%FT%T),$pids" | tee -a "$RESULTS/pauses.csv" ;;
  alone)
    # One run of the cpu sweep (ALGO:TASK:SEED) on IRLBENCH_THREADS torch threads (default 2), run as the sweep runs
    # it (run_experiment, the same folder, config and code) but not pinned to one thread: the sweep is. A CSIL run
    # takes ~3.5 h on one thread beside a second worker, which a 3-h session on a fresh machine cannot finish; its
    # update is ~1.6x faster on 2 threads (63-73 ms against 36-59 ms, results/diagnosis/csil-hopper), so ~2.7 h a
    # run. The thread count changes float
    # rounding only; each such run is logged in $RESULTS/alone.csv (UTC, run, threads) to be said beside its number.
    # Run it with the queue stopped (the two would share the cores), e.g.
    #   FROZEN=... RESULTS=... nohup setsid tools/published_runs.sh alone csil:Hopper-v4:2 >> alone.log 2>&1 &
    pattern="${2:?usage: $0 alone ALGO:TASK:SEED}"
    threads="${IRLBENCH_THREADS:-2}"
    cd "$FROZEN" || exit 1
    export OMP_NUM_THREADS="$threads" MKL_NUM_THREADS="$threads" MPLBACKEND=Agg
    # -B -c, as the sweep's workers run, so `pause` and `resume` find it too
    code=$(cat <<'PY'
import sys, time
from pathlib import Path
from irlbench.errors import UserError
from irlbench.sac.runtime import configure_process
from irlbench.sweep import expand, load_suite, select_runs
from irlbench.trainer import run_experiment
pattern, results, threads = sys.argv[1], Path(sys.argv[2]), int(sys.argv[3])
configure_process(threads=threads)
suite = load_suite("table1", "cpu")
try:
    chosen = select_runs(expand(suite), [pattern])
except UserError as exc:
    sys.exit(f"alone: {exc}")
if len(chosen) != 1:
    sys.exit(f"alone: '{pattern}' names {len(chosen)} runs; name one, ALGO:TASK:SEED")
spec = chosen[0]
log = results / "alone.csv"
with log.open("a") as f:
    f.write(("" if log.stat().st_size else "utc,run,threads\n") + f"{time.strftime('%Y-%m-%dT%H:%M:%S', time.gmtime())},{pattern},{threads}\n")
print(f"{pattern}: {spec.algo} {spec.task} seed {spec.seed} into {results} on {threads} threads", flush=True)
run_experiment(spec.algo, spec.task, spec.seed, spec.overrides, spec.steps, spec.suite or suite.name, results,
               progress=False)
print(f"{pattern}: complete", flush=True)
PY
)
    "$FROZEN/.venv/bin/python3" -B -c "$code" "$pattern" "$RESULTS" "$threads" ;;
  *) echo "usage: FROZEN=... RESULTS=... $0 setup|run|collect|commit|pause|resume|alone ALGO:TASK:SEED"; exit 2 ;;
esac
