"""Result rows -> tidy DataFrames -> tables. Tables are regenerated from rows, never edited."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from irlbench.runs import read_rows


def load_results(results_root: Path, suite: str) -> pd.DataFrame:
    """Every evaluation row under results/<suite>/, with its run's status."""
    frames = []
    for path in sorted(Path(results_root, suite).glob("*/*/seed*/evals.csv")):
        rows = read_rows(path)
        if rows:
            frame = pd.DataFrame(rows)
            status_path = path.parent / "status.json"
            frame["status"] = __import__("json").loads(status_path.read_text()).get("status") if status_path.exists() else "unknown"
            frames.append(frame)
    if not frames:
        return pd.DataFrame()
    df = pd.concat(frames, ignore_index=True)
    for col in ("seed", "iteration", "env_steps", "updates", "n_episodes"):
        df[col] = pd.to_numeric(df[col]).astype(int)
    for col in ("wall_s", "return_mean", "return_std", "length_mean", "normalised"):
        df[col] = pd.to_numeric(df[col], errors="coerce")
    return df


def final_rows(df: pd.DataFrame) -> pd.DataFrame:
    """The last evaluation of each (algo, task, seed) run: the number a table reports."""
    return df.sort_values(["iteration", "env_steps", "updates"]).groupby(["algo", "task", "seed"], as_index=False).last()


def summary_table(df: pd.DataFrame, value: str = "return_mean") -> pd.DataFrame:
    """task x algo cells 'mean ± std (n seeds)' of the final evaluation."""
    final = final_rows(df)
    stats = final.groupby(["task", "algo"])[value].agg(["mean", "std", "count"]).reset_index()

    def cell(r) -> str:
        std = 0.0 if np.isnan(r["std"]) else r["std"]
        return f"{r['mean']:.1f} ± {std:.1f} (n={int(r['count'])})"

    stats["cell"] = stats.apply(cell, axis=1)
    return stats.pivot(index="task", columns="algo", values="cell").fillna("—")


def to_markdown(table: pd.DataFrame) -> str:
    cols = [table.index.name or "", *table.columns]
    lines = ["| " + " | ".join(map(str, cols)) + " |", "|" + "---|" * len(cols)]
    for idx, row in table.iterrows():
        lines.append("| " + " | ".join([str(idx), *map(str, row.values)]) + " |")
    return "\n".join(lines) + "\n"


def print_run_summary(folder: Path, rows: list[dict]) -> None:
    if not rows:
        print(f"{folder}: no evaluation rows")
        return
    last = rows[-1]
    print(f"{folder}: {len(rows)} evaluations; final return {float(last['return_mean']):.1f} ± "
          f"{float(last['return_std']):.1f}, normalised {float(last['normalised']):.3f} "
          f"(env steps {last['env_steps']}, updates {last['updates']}, {float(last['wall_s']):.0f} s)")
