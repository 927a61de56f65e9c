"""Reward curves: one panel per task, mean and a shaded band over seeds, one line per algorithm."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd


def save_figure(fig, out: Path) -> list[Path]:
    """Write a figure as PNG and PDF next to each other and close it."""
    import matplotlib.pyplot as plt

    from irlbench.runs import atomic_write

    out = Path(out)
    paths = [out.with_suffix(".png"), out.with_suffix(".pdf")]
    try:
        for p in paths:  # atomic: a kill mid-write leaves the previous figure, never half of one
            atomic_write(p, lambda f, fmt=p.suffix[1:]: fig.savefig(f, dpi=120, format=fmt), binary=True)
    finally:
        plt.close(fig)
    return paths


def plot_curves(df: pd.DataFrame, out: Path, expert_returns: dict[str, float] | None = None,
                title: str = "") -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tasks = sorted(df["task"].unique())
    fig, axes = plt.subplots(1, len(tasks), figsize=(4.5 * len(tasks), 3.4), squeeze=False)
    for ax, task in zip(axes[0], tasks):
        sub = df[df["task"] == task]
        # online methods are drawn against env steps; purely offline ones against updates
        for algo, group in sorted(sub.groupby("algo")):
            x_col = "env_steps" if group["env_steps"].max() > 0 else "updates"
            curve = group.groupby(x_col)["return_mean"].agg(["mean", "std", "count"]).reset_index()
            std = curve["std"].fillna(0.0)
            label = f"{algo} (x: {x_col.replace('_', ' ')})" if x_col == "updates" else algo
            ax.plot(curve[x_col], curve["mean"], label=label)
            ax.fill_between(curve[x_col], curve["mean"] - std, curve["mean"] + std, alpha=0.2)
        if expert_returns and task in expert_returns and np.isfinite(expert_returns[task]):
            ax.axhline(expert_returns[task], color="k", linestyle="--", linewidth=1, label="expert")
        ax.set_title(task)
        ax.set_xlabel("training steps")
        ax.set_ylabel("return (true reward, deterministic)")
        ax.legend(fontsize=7)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return save_figure(fig, out)


def plot_grid_rewards(rewards: dict[str, np.ndarray], grid, out: Path, starts: list[int] | None = None) -> list[Path]:
    """Ground truth and each method's recovered state reward as heatmaps, with the greedy paths
    of the policy optimal for that reward from a few start cells (like the PIRO paper's Figure 5)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from irlbench.envs.gridworld import MOVES
    from irlbench.tabular import value_iteration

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
    return save_figure(fig, out)
