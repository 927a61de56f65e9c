"""`irlbench` command line: list | expert | run | transfer | sweep | table | report | plot | pin | bench."""

from __future__ import annotations

import argparse
import os
import signal
import sys
from typing import TYPE_CHECKING
from importlib.metadata import version

from irlbench.errors import UserError, one_line

if TYPE_CHECKING:
    from irlbench.envs import TaskSpec


def _single_thread() -> None:
    """One torch/OpenMP thread per process and the allocator tuning (irlbench/sac/runtime.py)."""
    from irlbench.sac.runtime import configure_process

    configure_process()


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
    from irlbench.envs import get_task, task_names
    from irlbench.registry import ALGORITHMS, methods_markdown

    if args.markdown:
        print(methods_markdown(), end="")
        return 0
    print("Algorithms (LfO: can learn from observation, `--set lfo=true`):")
    for name in sorted(ALGORITHMS):
        tag = " [LfO]" if ALGORITHMS[name].lfo else ""
        print(f"  {name:<14} {ALGORITHMS[name].summary}{tag}")
    print("Tasks:")
    width = max(len(n) for n in task_names())
    for name in task_names():
        task = get_task(name)
        print(f"  {name:<{width}} {task.summary}")
        print(f"  {'':<{width}} demos: {_demo_status(task)}")
    return 0


def _demo_status(task: TaskSpec) -> str:
    from irlbench.data import demo_meta

    try:
        meta = demo_meta(task)
    except UserError as exc:
        return str(exc)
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
    from irlbench.envs import get_task
    from irlbench.experts import ensure_expert, with_expert_recipe

    from irlbench.resolve import check_seed

    if args.seed is not None:
        check_seed(args.seed)
    for flag, value in (("--n-demos", args.n_demos), ("--steps", args.steps)):
        if value is not None and value <= 0:
            raise UserError(f"{flag} must be a positive integer, got {value}")
    from irlbench.config import parse_set_overrides

    try:
        sac = parse_set_overrides(args.sac or [])
    except UserError as exc:
        raise UserError(str(exc).replace("--set", "--sac")) from None
    task = with_expert_recipe(get_task(args.env), algo=args.algo, steps=args.steps, sac=sac,
                              confirm_episodes=args.confirm_episodes)
    if args.seed is None:  # the committed expert is what a plain `irlbench expert --env T` returns, whatever its seed
        from irlbench.data import demo_meta

        args.seed = int((demo_meta(task) or {}).get("seed", 0)) if args.out is None else 0
    if sac and task.expert.algo != "sac":
        raise UserError(f"--sac sets a SAC expert's training; {task.name}'s expert is {task.expert.algo} (add --algo sac)")
    if args.export_warm_start:
        from irlbench.experts import export_warm_start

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
        from irlbench.data import minari_dataset_id, save_minari
        from irlbench.envs import make_env

        dataset_id = args.minari_id or minari_dataset_id(task.name)
        path = save_minari(demos, dataset_id, make_env(task))
        print(f"Minari dataset {dataset_id} -> {path} (use it with --set run.demos=minari:{dataset_id})")
    return 0


def cmd_run(args: argparse.Namespace) -> int:
    """`irlbench run`: one run of one method on one task and seed."""
    _single_thread()
    from pathlib import Path

    from irlbench.config import parse_set_overrides
    from irlbench.tables import print_run_summary
    from irlbench.trainer import run_experiment

    from irlbench.sweep import check_suite_name

    overrides = parse_set_overrides(args.set or [])
    if args.steps is not None and args.steps <= 0:
        raise UserError(f"--steps must be a positive integer, got {args.steps}")
    check_suite_name(args.suite, nested=True)
    folder, rows = run_experiment(args.algo, args.env, args.seed, overrides, args.steps, args.suite,
                                  Path(args.results), progress=not args.no_progress, argv=args.argv,
                                  algo_yaml=Path(args.config) if args.config else None)
    print_run_summary(folder, rows)
    return 0


