#!/usr/bin/env bash
# Issue 50's published runs (Table 1, cpu scale, then the cpu-ceiling rows) from a frozen worktree of one code
# version, into a results folder outside the work tree; resumable (finished runs are reused, interrupted ones
# resume from their checkpoints). Run it in the background and again after every stop:
#   FROZEN=/work/frozen-acb5fea RESULTS=/work/irlbench-runs/results nohup setsid tools/published_runs.sh run > queue.log 2>&1 &
# `collect` copies the small files of every finished run into this checkout's results/ (commit them with their
# finals; never half-runs). On a fresh machine copy the committed results/table1-cpu* into $RESULTS first.
set -u
FROZEN="${FROZEN:?the frozen worktree (git worktree add --detach <dir> <commit>; make setup there)}"
RESULTS="${RESULTS:?a results folder outside the work tree}"
HERE="$(cd "$(dirname "$0")/.." && pwd)"
ORDER="sac piro gail dac ml_irl iq_learn bc hype piro_released airl f_irl mm filter csil p2il rank_pal rank_ral sqil dagger"
case "${1:-}" in
  run)
    cd "$FROZEN" || exit 1
    export OMP_NUM_THREADS=1 MPLBACKEND=Agg
    # one sweep over every method, in this order, so both workers stay busy across methods (a sweep per method
    # left one core idle while each method's last seed ran alone)
    only=(); for a in $ORDER; do only+=(--only "$a"); done
    echo "== $(date -u +%FT%T) table1 cpu: $ORDER"
    .venv/bin/irlbench sweep --suite table1 --scale cpu "${only[@]}" --results "$RESULTS" --workers 2 --keep-going
    echo "== $(date -u +%FT%T) table1 cpu-ceiling"
    .venv/bin/irlbench sweep --suite table1 --scale cpu-ceiling --results "$RESULTS" --workers 2 --keep-going
    echo "== $(date -u +%FT%T) done" ;;
  collect)
    cd "$RESULTS" || exit 1
    for st in $(find table1-cpu table1-cpu-ceiling -name status.json 2>/dev/null); do
      grep -q '"complete"' "$st" || continue
      d=$(dirname "$st"); mkdir -p "$HERE/results/$d"
      for f in config.yaml evals.csv meta.json metrics.jsonl status.json; do
        [ -f "$d/$f" ] && ! cmp -s "$d/$f" "$HERE/results/$d/$f" && cp "$d/$f" "$HERE/results/$d/$f" && echo "copied $d/$f"
      done
    done ;;
  *) echo "usage: FROZEN=... RESULTS=... $0 run|collect"; exit 2 ;;
esac
