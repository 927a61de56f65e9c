"""Apprenticeship learning via inverse RL, projection method (Abbeel & Ng 2004), tabular.

Features are one-hot cells, so feature expectations are discounted state visitations mu(pi).
  w_i = mu_E - mubar_{i-1};  pi_i = optimal (hard) policy for r = w_i;  mu_i = mu(pi_i)
  mubar_i = mubar_{i-1} + <mu_i - mubar_{i-1}, mu_E - mubar_{i-1}> / ||mu_i - mubar_{i-1}||^2 (mu_i - mubar_{i-1})
The recovered reward is the last w; the policy is pi_i (the one for that reward).

Deviations: no official code exists; the last pi_i is returned, not the paper's mixture of policies.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from irlbench.algorithms.tabular.core import TabularConfig, TabularIRL
from irlbench.envs.tabular import state_visitation, value_iteration


@dataclass(frozen=True)
class ApprenticeshipConfig(TabularConfig):
    epsilon: float = 1e-3              # stop when ||mu_E - mubar|| <= epsilon
    iterations_per_call: int = 5


class Apprenticeship(TabularIRL):
    name = "apprenticeship"
    Config = ApprenticeshipConfig
    checkpointed: ClassVar[tuple[str, ...]] = ("mubar",)

    def __init__(self, cfg, ctx):
        super().__init__(cfg, ctx)
        self.mubar = state_visitation(self.mdp, self.pi)  # pi_0: uniform random

    def iterate(self) -> dict[str, float]:
        w = self.mu_E - self.mubar
        t = float(np.linalg.norm(w))
        if t > self.cfg.epsilon:
            scale = self.cfg.reward_bound / max(np.abs(w).max(), 1e-12)
            self.theta = w * scale  # direction only matters; scaled into the reward bound
            _, self.pi = value_iteration(self.mdp, self.theta)
            mu = state_visitation(self.mdp, self.pi)
            step = mu - self.mubar
            denom = float(step @ step)
            if denom > 0:
                self.mubar = self.mubar + float(step @ w) / denom * step
        return {"margin": t}
