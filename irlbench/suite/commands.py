"""What each `irlbench` verb of the suite wing does (list, expert, run, transfer, sweep, bench, pin): the checks of
its arguments, the calls, and what it prints. irlbench.cli parses and dispatches here."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from irlbench.common.config import parse_set_overrides
from irlbench.common.errors import UserError
from irlbench.core.registry import ALGORITHMS, get_algorithm_entry, methods_markdown
from irlbench.core.resolve import check_seed
from irlbench.data.files import demo_meta, minari_dataset_id, save_minari
from irlbench.envs import TaskSpec, get_task, make_env, task_names
from irlbench.experts.pipeline import ensure_expert
from irlbench.experts.sac_expert import export_warm_start
from irlbench.experts.training import with_expert_recipe
from irlbench.run.folder import RunFolder
from irlbench.run.trainer import run_experiment
from irlbench.sac.runtime import configure_process
from irlbench.suite import pins
from irlbench.suite.bench import (
    methods_bench,
    sac_based_methods,
    update_speed_file,
    write_evaluation_bench,
    write_flops_bench,
    write_method_speeds,
    write_side_by_side,
    write_sweep_bench,
)
from irlbench.suite.cost import (
    describe_cost,
    estimate,
    missing_demos,
    recorded_config_change,
    recorded_expert_change,
    run_progress,
)
from irlbench.suite.specs import check_suite_name, expand, load_suite, select_runs
from irlbench.suite.sweep import reoptimisation_runs, run_reoptimisation, run_suite, summarise
from irlbench.suite.transfer import run_transfer


def _single_thread() -> None:
    """One torch/OpenMP thread per process and the allocator tuning (irlbench/sac/runtime.py)."""
    configure_process()


def print_run_summary(folder: Path, rows: list[dict]) -> None:
    """One run's final evaluation and folder, printed after `irlbench run`."""
    if not rows:
        print(f"{folder}: no evaluation rows")
        return
    last = rows[-1]
    print(f"{folder}: {len(rows)} evaluations; final return {float(last['return_mean']):.1f} ± "
          f"{float(last['return_std']):.1f}, normalised {float(last['normalised']):.3f} "
          f"(env steps {last['env_steps']}, updates {last['updates']}, {float(last['wall_s']):.0f} s)")


def print_recovery_summary(folder: Path) -> None:
    """A grid run's reward recovery at its last evaluation (recovery.jsonl), or an arena run's visitation error
    (visitation.jsonl): what `irlbench run` on those tasks is for, printed under its final return."""
    rf = RunFolder(folder)
    recovery, visitation = rf.log_rows(RunFolder.RECOVERY), rf.log_rows(RunFolder.VISITATION)
    if recovery:
        r = recovery[-1]
        optimal = ", ".join(f"{where} {r[key]:.2f}" for where, key in (
            ("training MDP", "normalised_optimal_for_learned"), ("far start", "far_start_normalised_optimal_for_learned"),
            ("slip", "slip_normalised_optimal_for_learned")) if isinstance(r.get(key), (int, float)))
        print(f"  reward recovery: Pearson {r['pearson']:.2f}, Spearman {r['spearman']:.2f} (state reward), EPIC "
              f"{r['epic_transitions']:.2f} on (s, a, s'); the policy optimal for it, normalised: {optimal}")
    if visitation and isinstance(visitation[-1].get("visitation_error"), (int, float)):
        print(f"  zone visitation error against the real animals' (weighted mean): {visitation[-1]['visitation_error']:.1%}")


