"""BC (bc_common.fit_bc) on demo 0 of the committed Hopper expert, then along BC's own deterministic episodes:
the squared error between BC's action and the expert policy's mean action at the states BC visits, and those
states' distance to the nearest state of the demo (standardised by the demos' per-dimension std), per 10 steps."""
import sys

import numpy as np
import torch

from bc_common import episodes, fit_bc, mean_action
from irlbench.envs import get_task, make_env
from irlbench.policy_file import load_policy, policy_act_fn
from irlbench.runs import REPO_ROOT

torch.set_num_threads(1)
updates = int(sys.argv[1])
env = make_env(get_task("Hopper-v4"))
expert = policy_act_fn(load_policy(REPO_ROOT / "envs/experts/Hopper-v4"))
obs, act = episodes(str(REPO_ROOT / "envs/experts/Hopper-v4/demos.npz"))
scale = np.concatenate(obs).std(0) + 1e-8
demo0 = obs[0] / scale
pol = fit_bc(obs[0], act[0], env, updates)
# the demo's own consecutive states: how far a demo state is from the nearest *other-demo* state (the scale of "near")
near = np.median([np.sqrt(((obs[1][::3] / scale - s) ** 2).sum(1)).min() for s in demo0[::10]])
print(f"BC {updates} updates on demo 0; median distance of a demo-0 state to demo 1's nearest: {near:.3f}")
for ep in range(3):
    o, _ = env.reset(seed=3_000_000 + ep); t, errs, dists = 0, [], []
    while True:
        a = mean_action(pol, o[None])[0]
        errs.append(float(((a - expert(o, True)) ** 2).mean()))
        dists.append(float(np.sqrt(((demo0 - o / scale) ** 2).sum(1)).min()))
        o, r, term, trunc, _ = env.step(a); t += 1
        if term or trunc: break
    chunks = [(i, np.mean(errs[i:i + 10]), np.mean(dists[i:i + 10])) for i in range(0, t, 10)]
    print(f"episode {ep}: length {t}; per 10 steps (start, action error vs expert, distance to demo 0): " +
          ", ".join(f"{i}: {e:.4f}/{dd:.2f}" for i, e, dd in chunks[:12]))
