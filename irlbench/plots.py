"""Reward curves: one panel per task, mean and a shaded band over seeds, one line per algorithm."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd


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
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    paths = [out.with_suffix(".png"), out.with_suffix(".pdf")]
    for p in paths:
        fig.savefig(p, dpi=120)
    plt.close(fig)
    return paths