def cmd_transfer(args: argparse.Namespace) -> int:
    """`irlbench transfer`: SAC on a finished run's frozen learned reward in another task."""
    _single_thread()
    from pathlib import Path

    from irlbench.config import parse_set_overrides
    from irlbench.sweep import check_suite_name
    from irlbench.transfer import run_transfer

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
    from pathlib import Path

    from irlbench.sweep import (describe_cost, estimate, expand, load_suite, missing_demos, recorded_expert_change,
                                run_progress, run_suite, select_runs, summarise)

    suite = load_suite(args.suite, args.scale, args.seeds)
    if args.reoptimise:
        return _reoptimise(args, suite)
    runs = select_runs(expand(suite), args.only or [])
    workers = sweep_workers(args.workers)
    cost_line = describe_cost(estimate(runs, Path(args.results), suite.name), workers)
    lacking = missing_demos(runs)
    if args.dry_run:
        other_expert = 0
        for spec in runs:
            state, done = run_progress(spec, suite.name, Path(args.results))
            where = {"complete": "  complete", "partial": f"  resumes near {done:,}", "new": ""}[state]
            change = recorded_expert_change(spec, suite.name, Path(args.results)) if state != "new" else None
            if change:
                other_expert += 1
                where = (f"  complete on an earlier expert ({change})" if state == "complete" else
                         f"  started on an earlier expert ({change}): refused on resume")
            print(f"{spec.algo:<14} {spec.task:<22} seed {spec.seed}  steps {spec.steps or 'default'}{where}")
        print(f"suite {suite.name}: {cost_line}")
        if other_expert:
            print(f"{other_expert} run folder{'s' if other_expert > 1 else ''} from an earlier expert than the "
                  "committed one (the table names which expert its scores are normalised by); remove "
                  f"{'them' if other_expert > 1 else 'it'} to run again on today's demos")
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
    from pathlib import Path

    from irlbench.sweep import reoptimisation_runs, run_reoptimisation, summarise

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


def cmd_table(args: argparse.Namespace) -> int:
    """`irlbench table`: a suite's paper-style table from its finished runs."""
    from pathlib import Path

    from irlbench.sweep import load_suite
    from irlbench.tables import (load_results, reoptimised_results, write_recovery_table, write_suite_table,
                                 write_visitation_table)

    suite = load_suite(args.suite, args.scale)
    df = load_results(Path(args.results), suite.name)
    if df.empty:
        raise UserError(f"no results under {Path(args.results) / suite.name}; run `irlbench sweep --suite {args.suite}"
                        f"{' --scale ' + args.scale if args.scale else ''}` first")
    base = Path(args.out) if args.out else Path("tables") / suite.name
    md = write_suite_table(suite, df, base, reoptimised_results(Path(args.results), suite.name))
    recovery_md = write_recovery_table(suite, df, Path(args.results), base)
    visitation_md = write_visitation_table(suite, Path(args.results), base)
    print(md + "".join("\n" + extra for extra in (recovery_md, visitation_md) if extra), end="")
    extras = [f"{base}_{name}.md, .tex, .csv and its figure" for name, text in (("recovery", recovery_md),
                                                                           ("visitation", visitation_md)) if text]
    print(f"(written to {base}.md, .tex, .csv" + "".join(f"; {e}" for e in extras) + ")")
    return 0


MAX_BOOTSTRAP_REPS = 100_000  # rliable holds reps x runs x tasks scores per method: 2,000 is its default


def check_bootstrap_reps(reps: int) -> None:
    """A one-line UserError unless `reps` is a bootstrap count rliable can hold."""
    if not 0 < reps <= MAX_BOOTSTRAP_REPS:
        raise UserError(f"--bootstrap-reps must be a positive integer up to {MAX_BOOTSTRAP_REPS:,}, got {reps}")


def cmd_report(args: argparse.Namespace) -> int:
    """`irlbench report`: a suite's self-contained HTML report."""
    from pathlib import Path

    from irlbench.report import build_report, default_path
    from irlbench.sweep import load_suite

    suite = load_suite(args.suite, args.scale)
    check_bootstrap_reps(args.bootstrap_reps)
    path = build_report(suite, Path(args.results), Path(args.out) if args.out else default_path(suite),
                        reps=args.bootstrap_reps)
    print(f"report: {path.resolve()} (one self-contained page: open it in a browser, no network needed)")
    return 0


