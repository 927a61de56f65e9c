"""How P2IL's critic and its importance weights move along table1-cpu's Hopper-v4 runs (issue 50), from the
committed metrics.jsonl and evals.csv alone (no checkpoint needed):
    python results/diagnosis/p2il-hopper/p2il_critic_scale.py [results/table1-cpu] > p2il_critic_scale.out
The objective is the CSIL authors' port (`objective: sil_port`, algorithms/p2il.py), on one combined batch of
expert and policy rows c (256 + 256 here):
    loss = -E_E[r_w] + sum_c w_c |delta_c| + (1 - gamma) E_E[V] + 0.5 E_c[r_w^2],   w = softmax(tau |delta|)
Per 25k window of each run: the evaluation at its end, and the medians of the logged minibatch metrics:
  ess         1 / sum w^2, the number of rows the weighted Bellman error effectively reads (512 at most)
  bellman     sum w |delta| (with ess near 1, the largest Bellman error of the batch)
  r_E         E_E[r_w], the reward of the expert rows
  V_E         E_E[V] = value_term / (1 - gamma)
  -actor      minus the actor loss, E[min Q - alpha log pi] at the batch's states: the critic's own value scale
and r_E / (1 - gamma), the value a policy that earned the expert's reward at every step forever would have.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

WINDOW = 25_000


def run_windows(folder: Path) -> pd.DataFrame:
    gamma = float(yaml.safe_load((folder / "config.yaml").read_text())["sac"]["gamma"])
    rows = [json.loads(line) for line in (folder / "metrics.jsonl").read_text().splitlines() if line.strip()]
    m = pd.DataFrame([r for r in rows if "ess" in r])
    m["window"] = ((m["progress"] - 1) // WINDOW + 1) * WINDOW
    m["V_E"] = m["value_term"] / (1 - gamma)
    m["-actor"] = -m["actor_loss"]
    out = m.groupby("window")[["ess", "bellman", "expert_reward", "V_E", "-actor"]].median()
    out = out.rename(columns={"expert_reward": "r_E"})
    out["r_E/(1-g)"] = out["r_E"] / (1 - gamma)
    evals = pd.read_csv(folder / "evals.csv").set_index("env_steps")["normalised"]
    out.insert(0, "eval", evals.reindex(out.index).to_numpy())
    return out


def main(root: Path) -> None:
    pd.set_option("display.width", 200)
    for folder in sorted((root / "p2il" / "Hopper-v4").glob("seed*")):
        if not (folder / "metrics.jsonl").exists():
            continue
        status = json.loads((folder / "status.json").read_text()).get("status")
        table = run_windows(folder)
        print(f"== {folder} ({status}; evaluation at step 0: "
              f"{pd.read_csv(folder / 'evals.csv')['normalised'].iloc[0]:.3f})")
        print(table.round({"eval": 3, "ess": 1, "bellman": 1, "r_E": 2, "V_E": 0, "-actor": 0,
                           "r_E/(1-g)": 0}).to_string())
        first = table.index[np.argmax(table["ess"].to_numpy() < 5)] if (table["ess"] < 5).any() else None
        print(f"median ess below 5 from the window ending at {first}; the critic's value scale at the end "
              f"{table['-actor'].iloc[-1]:.0f} against r_E/(1-gamma) {table['r_E/(1-g)'].iloc[-1]:.0f}\n")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("results/table1-cpu"))
