"""Result rows -> tidy DataFrames -> tables. Tables are regenerated from rows, never edited."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pandas as pd

from irlbench.common.errors import UserError
from irlbench.common.files import write_text
from irlbench.data.files import demo_meta, task_normaliser
from irlbench.envs import get_task, make_env
from irlbench.envs.arena import table_visitation, visitation_error
from irlbench.report.bootstrap import interval_estimates
from irlbench.report.figures import save_figure
from irlbench.run.folder import RunFolder
from irlbench.suite.sweep import REOPT_SUFFIX, learns_reward, suite_paper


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


# -- the grid table (issue 24): reward recovery, shaping-invariant EPIC first ------------------------------
# recovery.jsonl key -> column; EPIC on (s, a, s') is the headline: potential shaping leaves it (and the
# optimal policy) unchanged, where a correlation of state rewards does not.
RECOVERY_COLUMNS = {"epic_transitions": "EPIC", "pearson": "Pearson",
                    "normalised_optimal_for_learned": "re-optimised",
                    "far_start_normalised_optimal_for_learned": "far start",
                    "slip_normalised_optimal_for_learned": "slip 0.2",
                    "return_optimal_for_learned": "return"}


def final_log_lines(results_root: Path, suite: str, name: str) -> pd.DataFrame:
    """The last line of the per-evaluation log `name` (recovery.jsonl, visitation.jsonl) of each finished run of
    the suite: the final reward's or policy's metrics, one row per (algo, task, seed)."""
    rows = []
    for rf in RunFolder.find(Path(results_root, suite)):
        if not (rf / name).exists() or (rf.status() or {}).get("status") != "complete":
            continue
        lines = rf.log_rows(name)
        if lines:
            rows.append({"algo": rf.algo, "task": rf.task, "seed": rf.seed, **lines[-1]})
    return pd.DataFrame(rows)


def load_recovery(results_root: Path, suite: str) -> pd.DataFrame:
    """The final recovery metrics of each finished run of the suite (tasks with an exactly known reward)."""
    return final_log_lines(results_root, suite, RunFolder.RECOVERY)


def recovery_table(recovery: pd.DataFrame, df: pd.DataFrame, algos: list[str]) -> tuple[pd.DataFrame, str]:
    """Rows (task, method) with mean ± std over seeds of: EPIC on (s, a, s') to the true reward, Pearson of the
    state projection, the method's own imitation score, and the true return of the policy optimal for its final
    reward (planned exactly) in the training MDP, from the far start and under slip 0.2, each normalised
    (learned - uniform) / (optimum - uniform) in that MDP, and in the training MDP raw."""
    imitation = (counted_runs(final_rows(df)).set_index(["algo", "task", "seed"])["normalised"]
                 if not df.empty else pd.Series(dtype=float))
    rec = recovery.set_index(["algo", "task", "seed"])
    rec = rec.assign(imitation=imitation.reindex(rec.index))
    columns = {"epic_transitions": "EPIC", "pearson": "Pearson", "imitation": "imitation",
               **{k: v for k, v in RECOVERY_COLUMNS.items() if k not in ("epic_transitions", "pearson")}}
    rows, index = [], []
    order = {a: i for i, a in enumerate(algos)}
    for (task, algo), group in sorted(rec.groupby(level=["task", "algo"]), key=lambda kv: (kv[0][0], order.get(kv[0][1], 99))):
        row = {}
        for key, name in columns.items():
            values = group[key].dropna() if key in group else pd.Series(dtype=float)
            digits = 1 if key == "return_optimal_for_learned" else 2
            row[name] = (f"{values.mean():.{digits}f} ± {float(np.std(values)):.{digits}f}" if len(values) else MISSING)
        row["seeds"] = str(len(group))
        rows.append(row)
        index.append((task, algo))
    table = pd.DataFrame(rows, index=pd.MultiIndex.from_tuples(index, names=["task", "algo"]) if index else None,
                         columns=[*columns.values(), "seeds"])
    first = recovery.groupby("task").first()
    references = "; ".join(
        f"{task}: optimum {r.return_expert:.2f}, demonstrator {r.return_demonstrator:.2f}, far start optimum "
        f"{r.far_start_return_expert:.2f}, slip 0.2 optimum {r.slip_return_expert:.2f}" for task, r in first.iterrows())
    caption = ("Reward recovery on the grid, final reward of each run, mean ± std over seeds. EPIC: distance of the "
               "learned r(s, a, s') to the true reward (0 = equal up to potential shaping and scale; 1 = opposite); "
               "Pearson: of the state projection (a network read under the demonstrator's actions). imitation: the "
               "method's own policy, normalised to the demos. re-optimised / far start / slip 0.2: the true return of "
               "the policy optimal for the learned reward, planned exactly, in the training MDP, from the cell "
               "farthest from the goal, and under slip 0.2 (replanned in those dynamics), each normalised (learned - "
               "uniform) / (optimum - uniform) there; return: its raw true return in the training MDP, 50 steps. "
               "Reaching the goal ends an episode: worth 0 after it, except to a method with absorbing states (DAC, "
               "AIRL), planned with its learned reward into and at s_abs. "
               f"Exact returns: {references}.")
    return table, caption


def recovery_figure(recovery: pd.DataFrame, algos: list[str]):
    """Per task: EPIC of each method's final reward (bars, mean with std over seeds, best first), and the
    normalised true return of the policy optimal for it in the training MDP, from the far start, under slip."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tasks = sorted(set(recovery["task"]))
    fig, axes = plt.subplots(len(tasks), 2, figsize=(13, 3.6 * len(tasks)), squeeze=False)
    transfers = [k for k in RECOVERY_COLUMNS if "normalised" in k]
    for row, task in zip(axes, tasks):
        stats = recovery[recovery["task"] == task].groupby("algo")[["epic_transitions", *transfers]].agg(["mean", "std"])
        stats = stats.sort_values(("epic_transitions", "mean"))
        x = np.arange(len(stats))
        row[0].bar(x, stats[("epic_transitions", "mean")], yerr=stats[("epic_transitions", "std")].fillna(0),
                   color="tab:blue", capsize=2)
        row[0].set_ylabel("EPIC (lower is better)")
        width = 0.8 / len(transfers)
        for i, key in enumerate(transfers):
            row[1].bar(x + (i - 1) * width, stats[(key, "mean")], width, yerr=stats[(key, "std")].fillna(0),
                       label=RECOVERY_COLUMNS[key], capsize=1.5)
        row[1].axhline(1.0, color="grey", linewidth=0.8, linestyle="--")
        row[1].set_ylabel("normalised true return")
        row[1].legend(fontsize=8, loc="lower left")
        for ax in row:
            ax.set_xticks(x)
            ax.set_xticklabels(stats.index, rotation=60, ha="right", fontsize=8)
            ax.set_title(f"{task}: " + ("EPIC to the true reward" if ax is row[0] else
                                        "policy optimal for the learned reward"), fontsize=9)
    fig.tight_layout()
    return fig


def write_recovery_table(suite, df: pd.DataFrame, results_root: Path, base: Path) -> str | None:
    """base_recovery.{md,tex,csv} and the figure base_recovery.{png,pdf} when the suite has finished runs with
    recovery metrics (tasks whose true reward is known exactly); returns the Markdown, None when there are none."""
    recovery = load_recovery(results_root, suite.name)
    if recovery.empty:
        return None
    table, caption = recovery_table(recovery, df, suite.algo_names())
    rbase = base.with_name(base.name + "_recovery")
    flat = table.reset_index().set_index("task")  # one index column: the method is a column beside it
    md = caption + "\n\n" + to_markdown(flat)
    write_text(rbase.with_suffix(".md"), md)
    write_text(rbase.with_suffix(".tex"), to_latex(flat, caption))
    write_text(rbase.with_suffix(".csv"), table.to_csv())
    save_figure(recovery_figure(recovery, suite.algo_names()), rbase)
    return md


# -- the arena table (issue 24, part 3): zone visitation of each method's policy against the real animals' ----
def load_visitation(results_root: Path, suite: str) -> pd.DataFrame:
    """The final zone visitation map and weighted mean error of each finished arena run of the suite."""
    return final_log_lines(results_root, suite, RunFolder.VISITATION)


def arena_references(task_name: str) -> dict[str, np.ndarray]:
    """Two exact reference maps for a zone arena: the uniform random policy's and the demos' own empirical
    policy's (each zone's observed move frequencies, uniform where no animal was), the floor any model should
    beat and what a per-zone count model reaches."""
    arena = make_env(get_task(task_name)).unwrapped
    S, A = arena.mdp.n_states, arena.mdp.n_actions
    counts = np.zeros((S, A))
    for episode, moves in zip(arena.episodes, arena.demo_moves()):
        np.add.at(counts, (episode[:-1], moves), 1.0)
    empirical = np.where(counts.sum(1, keepdims=True) > 0, counts / np.maximum(counts.sum(1, keepdims=True), 1), 1.0 / A)
    return {"uniform policy": table_visitation(np.full((S, A), 1.0 / A), arena),
            "empirical policy": table_visitation(empirical, arena), "real": arena.real_visitation()}


def visitation_table(visitation: pd.DataFrame, algos: list[str]) -> tuple[pd.DataFrame, str]:
    """Rows (task, method): the weighted mean error of the final policy's zone visitation map against the real
    animals' (mean ± std over seeds), best first, with the two exact reference policies of each task."""
    rows, index = [], []
    for task, frame in visitation.groupby("task", sort=True):
        stats = frame.groupby("algo")["visitation_error"].agg(["mean", "std", "count"]).sort_values("mean")
        for algo, r in stats.iterrows():
            rows.append({"weighted mean error": f"{100 * r['mean']:.1f}% ± {100 * np.nan_to_num(r['std']):.1f}",
                         "seeds": str(int(r["count"]))})
            index.append((task, algo))
        references = arena_references(task)
        for name in ("empirical policy", "uniform policy"):
            rows.append({"weighted mean error": f"{100 * visitation_error(references[name], references['real']):.1f}%",
                         "seeds": "exact"})
            index.append((task, f"({name})"))
    table = pd.DataFrame(rows, index=pd.MultiIndex.from_tuples(index, names=["task", "algo"]),
                         columns=["weighted mean error", "seeds"])
    caption = ("Behaviour modelling on real trajectories: the weighted mean error of each method's regional visitation "
               "map (zone visitation of its final stochastic policy over the arena's horizon from the real start "
               "zones; exact for tabular policies, 200 Monte-Carlo episodes otherwise) against the real animals' "
               "(sum over zones of the real frequency times the relative error |model - real| / real, which is the "
               "L1 distance of the maps); mean ± std over seeds, lowest first. References, exact: the demos' "
               "empirical per-zone move frequencies, and the uniform random policy.")
    return table, caption


def visitation_figure(visitation: pd.DataFrame, task: str):
    """The real animals' regional visitation map and each method's (mean over seeds), with their weighted mean
    errors, as heatmaps on the arena's zones (as the talk's Figure 13)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    frame = visitation[visitation["task"] == task]
    references = arena_references(task)
    real = references["real"]
    maps = {"real animals": real}
    order = frame.groupby("algo")["visitation_error"].mean().sort_values().index
    for algo in order:
        maps[algo] = np.mean(np.stack([np.asarray(v) for v in frame[frame["algo"] == algo]["visitation"]]), 0)
    maps["(empirical policy)"] = references["empirical policy"]
    n = int(round(np.sqrt(len(real))))
    cols = 6
    rows = int(np.ceil(len(maps) / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(2.3 * cols, 2.8 * rows), squeeze=False)
    top = 1.5 * float(real.max())  # the real map's scale: a policy that piles into one zone saturates, as it should
    for ax, (name, m) in zip(axes.flat, maps.items()):
        image = ax.imshow(np.asarray(m).reshape(n, n), cmap="magma", vmin=0, vmax=top)
        title = name if name == "real animals" else f"{name}\n{100 * visitation_error(m, real):.1f}%"
        ax.set_title(title, fontsize=8)
    for ax in axes.flat:
        ax.set_xticks([])
        ax.set_yticks([])
    for ax in list(axes.flat)[len(maps):]:
        ax.set_visible(False)
    fig.colorbar(image, ax=axes.ravel().tolist(), shrink=0.6, label="visit frequency")
    fig.suptitle(f"{task}: regional visitation frequency, mean map over seeds (its weighted mean error to the real "
                 "animals')", fontsize=9)
    return fig


def write_visitation_table(suite, results_root: Path, base: Path) -> str | None:
    """base_visitation.{md,tex,csv} and one figure base_visitation_<task>.{png,pdf} per arena task when the
    suite has finished arena runs; returns the Markdown, None when there are none."""
    visitation = load_visitation(results_root, suite.name)
    if visitation.empty:
        return None
    table, caption = visitation_table(visitation, suite.algo_names())
    vbase = base.with_name(base.name + "_visitation")
    flat = table.reset_index().set_index("task")
    md = caption + "\n\n" + to_markdown(flat)
    write_text(vbase.with_suffix(".md"), md)
    write_text(vbase.with_suffix(".tex"), to_latex(flat, caption))
    write_text(vbase.with_suffix(".csv"), table.to_csv())
    for task in sorted(set(visitation["task"])):
        save_figure(visitation_figure(visitation, task), vbase.with_name(f"{vbase.name}_{task}"))
    return md