def demo_quality(demos, task: TaskSpec) -> str:
    """What a researcher checks before trusting an expert: the spread of its demos' returns, how many end
    before the horizon (a fall), and the gap to the task's target."""
    returns, lengths = demos.episode_returns(), demos.episode_lengths
    short = lengths < task.horizon
    falls = (f"{int(short.sum())} end before the {task.horizon}-step horizon (shortest {int(lengths.min())})"
             if short.any() else f"all {task.horizon} steps")
    target = task.expert.target_return
    gap = "" if target is None else (f"; target {target:g} reached" if returns.mean() >= target
                                     else f"; target {target:g}: short by {target - returns.mean():.1f}")
    return f"returns {returns.min():.1f}..{returns.max():.1f}, {falls}{gap}"


def sweep_workers(requested: int | None) -> int:
    """A sweep's worker count: as asked, or one per core this process may use (runs are single-threaded)."""
    if requested is None:
        return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
    if requested < 1:
        raise UserError(f"--workers must be a positive integer, got {requested}")
    return requested


def cmd_list(args: argparse.Namespace) -> int:
    """`irlbench list`: the registered algorithms and the tasks with their demos."""
    if args.markdown:
        print(methods_markdown(), end="")
        return 0
    print("Algorithms (LfO: can learn from observation, `--set lfo=true`; discrete: runs Discrete-action tasks too;\n"
          "tabular: runs the exact tabular tasks only):")
    for name in sorted(ALGORITHMS):
        e = ALGORITHMS[name]
        tags = [t for t, on in (("LfO", e.lfo), ("discrete", e.discrete), ("tabular", e.tabular)) if on]
        print(f"  {name:<14} {e.summary}" + "".join(f" [{t}]" for t in tags))
    print("Tasks (actions: box or discrete):")
    width = max(len(n) for n in task_names())
    for name in task_names():
        task = get_task(name)
        print(f"  {name:<{width}} {task.summary} [{task.actions}]")
        print(f"  {'':<{width}} demos: {_demo_status(task)}")
    return 0


def _demo_status(task: TaskSpec) -> str:
    try:
        meta = demo_meta(task)
    except UserError as exc:
        return str(exc)
    if meta is None and task.discrete and not task.tabular:
        return "none (no expert recipe for discrete actions yet: methods that need no demos run here)"
    if meta is None:
        return f"none (run `irlbench expert --env {task.name}`)"
    train = meta.get("expert_training", {})
    paper = f"; the paper's expert: {task.paper_expert_return:g}" if task.paper_expert_return is not None else ""
    return (f"{meta.get('n_episodes')} episodes, expert return {meta.get('expert_return_mean', float('nan')):.1f}"
            f" ± {meta.get('expert_return_std', float('nan')):.1f} (random {meta.get('random_return_mean', float('nan')):.1f}),"
            f" {train.get('algo')} {train.get('steps')} steps, {meta.get('source')}{paper}")


def cmd_expert(args: argparse.Namespace) -> int:
    """`irlbench expert`: train (or resume) a task's expert and roll out its demos."""
    _single_thread()

    if args.seed is not None:
        check_seed(args.seed)
    for flag, value in (("--n-demos", args.n_demos), ("--steps", args.steps)):
        if value is not None and value <= 0:
            raise UserError(f"{flag} must be a positive integer, got {value}")

    try:
        sac = parse_set_overrides(args.sac or [])
    except UserError as exc:
        raise UserError(str(exc).replace("--set", "--sac")) from None
    task = with_expert_recipe(get_task(args.env), algo=args.algo, steps=args.steps, sac=sac,
                              confirm_episodes=args.confirm_episodes)
    if args.seed is None:  # the committed expert is what a plain `irlbench expert --env T` returns, whatever its seed
        args.seed = int((demo_meta(task) or {}).get("seed", 0)) if args.out is None else 0
    if sac and task.expert.algo != "sac":
        raise UserError(f"--sac sets a SAC expert's training; {task.name}'s expert is {task.expert.algo} (add --algo sac)")
    if args.export_warm_start:
        if task.expert.algo != "sac":
            raise UserError(f"--export-warm-start is for SAC experts; {task.name}'s is {task.expert.algo} (add --algo sac)")
        print(f"warm start -> {export_warm_start(task, args.seed, args.work)} (commit it; a training on a fresh "
              "machine goes on from it without its replay buffer)")
        return 0
    demos = ensure_expert(task, seed=args.seed, n_demos=args.n_demos,
                          deterministic=None if args.stochastic is None else not args.stochastic,
                          out=args.out, progress=not args.no_progress, rollout_only=args.rollout_only,
                          work_root=args.work, force=args.force,
                          match_recipe=args.algo is not None or args.steps is not None or bool(sac)
                          or args.confirm_episodes is not None)
    m = demos.meta
    print(f"{task.name}: {demos.n_episodes} demos, expert return {m['expert_return_mean']:.1f} ± "
          f"{m['expert_return_std']:.1f}, random {m['random_return_mean']:.1f} -> {args.out or task.expert_dir}")
    print(f"  {demo_quality(demos, task)}")
    if args.minari or args.minari_id:
        dataset_id = args.minari_id or minari_dataset_id(task.name)
        path = save_minari(demos, dataset_id, make_env(task))
        print(f"Minari dataset {dataset_id} -> {path} (use it with --set run.demos=minari:{dataset_id})")
    return 0


