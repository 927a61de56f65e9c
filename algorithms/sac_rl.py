"""SAC on a fixed reward: the task's true reward (the RL reference), or a learned reward frozen from a
finished run (`reward_from`), which is what `irlbench transfer` trains in a task with altered dynamics."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from irlbench.algorithm import Algorithm, Context, IterationInfo
from irlbench.sac import online_agent


@dataclass(frozen=True)
class SACRLConfig:
    reward_from: str = ""              # a finished run folder whose learned reward is used, frozen ("": true reward)
    reward_from_best: bool = False     # that run's reward at its best evaluation (best.pt), not its final one
    chunk: int = 1000                  # env steps per trainer callback


class SACRL(Algorithm):
    name = "sac"
    Config = SACRLConfig
    needs_demos = False                # demos, where the task has them, only set the normalisation

    def __init__(self, cfg: SACRLConfig, ctx: Context):
        super().__init__(cfg, ctx)
        self.sac, self.stepper = online_agent(ctx)
        self.learned = None
        if cfg.reward_from:
            from irlbench.transfer import load_learned_reward

            self.learned = load_learned_reward(cfg.reward_from, ctx.obs_dim, ctx.act_dim, cfg.reward_from_best)

    def _relabel(self, batch: dict) -> torch.Tensor:
        assert self.learned is not None  # only passed as reward_fn when a learned reward was loaded
        return self.learned.reward(batch["obs"], batch["act"], batch["next_obs"])

    def train_iteration(self, max_steps: int) -> IterationInfo:
        n = min(self.cfg.chunk, max_steps)
        metrics = self.stepper.step(n, reward_fn=self._relabel if self.learned is not None else None)
        return IterationInfo(steps=n, env_steps=n, updates=self.stepper.last_updates, metrics=metrics)

    def act(self, obs: np.ndarray, deterministic: bool) -> np.ndarray:
        return self.sac.act(obs, deterministic)

    def reward(self, obs: torch.Tensor, act: torch.Tensor, next_obs: torch.Tensor) -> torch.Tensor:
        if self.learned is None:
            return super().reward(obs, act, next_obs)
        return self.learned.reward(obs, act, next_obs)

    def state_dict(self) -> dict:
        return {"sac": self.sac.state_dict_full(), "stepper": self.stepper.state_dict()}

    def load_state_dict(self, state: dict) -> None:
        self.sac.load_state_dict_full(state["sac"])
        self.stepper.load_state_dict(state["stepper"])
