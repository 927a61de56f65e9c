"""BC (table1's cpu settings: [64, 64] relu, lr 1e-4, batch 100, l2 5e-4, ent 1e-3) on demo 0 of an expert, then
the mean action's squared error on that demo and on the other 24, and 5 deterministic episodes.
usage: bc_fit_compare.py UPDATES DEMOS.npz [DEMOS.npz ...]"""
import sys
import numpy as np, torch
torch.set_num_threads(1)
from algorithms.bc import bc_loss
from irlbench.data import load_demos
from irlbench.envs import get_task, make_env
from irlbench.networks import GaussianPolicy
updates = int(sys.argv[1])
env = make_env(get_task("Hopper-v4"))
for path in sys.argv[2:]:
    d = load_demos(path)
    L = d.episode_lengths; st = np.concatenate([[0], np.cumsum(L)[:-1]])
    obs = [np.asarray(d.observations[st[i] + i: st[i] + i + L[i]]) for i in range(len(L))]
    act = [np.asarray(d.actions[st[i]: st[i] + L[i]]) for i in range(len(L))]
    torch.manual_seed(0)
    pol = GaussianPolicy(11, 3, (64, 64), "relu", squash=False, state_dependent_std=False,
                         action_low=env.action_space.low, action_high=env.action_space.high, init_log_std=-0.5)
    opt = torch.optim.Adam(pol.parameters(), lr=1e-4)
    o0, a0 = torch.as_tensor(obs[0], dtype=torch.float32), torch.as_tensor(act[0], dtype=torch.float32)
    g = torch.Generator().manual_seed(0)
    def mse(o, a):
        with torch.no_grad():
            m, _ = pol(torch.as_tensor(o, dtype=torch.float32), deterministic=True, with_log_prob=False)
        return float(((m.numpy() - a) ** 2).mean())
    held_o, held_a = np.concatenate(obs[1:]), np.concatenate(act[1:])
    out = []
    for k in range(updates):
        idx = torch.randint(0, len(o0), (100,), generator=g)
        loss, _ = bc_loss(pol, o0[idx], a0[idx], 1e-3, 5e-4)
        opt.zero_grad(); loss.backward(); opt.step()
        if (k + 1) in (updates // 10, updates // 2, updates):
            out.append(f"{k + 1}: mse train {mse(obs[0], act[0]):.4f} held-out {mse(held_o, held_a):.4f}")
    rets = []
    for ep in range(5):
        o, _ = env.reset(seed=3_000_000 + ep); ret, t = 0.0, 0
        while True:
            with torch.no_grad():
                a, _ = pol(torch.as_tensor(o, dtype=torch.float32)[None], deterministic=True, with_log_prob=False)
            o, r, term, trunc, _ = env.step(a.numpy()[0]); ret += r; t += 1
            if term or trunc: break
        rets.append((round(ret), t))
    spread = np.concatenate(obs).std(0).mean()
    print(path, f"| action var {np.concatenate(act).var(0).mean():.4f} | obs std (mean over dims) {spread:.3f} |",
          "; ".join(out), "| episodes", rets, flush=True)
