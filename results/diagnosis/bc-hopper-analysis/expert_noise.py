"""How much action noise each Hopper expert's deterministic gait tolerates: return and length of 5 episodes
with Gaussian noise of std sigma added to the mean action (clipped to the action box)."""
import sys
import numpy as np, torch
from irlbench.envs import get_task, make_env
from irlbench.policy_file import load_policy, policy_act_fn
from irlbench.runs import REPO_ROOT
env = make_env(get_task("Hopper-v4"))
for name, folder in (("sac (committed)", REPO_ROOT / "envs/experts/Hopper-v4"), ("ppo (7e0889e^)", "/tmp/ppo_hopper")):
    act = policy_act_fn(load_policy(folder))
    for sigma in (0.0, 0.1, 0.2, 0.3):
        rng = np.random.default_rng(0)
        rets, lens = [], []
        for ep in range(5):
            o, _ = env.reset(seed=2_000_000 + ep); ret, t = 0.0, 0
            while True:
                a = np.clip(act(o, True) + sigma * rng.standard_normal(3), -1, 1)
                o, r, term, trunc, _ = env.step(a); ret += r; t += 1
                if term or trunc: break
            rets.append(ret); lens.append(t)
        print(f"{name:16s} sigma {sigma:.1f}: return {np.mean(rets):7.1f} +- {np.std(rets):6.1f}, lengths {lens}", flush=True)
