"""Result rows -> tidy DataFrames -> tables. Tables are regenerated from rows, never edited."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pandas as pd

from irlbench.common.errors import UserError
from irlbench.common.files import write_text
from irlbench.data.files import demo_meta, task_normaliser
from irlbench.envs import get_task
from irlbench.report.bootstrap import interval_estimates
from irlbench.run.folder import RunFolder
from irlbench.suite.specs import suite_paper
from irlbench.suite.sweep import REOPT_SUFFIX, learns_reward


def load_results(results_root: Path, suite: str) -> pd.DataFrame:
    """Every evaluation row under results/<suite>/, with its run's status."""
    frames = []
    for rf in RunFolder.find(Path(results_root, suite)):
        rows = rf.eval_rows() if rf.evals_path.exists() else []
        if not rows and (rf.status() or {}).get("status") == "complete":
            raise UserError(f"{rf.evals_path}: the run is marked complete but has no evaluation rows (the file was "
                            "emptied or removed); remove the run folder to run it again")
        if rows:
            frame = pd.DataFrame(rows)
            frame["status"] = (rf.status() or {}).get("status", "unknown")
            frame["expert_return"] = _recorded_expert_return(rf, frame)
            frame["random_return"] = _recorded_random_return(rf)
            if _on_another_expert(rf, str(frame["task"].iloc[0])):
                frame["status"] = OTHER_EXPERT
            frames.append(frame)
    if not frames:
        return pd.DataFrame()
    df = pd.concat(frames, ignore_index=True)
    for col in ("seed", "iteration", "env_steps", "updates", "n_episodes"):
        df[col] = pd.to_numeric(df[col]).astype(int)
    for col in ("wall_s", "return_mean", "return_std", "length_mean", "normalised"):
        df[col] = pd.to_numeric(df[col], errors="coerce")
    return df


def _recorded_expert_return(rf: RunFolder, rows: pd.DataFrame) -> float:
    """The expert return a run normalised its scores by: from its meta.json, or, for runs written before runs
    recorded it, solved from two of its evaluations (normalised = (R - random) / (expert - random) is linear in
    R); NaN when neither is possible."""
    demos = (rf.meta() or {}).get("demos")
    value = demos.get("normalised_by", demos.get("expert_return_mean")) if isinstance(demos, dict) else None
    if isinstance(value, (int, float)):
        return float(value)
    returns = pd.to_numeric(rows["return_mean"], errors="coerce").to_numpy(float)
    scores = pd.to_numeric(rows["normalised"], errors="coerce").to_numpy(float)
    ok = np.isfinite(returns) & np.isfinite(scores)
    if ok.sum() < 2 or np.ptp(scores[ok]) < 0.05:
        return float("nan")
    lo, hi = np.argmin(np.where(ok, scores, np.inf)), np.argmax(np.where(ok, scores, -np.inf))
    span = (returns[hi] - returns[lo]) / (scores[hi] - scores[lo])  # expert - random
    return float(returns[lo] - scores[lo] * span + span)


def _recorded_random_return(rf: RunFolder) -> float:
    """The random return a run's normalisation starts from (its meta.json), NaN when it recorded none."""
    demos = (rf.meta() or {}).get("demos")
    value = demos.get("random_return_mean") if isinstance(demos, dict) else None
    return float(value) if isinstance(value, (int, float)) and not isinstance(value, bool) else float("nan")


def _on_another_expert(rf: RunFolder, task: str) -> bool:
    """True for a run whose meta.json records demos of another expert than the task's committed one (the task's
    expert was replaced since): a table row names one expert, so such a run is marked and not counted. Runs that
    recorded nothing, or brought their own demos (run.demos), are not judged."""
    demos = (rf.meta() or {}).get("demos")
    then = demos.get("expert_return_mean") if isinstance(demos, dict) else None
    try:
        config = rf.config()
        own_demos = bool((config.get("run") or {}).get("demos"))
        today = (demo_meta(get_task(task)) or {}).get("expert_return_mean")
    except (UserError, OSError, AttributeError):
        return False
    if own_demos or not isinstance(then, (int, float)) or not isinstance(today, (int, float)):
        return False
    return round(float(then), 1) != round(float(today), 1)


