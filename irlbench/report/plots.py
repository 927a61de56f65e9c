"""Reward curves: one panel per task, mean and a shaded band over seeds, one line per algorithm."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from irlbench.envs.tabular import value_iteration
from irlbench.report.bootstrap import interval_estimates, performance_profiles
from irlbench.report.figures import save_figure
from irlbench.report.tables import UNFINISHED, expert_returns
from irlbench.run.folder import RunFolder


def plot_curves(df: pd.DataFrame, out: Path, expert_returns: dict[str, float] | None = None,
                title: str = "") -> list[Path]:
    """Reward curves (normalised return vs budget, mean and band over seeds) per task, PNG and PDF."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker

    tasks = sorted(df["task"].unique())
    algos = sorted(df["algo"].unique())
    colours = algo_colours(algos)
    outside = len(algos) > 6  # a legend of many methods would cover the curves
    columns = -(-(len(algos) + 1) // LEGEND_ROWS) if outside else 0  # the expert's line has an entry too
    fig, axes = plt.subplots(1, len(tasks), figsize=(4.5 * len(tasks) + 2.2 * columns, 3.4), squeeze=False)
    longest = df.loc[df["env_steps"] > 0, "env_steps"].max()  # the x range of a panel with offline lines only
    for ax, task in zip(axes[0], tasks):
        sub = df[df["task"] == task]
        if not (sub["env_steps"] > 0).any() and np.isfinite(longest):
            ax.set_xlim(0, longest)
        for algo, group in sorted(sub.groupby("algo")):
            if is_offline_curve(group):
                offline_reference(ax, algo, group, colours[algo])
                continue
            curve = on_common_points(group, "env_steps").groupby("env_steps")["return_mean"].agg(["mean", "std"]).reset_index()
            std = curve["std"].fillna(0.0)
            ax.plot(curve["env_steps"], curve["mean"], label=algo, color=colours[algo])
            ax.fill_between(curve["env_steps"], curve["mean"] - std, curve["mean"] + std, alpha=0.2, color=colours[algo])
        if expert_returns and task in expert_returns and np.isfinite(expert_returns[task]):
            ax.axhline(expert_returns[task], color="k", linestyle="--", linewidth=1, label="expert")
        ax.xaxis.set_major_locator(matplotlib.ticker.MaxNLocator(5))  # env-step labels of 6 digits overlap
        ax.set_title(task)
        ax.set_xlabel("env steps")
        ax.set_ylabel("return (true reward, deterministic)")
        if not outside:
            ax.legend(fontsize=7)
    if outside:  # one legend for every panel, beside the last
        handles = {label: h for ax in axes[0] for h, label in zip(*ax.get_legend_handles_labels())}
        axes[0][-1].legend(handles.values(), handles.keys(), fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0),
                           ncol=columns)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return save_figure(fig, out)


PANELS_FROM = 7          # methods on one task from which `plot curves` also draws one panel per method
REFERENCE_METHOD = "sac"  # drawn in every method's panel, where it ran: SAC on the true reward, the budget's ceiling


def wants_method_panels(df: pd.DataFrame, task: str) -> bool:
    """Whether a task has enough methods that one panel of all of them is hard to read (PANELS_FROM)."""
    return df.loc[df["task"] == task, "algo"].nunique() >= PANELS_FROM


def _mean_curve(group: pd.DataFrame) -> pd.Series:
    """One method's mean return over seeds on the env-step points they share (on_common_points)."""
    return on_common_points(group, "env_steps").groupby("env_steps")["return_mean"].mean()


def plot_method_panels(df: pd.DataFrame, task: str, out: Path, expert_return: float | None = None,
                       title: str = "") -> list[Path]:
    """method_panels_figure as PNG and PDF."""
    return save_figure(method_panels_figure(df, task, expert_return, title), out)


