"""How much each method's evaluations move between consecutive checkpoints in the committed table1-cpu runs
(issue 50): per run, the mean |change| of the normalised score between consecutive 25k-step evaluations from 75k
env steps on (the last six gaps), and its mean over seeds. A final score from a method that swings is one draw
from that range, whatever its loss curves do (`irlbench plot metrics`).

    .venv/bin/python results/diagnosis/table1-cpu-swings/swings.py results/table1-cpu
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pandas as pd

FROM_STEPS = 75_000


def main(root: str) -> None:
    for algo_dir in sorted(p for p in Path(root).iterdir() if p.is_dir()):
        swings, finals = [], []
        for evals in sorted(algo_dir.glob("Hopper-v4/seed*/evals.csv")):
            rows = pd.read_csv(evals)
            late = rows[rows["env_steps"] >= FROM_STEPS]["normalised"].to_numpy()
            if (rows["env_steps"] == 0).all() or len(late) < 2:
                continue  # offline (BC): its evaluations are by updates; a run still going has too few
            swings.append(float(np.abs(np.diff(late)).mean()))
            finals.append(float(rows["normalised"].iloc[-1]))
        if swings:
            print(f"{algo_dir.name:10s} seeds {len(swings)}: swing per 25k {' '.join(f'{s:.2f}' for s in swings)}, "
                  f"mean {np.mean(swings):.2f}; finals {' '.join(f'{f:.2f}' for f in finals)}")


if __name__ == "__main__":
    main(sys.argv[1])
