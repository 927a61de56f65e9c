"""The tables beside Table 1 for tasks whose truth is known exactly: the grid's reward recovery (EPIC, Pearson,
the return of the policy optimal for each learned reward) and the arena's zone visitation against the real animals'.
Each is built from the last line of a per-evaluation log of every finished run (recovery.jsonl, visitation.jsonl)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from irlbench.common.files import write_text
from irlbench.envs import get_task, make_env
from irlbench.envs.arena import table_visitation, visitation_error
from irlbench.report.figures import save_figure
from irlbench.report.tables import MISSING, counted_runs, final_rows, to_latex, to_markdown
from irlbench.run.folder import RunFolder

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
