"""BC (bc_common.fit_bc) on demo 0 of an expert, then the mean action's squared error on that demo and on the
other 24, and 5 deterministic episodes.
usage: PYTHONPATH=<repo>:<this folder> bc_fit_compare.py UPDATES DEMOS.npz [DEMOS.npz ...]"""
import sys

import numpy as np
import torch

from bc_common import episodes, fit_bc, mean_action
from irlbench.envs import get_task, make_env

torch.set_num_threads(1)
updates = int(sys.argv[1])
env = make_env(get_task("Hopper-v4"))
for path in sys.argv[2:]:
    obs, act = episodes(path)
    held_o, held_a = np.concatenate(obs[1:]), np.concatenate(act[1:])
    out = []

    def report(k, pol):
        if k in (updates // 10, updates // 2, updates):
            train = ((mean_action(pol, obs[0]) - act[0]) ** 2).mean()
            held = ((mean_action(pol, held_o) - held_a) ** 2).mean()
            out.append(f"{k}: mse train {train:.4f} held-out {held:.4f}")

    pol = fit_bc(obs[0], act[0], env, updates, report)
    rets = []
    for ep in range(5):
        o, _ = env.reset(seed=3_000_000 + ep)
        ret, t = 0.0, 0
        while True:
            o, r, term, trunc, _ = env.step(mean_action(pol, o[None])[0])
            ret += r
            t += 1
            if term or trunc:
                break
        rets.append((round(ret), t))
    spread = np.concatenate(obs).std(0).mean()
    print(path, f"| action var {np.concatenate(act).var(0).mean():.4f} | obs std (mean over dims) {spread:.3f} |",
          "; ".join(out), "| episodes", rets, flush=True)
