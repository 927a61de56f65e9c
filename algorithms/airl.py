"""AIRL: adversarial inverse RL (Fu, Luo, Levine, ICLR 2018) on the shared adversarial core.

    f(s, a, s') = g(s, a) + gamma (1 - done) h(s') - h(s)
    D = exp(f) / (exp(f) + pi(a|s))   i.e. logit = f - log pi(a|s), with the current policy's log-probs
The policy (SAC, which adds the entropy term itself) maximises f; the reward a user gets from
`reward(...)` is g, the part meant to transfer. The terminal potential is fixed to 0.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

from irlbench.adversarial import AdversarialConfig, AdversarialIRL
from irlbench.networks import mlp


@dataclass(frozen=True)
class AIRLConfig(AdversarialConfig):
    reward_hidden_sizes: tuple[int, ...] = (32,)       # g(s, a) (imitation's BasicShapedRewardNet)
    potential_hidden_sizes: tuple[int, ...] = (32, 32)  # h(s)
    g_state_only: bool = False                          # g(s): the disentangled form of the paper


class AIRL(AdversarialIRL):
    name = "airl"
    Config = AIRLConfig

    def build_discriminator(self) -> None:
        cfg = self.cfg
        g_in = self.obs_dim + (0 if cfg.g_state_only else self.ctx.act_dim)
        self.g = mlp([g_in, *cfg.reward_hidden_sizes, 1], "relu")
        self.h = mlp([self.obs_dim, *cfg.potential_hidden_sizes, 1], "relu")
        self.disc = lambda x: self.g(x)  # gradient-penalty input: the g network on (s, a)

    def disc_parameters(self):
        return [*self.g.parameters(), *self.h.parameters()]

    def g_value(self, b: dict) -> torch.Tensor:
        x = b["obs"] if self.cfg.g_state_only else torch.cat([b["obs"], b["act"]], -1)
        return self.g(x).squeeze(-1)

    def shaped(self, b: dict) -> torch.Tensor:
        gamma = self.ctx.sac.gamma
        h_next = self.h(b["next_obs"]).squeeze(-1) * (1 - b["terminated"])
        return self.g_value(b) + gamma * h_next - self.h(b["obs"]).squeeze(-1)

    def logits(self, b: dict) -> torch.Tensor:
        with torch.no_grad():
            log_pi = self.sac.actor.log_prob(b["obs"], b["act"])
        return self.shaped(b) - log_pi

    def policy_reward(self, b: dict) -> torch.Tensor:
        return self.shaped(b)

    def user_reward(self, b: dict) -> torch.Tensor:
        return self.g_value(b)

    def _disc_modules(self) -> dict:
        return {"g": self.g.state_dict(), "h": self.h.state_dict()}