def method_panels_figure(df: pd.DataFrame, task: str, expert_return: float | None = None, title: str = "",
                         columns: int = 4):
    """One task's curves as one panel per method on shared axes: each seed's own evaluations as a
    thin line, their mean on the points every seed shares as a thick one, the reference method's mean (SAC on the
    true reward) in grey and the expert's return dashed. With many methods one panel of all of them is unreadable,
    and a mean hides how a method's seeds swing."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker

    sub = df[df["task"] == task]
    algos = sorted(sub["algo"].unique())
    colours = algo_colours(algos)
    rows = -(-len(algos) // columns)
    fig, axes = plt.subplots(rows, columns, figsize=(3.0 * columns, 2.3 * rows), sharex=True, sharey=True,
                             squeeze=False)
    reference = sub[sub["algo"] == REFERENCE_METHOD]
    ref_curve = None if reference.empty or is_offline_curve(reference) else _mean_curve(reference)
    for ax, algo in zip(axes.flat, algos):
        group = sub[sub["algo"] == algo]
        if ref_curve is not None and algo != REFERENCE_METHOD:
            ax.plot(ref_curve.index, ref_curve.to_numpy(), color="0.6", linewidth=1.2, label=f"{REFERENCE_METHOD} (mean)")
        if is_offline_curve(group):
            offline_reference(ax, algo, group, colours[algo])
        else:
            for _, seed_rows in group.groupby("seed"):
                seed_rows = seed_rows.sort_values("env_steps")
                ax.plot(seed_rows["env_steps"], seed_rows["return_mean"], color=colours[algo], linewidth=0.6, alpha=0.55)
            mean = _mean_curve(group)
            ax.plot(mean.index, mean.to_numpy(), color=colours[algo], linewidth=2.0)
        if expert_return is not None and np.isfinite(expert_return):
            ax.axhline(expert_return, color="k", linestyle="--", linewidth=0.8)
        ax.set_title(f"{algo} ({group['seed'].nunique()} seeds)", fontsize=9)
        ax.xaxis.set_major_locator(matplotlib.ticker.MaxNLocator(4))
        ax.tick_params(labelsize=7)
    for ax in list(axes.flat)[len(algos):]:
        ax.set_visible(False)
    for ax in axes[:, 0]:
        ax.set_ylabel("return", fontsize=8)
    for ax in axes[-1]:
        ax.set_xlabel("env steps", fontsize=8)
    note = (f"thin: each seed; thick: mean over seeds; grey: {REFERENCE_METHOD} on the true reward (mean); "
            "dashed: expert" if ref_curve is not None else "thin: each seed; thick: mean over seeds; dashed: expert")
    fig.suptitle(f"{title or task}\n{note}", fontsize=9)
    fig.tight_layout()
    return fig


LEGEND_ROWS = 12  # entries a column of the legend beside the panels holds at fontsize 7 in a 3.4-inch figure


def algo_colours(algos: list[str]) -> dict[str, tuple]:
    """One colour per method, the same in every panel: tab10, then tab20 and tab20b beyond its colours, the
    greys left out (grey is the true-reward reference's colour in every panel)."""
    import matplotlib

    def hues(name: str) -> list[tuple]:
        cmap = matplotlib.colormaps[name]
        return [c for c in (cmap(i) for i in range(cmap.N)) if max(c[:3]) - min(c[:3]) > 0.05]

    palette = hues("tab10") if len(algos) <= 9 else hues("tab20") + hues("tab20b")
    return {algo: palette[i % len(palette)] for i, algo in enumerate(algos)}


def is_offline_curve(group: pd.DataFrame) -> bool:
    """A purely offline method's rows (it never steps the env): its x would be updates, not env steps."""
    return bool(group["env_steps"].max() <= 0)


def offline_reference(ax, algo: str, group: pd.DataFrame, colour) -> None:
    """An offline method on an env-step axis: its final return (mean over seeds, band of one std) as a
    horizontal line, as papers draw BC; its curve against updates is in the run's own evals.csv."""
    finals = group.sort_values("updates").groupby("seed")["return_mean"].last()
    mean, std = float(finals.mean()), float(finals.std()) if len(finals) > 1 else 0.0
    updates = int(group["updates"].max())
    ax.axhline(mean, color=colour, linestyle=":", linewidth=1.5,
               label=f"{algo} (offline: final after {updates:,} updates)")
    ax.axhspan(mean - std, mean + std, color=colour, alpha=0.08)


def plot_grid_rewards(rewards: dict[str, np.ndarray], grid, out: Path, starts: list[int] | None = None) -> list[Path]:
    """Ground truth and each method's recovered state reward as heatmaps (PNG and PDF)."""
    return save_figure(grid_rewards_figure(rewards, grid, starts), out)


def grid_rewards_figure(rewards: dict[str, np.ndarray], grid, starts: list[int] | None = None):
    """Ground truth and each method's recovered state reward as heatmaps, with the greedy paths
    of the policy optimal for that reward from a few start cells (like the PIRO paper's Figure 5)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = grid.size
    starts = starts if starts is not None else [grid.index(0, 0), grid.index(0, n - 1), grid.index(n - 1, 0), grid.index(n // 2, 1)]
    panels = {"ground truth": grid.mdp.R, **rewards}
    fig, axes = plt.subplots(1, len(panels), figsize=(3.2 * len(panels), 3.3), squeeze=False)
    for ax, (name, reward) in zip(axes[0], panels.items()):
        shown = np.array(reward, dtype=float).copy()
        ax.imshow(shown.reshape(n, n), cmap="viridis")
        _, pi = value_iteration(grid.mdp, reward)
        for s0 in starts:
            path, s = [s0], s0
            for _ in range(4 * n):
                if grid.mdp.terminal[s]:
                    break
                s = int(grid.mdp.P[s, int(pi[s].argmax())].argmax())
                path.append(s)
            rc = np.array([grid.cell(s) for s in path])
            ax.plot(rc[:, 1], rc[:, 0], color="white", linewidth=1.5)
            ax.plot(rc[0, 1], rc[0, 0], "o", color="white", markersize=4)
        ax.plot(grid.goal[1], grid.goal[0], "*", color="red", markersize=10)
        ax.set_title(name, fontsize=9)
        ax.set_xticks([])
        ax.set_yticks([])
    fig.tight_layout()
    return fig


def seed_band(values: np.ndarray, level: float = 0.95) -> tuple[float, float, float]:
    """Mean and the Student-t confidence interval of the mean over seeds ((mean, mean) for one seed: no band is
    drawn from a single run)."""
    from scipy import stats

    values = np.asarray(values, dtype=float)
    mean = float(values.mean())
    if len(values) < 2:
        return mean, mean, mean
    half = float(stats.t.ppf(0.5 + level / 2, len(values) - 1) * values.std(ddof=1) / np.sqrt(len(values)))
    return mean, mean - half, mean + half


def _last_known(x: np.ndarray, y: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """The most recent evaluation at or before each grid point (NaN before the first): what a run had shown by then."""
    idx = np.searchsorted(x, grid, side="right") - 1
    return np.where(idx >= 0, y[np.clip(idx, 0, None)], np.nan)


def on_common_points(group: pd.DataFrame, x_col: str, points: int = 60) -> pd.DataFrame:
    """One algorithm on one task: rows (x_col, seed, return_mean) whose x points every seed shares. Seeds
    evaluated at the same points are returned as they are. Otherwise (wall time; env steps of a sample-based
    IRL method, whose reward-step rollouts vary in length) each seed's curve is read, as its most recent
    evaluation, on a common grid up to the shortest seed's end, so a mean over seeds never mixes seeds
    evaluated at different points, nor seeds that have stopped with ones still going."""
    seeds = [g.sort_values(x_col) for _, g in group.groupby("seed")]
    shared = set.intersection(*(set(g[x_col]) for g in seeds))
    if x_col != "wall_s" and all(set(g[x_col]) == shared for g in seeds):
        return group[[x_col, "seed", "return_mean"]]
    grid = np.linspace(0.0, min(float(g[x_col].max()) for g in seeds), points)
    rows = [pd.DataFrame({x_col: grid, "seed": seed, "return_mean": _last_known(g[x_col].to_numpy(),
                                                                                  g["return_mean"].to_numpy(), grid)})
            for seed, g in zip(sorted(group["seed"].unique()), seeds)]
    return pd.concat(rows).dropna(subset=["return_mean"])


def band_curves(group: pd.DataFrame, x_col: str, points: int = 60) -> pd.DataFrame:
    """One algorithm on one task: x, mean, CI low and high of the return over seeds, on points every seed
    shares (`on_common_points`)."""
    aligned = on_common_points(group, x_col, points)
    rows = [(x, *seed_band(g["return_mean"].to_numpy())) for x, g in aligned.groupby(x_col)]
    return pd.DataFrame(rows, columns=[x_col, "mean", "low", "high"])


def _limit_to_means(ax, means: list[np.ndarray]) -> None:
    """The y-axis spans the curves' means and the expert line: with few seeds a t band is wide (t = 12.7 for
    two) and would flatten the means; bands beyond the axis are cut off there."""
    values = np.concatenate([m[np.isfinite(m)] for m in means]) if means else np.array([])
    if values.size:
        low, high = float(values.min()), float(values.max())
        margin = 0.15 * (high - low) or 1.0
        ax.set_ylim(low - margin, high + margin)


def band_curves_figure(df: pd.DataFrame, task: str, expert_return: float | None = None):
    """One task's reward curves, mean and 95% CI over seeds: against env steps on the left (a purely offline
    method as a line at its final return), against wall time on the right."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.5))
    for ax, x in zip(axes, ("steps", "wall_s")):
        means = []
        sub = df[df["task"] == task]
        colours = algo_colours(sorted(sub["algo"].unique()))
        for algo, group in sorted(sub.groupby("algo")):
            if x != "wall_s" and is_offline_curve(group):
                offline_reference(ax, algo, group, colours[algo])
                means.append(np.array([group.sort_values("updates").groupby("seed")["return_mean"].last().mean()]))
                continue
            x_col = "wall_s" if x == "wall_s" else "env_steps"
            curve = band_curves(group, x_col)
            ax.plot(curve[x_col], curve["mean"], label=algo, color=colours[algo])
            ax.fill_between(curve[x_col], curve["low"], curve["high"], alpha=0.2, color=colours[algo])
            means.append(curve["mean"].to_numpy())
        if expert_return is not None and np.isfinite(expert_return):
            ax.axhline(expert_return, color="k", linestyle="--", linewidth=1, label="expert")
            means.append(np.array([expert_return]))
        _limit_to_means(ax, means)
        ax.xaxis.set_major_locator(matplotlib.ticker.MaxNLocator(5))
        ax.set_title(f"{task}: against {'wall time' if x == 'wall_s' else 'env steps'}")
        ax.set_xlabel("wall time (s)" if x == "wall_s" else "env steps")
        ax.set_ylabel("return (true reward)")
        ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def aggregate_figures(scores: dict[str, np.ndarray], highlight: str | None, reps: int = 2000, seed: int = 0) -> dict:
    """rliable's figures from (runs, tasks) normalised-score matrices: IQM / median / mean / optimality gap with
    stratified-bootstrap 95% CIs, performance profiles, and the probability that `highlight` improves on each
    other method. Returns name -> figure (the probability figure only with a highlight and another method)."""
    import matplotlib

    matplotlib.use("Agg")

    import matplotlib.pyplot as plt
    from rliable import metrics, plot_utils

    algos = list(scores)
    aggregate = lambda x: np.array([metrics.aggregate_iqm(x), metrics.aggregate_median(x),
                                    metrics.aggregate_mean(x), metrics.aggregate_optimality_gap(x)])
    point, interval = interval_estimates(scores, aggregate, reps, seed)
    fig, _ = plot_utils.plot_interval_estimates(point, interval, metric_names=["IQM", "Median", "Mean", "Optimality gap"],
                                                algorithms=algos, xlabel="expert-normalised score",
                                                subfigure_width=3.2, row_height=0.45, max_ticks=3,
                                                xlabel_y_coordinate=-0.1 - 1.0 / len(algos))
    figures = {"aggregate": fig}
    top = max(1.2, float(max(s.max() for s in scores.values())))
    taus = np.linspace(min(0.0, float(min(s.min() for s in scores.values()))), top, 41)
    profiles, profile_cis = performance_profiles(scores, taus, reps, seed)
    fig, ax = plt.subplots(figsize=(6, 3.6))
    plot_utils.plot_performance_profiles(profiles, taus, performance_profile_cis=profile_cis, ax=ax,
                                         xlabel=r"expert-normalised score ($\tau$)")
    ax.legend(ax.get_lines()[:len(algos)], algos, fontsize=7, loc="lower left")  # one entry per method's line
    figures["profiles"] = fig
    others = [a for a in algos if a != highlight]
    if highlight in scores and others:
        pairs = {f"{highlight},{other}": (scores[highlight], scores[other]) for other in others}
        prob, prob_ci = interval_estimates(pairs, metrics.probability_of_improvement, reps, seed)
        fig, ax = plt.subplots(figsize=(4.5, 0.6 + 0.5 * len(others)))
        plot_utils.plot_probability_of_improvement(prob, prob_ci, ax=ax)
        figures["improvement"] = fig
    return figures


