"""What CSIL's coherent reward and its KL term pay along its own episodes and along the demo, on Hopper-v4 (issue 50).

Runs against the frozen worktree of the published runs (code acb5fea; its checkpoints load with that version only):
    cd /work/frozen-acb5fea && OMP_NUM_THREADS=1 .venv/bin/python <this file> <results>/table1-cpu 0 1 ...
(the arguments after the results folder are CSIL seeds; loading one rebuilds CSIL, BC and critic pretraining
included, ~5 min, before its checkpoint replaces what they made). CSIL's policy maximises, per step,
    r(s, a) - alpha (log pi(a|s) - log pi_BC(a|s)),   r = alpha_r (log pi_psi(a|s) - log p(a))
(alpha the fixed KL weight, pi_psi the refined reward policy, p uniform on the action box). Per run: r along the
demo (and, for comparison, the reward of pi_BC, the one the critic was pretrained on); the deterministic policy's
first evaluation episode and the same policy with N(0, 0.3^2) action noise, with r, the KL term at fresh samples
of pi at the episode's states, and how far those states lie from the demo's (the nearest demo state, in units of
the demo's per-dimension std); and pi_BC's own deterministic episode (where CSIL starts).
"""

from __future__ import annotations

import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import torch

# the episode, reward and discounting helpers of the other reward-reading script, so both read episodes alike
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "hopper-learned-reward-along-episodes"))
from reward_along_episodes import discounted, episode, learned  # noqa: E402

from irlbench.algorithms.csil import coherent_reward  # noqa: E402
from irlbench.envs import get_task, make_env  # noqa: E402
from irlbench.evaluate import EVAL_SEED_BASE  # noqa: E402
from irlbench.transfer import load_run  # noqa: E402


def stats(x: np.ndarray) -> str:
    return f"mean {x.mean():.3f} [p10 {np.percentile(x, 10):.3f}, p90 {np.percentile(x, 90):.3f}]"


def kl_term(algo, obs: np.ndarray) -> np.ndarray:
    """-alpha (log pi(a|s) - log pi_BC(a|s)) at a ~ pi: what the KL regulariser adds to r along these states."""
    with torch.no_grad():
        o = torch.as_tensor(obs)
        act, log_pi = algo.sac.actor(o)
        return (-float(algo.sac.alpha) * (log_pi - algo.bc_policy.log_prob(o, act))).numpy()


def demo_distance(obs: np.ndarray, demo: np.ndarray) -> np.ndarray:
    """Each state's distance to its nearest demo state, per dimension in units of the demo's std."""
    scale = demo.std(0) + 1e-6
    d = ((obs[:, None, :] - demo[None, :, :]) / scale) ** 2
    return np.sqrt(d.mean(-1).min(1))


def main(root: str, seeds: list[str]) -> None:
    env = make_env(get_task("Hopper-v4"))
    for seed in seeds:
        torch.manual_seed(0)  # the fresh policy samples of the KL column: the same on every rerun
        algo = load_run(f"{root}/csil/Hopper-v4/seed{seed}").algorithm
        gamma = algo.sac.cfg.gamma
        e_obs, e_act, e_next = (algo.expert[k].numpy() for k in ("obs", "act", "next_obs"))
        r_exp = learned(algo, e_obs, e_act, e_next)
        with torch.no_grad():
            r_bc = coherent_reward(algo.bc_policy, torch.as_tensor(e_obs), torch.as_tensor(e_act), algo.alpha_r,
                                   algo.log_prior).numpy()
        print(f"csil seed {seed} (gamma {gamma}, alpha_r {algo.alpha_r:.3f}, KL weight {float(algo.sac.alpha):.3g}): "
              f"demo {len(r_exp)} steps, r per step {stats(r_exp)}, discounted {discounted(r_exp, gamma):.1f}; "
              f"pi_BC's reward there {stats(r_bc)}; KL term {stats(kl_term(algo, e_obs))}")
        def bc_act(obs: np.ndarray, deterministic: bool, bc=algo.bc_policy) -> np.ndarray:
            with torch.no_grad():
                return bc(torch.as_tensor(obs, dtype=torch.float32), deterministic=deterministic,
                          with_log_prob=False)[0].numpy()
        bc_only = SimpleNamespace(act=bc_act)
        for label, who, noise in (("own", algo, 0.0), ("noisy 0.3", algo, 0.3), ("pi_BC", bc_only, 0.0)):
            ep = episode(who, env, EVAL_SEED_BASE, noise)
            r = learned(algo, ep["obs"], ep["act"], ep["next_obs"])
            kl = kl_term(algo, ep["obs"])
            far = demo_distance(ep["obs"], e_obs)
            print(f"  {label:9s}: {len(r)} steps{' (falls)' if ep['terminated'] else ''}, true return "
                  f"{float(ep['true'].sum()):.1f}, r per step {stats(r)}, discounted {discounted(r, gamma):.1f}; "
                  f"KL term {stats(kl)}; r + KL discounted {discounted(r + kl, gamma):.1f}; distance to the demo "
                  f"{stats(far)}", flush=True)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2:])
