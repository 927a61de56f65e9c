"""Tabular ML-IRL (Zeng et al. 2022): one reward gradient step per a few soft policy-iteration steps.

Unlike MaxEnt IRL, the policy is not solved to optimality between reward steps: `policy_backups`
soft Bellman backups, warm-started from the previous Q, play the role of the deep version's
few SAC steps. Reward step: theta += lr (mu_E - mu_pi).

Deviations: no reference code exists; this is our tabular reading of the deep algorithm.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from irlbench.algorithms.tabular.core import TabularConfig, TabularIRL
from irlbench.envs.tabular import soft_value_iteration, state_visitation


@dataclass(frozen=True)
class TabularMLIRLConfig(TabularConfig):
    lr: float = 0.1
    policy_backups: int = 5            # soft Bellman backups per iteration (partial policy improvement)


class TabularMLIRL(TabularIRL):
    name = "ml_irl_tabular"
    Config = TabularMLIRLConfig
    checkpointed: ClassVar[tuple[str, ...]] = ("Q",)

    def __init__(self, cfg, ctx):
        super().__init__(cfg, ctx)
        self.Q = np.zeros((self.mdp.n_states, self.mdp.n_actions))

    def iterate(self) -> dict[str, float]:
        self.Q, _, self.pi = soft_value_iteration(self.mdp, self.theta, q_init=self.Q, iterations=self.cfg.policy_backups)
        grad = self.mu_E - state_visitation(self.mdp, self.pi)
        self.theta = self.theta + self.cfg.lr * grad
        return {"grad_norm": float(abs(grad).sum())}