def cmd_run(args: argparse.Namespace) -> int:
    """`irlbench run`: one run of one method on one task and seed."""
    run_and_summarise(args)
    return 0


def run_and_summarise(args: argparse.Namespace) -> Path:
    """`irlbench run`'s work: the run, its final evaluation (and on the grid / arena its recovery) printed; the
    run folder."""
    _single_thread()
    overrides = parse_set_overrides(args.set or [])
    if args.steps is not None and args.steps <= 0:
        raise UserError(f"--steps must be a positive integer, got {args.steps}")
    check_suite_name(args.suite, nested=True)
    folder, rows = run_experiment(args.algo, args.env, args.seed, overrides, args.steps, args.suite,
                                  Path(args.results), progress=not args.no_progress, argv=args.argv,
                                  algo_yaml=Path(args.config) if args.config else None)
    print_run_summary(folder, rows)
    print_recovery_summary(folder)
    return folder


def cmd_transfer(args: argparse.Namespace) -> int:
    """`irlbench transfer`: SAC on a finished run's frozen learned reward in another task."""
    _single_thread()

    for flag, value in (("--steps", args.steps), ("--episodes", args.episodes)):
        if value is not None and value <= 0:
            raise UserError(f"{flag} must be a positive integer, got {value}")
    if args.suite is not None:
        check_suite_name(args.suite, nested=True)
    run_transfer(Path(args.source), args.env, args.seed, parse_set_overrides(args.set or []), args.steps, args.suite,
                 Path(args.results), checkpoint=args.checkpoint, baseline=args.baseline, episodes=args.episodes,
                 progress=not args.no_progress, argv=args.argv)
    return 0