def plot_suite_curves(df, suite_name: str, groups: dict[str, list[str]], base: Path) -> list[Path]:
    """`irlbench plot curves`: one figure per task group of the suite (tasks in no group under "other", or
    "all" without groups), only the tasks with results, and for a task with PANELS_FROM methods or more one panel
    per method (`<base>_<task>_by_method`); returns the files written. Runs still going are left
    out: a mean over seeds stops at the shortest seed's end, so one just started would cut its method's curve."""
    if "status" in df.columns:
        df = df[~df["status"].isin(UNFINISHED)]
    present = set(df["task"])
    groups = {g: [t for t in tasks if t in present] for g, tasks in groups.items()}
    groups = {g: tasks for g, tasks in groups.items() if tasks}
    grouped = {t for tasks in groups.values() for t in tasks}
    if present - grouped:
        groups["other" if groups else "all"] = sorted(present - grouped)
    written: list[Path] = []
    for group, tasks in groups.items():
        out = base if len(groups) == 1 else base.with_name(f"{base.name}_{group}")
        experts = expert_returns(tasks, df)
        written += plot_curves(df[df["task"].isin(tasks)], out, experts, title=f"{suite_name}: {group}")
        for task in tasks:
            if wants_method_panels(df, task):
                written += plot_method_panels(df, task, base.with_name(f"{base.name}_{task}_by_method"),
                                              experts.get(task), title=f"{suite_name}: {task}")
    return written


