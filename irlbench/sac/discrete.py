"""Soft actor-critic for a Discrete action space (Christodoulou 2019, "Soft Actor-Critic for Discrete Action
Settings", arXiv:1910.07207): the first piece of discrete actions in the backend (issue 52).

What differs from the continuous SAC, each as the paper defines it:
- the policy is categorical, pi(.|s) = softmax(actor(s)), and each critic outputs Q(s, .) for every action;
- the soft value is computed exactly over the actions, V(s') = sum_a pi(a|s') [min_i Q_i'(s', a) - alpha log pi(a|s')],
  so no action is sampled in the TD target (eq. 10);
- the actor's loss is the exact expectation sum_a pi(a|s) [alpha log pi(a|s) - min_i Q_i(s, a)] (eq. 12), with no
  reparameterisation;
- the temperature loss is sum_a pi(a|s) [-alpha (log pi(a|s) + H_target)] (eq. 11), with the target entropy a
  fraction of the uniform policy's, H_target = target_entropy_ratio * log |A| (the paper: 0.98).

Actions are stored in the shared ReplayBuffer as one float column holding the action's index. The updates run
through autograd (no hand-derived kernels: the networks are small and the continuous path stays as it is).
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from irlbench.common.seeding import torch_generator
from irlbench.sac.networks import mlp


@dataclass(frozen=True)
class DiscreteSACConfig:
    hidden_sizes: tuple[int, ...] = (256, 256)
    lr: float = 3e-4
    gamma: float = 0.99
    tau: float = 0.005                 # polyak step of the target critics
    alpha: float = 1.0                 # initial temperature
    learn_alpha: bool = True
    target_entropy_ratio: float = 0.98  # H_target = ratio * log |A| (Christodoulou 2019)


class DiscreteSAC(nn.Module):
    """Categorical actor, twin critics Q(s, .), their polyak targets and a learned temperature."""

    def __init__(self, obs_dim: int, n_actions: int, cfg: DiscreteSACConfig, seed: int = 0):
        super().__init__()
        if n_actions < 2:
            raise ValueError(f"a discrete action space needs at least 2 actions, got {n_actions}")
        self.cfg, self.n_actions = cfg, n_actions
        torch.manual_seed(seed)  # the initial weights are a function of the seed wherever it is built, as SAC's
        sizes = [obs_dim, *cfg.hidden_sizes, n_actions]
        self.actor, self.q1, self.q2 = mlp(sizes), mlp(sizes), mlp(sizes)
        self.q1_target, self.q2_target = copy.deepcopy(self.q1), copy.deepcopy(self.q2)
        for p in [*self.q1_target.parameters(), *self.q2_target.parameters()]:
            p.requires_grad_(False)
        self.log_alpha = nn.Parameter(torch.tensor(math.log(cfg.alpha)))
        self.target_entropy = cfg.target_entropy_ratio * math.log(n_actions)
        self.actor_opt = torch.optim.Adam(self.actor.parameters(), lr=cfg.lr)
        self.critic_opt = torch.optim.Adam([*self.q1.parameters(), *self.q2.parameters()], lr=cfg.lr)
        self.alpha_opt = torch.optim.Adam([self.log_alpha], lr=cfg.lr)
        self.action_gen = torch_generator(seed, "discrete_sac_actions")

    @property
    def alpha(self) -> torch.Tensor:
        """The temperature, exp(log_alpha)."""
        return self.log_alpha.exp()

    def policy(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """pi(.|s) and log pi(.|s), each (batch, |A|)."""
        log_probs = F.log_softmax(self.actor(obs), dim=-1)
        return log_probs.exp(), log_probs

    @torch.no_grad()
    def act(self, obs: np.ndarray, deterministic: bool = False) -> np.ndarray:
        """Action indices for a batch of observations (or one): the most probable, or sampled from pi."""
        x = torch.as_tensor(np.atleast_2d(obs), dtype=torch.float32)
        probs, _ = self.policy(x)
        idx = probs.argmax(-1) if deterministic else torch.multinomial(probs, 1, generator=self.action_gen)[:, 0]
        out = idx.numpy()
        return out if np.ndim(obs) > 1 else out[:1]

    @staticmethod
    def action_index(act: torch.Tensor) -> torch.Tensor:
        """The buffer's one float column of action indices as a (batch,) long tensor."""
        return act.reshape(len(act), -1)[:, 0].round().long()

    @torch.no_grad()
    def td_target(self, batch: dict[str, torch.Tensor], reward: torch.Tensor) -> torch.Tensor:
        """r + gamma (1 - terminated) V(s'), V exact over the actions (eq. 10)."""
        probs, log_probs = self.policy(batch["next_obs"])
        q_next = torch.min(self.q1_target(batch["next_obs"]), self.q2_target(batch["next_obs"]))
        v_next = (probs * (q_next - self.alpha * log_probs)).sum(-1)
        return reward + self.cfg.gamma * (1.0 - batch["terminated"]) * v_next

    def critic_loss(self, batch: dict[str, torch.Tensor], reward: torch.Tensor) -> torch.Tensor:
        """Both critics' squared TD errors at the taken actions."""
        target = self.td_target(batch, reward)
        a = self.action_index(batch["act"])[:, None]
        q1 = self.q1(batch["obs"]).gather(1, a)[:, 0]
        q2 = self.q2(batch["obs"]).gather(1, a)[:, 0]
        return 0.5 * (F.mse_loss(q1, target) + F.mse_loss(q2, target))

    def actor_loss(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """E_s sum_a pi(a|s) [alpha log pi(a|s) - min Q(s, a)] (eq. 12), and the policy's entropy per state."""
        probs, log_probs = self.policy(obs)
        with torch.no_grad():
            q = torch.min(self.q1(obs), self.q2(obs))
        loss = (probs * (self.alpha.detach() * log_probs - q)).sum(-1).mean()
        entropy = -(probs * log_probs).sum(-1)
        return loss, entropy

    def alpha_loss(self, entropy: torch.Tensor) -> torch.Tensor:
        """log_alpha's loss, eq. 11 written with the exact entropy: -log_alpha (H_target - H(pi(.|s)))."""
        return (self.log_alpha * (entropy.detach() - self.target_entropy)).mean()

    def soft_update_targets(self) -> None:
        """target <- (1 - tau) target + tau online, for both critics."""
        with torch.no_grad():
            for net, target in ((self.q1, self.q1_target), (self.q2, self.q2_target)):
                for p, tp in zip(net.parameters(), target.parameters()):
                    tp.lerp_(p, self.cfg.tau)

    def update(self, batch: dict[str, torch.Tensor], reward: torch.Tensor | None = None) -> dict[str, float]:
        """One gradient step of the critics, the actor and (learn_alpha) the temperature; `reward` defaults to the
        environment's (a method passes its learned one)."""
        reward = batch["env_reward"] if reward is None else reward
        critic = self.critic_loss(batch, reward)
        self.critic_opt.zero_grad(set_to_none=True)
        critic.backward()
        self.critic_opt.step()
        actor, entropy = self.actor_loss(batch["obs"])
        self.actor_opt.zero_grad(set_to_none=True)
        actor.backward()
        self.actor_opt.step()
        metrics = {"critic_loss": critic.item(), "actor_loss": actor.item(), "entropy": entropy.mean().item()}
        if self.cfg.learn_alpha:
            alpha = self.alpha_loss(entropy)
            self.alpha_opt.zero_grad(set_to_none=True)
            alpha.backward()
            self.alpha_opt.step()
        metrics["alpha"] = self.alpha.item()
        self.soft_update_targets()
        return metrics
