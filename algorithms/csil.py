"""CSIL: coherent soft imitation learning (Watson, Huang, Heess, NeurIPS 2023), on the shared SAC backend.

1. BC pretraining of a heteroscedastic policy pi_BC (SAC's tanh-Gaussian actor, state-dependent std),
   negative log-likelihood of the demos; it is also the initial actor.
2. The coherent reward r(s, a) = alpha (log pi_psi(a|s) - log p(a)), p uniform on the action box,
   alpha = reward_scaling / |A|, with pi_psi initialised as a copy of pi_BC.
3. Critic pretraining on the demos with that reward (soft policy evaluation of pi_BC).
4. Online soft policy iteration (SAC, fixed entropy weight 0.01) on the coherent reward, with the
   reward refined jointly:  -E_E[r] + refine_scale E_pi[exp(-max(r, -5)) - 1 + r].
Deviations: no LayerNorm critic, no SARSA next-action target, no dQ/da gradient penalty (weight 0 here;
its reference weight was not recovered), no distributed actors.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass

import numpy as np
import torch

from irlbench.algorithm import Algorithm, Context, IterationInfo
from irlbench.sac import online_agent


@dataclass(frozen=True)
class CSILConfig:
    bc_steps: int = 25000              # BC pretraining steps (reference: 25k)
    bc_lr: float = 1e-3
    bc_batch_size: int = 256
    critic_pretrain_steps: int = 5000  # reference: 5k
    critic_pretrain_lr: float = 1e-4
    reward_scaling: float = 1.0        # alpha = reward_scaling / |A|
    refine_reward: bool = True
    refine_scale: float = 1.0
    reward_lr: float = 1e-3
    chunk: int = 1000


MAX_REWARD = -0.5 * math.log(1e-5) + math.log(2)  # per action dimension (reference sil/networks.py)


def coherent_reward(policy, obs, act, alpha: float, log_prior: float) -> torch.Tensor:
    """alpha (log pi(a|s) - log p(a)), the log-ratio bounded to [-20, MAX_REWARD] per action dimension: a
    near-deterministic BC policy otherwise gives -inf to off-support actions and +huge to its mean."""
    dims = act.shape[-1]
    ratio = (policy.log_prob(obs, act) - log_prior).clamp(-20.0 * dims, MAX_REWARD * dims)
    return alpha * ratio


def refine_loss(r_expert: torch.Tensor, r_policy: torch.Tensor, scale: float) -> torch.Tensor:
    """-E_E[r] + scale E_pi[exp(-max(r, -5)) - 1 + r] (a KL estimator that keeps policy rewards honest)."""
    rp = torch.clamp(r_policy, min=-5.0)
    return -r_expert.mean() + scale * (torch.exp(-rp) - 1 + r_policy).mean()


class CSIL(Algorithm):
    name = "csil"
    Config = CSILConfig

    def __init__(self, cfg: CSILConfig, ctx: Context):
        super().__init__(cfg, ctx)
        self.sac, self.stepper = online_agent(ctx)
        self.expert = {k: v for k, v in ctx.expert_tensors().items() if k in ("obs", "act", "next_obs", "terminated")}
        self.alpha = cfg.reward_scaling / ctx.act_dim
        self.log_prior = -float(np.log(ctx.action_high - ctx.action_low).sum())
        self.gen = torch.Generator().manual_seed(ctx.seed + 29)
        self.pretrain_metrics = self._pretrain()
        self.reward_policy = copy.deepcopy(self.sac.actor)  # pi_psi, refined online
        self.reward_opt = torch.optim.Adam(self.reward_policy.parameters(), lr=cfg.reward_lr)
        self._critic_pretrain()

    def _expert_batch(self, n: int) -> dict:
        idx = torch.randint(0, len(self.expert["obs"]), (n,), generator=self.gen)
        return {k: v[idx] for k, v in self.expert.items()}

    def _pretrain(self) -> dict:
        opt = torch.optim.Adam(self.sac.actor.parameters(), lr=self.cfg.bc_lr)
        nll = torch.zeros(())
        for _ in range(self.cfg.bc_steps):
            b = self._expert_batch(self.cfg.bc_batch_size)
            nll = -self.sac.actor.log_prob(b["obs"], b["act"]).mean()
            opt.zero_grad(set_to_none=True)
            nll.backward()
            opt.step()
        return {"bc_nll": nll.item()}

    def _critic_pretrain(self) -> None:
        sac = self.sac
        opt = torch.optim.Adam(sac.critic.parameters(), lr=self.cfg.critic_pretrain_lr)
        for _ in range(self.cfg.critic_pretrain_steps):
            b = self._expert_batch(sac.cfg.batch_size)
            with torch.no_grad():
                r = self.reward(b["obs"], b["act"], b["next_obs"])
            loss = sac.critic_loss(b, r)
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
            sac.soft_update_targets()

    def _relabel(self, batch: dict) -> torch.Tensor:
        return coherent_reward(self.reward_policy, batch["obs"], batch["act"], self.alpha, self.log_prior)

    def _update(self) -> dict:
        metrics = self.sac.train_step(self._relabel)
        if self.cfg.refine_reward:
            exp = self._expert_batch(self.sac.cfg.batch_size)
            pol = self.sac.buffer.sample(self.sac.cfg.batch_size, self.gen)
            loss = refine_loss(self._relabel(exp), self._relabel(pol), self.cfg.refine_scale)
            self.reward_opt.zero_grad(set_to_none=True)
            loss.backward()
            self.reward_opt.step()
            metrics["refine_loss"] = loss.detach()
        return metrics

    def train_iteration(self, max_steps: int) -> IterationInfo:
        n = min(self.cfg.chunk, max_steps)
        metrics = self.stepper.step(n, update=self._update)
        return IterationInfo(steps=n, env_steps=n, updates=n, metrics={**metrics, **self.pretrain_metrics})

    def act(self, obs: np.ndarray, deterministic: bool) -> np.ndarray:
        return self.sac.act(obs, deterministic)

    def reward(self, obs: torch.Tensor, act: torch.Tensor, next_obs: torch.Tensor) -> torch.Tensor:
        policy = getattr(self, "reward_policy", self.sac.actor)  # before refinement: pi_BC itself
        with torch.no_grad():
            return coherent_reward(policy, obs, act, self.alpha, self.log_prior)

    def state_dict(self) -> dict:
        return {"sac": self.sac.state_dict_full(), "stepper": self.stepper.state_dict(), "gen": self.gen.get_state(),
                "reward_policy": self.reward_policy.state_dict(), "reward_opt": self.reward_opt.state_dict()}

    def load_state_dict(self, state: dict) -> None:
        self.sac.load_state_dict_full(state["sac"])
        self.stepper.load_state_dict(state["stepper"])
        self.gen.set_state(state["gen"])
        self.reward_policy.load_state_dict(state["reward_policy"])
        self.reward_opt.load_state_dict(state["reward_opt"])
