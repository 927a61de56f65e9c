"""f-IRL: IRL via state-marginal matching (Ni, Sikchi, Wang, Gupta, Lee, Eysenbach, CoRL 2020).

Per outer iteration, after the shared policy phase and agent-sample collection:
  1. a density-ratio discriminator on states, BCE expert=1 / agent=0, so its logit
     l(s) ~ log rho_E(s) / rho_theta(s) (never reinitialised, as in the reference);
  2. the reward step with the covariance form of the f-divergence gradient, per agent trajectory
     (plus `expert_resample` expert trajectories, as the reference configs do):
       t1_i = -sum_t h_f(l(s_t)),  t2_i = sum_t r_theta(s_t)
       loss = (mean_i t1_i t2_i - mean_i t1_i * mean_i t2_i) / T
     with h_fkl(l) = exp(l), h_rkl(l) = l, h_js(l) = softplus(l).
Fixed-horizon reward samples by default (`fixed_horizon: true`, envs/fixed_horizon.py), as the
reference's `*FH-v0` envs: in the agent samples handed to the reward step the terminal state repeats
until the horizon (expert demos that end early count their terminal state likewise), so dying early
shows up in the state marginal. The policy's SAC trains on the terminating env, with done at the true
termination, as the reference's SAC (common/sac.py) does: the padded terminal state never enters its
buffer. `--set fixed_horizon=false` hands the reward step the raw, variable-length episodes.

Deviations from the reference (twni2016/f-IRL): SAC from the shared backend; the discriminator is a
plain MLP (the reference's ResNetAIRLDisc has a linear first layer and residual tanh blocks); the reward net's
first layer is non-linear (the reference's MLPReward has a linear `first_fc`; `reward_first_linear: true` gives
it, algorithms/irl/core.py).

Reference budget: 1M env steps on Hopper (twni2016/f-IRL configs; algorithms.md section 14). The paper's
f-IRL column (PIRO's Table 1) came from PIRO's baselines/f-IRL/firl.py, an SB3/PPO-based f-IRL from the TRRL repo:
a different algorithm from this one (SAC, the reference's covariance gradient). irlbench: the task's budget.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Literal

import torch
from torch.nn import functional as F

from irlbench.algorithms.irl.core import IRLConfig, SampleBasedIRL, Trajectories
from irlbench.common.seeding import torch_generator
from irlbench.sac.networks import mlp

H_FUNCTIONS = {"fkl": torch.exp, "rkl": lambda l: l, "js": F.softplus}


@dataclass(frozen=True)
class FIRLConfig(IRLConfig):
    reward_input: Literal["s", "sa"] = "s"  # f-IRL's reward is state-only
    fixed_horizon: bool = True         # the reference trains in fixed-horizon *FH-v0 envs (envs/fixed_horizon.py)
    divergence: Literal["fkl", "rkl", "js"] = "fkl"
    disc_hidden_sizes: tuple[int, ...] = (128, 128)
    disc_activation: str = "tanh"
    disc_lr: float = 3e-4
    disc_weight_decay: float = 1e-4
    disc_steps: int = 1200             # discriminator steps per iteration (reference: 1200)
    disc_batch_size: int = 800         # per side
    disc_clamp: float = 10.0           # logit clamp
    reward_steps: int = 1
    expert_resample: int = 10          # expert trajectories (drawn with replacement) added to the covariance


def firl_reward_loss(logits: torch.Tensor, rewards: torch.Tensor, divergence: str, horizon: int) -> torch.Tensor:
    """Covariance-form f-IRL loss; logits and rewards are (N trajectories, T)."""
    t1 = -H_FUNCTIONS[divergence](logits).sum(1)
    t2 = rewards.sum(1)
    return ((t1 * t2).mean() - t1.mean() * t2.mean()) / horizon


class FIRL(SampleBasedIRL):
    name = "f_irl"
    supports_discrete = True  # the reward net reads (s, one-hot a) or s; the discrete SAC is the policy step
    Config = FIRLConfig
    checkpointed: ClassVar[tuple[str, ...]] = ("disc", "disc_opt", "disc_gen")

    def __init__(self, cfg: FIRLConfig, ctx):
        super().__init__(cfg, ctx)
        self.disc = mlp([ctx.obs_dim, *cfg.disc_hidden_sizes, 1], cfg.disc_activation)
        self.disc_opt = torch.optim.Adam(self.disc.parameters(), lr=cfg.disc_lr, weight_decay=cfg.disc_weight_decay)
        self.disc_gen = torch_generator(ctx.seed, "f_irl_discriminator")

    def logits(self, states: torch.Tensor) -> torch.Tensor:
        return self.disc(states).squeeze(-1).clamp(-self.cfg.disc_clamp, self.cfg.disc_clamp)

    def train_disc(self, agent_states: torch.Tensor, expert_states: torch.Tensor) -> float:
        b = self.cfg.disc_batch_size
        for _ in range(self.cfg.disc_steps):
            e = expert_states[torch.randint(0, len(expert_states), (b,), generator=self.disc_gen)]
            a = agent_states[torch.randint(0, len(agent_states), (b,), generator=self.disc_gen)]
            logits = self.logits(torch.cat([e, a]))
            labels = torch.cat([torch.ones(b), torch.zeros(b)])
            loss = F.binary_cross_entropy_with_logits(logits, labels)
            self.disc_opt.zero_grad(set_to_none=True)
            loss.backward()
            self.disc_opt.step()
        return loss.item()

    def update_reward(self, agent: Trajectories, expert: Trajectories) -> dict[str, float]:
        # states s_1..s_T of each trajectory, padding included (fixed-horizon convention)
        agent_states = agent.next_obs
        expert_states = expert.next_obs.reshape(-1, expert.next_obs.shape[-1])
        disc_loss = self.train_disc(agent_states.reshape(-1, agent_states.shape[-1]), expert_states)
        states, actions = agent_states, agent.act
        if self.cfg.expert_resample:
            # the reference's `resample_episodes`: expert trajectories join the covariance estimate,
            # which gives a signal before any agent trajectory comes near the expert's states
            pick = torch.randint(0, expert.next_obs.shape[0], (self.cfg.expert_resample,), generator=self.disc_gen)
            T = agent_states.shape[1]
            states = torch.cat([agent_states, expert.next_obs[pick, :T]])
            actions = torch.cat([agent.act, expert.act[pick, :T]])
        with torch.no_grad():
            logits = self.logits(states)
        for _ in range(self.cfg.reward_steps):
            rewards = self.reward_net(states, actions)
            loss = firl_reward_loss(logits, rewards, self.cfg.divergence, self.ctx.task.horizon)
            self.reward_step(loss)
        return {"reward_loss": loss.item(), "disc_loss": disc_loss}