def final_rows(df: pd.DataFrame) -> pd.DataFrame:
    """The last evaluation of each (algo, task, seed) run, whole: every number a table reports from it comes from
    that one row (groupby.last() would take each column's last non-missing value, so a NaN final return would
    show the evaluation before it). A run whose final return or score is not finite is marked diverged."""
    ordered = df.sort_values(["iteration", "env_steps", "updates"], kind="stable")
    final = ordered.groupby(["algo", "task", "seed"], as_index=False, sort=True).tail(1).reset_index(drop=True)
    if "status" in final.columns and not final.empty:
        broken = ~np.isfinite(final["return_mean"].astype(float))
        if "normalised" in final.columns:
            broken |= final["normalised"].isna() & final["expert_return"].notna() if "expert_return" in final.columns \
                else final["normalised"].isna()
        final.loc[broken & ~final["status"].isin([*NOT_COUNTED, *AT_ZERO]), "status"] = "diverged"  # finished ones
    return final.sort_values(["algo", "task", "seed"]).reset_index(drop=True)


def to_markdown(table: pd.DataFrame) -> str:
    """The table as Markdown."""
    cols = [table.index.name or "", *table.columns]
    lines = ["| " + " | ".join(map(str, cols)) + " |", "|" + "---|" * len(cols)]
    for idx, row in table.iterrows():
        lines.append("| " + " | ".join([str(idx), *map(str, row.values)]) + " |")
    return "\n".join(lines) + "\n"




# -- the paper-style table (Table 1) ---------------------------------------------------------------
MISSING = "—"


UNFINISHED = ("running", "interrupted")  # runs whose last evaluation is from part of their budget
OTHER_EXPERT = "on another expert"       # a run whose demos came from an expert the task no longer has
NOT_COUNTED = (*UNFINISHED, OTHER_EXPERT)  # statuses whose last evaluation is no final score of this table
AT_ZERO = ("diverged", "failed")  # runs that end without a finite final score: counted at the random level
COUNTING_RULE = ("diverged and failed runs count at the random policy's level (0 normalised, the random return: "
                 "an unstable method is not flattered by dropping its failures); unfinished (running or interrupted) "
                 "runs and runs on another expert than the task's committed one are named in their cell and not counted")


def counted_runs(final: pd.DataFrame) -> pd.DataFrame:
    """The final rows of runs that count, as they count: finished runs at their last evaluation, diverged and
    failed ones at 0 normalised (the random return); unfinished runs and runs on another expert are left out."""
    if "status" not in final.columns:
        return final
    final = final[~final["status"].isin(NOT_COUNTED)].copy()
    zero = final["status"].isin(AT_ZERO)
    if zero.any():
        final.loc[zero, "normalised"] = 0.0
        random = final["random_return"] if "random_return" in final.columns else pd.Series(np.nan, index=final.index)
        final.loc[zero, "return_mean"] = random[zero]
    return final


def cell_stats(final: pd.DataFrame) -> pd.DataFrame:
    """(task, algo) -> mean, std (population, over seeds), n of the final return."""
    return final.groupby(["task", "algo"])["return_mean"].agg(mean="mean", std=lambda x: float(np.std(x)),
                                                                n="count").reset_index()


RUN_KEYS = ["algo", "task", "seed"]


def median_seconds_per_step(run: pd.DataFrame) -> float:
    """A run's median wall seconds per env step over its evaluation intervals (from 0): a stretch in which its
    process was stopped (the published runs were SIGSTOPped while CI used the cores; a suspended laptop) or shared
    a loaded machine moves one interval, not the run's number, as it moves the run's total wall_s."""
    run = run.sort_values(["iteration", "env_steps"], kind="stable")
    wall = np.diff(run["wall_s"].to_numpy(float), prepend=0.0)
    steps = np.diff(run["env_steps"].to_numpy(float), prepend=0.0)
    ok = steps > 0
    return float(np.median(wall[ok] / steps[ok])) if ok.any() else float("nan")


def runtime_per_iteration(df: pd.DataFrame, counted: pd.DataFrame, steps_per_iteration: int = 5000) -> pd.Series:
    """Wall seconds per `steps_per_iteration` env steps (the reference IRL iteration) per algo, (min, max) over
    the `counted` runs (final rows) that stepped an env, each run's value its median over its evaluation intervals in
    `df` (every evaluation row)."""
    online = counted[counted["env_steps"] > 0][RUN_KEYS]
    rows = df.merge(online, on=RUN_KEYS)
    if rows.empty:
        return pd.Series(dtype=object)
    per = rows.groupby(RUN_KEYS).apply(median_seconds_per_step, include_groups=False) * steps_per_iteration
    per = per.dropna().reset_index(name="s")
    return per.groupby("algo")["s"].agg(["min", "max"]).apply(lambda r: (r["min"], r["max"]), axis=1)