COUNTER_KEYS = ("iteration", "progress")  # metrics.jsonl's counters, not training signals


def logged_metrics(runs: list[RunFolder]) -> list[str]:
    """The numeric training metrics any of these runs logged (metrics.jsonl), in first-seen order."""
    names: dict[str, None] = {}
    for rf in runs:
        for row in rf.log_rows(rf.METRICS):
            names.update({k: None for k, v in row.items() if k not in COUNTER_KEYS and isinstance(v, (int, float))
                          and not isinstance(v, bool)})
    return list(names)


def seed_diagnostics_figure(runs: list[RunFolder], metrics: list[str], smooth: int = 10, title: str = ""):
    """One column per run (seed), one row per training metric: the metric against training progress (thin: every
    iteration; bold: a rolling median over `smooth` iterations), the run's normalised evaluations on a second
    axis, so a swing in the score can be read beside the loss that came with it."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker

    fig, axes = plt.subplots(len(metrics), len(runs), figsize=(3.2 * len(runs), 2.3 * len(metrics) + 0.6),
                             squeeze=False, sharex="col")
    for col, rf in enumerate(runs):
        logs = pd.DataFrame(rf.log_rows(rf.METRICS))
        evals = pd.DataFrame(rf.eval_rows())
        x_eval = "env_steps" if pd.to_numeric(evals["env_steps"]).max() > 0 else "updates"
        for row, name in enumerate(metrics):
            ax = axes[row][col]
            if name in logs.columns:
                series = logs[["progress", name]].dropna()
                ax.plot(series["progress"], series[name], color="tab:blue", alpha=0.25, linewidth=0.6)
                ax.plot(series["progress"], series[name].rolling(smooth, min_periods=1).median(), color="tab:blue",
                        linewidth=1.2)
            score = ax.twinx()
            score.plot(pd.to_numeric(evals[x_eval]), pd.to_numeric(evals["normalised"]), color="tab:red",
                       marker="o", markersize=3, linewidth=1)
            score.set_ylim(-0.05, 1.2)
            score.tick_params(axis="y", labelcolor="tab:red", labelsize=7)
            ax.tick_params(labelsize=7)
            ax.xaxis.set_major_locator(matplotlib.ticker.MaxNLocator(4))  # 6-digit step labels overlap
            if col == 0:
                ax.set_ylabel(name, color="tab:blue")
            if col == len(runs) - 1:
                score.set_ylabel("normalised score", color="tab:red")
            if row == 0:
                state = (rf.status() or {}).get("status", "unknown")
                ax.set_title(f"seed {rf.seed}" + ("" if state == "complete" else f" ({state})"), fontsize=9)
            if row == len(metrics) - 1:
                ax.set_xlabel("env steps" if x_eval == "env_steps" else "updates", fontsize=8)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig


def plot_seed_diagnostics(runs: list[RunFolder], metrics: list[str], out: Path, title: str = "") -> list[Path]:
    """`irlbench plot metrics`: seed_diagnostics_figure as PNG and PDF."""
    return save_figure(seed_diagnostics_figure(runs, metrics, title=title), out)
