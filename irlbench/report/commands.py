"""What each `irlbench` verb of the report wing does (table, report, compare, inspect, plot): the checks of its arguments,
the calls, and what it prints. irlbench.cli parses and dispatches here."""

from __future__ import annotations

import argparse
from pathlib import Path

from irlbench.common.errors import UserError
from irlbench.envs import get_task, make_env
from irlbench.report.compare import compare
from irlbench.report.html import build_report, default_path
from irlbench.report.inspect import inspect_run
from irlbench.report.plots import logged_metrics, plot_grid_rewards, plot_seed_diagnostics, plot_suite_curves
from irlbench.report.recovery import write_recovery_table, write_visitation_table
from irlbench.report.tables import load_results, reoptimised_results, write_suite_table
from irlbench.run.folder import RunFolder
from irlbench.suite.commands import run_and_summarise
from irlbench.suite.specs import check_suite_name, is_suite_path, load_suite, packaged_suite, suite_names


def cmd_table(args: argparse.Namespace) -> int:
    """`irlbench table`: a suite's paper-style table from its finished runs."""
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
    suite = load_suite(args.suite, args.scale)
    check_bootstrap_reps(args.bootstrap_reps)
    path = build_report(suite, Path(args.results), Path(args.out) if args.out else default_path(suite),
                        reps=args.bootstrap_reps)
    print(f"report: {path.resolve()} (one self-contained page: open it in a browser, no network needed)")
    return 0


def cmd_compare(args: argparse.Namespace) -> int:
    """`irlbench compare`: a user's runs beside a suite's published ones (irlbench.report.compare)."""
    check_bootstrap_reps(args.bootstrap_reps)
    text, path = compare(Path(args.runs), load_suite(args.suite, args.scale), Path(args.results),
                         Path(args.out) if args.out else None, args.bootstrap_reps)
    print(text + f"(written to {path})")
    return 0


def cmd_inspect(args: argparse.Namespace) -> int:
    """`irlbench inspect`: a finished run's learned reward along its own episodes and along its demos."""
    print(inspect_run(args.run, args.episodes), end="")
    return 0


def cmd_plot(args: argparse.Namespace) -> int:
    """`irlbench plot`: a suite's reward curves, or the grid world's recovered rewards."""
    is_suite = is_suite_path(args.suite) or packaged_suite(args.suite).exists()
    if not is_suite:
        check_suite_name(args.suite, nested=True)
    if args.kind in ("grid", "metrics"):
        if is_suite:
            args.suite = load_suite(args.suite, args.scale).name
        return _plot_grid(args) if args.kind == "grid" else _plot_metrics(args)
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
    task = get_task(args.env or "GridWorld-v0")
    with_maps = [rf for rf in RunFolder.find(Path(args.results, args.suite))
                 if rf.task == task.name and rf.seed == args.seed and rf.reward_map_path.exists()]
    if not with_maps:
        raise UserError(f"no recovered rewards under {Path(args.results) / args.suite}; run reward learners on {task.name} first")
    rewards = {rf.algo: rf.reward_map() for rf in with_maps}
    out = Path(args.out or f"tables/{args.suite}_grid")
    paths = plot_grid_rewards(rewards, make_env(task).unwrapped, out)
    print("wrote " + ", ".join(map(str, paths)))
    return 0


def _plot_metrics(args: argparse.Namespace) -> int:
    """One method's runs of a suite: its logged training metrics per seed beside its evaluations."""
    suite_dir = Path(args.results, args.suite)
    every = [rf for rf in RunFolder.find(suite_dir) if rf.evals_path.exists()]
    algos = sorted({rf.algo for rf in every})
    if not args.algo or args.algo not in algos:
        what = f"--algo {args.algo!r} has no runs there" if args.algo else "--algo is required for `plot metrics`"
        raise UserError(f"{what}; methods with runs under {suite_dir}: {', '.join(algos) or 'none'}")
    runs = [rf for rf in every if rf.algo == args.algo]
    tasks = sorted({rf.task for rf in runs})
    task = args.env or (tasks[0] if len(tasks) == 1 else None)
    if task not in tasks:
        raise UserError(f"--env {'is required: ' + args.algo + ' ran on several tasks' if task is None else repr(task) + ' has no ' + args.algo + ' runs'}"
                        f"; its tasks: {', '.join(tasks)}")
    runs = sorted((rf for rf in runs if rf.task == task), key=lambda rf: rf.seed)
    available = logged_metrics(runs)
    metrics = args.metric or available
    unknown = [m for m in metrics if m not in available]
    if unknown or not metrics:
        raise UserError(f"{args.algo} on {task} logged no metric {', '.join(map(repr, unknown))}; "
                        f"it logged: {', '.join(available) or 'none'}")
    out = Path(args.out or f"tables/{args.suite}_{args.algo}_{task}_metrics")
    paths = plot_seed_diagnostics(runs, metrics, out, title=f"{args.suite}: {args.algo} on {task}")
    print("wrote " + ", ".join(map(str, paths)))
    return 0


def cmd_run(args: argparse.Namespace) -> int:
    """`irlbench run`: the suite wing's run and summary, then on the grid the run's reward map beside the truth
    (reward_map.png / .pdf in its folder, with the greedy paths of the policy optimal for each)."""
    rf = RunFolder(run_and_summarise(args))
    if rf.reward_map_path.exists():
        task = get_task(args.env)
        paths = plot_grid_rewards({args.algo: rf.reward_map()}, make_env(task).unwrapped, rf.reward_figure_stem)
        print(f"  reward map beside the truth: {paths[0]}")
    return 0