def cmd_compare(args: argparse.Namespace) -> int:
    """`irlbench compare`: a user's runs beside a suite's published ones (irlbench.compare)."""
    from pathlib import Path

    from irlbench.compare import compare
    from irlbench.sweep import load_suite

    check_bootstrap_reps(args.bootstrap_reps)
    text, path = compare(Path(args.runs), load_suite(args.suite, args.scale), Path(args.results),
                         Path(args.out) if args.out else None, args.bootstrap_reps)
    print(text + f"(written to {path})")
    return 0


def cmd_plot(args: argparse.Namespace) -> int:
    """`irlbench plot`: a suite's reward curves, or the grid world's recovered rewards."""
    from pathlib import Path

    from irlbench.plots import plot_suite_curves
    from irlbench.tables import load_results

    from irlbench.sweep import TABLES_DIR, check_suite_name, is_suite_path, load_suite, suite_names

    is_suite = is_suite_path(args.suite) or (TABLES_DIR / f"{args.suite}.yaml").exists()
    if not is_suite:
        check_suite_name(args.suite, nested=True)
    if args.kind == "grid":
        if is_suite:
            args.suite = load_suite(args.suite, args.scale).name
        return _plot_grid(args)
    suite_name, groups = args.suite, {}
    if is_suite:
        suite = load_suite(args.suite, args.scale)
        suite_name, groups = suite.name, dict(suite.groups)
    df = load_results(Path(args.results), suite_name)
    if df.empty:
        hint = (f"run `irlbench sweep --suite {args.suite}` first" if is_suite else
                f"{args.suite!r} is neither a suite ({', '.join(suite_names())}) nor a results folder with runs")
        raise UserError(f"no results under {Path(args.results) / suite_name}; {hint}")
    written = plot_suite_curves(df, suite_name, groups, Path(args.out or f"tables/{suite_name}_curves"))
    print("wrote " + ", ".join(map(str, written)))
    return 0


def _plot_grid(args: argparse.Namespace) -> int:
    from pathlib import Path

    from irlbench.envs import get_task, make_env
    from irlbench.plots import plot_grid_rewards
    from irlbench.runs import load_reward_map

    task = get_task(args.env or "GridWorld-v0")
    files = sorted(Path(args.results, args.suite).glob(f"*/{task.name}/seed{args.seed}/recovered_reward.npy"))
    if not files:
        raise UserError(f"no recovered rewards under {Path(args.results) / args.suite}; run reward learners on {task.name} first")
    rewards = {f.parts[-4]: load_reward_map(f) for f in files}
    out = Path(args.out or f"tables/{args.suite}_grid")
    paths = plot_grid_rewards(rewards, make_env(task).unwrapped, out)
    print("wrote " + ", ".join(map(str, paths)))
    return 0


def _bench_side_by_side(args: argparse.Namespace) -> int:
    from irlbench.bench import write_side_by_side

    for title, table, path in write_side_by_side(args.steps, phases=not args.no_phases):
        print(f"{title}\n{table.drop(columns=['versions']).to_string(index=False)}\nwritten to {path}\n")
    return 0


