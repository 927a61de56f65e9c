"""What the grid's demos identify of a reward (issue 52).

For finished runs of the grid suite whose folders keep their checkpoints (`irlbench sweep --suite grid --results
R`), per run: EPIC under the uniform coverage (the grid table's), EPIC under the demonstrator's support (its
occupancy d_E(s) pi_E(a|s) P(s'|s, a)), the least-squares residual of the learned reward against
c r_true(s) + b + gamma phi(s') - phi(s) on that support (0: the truth up to scale and shaping there), and the
state projection's Pearson. Then the null: the same residual for a random reward. Where the demonstrator takes
one action per state, the support holds one transition per state and a potential per state fits any reward
there, so the demos pin down nothing of the reward's values and the recovery metrics measure extrapolation.

    python tools/grid_support_check.py R/grid GridWorld-v0 piro ml_irl rank_ral
    python tools/grid_support_check.py R/grid-boltzmann GridWorldNoisy-v0 piro ml_irl
"""

from __future__ import annotations

import sys

import numpy as np

from irlbench.envs import get_task, make_env
from irlbench.envs.tabular import demonstrator_policy, occupancy
from irlbench.run.build import load_run
from irlbench.run.recovery import learned_state_reward, learned_transition_reward


def canonical(reward: np.ndarray, gamma: float) -> np.ndarray:
    """EPIC's canonical form of an (S, A, S) reward (uniform A and S', as irlbench.run.recovery)."""
    m = reward.mean(axis=(1, 2))
    return reward + gamma * m[None, None, :] - m[:, None, None] - gamma * m.mean()


def epic(r1: np.ndarray, r2: np.ndarray, weights: np.ndarray, gamma: float) -> float:
    """sqrt((1 - rho) / 2), rho the weighted Pearson of the canonical forms."""
    x, y = canonical(r1, gamma).reshape(-1), canonical(r2, gamma).reshape(-1)
    w = weights.reshape(-1) / weights.sum()
    mx, my = (w * x).sum(), (w * y).sum()
    rho = (w * (x - mx) * (y - my)).sum() / np.sqrt((w * (x - mx) ** 2).sum() * (w * (y - my) ** 2).sum())
    return float(np.sqrt((1 - np.clip(rho, -1, 1)) / 2))


def shaping_residual(reward: np.ndarray, weights: np.ndarray, true_state: np.ndarray, gamma: float) -> float:
    """The weighted least-squares residual of reward - (c r_true(s) + b + gamma phi(s') - phi(s)) over the
    transitions with weight, relative to the reward's weighted variance there."""
    n_states = len(true_state)
    support = np.argwhere(weights > 1e-12)
    design = np.zeros((len(support), 2 + n_states))
    target, w = np.zeros(len(support)), np.zeros(len(support))
    for i, (s, a, t) in enumerate(support):
        design[i, 0], design[i, 1] = true_state[s], 1.0
        design[i, 2 + t] += gamma
        design[i, 2 + s] -= 1.0
        target[i], w[i] = reward[s, a, t], weights[s, a, t]
    root = np.sqrt(w)
    coef, *_ = np.linalg.lstsq(design * root[:, None], target * root, rcond=None)
    spread = (w * (target - np.average(target, weights=w)) ** 2).sum()
    return float((w * (design @ coef - target) ** 2).sum() / spread)


def main(root: str, task_name: str, algos: list[str]) -> None:
    task = get_task(task_name)
    grid = make_env(task).unwrapped
    mdp = grid.mdp
    n_states, n_actions = mdp.n_states, mdp.n_actions
    policy = demonstrator_policy(mdp, task.expert.temperature)
    support = occupancy(mdp, policy)[:, :, None] * mdp.P
    uniform = mdp.P / (n_states * n_actions)
    truth = np.broadcast_to(mdp.R[:, None, None], (n_states, n_actions, n_states)).astype(float)
    live = ~mdp.terminal
    print(f"{task_name}: {int((support > 1e-12).sum())} support transitions over {int(live.sum())} live states; "
          f"expert actions per state {sorted({int(k) for k in (policy > 1e-9).sum(1)})}")
    for algo in algos:
        for seed in (0, 1):
            run = load_run(f"{root}/{algo}/{task_name}/seed{seed}")
            reward = learned_transition_reward(run.algorithm, grid)
            state = learned_state_reward(run.algorithm, grid, policy)
            pearson = float(np.corrcoef(state[live], mdp.R[live])[0, 1])
            print(f"{algo:10s} s{seed}  EPIC uniform {epic(reward, truth, uniform, mdp.gamma):.3f}  "
                  f"EPIC on the support {epic(reward, truth, support, mdp.gamma):.3f}  shaping residual there "
                  f"{shaping_residual(reward, support, mdp.R, mdp.gamma):.3f}  state Pearson {pearson:.2f}", flush=True)
    noise = np.random.default_rng(0).normal(size=truth.shape)
    print(f"null: a random reward's shaping residual on the support {shaping_residual(noise, support, mdp.R, mdp.gamma):.3f}")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2], sys.argv[3:])
