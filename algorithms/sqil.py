"""SQIL: soft Q imitation learning (Reddy, Dragan, Levine, ICLR 2020), on the shared SAC backend.

No learned reward: the demos enter the replay with the constant reward r = +1, the agent's own transitions
with r = 0, and every SAC minibatch is balanced, half demos, half agent samples (the paper's lambda_samp = 1:
both squared soft Bellman errors weigh the same). The paper's continuous-control form runs an off-policy
actor-critic; here that is irlbench's SAC with the task's settings (entropy weight, targets, schedule).
Terminations keep their done flags (the paper's soft Bellman target has no absorbing-state treatment).

Reference budget: not part of PIRO's Table 1 and not read from a reference script; irlbench: the task's budget.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import torch

from irlbench.common.errors import UserError
from irlbench.common.seeding import torch_generator
from irlbench.core.algorithm import Context
from irlbench.core.online import OnlineSAC


@dataclass(frozen=True)
class SQILConfig:
    expert_fraction: float = 0.5       # share of each SAC minibatch drawn from the demos (paper: balanced, 0.5)
    expert_reward: float = 1.0         # r for demo transitions (the agent's: 0)

    def __post_init__(self):
        if not 0 < self.expert_fraction < 1:
            raise UserError(f"sqil.expert_fraction must lie in (0, 1), got {self.expert_fraction}")


class SQIL(OnlineSAC):
    name = "sqil"
    supports_discrete = True  # its paper's own setting (soft Q-learning on Atari): here the discrete SAC's soft Q
    Config = SQILConfig
    checkpointed: ClassVar[tuple[str, ...]] = ("gen",)

    def __init__(self, cfg: SQILConfig, ctx: Context):
        super().__init__(cfg, ctx)
        demos = ctx.expert_tensors()
        self.expert = {k: demos[k] for k in ("obs", "act", "next_obs", "terminated")}
        self.gen = torch_generator(ctx.seed, "sqil_demos")

    def update(self) -> dict:
        """One SAC step on a balanced minibatch: demos at r = expert_reward, agent samples at r = 0."""
        sac, B = self.sac, self.sac.cfg.batch_size
        n_exp = int(round(B * self.cfg.expert_fraction))
        agent = sac.buffer.sample(B - n_exp, sac.generator)
        idx = torch.randint(0, len(self.expert["obs"]), (n_exp,), generator=self.gen)
        batch = {k: torch.cat([agent[k], self.expert[k][idx]]) for k in ("obs", "act", "next_obs", "terminated")}
        batch["env_reward"] = torch.cat([torch.zeros(B - n_exp), torch.full((n_exp,), self.cfg.expert_reward)])
        return sac.update(batch)
