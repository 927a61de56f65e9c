"""SAC on a fixed reward: the task's true reward (the RL reference), or a learned reward frozen from a
finished run (`reward_from`), which is what `irlbench transfer` trains in a task with altered dynamics."""

from __future__ import annotations

from dataclasses import dataclass

import torch

from irlbench.common.errors import UserError
from irlbench.core.algorithm import Context
from irlbench.core.online import OnlineSAC


@dataclass(frozen=True)
class SACRLConfig:
    reward_from: str = ""              # a finished run folder whose learned reward is used, frozen ("": true reward)
    reward_from_best: bool = False     # that run's reward at its best evaluation (best.pt), not its final one


class SACRL(OnlineSAC):
    name = "sac"
    Config = SACRLConfig
    needs_demos = False                # demos, where the task has them, only set the normalisation
    supports_discrete = True           # the backend's discrete SAC on a Discrete action space

    def __init__(self, cfg: SACRLConfig, ctx: Context):
        super().__init__(cfg, ctx)
        self.learned = None
        if cfg.reward_from:
            if ctx.load_reward is None:
                raise UserError("reward_from: this Context has no way to load a run's reward; build with "
                                "irlbench.run.build.build_algorithm(cfg)")
            self.learned = ctx.load_reward(cfg.reward_from, ctx.obs_dim, ctx.act_dim, cfg.reward_from_best)

    def reward_fn(self):
        return self.policy_reward if self.learned is not None else None

    def policy_reward(self, batch: dict) -> torch.Tensor:
        """The frozen learned reward (only used when one was loaded), a terminating row's as its source reads it."""
        assert self.learned is not None
        return self.learned.batch_reward(batch)

    def reward(self, obs: torch.Tensor, act: torch.Tensor, next_obs: torch.Tensor) -> torch.Tensor:
        if self.learned is None:
            return super().reward(obs, act, next_obs)
        return self.learned.reward(obs, act, next_obs)
