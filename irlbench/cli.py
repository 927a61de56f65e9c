"""`irlbench` command line: list | expert | run | transfer | sweep | table | report | compare | inspect | plot | pin | bench.

Parsing and dispatch only: each verb's work is a function of the wing that owns it (irlbench.suite.commands,
irlbench.report.commands), named by its parser as "wing.module:function" and imported only when that verb runs,
so `irlbench --help` starts without torch or the simulators."""

from __future__ import annotations

import argparse
import importlib
import signal
import sys
from importlib.metadata import version

from irlbench.common.errors import UserError, one_line


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of every subcommand."""
    p = argparse.ArgumentParser(prog="irlbench", description="Unified IRL / imitation learning benchmark")
    p.add_argument("--debug", action="store_true", help="show tracebacks for input errors")
    p.add_argument("--version", action="version", version=f"irlbench {version('irlbench')}")
    sub = p.add_subparsers(dest="command", required=True)

    s = sub.add_parser("list", help="algorithms and tasks known, with demo status")
    s.add_argument("--markdown", action="store_true", help="only the methods, as the README's table")
    s.set_defaults(func="suite.commands:cmd_list")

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
    s.set_defaults(func="suite.commands:cmd_expert")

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
    s.set_defaults(func="report.commands:cmd_run")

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
    s.set_defaults(func="suite.commands:cmd_transfer")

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
    s.set_defaults(func="suite.commands:cmd_sweep")

    s = sub.add_parser("pin", help="show the pinned small-scale scores, or re-run and rewrite them (--update)")
    s.add_argument("--update", action="store_true")
    s.add_argument("--only", nargs="+", metavar="ALGO", help="with --update or --spread: only these algorithms")
    s.add_argument("--spread", action="store_true",
                   help="re-run the pins with SAC's autograd update (other rounding) -> results/pinned/spread.json")
    s.add_argument("--workers", type=int, default=1, help="processes running pins side by side (default 1)")
    s.set_defaults(func="suite.commands:cmd_pin")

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
    s.set_defaults(func="suite.commands:cmd_bench")

    s = sub.add_parser("table", help="write tables/<suite>.md, .tex and .csv from result rows")
    s.add_argument("suite")
    s.add_argument("--scale", default=None)
    s.add_argument("--results", default="results")
    s.add_argument("--out", default=None)
    s.set_defaults(func="report.commands:cmd_table")

    s = sub.add_parser("report", help="one self-contained HTML page of a suite: table, curves, rliable figures, runs")
    s.add_argument("--suite", required=True, help="a suite of tables/ or a suite YAML's path")
    s.add_argument("--scale", default=None)
    s.add_argument("--results", default="results")
    s.add_argument("--out", default=None, help="the HTML file (default: tables/<suite>.html)")
    s.add_argument("--bootstrap-reps", type=int, default=2000, help="bootstrap replicates of rliable's intervals")
    s.set_defaults(func="report.commands:cmd_report")

    s = sub.add_parser("compare", help="your runs of a suite's scale beside its published runs, with the "
                                       "probability of improvement over each")
    s.add_argument("runs", help="a folder of your runs, <algo>/<task>/seed<k>/ (e.g. mine/table1-cpu of your sweep)")
    s.add_argument("--suite", required=True, help="the published suite (a name of tables/ or a suite YAML's path)")
    s.add_argument("--scale", default=None)
    s.add_argument("--results", default="results", help="the results root holding the published runs")
    s.add_argument("--out", default=None, help="the Markdown file (default: <runs>/compare-<suite>.md)")
    s.add_argument("--bootstrap-reps", type=int, default=2000, help="bootstrap replicates of rliable's intervals")
    s.set_defaults(func="report.commands:cmd_compare")

    s = sub.add_parser("inspect", help="what a finished run's learned reward pays along its policy's own episodes "
                                       "and along the demos: whether it ranks the demos first")
    s.add_argument("run", help="a run folder with its checkpoint, e.g. results/runs/gail/Hopper-v4/seed0")
    s.add_argument("--episodes", type=int, default=10, help="evaluation episodes of the final policy to read "
                                                            "(the first run.eval_episodes are its last evaluation's)")
    s.set_defaults(func="report.commands:cmd_inspect")

    s = sub.add_parser("plot", help="reward curves from result rows; a method's training metrics per seed")
    s.add_argument("kind", choices=["curves", "grid", "metrics"],
                   help="curves: reward curves; grid: recovered grid rewards; metrics: one method's logged training "
                        "metrics (losses) per seed beside its evaluations")
    s.add_argument("--suite", required=True)
    s.add_argument("--scale", default=None)
    s.add_argument("--env", default=None, help="grid: the tabular task (default GridWorld-v0); metrics: the task "
                                                "(needed when the method ran on several)")
    s.add_argument("--algo", default=None, help="metrics: the method whose runs to plot")
    s.add_argument("--metric", action="append", default=None,
                   help="metrics: a logged metric to plot (repeatable; default: every one the runs logged)")
    s.add_argument("--seed", type=int, default=0, help="grid: which seed's rewards")
    s.add_argument("--results", default="results")
    s.add_argument("--out", default=None, help="output path without extension (PNG and PDF are written)")
    s.set_defaults(func="report.commands:cmd_plot")
    return p


def main(argv: list[str] | None = None) -> int:
    """Entry point: parse, dispatch, and turn a UserError into one line on stderr (exit 2)."""
    if hasattr(signal, "SIGPIPE"):
        signal.signal(signal.SIGPIPE, signal.SIG_DFL)  # `irlbench list | head` ends quietly
    parser = build_parser()
    argv = sys.argv[1:] if argv is None else list(argv)
    args = parser.parse_args(argv)
    args.argv = ["irlbench", *argv]
    module, function = args.func.split(":")
    try:
        return getattr(importlib.import_module(f"irlbench.{module}"), function)(args) or 0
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
