"""The moment-matching core of MM, FILTER and HyPE (Swamy, Ren et al., ICML 2023 / 2024).

An integral-probability-metric critic f(s, a) is a *cost*: each outer iteration, after `policy_steps`
SAC steps on r = -f (rewards relabelled per minibatch, irlbench.algorithms.irl.core's loop), `agent_trajs` fresh
learner episodes are compared with the demos and f takes `f_steps` steps on
    L_f = E_E[f] - E_learner[f] + gp_weight * E_x[(||grad_x f(x)|| - gp_target)^2],
x interpolating expert and learner (s, a) (GP target 0.4, weight 10), with learning rate f_lr / k at the
k-th f-step and (by default) optimistic Adam. The variants override one piece each: FILTER
(algorithms/moment/filter.py) the training env, which resets episodes to expert states with probability
`reset_prob` (ExpertStateReset below; needs qpos/qvel in the demos); HyPE (algorithms/moment/hype.py) the SAC
update, whose minibatches get a share of expert transitions annealed piecewise-linearly (hybrid_ratio).
Deviation: SAC is irlbench's backend with the task's settings (the reference used SB3 SAC with
gamma 0.98, 64 updates every 64 steps and trembling-hand noise).

Reference budget: garage's model-free configs (jren03/garage) and the PIRO authors' harness
(baselines/HyPE/garage/config/overrides/model_free_*.yaml, total_env_steps) run 1M env steps. irlbench: the task's
budget (1M on MuJoCo), the same.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import torch

from irlbench.algorithms.adversarial.core import gradient_penalty
from irlbench.algorithms.irl.core import IRLConfig, SampleBasedIRL, Trajectories
from irlbench.common.seeding import torch_generator
from irlbench.sac.networks import mlp


class OAdam(torch.optim.Optimizer):
    """Optimistic Adam (Daskalakis et al. 2018): theta -= lr (2 m_t/sqrt(v_t) - m_{t-1}/sqrt(v_{t-1}))."""

    def __init__(self, params, lr: float = 1e-3, betas=(0.9, 0.999), eps: float = 1e-8):
        super().__init__(params, dict(lr=lr, betas=betas, eps=eps))

    @torch.no_grad()
    def step(self, closure=None):
        for group in self.param_groups:
            b1, b2 = group["betas"]
            for p in group["params"]:
                if p.grad is None:
                    continue
                state = self.state[p]
                if not state:
                    state["step"] = 0
                    state["m"], state["v"] = torch.zeros_like(p), torch.zeros_like(p)
                    state["prev"] = torch.zeros_like(p)
                state["step"] += 1
                t = state["step"]
                state["m"].mul_(b1).add_(p.grad, alpha=1 - b1)
                state["v"].mul_(b2).addcmul_(p.grad, p.grad, value=1 - b2)
                update = (state["m"] / (1 - b1 ** t)) / ((state["v"] / (1 - b2 ** t)).sqrt() + group["eps"])
                p.add_(group["lr"] * (-2 * update + state["prev"]))
                state["prev"] = update
        return None


@dataclass(frozen=True)
class MomentConfig(IRLConfig):
    policy_steps: int = 5000           # env steps between f-steps (reference train_every: 5000 Hopper)
    agent_trajs: int = 4               # learner episodes per f-step (num_sample_trajectories)
    f_hidden_sizes: tuple[int, ...] = (256, 256)
    f_lr: float = 8e-4                 # f learning rate; the k-th f-step uses f_lr / k
    f_lr_decay: bool = True
    f_steps: int = 1
    f_batch_size: int = 4096           # per side
    gp_weight: float = 10.0
    gp_target: float = 0.4
    optimistic: bool = True            # OAdam (reference) or Adam


def moment_loss(f_expert: torch.Tensor, f_agent: torch.Tensor) -> torch.Tensor:
    """E_E[f] - E_learner[f]: minimised, f learns to cost the learner's behaviour."""
    return f_expert.mean() - f_agent.mean()


def hybrid_ratio(schedule, t: int) -> float:
    """Expert share of a SAC minibatch after t gradient steps: linear within each (start, end, until) piece."""
    begin = 0
    for start, end, until in schedule:
        if t < until:
            return start + (end - start) * (t - begin) / max(until - begin, 1)
        begin = until
    return schedule[-1][1]


class MomentMatching(SampleBasedIRL):
    Config = MomentConfig
    supports_lfo = False  # the critic f(s, a) and the references need expert actions
    supports_discrete = True  # f(s, one-hot a), the discrete SAC as the policy step (FILTER refuses: its resets)
    checkpointed: ClassVar[tuple[str, ...]] = ("f", "f_updates", "f_gen")  # f's optimiser is re-made at every f-step (and after a resume)

    def __init__(self, cfg: MomentConfig, ctx, env=None):
        super().__init__(cfg, ctx, env)
        self.f = mlp([ctx.obs_dim + self.action_width, *cfg.f_hidden_sizes, 1], "relu")
        self.f_updates = 0
        self.f_gen = torch_generator(ctx.seed, "moment_cost")
        self.f_opt = self._f_optimizer()

    def _f_optimizer(self):
        lr = self.cfg.f_lr / (self.f_updates + 1) if self.cfg.f_lr_decay else self.cfg.f_lr
        return (OAdam if self.cfg.optimistic else torch.optim.Adam)(self.f.parameters(), lr=lr)

    def cost(self, obs: torch.Tensor, act: torch.Tensor) -> torch.Tensor:
        """f(s, a): the critic's cost (a Discrete task's action one-hot)."""
        return self.f(torch.cat([obs, self.action_features(act)], -1)).squeeze(-1)

    def reward(self, obs: torch.Tensor, act: torch.Tensor, next_obs: torch.Tensor) -> torch.Tensor:
        return -self.cost(obs, act)

    def update_reward(self, agent: Trajectories, expert: Trajectories) -> dict[str, float]:
        cfg, b = self.cfg, self.cfg.f_batch_size
        ag, ex = agent.flat(), self.expert_flat
        for _ in range(cfg.f_steps):
            self.f_opt = self._f_optimizer()  # re-created each step with lr / k, as the reference does
            ie = torch.randint(0, len(ex["obs"]), (b,), generator=self.f_gen)
            ia = torch.randint(0, len(ag["obs"]), (b,), generator=self.f_gen)
            xe = torch.cat([ex["obs"][ie], self.action_features(ex["act"][ie])], -1)
            xa = torch.cat([ag["obs"][ia], self.action_features(ag["act"][ia])], -1)
            loss = moment_loss(self.f(xe).squeeze(-1), self.f(xa).squeeze(-1))
            gp = gradient_penalty(self.f, xe, xa, self.f_gen, target=cfg.gp_target)
            total = loss + cfg.gp_weight * gp
            self.f_opt.zero_grad(set_to_none=True)
            total.backward()
            self.f_opt.step()
            self.f_updates += 1
        return {"f_loss": loss.item(), "grad_penalty": gp.item()}

    def load_state_dict(self, state: dict) -> None:
        super().load_state_dict(state)
        self.f_opt = self._f_optimizer()
