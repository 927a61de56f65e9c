"""P²IL / PPIL: proximal point imitation learning (Viano et al., NeurIPS 2022), on the IQ-Learn machinery.

An explicit reward r_w(s, a) and the critic Q are trained jointly on (reference deep_PPIL/iq.py::ppil_loss)
    y      = (1 - done) gamma V(s')                      V(s) = Q(s, a ~ pi) - alpha log pi
    delta  = sg(r_w(s, a) - Q(s, a) + y),  w = softmax(tau * delta) over the policy samples
    loss   = -E_E[r_w] + sum_b w_b r_w(b)               (reward / apprenticeship term)
           + sum_b w_b (y(b) - Q(b))                    (importance-weighted logistic Bellman error)
           + E_E[V(s) - y]                              ('value_expert')
           + 1 / (4 alpha_chi) E_E[r_w^2]               (chi^2)
then SAC's actor step. Deviation: `critic_steps` critic/reward steps per actor step (reference: 20),
1 by default for CPU budgets; the target critic gives y (the README runs use_target false).
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

from irlbench.algorithms.iq_learn import IQLearn
from irlbench.networks import mlp


@dataclass(frozen=True)
class P2ILConfig:
    tau: float = 0.08                  # softmax temperature of the importance weights (agent.tau)
    chi_alpha: float = 0.5
    critic_steps: int = 1              # critic/reward steps per actor step (reference: 20)
    reward_hidden_sizes: tuple[int, ...] = (256, 256)
    reward_lr: float = 3e-4            # Adam(critic_lr) in the reference
    use_target: bool = True
    chunk: int = 1000


def p2il_loss(r_pol, r_exp, q_pol, y_pol, v_exp, y_exp, tau: float, chi_alpha: float) -> tuple[torch.Tensor, dict]:
    delta = (r_pol - q_pol + y_pol).detach()
    w = torch.softmax(tau * delta, dim=0)
    reward_term = -r_exp.mean() + (w * r_pol).sum()
    bellman = (w * (y_pol - q_pol)).sum()
    value = (v_exp - y_exp).mean()
    chi = (r_exp ** 2).mean() / (4 * chi_alpha)
    total = reward_term + bellman + value + chi
    return total, {"p2il_loss": total.detach(), "reward_term": reward_term.detach(), "bellman": bellman.detach(),
                   "value_term": value.detach(), "chi2": chi.detach()}


class P2IL(IQLearn):
    name = "p2il"
    Config = P2ILConfig

    def __init__(self, cfg: P2ILConfig, ctx):
        super().__init__(cfg, ctx)
        self.r = mlp([ctx.obs_dim + ctx.act_dim, *cfg.reward_hidden_sizes, 1], "relu")
        self.r_opt = torch.optim.Adam(self.r.parameters(), lr=cfg.reward_lr)

    def reward_value(self, obs, act) -> torch.Tensor:
        return self.r(torch.cat([obs, act], -1)).squeeze(-1)

    def _critic_step(self) -> dict:
        sac, B = self.sac, self.sac.cfg.batch_size
        pol = sac.buffer.sample(B, sac.generator)
        idx = torch.randint(0, len(self.expert["obs"]), (B,), generator=self.gen)
        exp = {k: v[idx] for k, v in self.expert.items()}
        gamma = sac.cfg.gamma
        target = sac.critic_target if self.cfg.use_target else sac.critic
        with torch.no_grad():
            y_pol = (1 - pol["terminated"]) * gamma * self.value(target, pol["next_obs"])
            y_exp = (1 - exp["terminated"]) * gamma * self.value(target, exp["next_obs"])
        q_pol = sac.critic(pol["obs"], pol["act"]).mean(0)
        v_exp = self.value(sac.critic, exp["obs"])
        loss, metrics = p2il_loss(self.reward_value(pol["obs"], pol["act"]), self.reward_value(exp["obs"], exp["act"]),
                                  q_pol, y_pol, v_exp, y_exp, self.cfg.tau, self.cfg.chi_alpha)
        sac.critic_opt.zero_grad(set_to_none=True)
        self.r_opt.zero_grad(set_to_none=True)
        loss.backward()
        sac.critic_opt.step()
        self.r_opt.step()
        return metrics

    def _update(self) -> dict:
        sac = self.sac
        for _ in range(self.cfg.critic_steps):
            metrics = self._critic_step()
        obs = torch.cat([sac.buffer.sample(sac.cfg.batch_size, sac.generator)["obs"],
                         self.expert["obs"][torch.randint(0, len(self.expert["obs"]), (sac.cfg.batch_size,), generator=self.gen)]])
        pi_loss, _ = sac.actor_step(obs)
        sac.soft_update_targets()
        sac.n_updates += 1
        return {**metrics, "actor_loss": pi_loss.detach()}

    def reward(self, obs: torch.Tensor, act: torch.Tensor, next_obs: torch.Tensor) -> torch.Tensor:
        with torch.no_grad():
            return self.reward_value(obs, act)

    def state_dict(self) -> dict:
        return {**super().state_dict(), "r": self.r.state_dict(), "r_opt": self.r_opt.state_dict()}

    def load_state_dict(self, state: dict) -> None:
        super().load_state_dict(state)
        self.r.load_state_dict(state["r"])
        self.r_opt.load_state_dict(state["r_opt"])