ENV_STEPS_ROW = "env steps per run (k)"


def env_steps_row(final: pd.DataFrame, algos: list[str], with_gain: bool) -> dict[str, str]:
    """Every simulator step a method's counted runs took, in thousands, range over runs: the policy's own steps
    (the budget) and, for the sample-based IRL methods, the agent episodes each reward step rolls out besides."""
    online = final[final["env_steps"] > 0] if not final.empty else final
    row = {"Expert": MISSING, **({"Gain": MISSING} if with_gain else {})}
    for algo in algos:
        steps = online[online["algo"] == algo]["env_steps"] if not online.empty else pd.Series(dtype=float)
        lo, hi = (steps.min() / 1000, steps.max() / 1000) if len(steps) else (np.nan, np.nan)
        row[algo] = MISSING if not len(steps) else (f"{lo:.0f}" if round(lo) == round(hi) else f"{lo:.0f}-{hi:.0f}")
    return row


def build_table(df: pd.DataFrame, algos: list[str], tasks: list[str], experts: dict[str, float],
                highlight: str | None = None, paper: pd.DataFrame | None = None,
                paper_columns: dict | None = None, gain_excludes: tuple[str, ...] = (),
                n_seeds: int | None = None, expert_cells: dict[str, str] | None = None) -> pd.DataFrame:
    """Rows: each task (and its paper row when given), then the runtime and env-steps rows. Columns: Expert,
    algos, Gain.
    `n_seeds`: the seeds the suite asks for; a cell with fewer counted runs says how many it has.
    `expert_cells`: Expert cells to show instead of `experts`' number (see mixed_expert_cells)."""
    final = final_rows(df) if not df.empty else df
    unfinished = {}  # (task, algo) -> "1 running, not counted; 1 diverged, counted at 0 normalised"
    if not df.empty and "status" in final.columns:
        for (task, algo), group in final.groupby(["task", "algo"]):
            counts = group["status"].value_counts()
            notes = [", ".join(f"{counts[st]} {st}" for st in sorted(statuses) if st in counts) + f", {how}"
                     for statuses, how in ((NOT_COUNTED, "not counted"), (AT_ZERO, "counted at 0 normalised"))
                     if any(st in counts for st in statuses)]
            if notes:
                unfinished[(task, algo)] = "; ".join(notes)
        final = counted_runs(final)
    stats = cell_stats(final) if not final.empty else pd.DataFrame(columns=["task", "algo", "mean", "std", "n"])
    lookup = {(r.task, r.algo): r for r in stats.itertuples()}
    columns = ["Expert", *algos] + (["Gain"] if highlight in algos else [])
    rows, index = [], []
    for task in tasks:
        row = {"Expert": f"{experts[task]:.1f}" if task in experts and np.isfinite(experts[task]) else MISSING}
        row["Expert"] = (expert_cells or {}).get(task, row["Expert"])
        means = {}
        for algo in algos:
            r = lookup.get((task, algo))
            row[algo] = f"{r.mean:.1f} ± {r.std:.1f}" if r is not None else MISSING
            if r is not None and n_seeds is not None and r.n < n_seeds:
                row[algo] += f" ({r.n} of {n_seeds} seeds)"  # a partial cell is no mean over the suite's seeds
            if (task, algo) in unfinished:
                row[algo] += f" ({unfinished[(task, algo)]})"
            if r is not None:
                means[algo] = r.mean
        if "Gain" in columns:
            others = [m for a, m in means.items() if a != highlight and a not in gain_excludes]
            row["Gain"] = f"{means[highlight] - max(others):+.1f}" if highlight in means and others else MISSING
        rows.append(row)
        index.append(task)
        if paper is not None and task in paper.index:
            prow = {"Expert": _paper_value(paper, task, "Expert")}
            for algo in algos:
                prow[algo] = _paper_value(paper, task, (paper_columns or {}).get(algo))
            if "Gain" in columns:
                prow["Gain"] = _paper_value(paper, task, "Gain")
            rows.append(prow)
            index.append(f"{task} (paper)")
    runtime = runtime_per_iteration(df, final) if not df.empty else pd.Series(dtype=object)
    rt = {"Expert": MISSING}
    for algo in algos:
        rt[algo] = f"{runtime[algo][0]:.0f}-{runtime[algo][1]:.0f}" if algo in runtime else MISSING
    if "Gain" in columns:
        rt["Gain"] = MISSING
    rows.append(rt)
    index.append("runtime per iteration (s)")
    rows.append(env_steps_row(final, algos, "Gain" in columns))
    index.append(ENV_STEPS_ROW)
    table = pd.DataFrame(rows, index=index, columns=columns)
    table.index.name = "task"
    return table


