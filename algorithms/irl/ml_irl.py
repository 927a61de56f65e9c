"""ML-IRL: maximum-likelihood IRL (Zeng, Li, Garcia, Hong, NeurIPS 2022).

Reward step: loss(theta) = T * (E_agent[r_theta(x)] - E_expert[r_theta(x)]), x = (s, a) or s,
one Adam step per outer iteration, after a few SAC steps on the current reward (irlbench.algorithms.irl.core).

Deviations from the reference (Cloud0723/ML-IRL irl_samples.py), all options documented in algorithms/irl/core.py
and off by default: the reward net's first layer has an activation (reference: linear), agent pairs are
(s_t, a_t) (reference: (s_{t+1}, a_t)), collection stops at termination (reference: steps on to T). The
budget is the task spec's 1M env steps everywhere; the reference's n_itrs give 3-5M on HalfCheetah,
Ant, Humanoid and Walker2d.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

from irlbench.algorithms.irl.core import IRLConfig, SampleBasedIRL, Trajectories


@dataclass(frozen=True)
class MLIRLConfig(IRLConfig):
    reward_steps: int = 1              # reward gradient steps per outer iteration (reference: 1)


def ml_irl_loss(r_agent: torch.Tensor, r_expert: torch.Tensor, horizon: int) -> torch.Tensor:
    """The likelihood surrogate: its gradient is T (E_pi[grad r] - E_E[grad r])."""
    return horizon * (r_agent.mean() - r_expert.mean())


class MLIRL(SampleBasedIRL):
    name = "ml_irl"
    supports_discrete = True  # the reward net reads (s, one-hot a) or s; the discrete SAC is the policy step
    Config = MLIRLConfig

    def likelihood_loss(self, agent: dict, expert: dict) -> torch.Tensor:
        return ml_irl_loss(self.reward_net(agent["obs"], agent["act"]),
                           self.reward_net(expert["obs"], expert["act"]), self.ctx.task.horizon)

    def update_reward(self, agent: Trajectories, expert: Trajectories) -> dict[str, float]:
        ag = self.agent_pairs(agent)
        for _ in range(self.cfg.reward_steps):
            loss = self.likelihood_loss(ag, self.expert_flat)
            self.reward_step(loss)
        return {"reward_loss": loss.item()}
