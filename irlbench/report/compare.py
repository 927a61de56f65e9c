"""`irlbench compare`: a user's own runs set beside a suite's published runs, under the same rules.

A researcher runs only their method (a plugin, or a changed setting) at a suite's scale, e.g.

    IRLBENCH_PLUGINS=mine irlbench sweep --suite table1 --scale cpu --only mine --results mine-results
    irlbench compare mine-results/table1-cpu --suite table1 --scale cpu

and gets one table: every method's counted runs (tables.counted_runs), its expert-normalised final score, the
IQM with a 95% stratified-bootstrap CI, and the probability that each of their methods improves on each published
one (rliable). Only runs made under the published runs' rules are compared: a run of another task, budget (scale),
expert, normaliser or demo count is refused in one line naming both sides, and so is an unfinished run.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from irlbench.common.errors import UserError
from irlbench.common.files import write_text
from irlbench.data.demos import normaliser_return
from irlbench.data.files import handed_demos_meta
from irlbench.envs import get_task
from irlbench.report.bootstrap import interval_estimates
from irlbench.report.tables import (
    MISSING,
    OTHER_EXPERT,
    UNFINISHED,
    ci_text,
    counted_runs,
    final_rows,
    load_results,
    score_matrix,
    to_markdown,
)
from irlbench.run.folder import RunFolder


@dataclass(frozen=True)
class Rules:
    """What a comparable run shares with the published ones, per task."""
    budget: int            # run.total_steps of an online method at the suite's scale
    n_expert_trajs: int    # demos handed
    expert_return: float   # the committed expert's return (which expert)
    normaliser: float      # the return scores are normalised by


def _budget(suite, task: str) -> int:

    default = suite.steps.get("default")
    return int(default) if default else int(get_task(task).total_steps)


def published_rules(suite, task: str) -> Rules:
    """The rules the suite's runs on `task` were made under: its scale's budget, its demo count, and the task's
    committed expert with the normaliser of the demos runs are handed (data.normaliser_return)."""
    spec = get_task(task)
    meta = handed_demos_meta(spec) or {}
    n = ((suite.overrides_for("default").get("run") or {}).get("n_expert_trajs")) or spec.n_expert_trajs
    normaliser = normaliser_return(meta)
    if normaliser is None:
        raise UserError(f"{task} has no committed demos with an expert return: there is no normalised score to compare")
    return Rules(_budget(suite, task), int(n), float(meta["expert_return_mean"]), float(normaliser))


def check_user_run(folder: Path, suite, rules: dict[str, Rules]) -> None:
    """A one-line UserError unless the run in `folder` is finished and was made under the published rules."""
    rf = RunFolder(folder)
    config = rf.config()
    task, run = config["task"], config.get("run") or {}
    where = f"{folder}: {config['algo']} seed {config['seed']}"
    if task not in rules:
        raise UserError(f"{where} is on {task}; the published {suite.name} runs are on {', '.join(rules)}")
    want = rules[task]
    status = (rf.status() or {}).get("status")
    if status != "complete":
        raise UserError(f"{where} is {status or 'without a status'}, not complete; finish it (run the same "
                        "command again) before comparing")
    if run.get("demos"):
        raise UserError(f"{where} trained on its own demos ({run['demos']}); the published runs use {task}'s "
                        "committed ones")
    if int(run.get("n_expert_trajs", -1)) != want.n_expert_trajs:
        raise UserError(f"{where} was handed {run.get('n_expert_trajs')} demos; the published {suite.name} runs "
                        f"{want.n_expert_trajs} (--set run.n_expert_trajs={want.n_expert_trajs})")
    rows = rf.eval_rows()
    online = bool(rows) and int(rows[-1]["env_steps"]) > 0  # an offline method's budget counts updates: not checked
    if online and int(run.get("total_steps", -1)) != want.budget:
        raise UserError(f"{where} ran {run.get('total_steps')} env steps; the published {suite.name} runs "
                        f"{want.budget} (another scale: give compare the scale the runs were made at)")
    demos = (rf.meta() or {}).get("demos") or {}
    expert, normaliser = demos.get("expert_return_mean"), demos.get("normalised_by")
    if not isinstance(expert, (int, float)) or round(float(expert), 1) != round(want.expert_return, 1):
        raise UserError(f"{where} is on an expert of return {expert}; the published runs on {task}'s committed "
                        f"expert ({want.expert_return:.1f})")
    if not isinstance(normaliser, (int, float)) or round(float(normaliser), 1) != round(want.normaliser, 1):
        raise UserError(f"{where} normalised its scores by {normaliser}; the published runs by {want.normaliser:.1f} "
                        "(the mean of the demos its task hands; a run from before that rule: run it again)")


def user_runs(folder: Path, suite) -> pd.DataFrame:
    """The finished runs under `folder` (<algo>/<task>/seed<k>/), each checked against the published rules."""
    folder = Path(folder)
    runs = [rf.path for rf in RunFolder.find(folder) if rf.has_run()]
    if not runs:
        raise UserError(f"no runs under {folder} (expected <algo>/<task>/seed<k>/ folders, e.g. "
                        f"results/{suite.name} of your own sweep)")
    rules = {task: published_rules(suite, task) for task in suite.tasks}
    for run in runs:
        check_user_run(run, suite, rules)
    return load_results(folder.parent, folder.name)


def comparison_table(published: pd.DataFrame, mine: pd.DataFrame, tasks: list[str], order: list[str],
                     reps: int = 2000, seed: int = 0) -> pd.DataFrame:
    """One row per method (the user's first): counted runs, mean ± std and IQM [95% CI] of the expert-normalised
    final score over tasks x runs, and per user method the probability that it improves on that row's (rliable)."""
    from rliable import metrics

    both = pd.concat([mine.assign(source="yours"), published.assign(source="published")], ignore_index=True)
    yours = list(dict.fromkeys(mine["algo"]))
    theirs = set(published["algo"]) - set(yours)  # in the suite's order (`order`), then any others by name
    algos = yours + [a for a in order if a in theirs] + sorted(theirs - set(order))
    cut: dict[str, str] = {}
    scores, _ = score_matrix(both, algos, tasks, cut)
    iqm, iqm_ci = interval_estimates(scores, lambda x: np.array([metrics.aggregate_iqm(x)]), reps, seed)
    pairs = {f"{a},{b}": (scores[a], scores[b]) for a in yours if a in scores for b in scores if b != a}
    prob: dict = {}
    prob_ci: dict = {}
    if pairs:
        prob, prob_ci = interval_estimates(pairs, metrics.probability_of_improvement, reps, seed)
    final = counted_runs(final_rows(both))
    rows = []
    for algo in algos:
        x = final[(final["algo"] == algo) & final["task"].isin(tasks)]["normalised"].dropna().to_numpy()
        row = {"method": algo + (" (yours)" if algo in yours else ""), "runs": len(x),
               "normalised": f"{x.mean():.3f} ± {x.std():.3f}" if len(x) else MISSING}
        if algo in scores:
            n = scores[algo].size
            row["IQM [95% CI]"] = f"{iqm[algo][0]:.3f} {ci_text(iqm_ci[algo][0][0], iqm_ci[algo][1][0], n)}"
        else:
            row["IQM [95% CI]"] = f"{MISSING} (no score on every task)"
        for mine_algo in yours:
            key = f"{mine_algo},{algo}"
            if key in prob:
                low, high = np.ravel(prob_ci[key])[:2]
                row[f"P({mine_algo} > it)"] = f"{float(np.ravel(prob[key])[0]):.2f} [{low:.2f}, {high:.2f}]"
            else:
                row[f"P({mine_algo} > it)"] = MISSING
        rows.append(row)
    return pd.DataFrame(rows).set_index("method")


def compare(user_folder: Path, suite, results_root: Path, out: Path | None = None, reps: int = 2000) -> tuple[str, Path]:
    """`irlbench compare`: the Markdown comparison of the user's runs with the suite's published ones, written to
    `out` (default: <user_folder>/compare-<suite>.md); returns the text and the path."""
    mine = user_runs(Path(user_folder), suite)
    published = load_results(Path(results_root), suite.name)
    if published.empty:
        raise UserError(f"no published runs under {Path(results_root) / suite.name}; `irlbench sweep --suite "
                        f"{suite.name}` makes them (or --results names the folder that holds them)")
    keep = ~published["status"].isin([*UNFINISHED, OTHER_EXPERT])
    published = published[keep & ~published["algo"].isin(set(mine["algo"]))]
    tasks = [t for t in suite.tasks if t in set(mine["task"])]
    table = comparison_table(published, mine, tasks, suite.algo_names(), reps)
    text = (f"Your runs ({Path(user_folder)}) beside the published {suite.name} runs ({Path(results_root) / suite.name}), "
            f"on {', '.join(tasks)}: expert-normalised final scores (the last evaluation; the same normaliser, "
            f"expert, demo count and budget, checked run by run), mean ± std over runs; IQM over tasks x runs with a "
            f"95% stratified bootstrap CI; P(yours > it) = the probability of improvement of your method over that "
            f"row's, with its 95% CI (rliable).\n\n" + to_markdown(table))
    path = Path(out) if out else Path(user_folder) / f"compare-{suite.name}.md"
    write_text(path, text)
    return text, path