def cmd_sweep(args: argparse.Namespace) -> int:
    """`irlbench sweep`: every run of a suite, resumable, over local workers or Ray."""
    _single_thread()

    suite = load_suite(args.suite, args.scale, args.seeds)
    if args.reoptimise:
        return _reoptimise(args, suite)
    runs = select_runs(expand(suite), args.only or [])
    workers = sweep_workers(args.workers)
    cost_line = describe_cost(estimate(runs, Path(args.results), suite.name), workers)
    lacking = missing_demos(runs)
    if args.dry_run:
        other_expert = other_config = 0
        for spec in runs:
            state, done = run_progress(spec, suite.name, Path(args.results))
            where = {"complete": "  complete", "partial": f"  resumes near {done:,}", "new": ""}[state]
            change = recorded_expert_change(spec, suite.name, Path(args.results)) if state != "new" else None
            settings = recorded_config_change(spec, suite.name, Path(args.results)) if state != "new" else None
            if change:
                other_expert += 1
                where = (f"  complete on an earlier expert ({change})" if state == "complete" else
                         f"  started on an earlier expert ({change}): refused on resume")
            elif settings:
                other_config += 1
                where = (f"  complete under other settings ({settings} differs from today's): refused" if state == "complete"
                         else f"  started under other settings ({settings} differs from today's): refused on resume")
            print(f"{spec.algo:<14} {spec.task:<22} seed {spec.seed}  steps {spec.steps or 'default'}{where}")
        print(f"suite {suite.name}: {cost_line}")
        if other_expert:
            print(f"{other_expert} run folder{'s' if other_expert > 1 else ''} from an earlier expert than the "
                  "committed one (the table names which expert its scores are normalised by); remove "
                  f"{'them' if other_expert > 1 else 'it'} to run again on today's demos")
        if other_config:
            print(f"{other_config} run folder{'s' if other_config > 1 else ''} made under other settings than the runs "
                  "resolve to today (each kept its config.yaml; the sweep fails them, naming each): remove "
                  f"{'them' if other_config > 1 else 'it'} to run again under today's, or sweep the code they were made by")
        if lacking:
            print(f"tasks without demos (their runs will fail): {', '.join(lacking)}")
        return 0
    print(f"suite {suite.name}: {cost_line}", file=sys.stderr)
    if args.confirm and sys.stdin.isatty() and input("run it? [y/N] ").strip().lower() not in ("y", "yes"):
        print("not started")
        return 0
    results = run_suite(suite, Path(args.results), workers=workers, backend=args.backend, wait=args.wait,
                        only=args.only)
    for spec, status in results:
        if status != "ok":
            print(f"{spec.algo} {spec.task} seed {spec.seed}: {status}", file=sys.stderr)
    counts = summarise(results)
    print(f"suite {suite.name}: {counts['ok']} runs complete, {counts['diverged']} diverged, {counts['failed']} failed, "
          f"{counts['skipped']} skipped (running elsewhere; --wait waits for them)")
    return 2 if (counts["failed"] or counts["diverged"]) and not args.keep_going else 0


def _reoptimise(args: argparse.Namespace, suite) -> int:
    """`sweep --reoptimise`: a fresh SAC on each finished reward-learning run's frozen reward."""
    if args.dry_run:
        runs, unfinished = reoptimisation_runs(suite, Path(args.results))
        for spec in runs:
            print(f"sac on {spec.overrides['reward_from']}  steps {spec.steps}")
        print(f"suite {suite.name}: {len(runs)} re-optimisation runs" +
              (f"; not finished, so not re-optimised: {', '.join(unfinished)}" if unfinished else ""))
        return 0
    results, unfinished = run_reoptimisation(suite, Path(args.results), sweep_workers(args.workers), args.backend)
    counts = summarise(results)
    print(f"suite {suite.name}: {counts['ok']} re-optimisation runs complete, {counts['failed']} failed, "
          f"{counts['diverged']} diverged" + (f"; not finished, so not re-optimised: {', '.join(unfinished)}"
                                              if unfinished else "")
          + f"; `irlbench table {args.suite}` shows them")
    return 2 if (counts["failed"] or counts["diverged"]) and not args.keep_going else 0


def _bench_side_by_side(args: argparse.Namespace) -> int:

    for title, table, path in write_side_by_side(args.steps, phases=not args.no_phases):
        print(f"{title}\n{table.drop(columns=['versions']).to_string(index=False)}\nwritten to {path}\n")
    return 0