def _paper_value(paper: pd.DataFrame, task: str, column: str | None) -> str:
    if column is None or column not in paper.columns:
        return MISSING
    value = str(paper.loc[task, column]).strip()
    return MISSING if value in ("-", "", "nan") else f"{value} (paper)"




def score_matrix(df: pd.DataFrame, algos: list[str], tasks: list[str],
                 cut: dict[str, str] | None = None) -> tuple[dict[str, np.ndarray], list[str]]:
    """algo -> (runs, tasks) matrix of expert-normalised final scores of every counted run (counted_runs), for
    rliable; algorithms without a score on every task are returned as skipped. rliable needs a full matrix: where
    a method has more runs on some task than on another, each task keeps its lowest seeds up to the fewest, and
    `cut` (when given) gets algo -> what was left out, for the caption."""
    final = counted_runs(final_rows(df))
    scores, skipped = {}, []
    for algo in algos:
        sub = final[(final["algo"] == algo) & final["task"].isin(tasks)].sort_values("seed")
        per_task = [sub[sub["task"] == t]["normalised"].to_numpy() for t in tasks]
        n = min((len(x) for x in per_task), default=0)
        if n == 0 or any(np.isnan(x).any() for x in per_task):
            skipped.append(algo)
            continue
        if cut is not None and any(len(x) > n for x in per_task):
            cut[algo] = ", ".join(f"{len(x) - n} on {t}" for t, x in zip(tasks, per_task) if len(x) > n)
        scores[algo] = np.stack([x[:n] for x in per_task], axis=1)  # (runs, tasks)
    return scores, skipped


MIN_CI_VALUES = 3  # a bootstrap over fewer values gives an interval that says nothing: the table says so instead


def normalised_table(df: pd.DataFrame, algos: list[str], tasks: list[str]) -> pd.DataFrame:
    """Task x algo: the expert-normalised final score of the counted runs, mean with its lowest and highest
    seed (how many of a method's seeds clear a bar is what a reader checks); methods without a run are left out."""
    final = counted_runs(final_rows(df)) if not df.empty else df
    cells: dict[str, dict[str, str]] = {}
    for algo in algos:
        for task in tasks:
            x = final[(final["algo"] == algo) & (final["task"] == task)]["normalised"].dropna().to_numpy() \
                if not final.empty else np.array([])
            if len(x):
                seeds = f"{len(x)} seed{'s' if len(x) > 1 else ''}"
                cells.setdefault(algo, {})[task] = f"{x.mean():.3f} ({x.min():.3f}..{x.max():.3f}, {seeds})"
    table = pd.DataFrame({a: {t: cells[a].get(t, "—") for t in tasks} for a in algos if a in cells}, index=tasks)
    table.index.name = "task"
    return table


SWING_RULE = ("the mean absolute change of the expert-normalised score between consecutive evaluations in the "
              "second half of each finished run's budget (env steps; updates for offline methods), averaged over "
              "seeds, with its lowest and highest seed; the final's own range: the lowest and highest evaluation "
              "there, over seeds. A final of a method that swings is one draw from that range")


def evaluation_swings(df: pd.DataFrame, algos: list[str], tasks: list[str]) -> pd.DataFrame:
    """Task x algo: how steady each method's evaluations are late in its finished runs (SWING_RULE), as text
    cells; a pair without a finished run with two late evaluations is left out ("—")."""
    cells: dict[str, dict[str, str]] = {}
    finished = df[df["status"] == "complete"] if "status" in df.columns else df
    for (algo, task), runs in finished.groupby(["algo", "task"]):
        if algo not in algos or task not in tasks:
            continue
        swings, lows, highs = [], [], []
        for _, run in runs.groupby("seed"):
            clock = "env_steps" if (run["env_steps"] > 0).any() else "updates"
            run = run.sort_values(clock)
            late = run[run[clock] >= run[clock].max() / 2]["normalised"].dropna().to_numpy()
            if len(late) >= 2:
                swings.append(float(np.abs(np.diff(late)).mean()))
                lows.append(float(late.min()))
                highs.append(float(late.max()))
        if swings:
            cells.setdefault(algo, {})[task] = (f"{np.mean(swings):.2f} ({min(swings):.2f}..{max(swings):.2f}; "
                                                f"late {min(lows):.2f}..{max(highs):.2f}, {len(swings)} seed{'s' if len(swings) > 1 else ''})")
    table = pd.DataFrame({a: {t: cells[a].get(t, MISSING) for t in tasks} for a in algos if a in cells}, index=tasks)
    table.index.name = "task"
    return table


