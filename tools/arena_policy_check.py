"""What sets the arena's order (issue 52): each run's final policy beside the fish's own moves.

For finished runs of the arena suite whose folders keep their checkpoints (`irlbench sweep --suite arena --results
R`), per run: the policy's move entropy in each zone and its probability of staying, averaged with the fish's zone
visits as weights, and the KL divergence from the fish's per-zone move frequencies (the empirical policy) to it.
A tabular table, a discrete SAC's actor, the soft-Q agent's softmax(Q / alpha) and a categorical BC policy are read
exactly; any other policy from MONTE_CARLO sampled actions per zone.

    python tools/arena_policy_check.py R/arena piro ml_irl gail bc iq_learn
"""

from __future__ import annotations

import sys

import numpy as np
import torch

from irlbench.envs import get_task, make_env
from irlbench.envs.gridworld import action_index
from irlbench.run.build import load_run
from irlbench.sac.discrete import CategoricalPolicy

MONTE_CARLO = 200  # sampled actions per zone for a policy read through act()


def empirical_policy(arena) -> tuple[np.ndarray, np.ndarray]:
    """The fish's per-zone move frequencies (S, A) and their zone-visit weights (S,), summing to 1."""
    counts = np.zeros((arena.mdp.n_states, arena.mdp.n_actions))
    for episode, moves in zip(arena.episodes, arena.demo_moves()):
        np.add.at(counts, (episode[:-1], moves), 1.0)
    visits = counts.sum(1)
    return counts / np.maximum(visits[:, None], 1.0), visits / visits.sum()


def policy_table(algo, arena, seed: int = 0) -> np.ndarray:
    """pi(a | zone) of a run's final policy: exact for a tabular table or a discrete SAC, else sampled."""
    S, A = arena.mdp.n_states, arena.mdp.n_actions
    table = getattr(algo, "pi", None)
    if isinstance(table, np.ndarray) and table.shape == (S, A):
        return table
    obs = arena.all_observations()
    sac = getattr(algo, "sac", None)
    if sac is not None and hasattr(sac, "policy") and hasattr(sac, "actor"):
        with torch.no_grad():
            return sac.policy(torch.as_tensor(algo.agent_obs(obs)))[0].numpy().astype(np.float64)
    if sac is not None and hasattr(sac, "log_policy"):  # the soft-Q agent (IQ-Learn, P2IL): softmax(Q / alpha)
        with torch.no_grad():
            return sac.log_policy(torch.as_tensor(algo.agent_obs(obs))).exp().numpy().astype(np.float64)
    if isinstance(getattr(algo, "policy", None), CategoricalPolicy):  # BC, DAgger: log-probabilities of the moves
        with torch.no_grad():
            return algo.policy(torch.as_tensor(obs)).exp().numpy().astype(np.float64)
    counts = np.zeros((S, A))
    with torch.random.fork_rng():
        torch.manual_seed(seed)
        for s in range(S):
            for _ in range(MONTE_CARLO):
                counts[s, action_index(algo.act(obs[s], False))] += 1.0
    return counts / MONTE_CARLO


def policy_stats(pi: np.ndarray, empirical: np.ndarray, weights: np.ndarray) -> dict[str, float]:
    """Visit-weighted move entropy (nats) and staying probability of pi, and KL(empirical || pi)."""
    p = np.clip(pi, 1e-12, None)
    entropy = -(pi * np.log(p)).sum(1)
    kl = (empirical * (np.log(np.clip(empirical, 1e-12, None)) - np.log(p))).sum(1)
    return {"entropy": float(weights @ entropy), "stay": float(weights @ pi[:, 0]), "kl": float(weights @ kl)}


def main(root: str, algos: list[str]) -> None:
    arena = make_env(get_task("FishArena-v0")).unwrapped
    empirical, weights = empirical_policy(arena)
    fish = policy_stats(empirical, empirical, weights)
    print(f"the fish: entropy {fish['entropy']:.3f} nats (log 5 = {np.log(5):.3f}), stay {fish['stay']:.3f}")
    for algo in algos:
        for seed in (0, 1):
            run = load_run(f"{root}/{algo}/FishArena-v0/seed{seed}")
            stats = policy_stats(policy_table(run.algorithm, arena, seed), empirical, weights)
            print(f"{algo:10s} s{seed}  entropy {stats['entropy']:.3f}  stay {stats['stay']:.3f}  KL {stats['kl']:.3f}",
                  flush=True)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2:])
