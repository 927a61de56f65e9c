"""TRRO: Trust Region Reward Optimization, the exact tabular form behind PIRO (PIRO slides).

Per iteration: pi_old = soft-optimal for r_old (exact), then
    theta_new = argmax_theta  l_old(theta) - C * eps_old(theta)
with the local approximation l_old(theta) = J(pi_E, r_theta) - J_soft(pi_old, r_theta), whose
gradient is mu_E - mu_old for a reward table.
  step: bound   eps = ||r_theta - r_old||_2^2 (our reading: the slides leave eps undefined; with
                the squared L2 distance the argmax is closed-form, theta_old + (mu_E - mu_old) / (2C)),
                C the slides' constant, which guarantees monotone improvement of the likelihood;
  step: adaptive  PIRO's form: n gradient steps on l_old(theta) - mu ||r_theta - r_old||_2, mu adapted.

Deviations: no code for TRRO exists; the constant C and the choice of eps (squared L2) are our reading.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Literal

import numpy as np

from irlbench.algorithms.irl.piro import adapt_mu
from irlbench.algorithms.tabular.core import TabularConfig, TabularIRL, trro_bound
from irlbench.envs.tabular import soft_value_iteration, state_visitation


@dataclass(frozen=True)
class TRROConfig(TabularConfig):
    step: Literal["adaptive", "bound"] = "adaptive"  # PIRO's mu, or the slides' C (monotone but slow)
    bound_scale: float = 1.0           # multiplies C (1.0 = the theorem's constant)
    lr: float = 0.1                    # adaptive: gradient step
    reward_steps: int = 5              # adaptive: n steps per iteration
    mu_init: float = 0.01
    target_distance: float = 0.5
    scale_threshold: float = 1.5
    scale_factor: float = 1.5
    mu_min: float = 1e-3
    mu_max: float = 10.0


class TRRO(TabularIRL):
    name = "trro"
    Config = TRROConfig
    checkpointed: ClassVar[tuple[str, ...]] = ("mu",)

    def __init__(self, cfg, ctx):
        super().__init__(cfg, ctx)
        self.C = cfg.bound_scale * trro_bound(self.mdp.n_actions, self.mdp.gamma, cfg.reward_bound)
        self.mu = cfg.mu_init

    def iterate(self) -> dict[str, float]:
        _, _, self.pi = soft_value_iteration(self.mdp, self.theta)
        grad = self.mu_E - state_visitation(self.mdp, self.pi)  # gradient of l_old, constant in theta
        old = self.theta.copy()
        if self.cfg.step == "bound":
            self.theta = old + grad / (2 * self.C)
            return {"step_norm": float(np.linalg.norm(self.theta - old)), "C": self.C}
        theta = old.copy()
        for _ in range(self.cfg.reward_steps):
            diff = theta - old
            norm = np.linalg.norm(diff)
            penalty_grad = diff / norm if norm > 0 else np.zeros_like(diff)
            theta = theta + self.cfg.lr * (grad - self.mu * penalty_grad)
        distance = float(np.linalg.norm(theta - old))
        self.mu = adapt_mu(self.mu, distance, self.cfg.target_distance, self.cfg.scale_threshold,
                           self.cfg.scale_factor, self.cfg.mu_min, self.cfg.mu_max)
        self.theta = theta
        return {"distance": distance, "mu": self.mu}