def iqm_aggregate(df: pd.DataFrame, algos: list[str], tasks: list[str], reps: int = 2000, seed: int = 0) -> pd.DataFrame:
    """IQM of expert-normalised final scores over tasks x seeds, with 95% stratified-bootstrap CIs (rliable).
    Only algorithms with a score on every task are aggregated (rliable needs a full matrix)."""
    from rliable import metrics

    cut: dict[str, str] = {}
    scores, _ = score_matrix(df, algos, tasks, cut)
    if not scores:
        return pd.DataFrame(columns=["algo", "iqm", "ci_low", "ci_high", "n", "cut"])
    point, interval = interval_estimates(scores, lambda x: np.array([metrics.aggregate_iqm(x)]), reps, seed)
    return pd.DataFrame([{"algo": a, "iqm": float(point[a][0]), "ci_low": float(interval[a][0][0]),
                          "ci_high": float(interval[a][1][0]), "n": int(scores[a].size), "cut": cut.get(a, "")}
                         for a in scores])


def ci_text(low: float, high: float, n: int) -> str:
    """A 95% CI as the tables print it, or why there is none (fewer than MIN_CI_VALUES values)."""
    if n < MIN_CI_VALUES:
        return f"no CI ({n} value{'s' if n != 1 else ''})"
    return f"[{low:.3f}, {high:.3f}]"


def recorded_experts(df: pd.DataFrame, task: str) -> list[float]:
    """The distinct expert returns (to 0.1) that the task's runs recorded normalising by, lowest first."""
    if df.empty or "expert_return" not in df.columns:
        return []
    if "status" in df.columns:
        df = df[df["status"] != OTHER_EXPERT]  # marked in their cells and not counted: not the row's expert
    runs = df[df["task"] == task].groupby(["algo", "seed"])["expert_return"].first()
    return sorted({round(float(v), 1) for v in runs if np.isfinite(v)})


def mixed_expert_cells(df: pd.DataFrame, tasks) -> dict[str, str]:
    """Task -> an Expert cell naming every expert, for tasks whose runs were normalised by several: one number
    there would claim a comparability the scores do not have."""
    cells = {}
    for task in tasks:
        recorded = recorded_experts(df, task)
        if len(recorded) > 1:
            cells[task] = f"{' / '.join(f'{v:.1f}' for v in recorded)} (runs on {len(recorded)} experts)"
    return cells


def expert_returns(tasks, df: pd.DataFrame | None = None) -> dict[str, float]:
    """Task -> the expert return its runs' scores are normalised by (the table's Expert column and the curves'
    dashed line): what the runs recorded when they all recorded the same one, else the mean return of the task's
    committed demos. A task whose runs were normalised by another expert than today's committed one, or by
    several, is named on stderr: a table mixing experts is not comparable across them."""
    normalisers = {name: task_normaliser(get_task(name)) for name in tasks}
    out = {name: value for name, value in normalisers.items() if value is not None}
    if df is None or df.empty or "expert_return" not in df.columns:
        return out
    if "status" in df.columns:
        df = df[df["status"] != OTHER_EXPERT]
    for name in tasks:
        runs = df[df["task"] == name].groupby(["algo", "seed"])["expert_return"].first()
        recorded = recorded_experts(df, name)
        if len(recorded) == 1 and len(runs.dropna()) == len(runs):
            if name in out and round(out[name], 1) != recorded[0]:
                print(f"note: the {name} runs were normalised by an expert of return {recorded[0]}, not the committed "
                      f"demos' {out[name]:.1f} (the mean of those a run is handed); the Expert column shows the runs'",
                      file=sys.stderr)
            out[name] = recorded[0]
        elif recorded:
            print(f"warning: the {name} runs were normalised by different experts ({', '.join(map(str, recorded))}"
                  f"{' and unrecorded ones' if len(runs.dropna()) < len(runs) else ''}); their scores are not "
                  f"comparable with each other", file=sys.stderr)
    return out


