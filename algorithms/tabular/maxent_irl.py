"""Maximum (causal) entropy IRL (Ziebart et al. 2008; 2010), tabular and exact.

Each iteration: pi = soft-optimal policy for r_theta (exact soft value iteration), then gradient
ascent on the expert log-likelihood, whose exact gradient for a state-reward table is
mu_E - mu_pi (discounted state visitations of the expert and of pi from the same start).

Deviations from the reference: none known (the exact discounted MCE gradient, as imitation's mce_irl
with a discount); not the z-scored variant of some tabular codes.
"""

from __future__ import annotations

from dataclasses import dataclass

from irlbench.algorithms.tabular.core import TabularConfig, TabularIRL
from irlbench.envs.tabular import soft_value_iteration, state_visitation


@dataclass(frozen=True)
class MaxEntConfig(TabularConfig):
    lr: float = 0.1                    # gradient-ascent step on theta


class MaxEntIRL(TabularIRL):
    name = "maxent_irl"
    Config = MaxEntConfig

    def gradient(self, theta):
        _, _, pi = soft_value_iteration(self.mdp, theta)
        return self.mu_E - state_visitation(self.mdp, pi), pi

    def iterate(self) -> dict[str, float]:
        grad, self.pi = self.gradient(self.theta)
        self.theta = self.theta + self.cfg.lr * grad
        return {"grad_norm": float(abs(grad).sum())}
