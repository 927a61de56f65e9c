"""The final deterministic policy of finished table1-cpu runs on Hopper-v4 over more evaluation episodes (issue 50).

Runs against the frozen worktree of the published runs (code acb5fea; its checkpoints load with that version only):
    cd /work/frozen-acb5fea && OMP_NUM_THREADS=1 .venv/bin/python <this file> <results>/table1-cpu 50 iq_learn:0 ...
The evaluator's own episodes (its seeds, mean actions, 10 at a time in lockstep) extended from the table's 10 to N: the first 10 are the
table's final evaluation. Per run: normalised mean over the first 10 and over all N, the share of episodes that
fall before 1000 steps, and the episodes' lengths and returns sorted, to read whether a final score is one gait
or a mix of falls and full runs.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from irlbench.envs import get_task, make_env
from irlbench.evaluate import evaluate, lockstep_envs
from irlbench.transfer import load_run


def main(root: str, n: int, runs: list[str]) -> None:
    env = make_env(get_task("Hopper-v4"))
    for item in runs:
        name, seed = item.split(":")
        folder = Path(f"{root}/{name}/Hopper-v4/seed{seed}")
        meta = json.loads((folder / "meta.json").read_text())
        expert, rand = meta["demos"]["normalised_by"], meta["demos"]["random_return_mean"]
        run = load_run(folder)
        # the trainer's way: 10 episodes at a time in lockstep, one batched act per step (batched and single-row
        # actions differ in the last float bits, which Hopper's dynamics amplify: single-row gave 0.870 for 0.908)
        envs = lockstep_envs(env, lambda: make_env(get_task("Hopper-v4")), 10, type(run.algorithm).batch_act)
        result = evaluate(run.algorithm.act, env, n, envs=envs)
        norm = (result.returns - rand) / (expert - rand)
        falls = result.lengths < 1000
        print(f"{name} seed {seed}: first 10 {norm[:10].mean():.3f}, all {n} {norm.mean():.3f} "
              f"(std {norm.std():.3f}); {falls.sum()} of {n} fall (first 10: {falls[:10].sum()}); "
              f"lengths {' '.join(map(str, np.sort(result.lengths)))}; "
              f"normalised {' '.join(f'{x:.2f}' for x in np.sort(norm))}", flush=True)


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]), sys.argv[3:])