def suite_table(suite, df: pd.DataFrame) -> tuple[pd.DataFrame, str, pd.DataFrame]:
    """The suite's paper-style table, its caption and its IQM aggregate: what `irlbench table` writes and
    `irlbench report` shows."""
    algos, tasks = suite.algo_names(), list(suite.tasks)
    paper = suite_paper(suite)
    table = build_table(df, algos, tasks, expert_returns(tasks, df), suite.highlight, paper, suite.paper_columns,
                        suite.gain_excludes, n_seeds=len(suite.seeds), expert_cells=mixed_expert_cells(df, tasks))
    rivals = [a for a in algos if a != suite.highlight and a not in suite.gain_excludes]
    excluded = f"; not {', '.join(suite.gain_excludes)}" if suite.gain_excludes else ""
    gain = (f" Gain = {suite.highlight} minus the best of {', '.join(rivals)}{excluded}."
            if suite.highlight in algos else "")
    caption = (f"{suite.description or suite.name}. Final = the last evaluation of each run, at the end of its budget "
               f"(deterministic mean actions, true reward); mean ± std over seeds; — = not run; {COUNTING_RULE}. "
               f"Expert = the return the runs were normalised by: the mean of the committed demos they are handed "
               f"from (the task's demo_selection; several where a task's counted runs differ).{gain} Runtime per "
               f"iteration = wall seconds per 5,000 env steps, each run's median over its evaluation intervals (a stretch "
               f"in which a run was stopped or shared a loaded machine moves one interval, not the number), range over "
               f"runs. Env steps per run = every simulator step "
               f"a counted run took, in thousands, range over runs: the budget counts the policy's own steps, and the "
               f"sample-based reward learners (ML-IRL, PIRO, f-IRL, rank-game, MM, FILTER, HyPE) also roll out agent episodes "
               f"for each reward step, which the curves' env-step axis includes.")
    return table, caption, iqm_aggregate(df, algos, tasks)


def to_latex(table: pd.DataFrame, caption: str) -> str:
    """The table as a LaTeX tabular with its caption."""
    cols = [table.index.name or "", *table.columns]
    esc = lambda s: str(s).replace("±", r"$\pm$").replace("_", r"\_").replace("—", "--")
    lines = [r"\begin{table}[t]", r"\centering", r"\caption{" + esc(caption) + "}",
             r"\begin{tabular}{l" + "r" * len(table.columns) + "}", r"\toprule",
             " & ".join(map(esc, cols)) + r" \\", r"\midrule"]
    for idx, row in table.iterrows():
        lines.append(" & ".join([esc(idx), *map(esc, row.values)]) + r" \\")
    lines += [r"\bottomrule", r"\end{tabular}", r"\end{table}"]
    return "\n".join(lines) + "\n"


