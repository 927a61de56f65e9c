"""DAgger (Ross, Gordon, Bagnell 2011; the `imitation` library's loop).

Round i: beta_i from the schedule (linear: clip((K - i) / K, 0, 1); exponential: p^i); roll out,
executing the expert's action with probability beta_i and the learner's otherwise, per step;
label every visited state with the expert's deterministic action; aggregate with all earlier data
(starting from the demos); then `bc_updates` steps of BC's loss on the aggregate. The expert is
the task's committed expert policy (envs/experts/<task>/policy.pt).

Deviations from the reference (imitation's dagger.py): the aggregate starts with the demos; no rule
of at least 3 episodes per round; the learner is irlbench's BC.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import torch

from irlbench.algorithms.bc import bc_loss, cloning_policy, policy_action
from irlbench.common.errors import UserError
from irlbench.common.seeding import numpy_generator, torch_generator
from irlbench.core.algorithm import Algorithm, Context, IterationInfo
from irlbench.data.policy_file import load_policy
from irlbench.envs import env_state, restore_env_state


@dataclass(frozen=True)
class DAggerConfig:
    hidden_sizes: tuple[int, ...] = (256, 256)
    activation: str = "relu"
    lr: float = 1e-3
    batch_size: int = 64
    ent_weight: float = 1e-3
    l2_weight: float = 0.0
    beta_schedule: str = "linear"      # linear | exponential
    beta_rounds: int = 15              # linear: K
    beta_decay: float = 0.7            # exponential: p
    round_steps: int = 500             # env steps per round (imitation: >= 500 and >= 3 episodes)
    bc_updates: int = 500              # BC steps on the aggregate after each round
    init_log_std: float = -0.5

    def __post_init__(self):
        if self.beta_schedule not in ("linear", "exponential"):
            raise UserError(f"dagger.beta_schedule must be linear or exponential, got {self.beta_schedule!r}")


def beta(cfg: DAggerConfig, round_index: int) -> float:
    if cfg.beta_schedule == "linear":
        return float(np.clip((cfg.beta_rounds - round_index) / cfg.beta_rounds, 0.0, 1.0))
    return float(cfg.beta_decay ** round_index)


class DAgger(Algorithm):
    name = "dagger"
    supports_discrete = True  # BC's categorical policy and likelihood, the categorical expert's argmax as labels
    batch_act = True  # the policy network acts on a batch of observations
    Config = DAggerConfig
    checkpointed: ClassVar[tuple[str, ...]] = ("policy", "opt", "obs", "labels", "gen", "rounds", "rng", "env_obs")

    def __init__(self, cfg: DAggerConfig, ctx: Context):
        super().__init__(cfg, ctx)
        if ctx.task.expert.algo == "tracks":
            raise UserError(f"dagger queries an expert policy for labels; {ctx.task.name}'s demos are recorded tracks "
                            "(expert.algo tracks), with no policy to query: a task with a trained or exact expert")
        self.expert = load_policy(ctx.task.expert_dir)
        self.policy = cloning_policy(ctx, cfg.hidden_sizes, cfg.activation, cfg.init_log_std)
        self.opt = torch.optim.Adam(self.policy.parameters(), lr=cfg.lr)
        t = ctx.expert_demos.transitions()
        self.obs = [torch.as_tensor(t["obs"])]
        self.labels = [torch.as_tensor(t["act"])]
        self.gen = torch_generator(ctx.seed, "bc_batches")
        self.rng = numpy_generator(ctx.seed, "dagger_mixing")
        self.rounds = 0
        self.env_obs, _ = ctx.env.reset(seed=ctx.seed)

    def _expert_action(self, obs: np.ndarray) -> np.ndarray:
        return policy_action(self.expert, obs, deterministic=True)

    def _collect(self, n: int) -> None:
        b = beta(self.cfg, self.rounds)
        obs_l, lab_l = [], []
        for _ in range(n):
            expert_a = self._expert_action(self.env_obs)
            a = expert_a if self.rng.random() < b else self.act(self.env_obs, deterministic=False)
            obs_l.append(self.env_obs)
            lab_l.append(expert_a)
            self.env_obs, _, terminated, truncated, _ = self.ctx.env.step(a)
            if terminated or truncated:
                self.env_obs, _ = self.ctx.env.reset()
        self.obs.append(torch.as_tensor(np.asarray(obs_l), dtype=torch.float32))
        self.labels.append(torch.as_tensor(np.asarray(lab_l).reshape(n, -1), dtype=torch.float32))  # indices: 1 column

    def train_iteration(self, max_steps: int) -> IterationInfo:
        n = min(self.cfg.round_steps, max_steps)
        self._collect(n)
        obs, labels = torch.cat(self.obs), torch.cat(self.labels)
        for _ in range(self.cfg.bc_updates):
            idx = torch.randint(0, len(obs), (self.cfg.batch_size,), generator=self.gen)
            loss, _ = bc_loss(self.policy, obs[idx], labels[idx], self.cfg.ent_weight, self.cfg.l2_weight)
            self.opt.zero_grad(set_to_none=True)
            loss.backward()
            self.opt.step()
        metrics = {"bc_loss": loss.item(), "beta": beta(self.cfg, self.rounds), "dataset": float(len(obs))}
        self.rounds += 1
        return IterationInfo(steps=n, env_steps=n, updates=self.cfg.bc_updates, metrics=metrics)

    def act(self, obs: np.ndarray, deterministic: bool) -> np.ndarray:
        return policy_action(self.policy, obs, deterministic)

    def state_dict(self) -> dict:
        """The checkpointed attributes and the env mid-episode (DAgger steps the training env itself)."""
        return {**super().state_dict(), "env": env_state(self.ctx.env)}

    def load_state_dict(self, state: dict) -> None:

        super().load_state_dict(state)
        restore_env_state(self.ctx.env, state["env"])
