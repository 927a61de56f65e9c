"""Where table1-cpu's BC policies leave the demo (issue 50): along each finished run's own deterministic episodes
(the evaluator's first 3 seeds), BC's action against the expert policy's mean action at the states BC visits
(mean squared error), and those states' distance to the nearest state of the one training demo (standardised by
the handed demos' per-dimension std), per 10 steps; and BC's fit on the demo itself.

Runs against the frozen worktree of the published runs (code acb5fea; its checkpoints load with that version only):
    cd /work/frozen-acb5fea && OMP_NUM_THREADS=1 .venv/bin/python <this file> <results>/table1-cpu 0 1 2 3 4
"""

from __future__ import annotations

import sys

import numpy as np
import torch

from irlbench.envs import get_task, make_env
from irlbench.evaluate import EVAL_SEED_BASE
from irlbench.policy_file import load_policy, policy_act_fn
from irlbench.runs import REPO_ROOT
from irlbench.transfer import load_run

CHUNK = 10


def main(root: str, seeds: list[int]) -> None:
    env = make_env(get_task("Hopper-v4"))
    expert = policy_act_fn(load_policy(REPO_ROOT / "envs/experts/Hopper-v4"))
    for seed in seeds:
        algo = load_run(f"{root}/bc/Hopper-v4/seed{seed}").algorithm
        demo_obs, demo_act = algo.obs.numpy(), algo.actions.numpy()
        scale = demo_obs.std(0) + 1e-8
        demo = demo_obs / scale
        fit = float(((np.stack([algo.act(o, True) for o in demo_obs]) - demo_act) ** 2).mean())
        print(f"bc seed {seed}: {len(demo_obs)} demo steps; action error on the demo itself {fit:.4f}", flush=True)
        for ep in range(3):
            obs, _ = env.reset(seed=EVAL_SEED_BASE + ep)
            errs, dists, steps, done = [], [], 0, False
            while not done:
                act = algo.act(obs, True)
                errs.append(float(((act - expert(obs, True)) ** 2).mean()))
                dists.append(float(np.sqrt(((demo - obs / scale) ** 2).sum(1)).min()))
                obs, _, terminated, truncated, _ = env.step(act)
                steps, done = steps + 1, terminated or truncated
            chunks = [(i, np.mean(errs[i:i + CHUNK]), np.mean(dists[i:i + CHUNK])) for i in range(0, steps, CHUNK)]
            print(f"  episode {ep}: {steps} steps; per {CHUNK} steps (start: action error vs expert / distance to "
                  "the demo): " + ", ".join(f"{i}: {e:.4f}/{d:.2f}" for i, e, d in chunks[:15]), flush=True)


if __name__ == "__main__":
    with torch.no_grad():
        main(sys.argv[1], [int(s) for s in sys.argv[2:]])
