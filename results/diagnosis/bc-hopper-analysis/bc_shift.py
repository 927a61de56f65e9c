"""BC on demo 0 of the committed Hopper expert (as bc_fit_compare.py), then along BC's own deterministic episodes:
the squared error between BC's action and the expert policy's mean action at the states BC visits, and those
states' distance to the nearest state of the demo (standardised by the demos' per-dimension std), per 10 steps."""
import sys
import numpy as np, torch
torch.set_num_threads(1)
from algorithms.bc import bc_loss
from irlbench.data import load_demos
from irlbench.envs import get_task, make_env
from irlbench.networks import GaussianPolicy
from irlbench.policy_file import load_policy, policy_act_fn
updates = int(sys.argv[1])
env = make_env(get_task("Hopper-v4"))
expert = policy_act_fn(load_policy("/work/main/envs/experts/Hopper-v4"))
d = load_demos("/work/main/envs/experts/Hopper-v4/demos.npz")
L = d.episode_lengths; st = np.concatenate([[0], np.cumsum(L)[:-1]])
obs = [np.asarray(d.observations[st[i] + i: st[i] + i + L[i]]) for i in range(len(L))]
act = [np.asarray(d.actions[st[i]: st[i] + L[i]]) for i in range(len(L))]
scale = np.concatenate(obs).std(0) + 1e-8
demo0 = obs[0] / scale
torch.manual_seed(0)
pol = GaussianPolicy(11, 3, (64, 64), "relu", squash=False, state_dependent_std=False,
                     action_low=env.action_space.low, action_high=env.action_space.high, init_log_std=-0.5)
opt = torch.optim.Adam(pol.parameters(), lr=1e-4)
o0, a0 = torch.as_tensor(obs[0], dtype=torch.float32), torch.as_tensor(act[0], dtype=torch.float32)
g = torch.Generator().manual_seed(0)
for k in range(updates):
    idx = torch.randint(0, len(o0), (100,), generator=g)
    loss, _ = bc_loss(pol, o0[idx], a0[idx], 1e-3, 5e-4)
    opt.zero_grad(); loss.backward(); opt.step()
# the demo's own consecutive states: how far a demo state is from the nearest *other-demo* state (the scale of "near")
near = np.median([np.sqrt(((obs[1][::3] / scale - s) ** 2).sum(1)).min() for s in demo0[::10]])
print(f"BC {updates} updates on demo 0; median distance of a demo-0 state to demo 1's nearest: {near:.3f}")
for ep in range(3):
    o, _ = env.reset(seed=3_000_000 + ep); t, errs, dists = 0, [], []
    while True:
        with torch.no_grad():
            a, _ = pol(torch.as_tensor(o, dtype=torch.float32)[None], deterministic=True, with_log_prob=False)
        a = a.numpy()[0]
        errs.append(float(((a - expert(o, True)) ** 2).mean()))
        dists.append(float(np.sqrt(((demo0 - o / scale) ** 2).sum(1)).min()))
        o, r, term, trunc, _ = env.step(a); t += 1
        if term or trunc: break
    chunks = [(i, np.mean(errs[i:i + 10]), np.mean(dists[i:i + 10])) for i in range(0, t, 10)]
    print(f"episode {ep}: length {t}; per 10 steps (start, action error vs expert, distance to demo 0): " +
          ", ".join(f"{i}: {e:.4f}/{dd:.2f}" for i, e, dd in chunks[:12]))