def _bench_methods(args: argparse.Namespace) -> int:

    accepted = sac_based_methods()
    for name in args.methods:
        get_algorithm_entry(name)  # an unknown name: the registry's one-line error
        if name not in accepted:
            raise UserError(f"{name} is not an online SAC-based method to set beside SAC; accepted: {', '.join(accepted)}")
    for flag, value in (("--window", args.window), ("--rounds", args.rounds)):
        if value is not None and value <= 0:
            raise UserError(f"{flag} must be a positive integer, got {value}")
    rows = []
    for task in args.tasks or ["Hopper-v4"]:
        rows += methods_bench(args.methods or None, task, window=args.window, rounds=args.rounds or 1)
    if args.update_estimates:
        path = write_method_speeds(rows)
        print(f"method speeds written to {path} (the sweep's cost estimate reads them)")
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    """`irlbench bench`: SAC beside SB3, measured speeds, or the methods side by side."""
    _single_thread()

    if args.steps <= 0:
        raise UserError(f"--steps must be a positive integer, got {args.steps}")
    for name in args.tasks or []:
        get_task(name)
    if args.methods is not None:
        return _bench_methods(args)
    if args.flops is not None:
        for name in args.flops:
            if name not in sac_based_methods():
                raise UserError(f"bench --flops: {name!r} is not an online SAC-based method; accepted: "
                                f"{', '.join(sac_based_methods())}")
        print(f"written to {write_flops_bench(args.flops or None, (args.tasks or ['Hopper-v4'])[0])}")
        return 0
    if args.sweep:
        runs = args.runs if args.runs is not None else 4
        if runs <= 0 or args.steps <= 0 or args.workers < 2:
            raise UserError(f"bench --sweep needs --runs >= 1, --steps >= 1 and --workers >= 2; got --runs {runs}, "
                            f"--steps {args.steps}, --workers {args.workers}")
        steps = args.steps if args.steps != 1000 else 30000  # --steps' default is the SAC bench's
        print(f"written to {write_sweep_bench(runs, steps, args.workers)}")
        return 0
    if args.evaluation:
        if args.rounds is not None and args.rounds <= 0:
            raise UserError(f"--rounds must be a positive integer, got {args.rounds}")
        print(f"written to {write_evaluation_bench(args.tasks or None, rounds=args.rounds or 3)}")
        return 0
    if not args.speed:
        return _bench_side_by_side(args)
    out = update_speed_file(args.tasks or None, args.steps, into_tables=args.update_estimates)
    print(f"written to {out}" + ("" if args.update_estimates else
                                 " (--update-estimates writes it into tables/ for the sweep's cost estimate)"))
    return 0


def cmd_pin(args: argparse.Namespace) -> int:
    """`irlbench pin`: show, update or spread-check the pinned scores."""
    _single_thread()

    if args.workers < 1:
        raise UserError(f"--workers must be a positive integer, got {args.workers}")
    if args.spread:
        data = pins.spread(workers=args.workers, only=args.only)
        fragile = {k: e for k, e in data["pins"].items()
                   if e["difference"] > pins.TOLERANCE or e["rerun"] < pins.FLOOR - pins.TOLERANCE}
        worst = max(data["pins"].items(), key=lambda kv: kv[1]["difference"], default=("-", {"difference": 0.0}))
        print(f"rounding spread: largest {worst[1]['difference']:.4f} ({worst[0]}); tolerance {pins.TOLERANCE}; "
              f"written {pins.SPREAD_FILE}")
        if fragile:
            print("outside the tolerance under other rounding (move these budgets to where the method has settled): "
                  + "; ".join(f"{k} pinned {e['pinned']:.3f} rerun {e['rerun']:.3f}" for k, e in fragile.items()))
            return 1
        return 0
    if not args.update:
        data = pins.load()
        print(f"pinned (floor {data['floor_normalised']}, tolerance {data['tolerance_normalised']} normalised):")
        for s in data["scores"]:
            print(f"  {pins.pin_id(s):<20} {s['task']:<20} {s['steps']:>6} steps  normalised {s['normalised']:.4f}"
                  f"  {s['commit'][:10]}")
        return 0
    pins.update(only=args.only, workers=args.workers)
    print(f"written {pins.PINS_FILE}" + (f" ({', '.join(args.only)} re-pinned)" if args.only else ""))
    return 0