def _bench_methods(args: argparse.Namespace) -> int:
    from irlbench.bench import methods_bench, sac_based_methods, write_method_speeds
    from irlbench.registry import get_algorithm_entry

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
    from irlbench.bench import update_speed_file
    from irlbench.envs import get_task

    if args.steps <= 0:
        raise UserError(f"--steps must be a positive integer, got {args.steps}")
    for name in args.tasks or []:
        get_task(name)
    if args.methods is not None:
        return _bench_methods(args)
    if args.flops is not None:
        from irlbench.bench import sac_based_methods, write_flops_bench

        for name in args.flops:
            if name not in sac_based_methods():
                raise UserError(f"bench --flops: {name!r} is not an online SAC-based method; accepted: "
                                f"{', '.join(sac_based_methods())}")
        print(f"written to {write_flops_bench(args.flops or None, (args.tasks or ['Hopper-v4'])[0])}")
        return 0
    if args.sweep:
        from irlbench.bench import write_sweep_bench

        runs = args.runs if args.runs is not None else 4
        if runs <= 0 or args.steps <= 0 or args.workers < 2:
            raise UserError(f"bench --sweep needs --runs >= 1, --steps >= 1 and --workers >= 2; got --runs {runs}, "
                            f"--steps {args.steps}, --workers {args.workers}")
        steps = args.steps if args.steps != 1000 else 30000  # --steps' default is the SAC bench's
        print(f"written to {write_sweep_bench(runs, steps, args.workers)}")
        return 0
    if args.evaluation:
        from irlbench.bench import write_evaluation_bench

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
    from irlbench import pins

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


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of every subcommand."""
    p = argparse.ArgumentParser(prog="irlbench", description="Unified IRL / imitation learning benchmark")
    p.add_argument("--debug", action="store_true", help="show tracebacks for input errors")
    p.add_argument("--version", action="version", version=f"irlbench {version('irlbench')}")
    sub = p.add_subparsers(dest="command", required=True)

    s = sub.add_parser("list", help="algorithms and tasks known, with demo status")
    s.add_argument("--markdown", action="store_true", help="only the methods, as the README's table")
    s.set_defaults(func=cmd_list)

    s = sub.add_parser("expert", help="train an expert on the true reward and roll out demonstrations")
    s.add_argument("--env", required=True, help="task name (see `irlbench list`)")
    s.add_argument("--seed", type=int, default=None,
                   help="training and rollout seed (default: the committed expert's seed, 0 with --out or none)")
    s.add_argument("--n-demos", type=int, default=None, help="number of demonstrations (default: task spec)")
    s.add_argument("--algo", choices=["sac", "ppo"], default=None, help="expert learner (default: task spec)")
    s.add_argument("--steps", type=int, default=None, help="expert training env steps (default: task spec)")
    s.add_argument("--sac", action="append", metavar="KEY=VALUE",
                   help="a SAC setting of the expert's training over the task spec's expert.sac, e.g. --sac lr=1e-3 "
                        "(recorded in the demos' metadata; a checkpoint goes on only under its own settings)")
    s.add_argument("--confirm-episodes", type=int, default=None, metavar="N",
                   help="SAC: keep a new best checkpoint only if N more deterministic episodes beat the best too "
                        "(default: task spec's expert.confirm_episodes; a training keeps the rule it started with)")
    s.add_argument("--stochastic", action="store_true", default=None, help="sample demo actions instead of mean actions")
    s.add_argument("--out", default=None, help="folder for demos and policy (default: envs/experts/<task>)")
    s.add_argument("--export-warm-start", action="store_true",
                   help="write the unfinished SAC training's weights (no replay buffer) into envs/experts/<task>/ "
                        "to commit; a training on a fresh machine goes on from them")
    s.add_argument("--force", action="store_true",
                   help="replace the task's committed expert in envs/experts/<task> (refused without it)")
    s.add_argument("--work", default=None, help="folder for the training's checkpoints (default: "
                   "$IRLBENCH_EXPERT_WORK, else results/experts); a training resumes from the checkpoint there")
    s.add_argument("--no-progress", action="store_true", help="no progress bar")
    s.add_argument("--minari", action="store_true",
                   help="also write the demos as a local Minari dataset (irlbench/<task>/expert-v0)")
    s.add_argument("--minari-id", default=None, metavar="ID", help="the Minari dataset id to write (implies --minari)")
    s.add_argument("--rollout-only", action="store_true",
                   help="no training: roll the demos out again from the kept expert policy in --out")
    s.set_defaults(func=cmd_expert)

    s = sub.add_parser("run", help="train one algorithm on one task with one seed")
    s.add_argument("--algo", required=True, help="algorithm name (see `irlbench list`)")
    s.add_argument("--env", required=True, help="task name (see `irlbench list`)")
    s.add_argument("--seed", type=int, default=0)
    s.add_argument("--steps", type=int, default=None, help="budget (env steps; gradient updates for offline methods)")
    s.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="override a config value (YAML scalar); sac.KEY and run.KEY reach those blocks")
    s.add_argument("--config", default=None, metavar="FILE",
                   help="your own settings for --algo: a YAML in the format of algorithms/<algo>.yaml (a default: "
                        "block and per-task blocks), used in place of the packaged one")
    s.add_argument("--suite", default="runs", help="results/<suite>/<algo>/<task>/seed<k>/ (default: runs)")
    s.add_argument("--results", default="results", help="results root folder")
    s.add_argument("--no-progress", action="store_true")
    s.set_defaults(func=cmd_run)

    s = sub.add_parser("transfer", help="train a fresh SAC policy on a frozen learned reward in another task")
    s.add_argument("--from", dest="source", required=True, help="a finished run folder of a reward-learning method")
    s.add_argument("--env", required=True, help="target task (e.g. one with altered dynamics)")
    s.add_argument("--seed", type=int, default=0)
    s.add_argument("--steps", type=int, default=None, help="policy env steps (default: the target task's budget)")
    s.add_argument("--set", action="append", metavar="KEY=VALUE", help="sac.KEY / run.KEY overrides for the new policy")
    s.add_argument("--checkpoint", choices=["final", "best"], default="final",
                   help="the source run's final reward, or its best evaluation's (runs with --set run.keep_best=true)")
    s.add_argument("--baseline", action="store_true", help="also train SAC on the target's true reward, same budget")
    s.add_argument("--episodes", type=int, default=5, help="trajectories drawn per policy in the figure")
    s.add_argument("--suite", default=None, help="default: transfer/<algo>-<source task>-seed<k>")
    s.add_argument("--results", default="results", help="results root folder")
    s.add_argument("--no-progress", action="store_true")
    s.set_defaults(func=cmd_transfer)

    s = sub.add_parser("sweep", help="run a suite (tables/<suite>.yaml); finished runs are skipped, others resume")
    s.add_argument("--suite", required=True)
    s.add_argument("--scale", default=None, help="a scale of the suite file (e.g. full, small, smoke)")
    s.add_argument("--seeds", type=int, default=None, help="number of seeds (0..N-1), overriding the suite's")
    s.add_argument("--backend", choices=["local", "ray"], default="local")
    s.add_argument("--workers", type=int, default=None,
                   help="parallel processes / Ray CPUs, one torch thread each (default: this machine's usable cores)")
    s.add_argument("--only", action="append", metavar="ALGO[:TASK[:SEED]]",
                   help="run only these of the suite's runs, in this order (repeatable; * for any part), e.g. "
                        "--only gail:Hopper-v4 --only dac:Hopper-v4:0")
    s.add_argument("--results", default="results")
    s.add_argument("--dry-run", action="store_true", help="print the runs and the estimated cost, run nothing")
    s.add_argument("--confirm", action="store_true", help="print the cost and ask before running")
    s.add_argument("--keep-going", action="store_true", help="exit 0 even when some runs failed (tables show them missing)")
    s.add_argument("--reoptimise", action="store_true",
                   help="instead: train a fresh SAC on each finished reward-learning run's frozen final reward "
                        "(same task, seed, budget), for the table's imitation / re-optimised column")
    s.add_argument("--wait", action="store_true",
                   help="wait for runs that another process is running (default: skip them), then collect them")
    s.set_defaults(func=cmd_sweep)

    s = sub.add_parser("pin", help="show the pinned small-scale scores, or re-run and rewrite them (--update)")
    s.add_argument("--update", action="store_true")
    s.add_argument("--only", nargs="+", metavar="ALGO", help="with --update or --spread: only these algorithms")
    s.add_argument("--spread", action="store_true",
                   help="re-run the pins with SAC's autograd update (other rounding) -> results/pinned/spread.json")
    s.add_argument("--workers", type=int, default=1, help="processes running pins side by side (default 1)")
    s.set_defaults(func=cmd_pin)

    s = sub.add_parser("bench", help="irlbench SAC beside SB3's on Hopper-v4 (steps/s, ratio, matmul floor, memory)")
    s.add_argument("--speed", action="store_true", help="instead: SAC env steps/s on each task -> tables/measured_speed.yaml")
    s.add_argument("--tasks", nargs="*", default=None)
    s.add_argument("--steps", type=int, default=1000)
    s.add_argument("--update-estimates", action="store_true",
                   help="with --speed: write the speeds into tables/measured_speed.yaml (the sweep's cost estimate; a "
                        "tracked file) instead of results/bench/")
    s.add_argument("--no-phases", action="store_true",
                   help="skip the PIRO / ML-IRL outer-iteration phase split (two iterations each, a few minutes)")
    s.add_argument("--methods", nargs="*", default=None, metavar="ALGO",
                   help="instead: each SAC-based method (all when none named) beside plain SAC at the same settings, "
                        "in turns, on --tasks (default Hopper-v4) at its table1 settings -> results/bench/methods.csv")
    s.add_argument("--window", type=int, default=None,
                   help="with --methods: budget steps per turn (default: the method's iteration, else 2000)")
    s.add_argument("--rounds", type=int, default=None, help="with --methods (default 1) or --evaluation (default 3): turns each")
    s.add_argument("--evaluation", action="store_true",
                   help="instead: the evaluator one episode at a time beside lock-step, on --tasks (default Hopper-v4) "
                        "-> results/bench/evaluation.csv")
    s.add_argument("--flops", nargs="*", default=None, metavar="ALGO",
                   help="instead: matrix-product FLOPs of one update of each method (default: the per-env-step ones) "
                        "beside plain SAC's at its settings, on the first of --tasks -> results/bench/flops.csv")
    s.add_argument("--sweep", action="store_true",
                   help="instead: a suite of --runs GAIL runs on Pendulum-v1 (--steps each, default 30000) swept with one "
                        "worker, then --workers; prints the throughput ratio -> results/bench/sweep.csv")
    s.add_argument("--runs", type=int, default=None, help="with --sweep: runs in the suite (default 4)")
    s.add_argument("--workers", type=int, default=2, help="with --sweep: workers of the second sweep (default 2)")
    s.set_defaults(func=cmd_bench)

    s = sub.add_parser("table", help="write tables/<suite>.md, .tex and .csv from result rows")
    s.add_argument("suite")
    s.add_argument("--scale", default=None)
    s.add_argument("--results", default="results")
    s.add_argument("--out", default=None)
    s.set_defaults(func=cmd_table)

    s = sub.add_parser("report", help="one self-contained HTML page of a suite: table, curves, rliable figures, runs")
    s.add_argument("--suite", required=True, help="a suite of tables/ or a suite YAML's path")
    s.add_argument("--scale", default=None)
    s.add_argument("--results", default="results")
    s.add_argument("--out", default=None, help="the HTML file (default: tables/<suite>.html)")
    s.add_argument("--bootstrap-reps", type=int, default=2000, help="bootstrap replicates of rliable's intervals")
    s.set_defaults(func=cmd_report)

    s = sub.add_parser("compare", help="your runs of a suite's scale beside its published runs, with the "
                                       "probability of improvement over each")
    s.add_argument("runs", help="a folder of your runs, <algo>/<task>/seed<k>/ (e.g. mine/table1-cpu of your sweep)")
    s.add_argument("--suite", required=True, help="the published suite (a name of tables/ or a suite YAML's path)")
    s.add_argument("--scale", default=None)
    s.add_argument("--results", default="results", help="the results root holding the published runs")
    s.add_argument("--out", default=None, help="the Markdown file (default: <runs>/compare-<suite>.md)")
    s.add_argument("--bootstrap-reps", type=int, default=2000, help="bootstrap replicates of rliable's intervals")
    s.set_defaults(func=cmd_compare)

    s = sub.add_parser("plot", help="reward curves from result rows")
    s.add_argument("kind", choices=["curves", "grid"], help="curves: reward curves; grid: recovered grid rewards")
    s.add_argument("--suite", required=True)
    s.add_argument("--scale", default=None)
    s.add_argument("--env", default=None, help="grid: the tabular task (default GridWorld-v0)")
    s.add_argument("--seed", type=int, default=0, help="grid: which seed's rewards")
    s.add_argument("--results", default="results")
    s.add_argument("--out", default=None, help="output path without extension (PNG and PDF are written)")
    s.set_defaults(func=cmd_plot)
    return p


def main(argv: list[str] | None = None) -> int:
    """Entry point: parse, dispatch, and turn a UserError into one line on stderr (exit 2)."""
    if hasattr(signal, "SIGPIPE"):
        signal.signal(signal.SIGPIPE, signal.SIG_DFL)  # `irlbench list | head` ends quietly
    parser = build_parser()
    argv = sys.argv[1:] if argv is None else list(argv)
    args = parser.parse_args(argv)
    args.argv = ["irlbench", *argv]
    try:
        return args.func(args) or 0
    except UserError as exc:
        if args.debug:
            raise
        print(f"irlbench: error: {one_line(exc)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("irlbench: interrupted; finished results are kept, rerun the same command to resume", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