def write_suite_table(suite, df: pd.DataFrame, base: Path, reopt: pd.DataFrame | None = None) -> str:
    """`irlbench table`: the suite's table with its caption and IQM aggregate as Markdown, LaTeX and CSV at
    base.{md,tex,csv}, and with re-optimisation runs (`reopt`) their table at base_reopt.*; returns the Markdown."""
    table, caption, aggregate = suite_table(suite, df)
    agg_text = "".join(f"| {r.algo} | {r.iqm:.3f} | {ci_text(r.ci_low, r.ci_high, r.n)} | {r.n} |\n"
                       for r in aggregate.itertuples())
    cuts = "; ".join(f"{r.algo}: {r.cut}" for r in aggregate.itertuples() if r.cut)
    md = caption + "\n\n" + to_markdown(table)
    normalised = normalised_table(df, suite.algo_names(), list(suite.tasks))
    if not normalised.empty and len(normalised.columns):
        md += ("\nExpert-normalised final score, (return - random) / (expert - random) with the returns the runs "
               "recorded: mean over seeds (lowest..highest seed, seeds counted):\n\n" + to_markdown(normalised))
    if agg_text:
        md += ("\nIQM of expert-normalised final scores over tasks x every counted run (" + COUNTING_RULE + "), 95% "
               "stratified bootstrap CI (rliable; none from fewer than 3 values); methods missing a task are left out"
               + (f"; rliable needs as many runs on each task, so runs beyond a method's fewest were left out "
                  f"({cuts})" if cuts else "") + ":\n\n| algo | IQM | 95% CI | runs |\n|---|---|---|---|\n" + agg_text)
    elif not normalised.empty and len(normalised.columns):  # scores, but no method has one on every task yet
        md += ("\nNo IQM yet: no method has a final score on every task of the suite (rliable needs one per task "
               "and seed).\n")
    else:  # e.g. the zone arena: no true reward, so no expert-normalised score
        md += "\nNo expert-normalised scores (the tasks' demos define none): no IQM.\n"
    swings = evaluation_swings(df, suite.algo_names(), list(suite.tasks))
    if not swings.empty and len(swings.columns):
        md += f"\nHow steady the finals are: {SWING_RULE}:\n\n" + to_markdown(swings)
    write_text(base.with_suffix(".md"), md)
    write_text(base.with_suffix(".tex"), to_latex(table, caption))
    write_text(base.with_suffix(".csv"), table.to_csv())
    if reopt is not None and not reopt.empty:
        rtable, rcaption = reoptimisation_table(df, reopt, suite.algo_names(), list(suite.tasks))
        rbase = base.with_name(base.name + "_reopt")
        rmd = rcaption + "\n\n" + to_markdown(rtable)
        write_text(rbase.with_suffix(".md"), rmd)
        write_text(rbase.with_suffix(".tex"), to_latex(rtable, rcaption))
        write_text(rbase.with_suffix(".csv"), rtable.to_csv())
        md += "\n" + rmd
    return md


# -- re-optimisation (issue 24): imitation / re-optimised, each normalised ----------------------------------
def reoptimised_results(results_root: Path, suite_name: str) -> pd.DataFrame:
    """The re-optimisation runs of a suite (results/<suite>-reopt/<method>/sac/...), labelled by the method whose
    frozen reward each SAC trained on."""
    frames = []
    for folder in sorted(Path(results_root, f"{suite_name}{REOPT_SUFFIX}").glob("*/")):
        df = load_results(results_root, f"{suite_name}{REOPT_SUFFIX}/{folder.name}")
        if not df.empty:
            frames.append(df.assign(algo=folder.name))
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()


def reoptimisation_table(df: pd.DataFrame, reopt: pd.DataFrame, algos: list[str], tasks: list[str],
                         reps: int = 2000) -> tuple[pd.DataFrame, str]:
    """Cells "imitation / re-optimised": the mean expert-normalised final score of the method's own policy, and
    of a fresh SAC trained on its frozen final reward (same task, seed and budget); "—" where a method learns no
    reward or was not re-optimised. Last row: the IQM of each over tasks x seeds."""
    def means(frame: pd.DataFrame) -> dict:
        if frame.empty:
            return {}
        final = counted_runs(final_rows(frame))
        return final.groupby(["task", "algo"])["normalised"].mean().to_dict()

    own, again = means(df), means(reopt)
    rows = {task: {a: f"{own.get((task, a), float('nan')):.2f} / " + (f"{again[(task, a)]:.2f}" if (task, a) in again
                                                                       else MISSING) if (task, a) in own else MISSING
                   for a in algos} for task in tasks}
    iqm_own = iqm_aggregate(df, algos, tasks, reps).set_index("algo")["iqm"].to_dict() if not df.empty else {}
    iqm_again = iqm_aggregate(reopt, algos, tasks, reps).set_index("algo")["iqm"].to_dict() if not reopt.empty else {}
    rows["IQM"] = {a: (f"{iqm_own[a]:.2f}" if a in iqm_own else MISSING) + " / "
                   + (f"{iqm_again[a]:.2f}" if a in iqm_again else MISSING) for a in algos}
    for a in algos:
        if not learns_reward(a):
            for task in rows:
                rows[task][a] = rows[task][a].split(" / ")[0] + " / " + MISSING
    table = pd.DataFrame.from_dict(rows, orient="index", columns=algos)
    table.index.name = "task"
    caption = ("Imitation / re-optimised: expert-normalised final score of each method's policy, and of a fresh SAC "
               "trained from scratch on the method's frozen final reward in the same task, seed and budget (the "
               "source run's run.total_steps in SAC env steps; the task's SAC settings; `irlbench sweep "
               "--reoptimise`); mean over seeds; — = learns no reward (BC, DAgger, SQIL) or not re-optimised. "
               "IQM over tasks x seeds of each (rliable).")
    return table, caption
