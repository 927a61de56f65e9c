"""Shared infrastructure of the sample-based IRL family (f-IRL -> ML-IRL -> rank-game -> PIRO).

All four alternate, per outer iteration,
  1. a policy phase: `policy_steps` env steps of the shared SAC backend, one update per step,
     on a persistent replay buffer whose rewards are relabelled with the *current* learned reward;
  2. agent-sample collection: `agent_trajs` fresh stochastic episodes of the current policy;
  3. a reward phase: the method's own loss on agent vs expert samples (`update_reward`).
Subclasses implement only step 3. Reference-code quirks are options (defaults are correct):
  - `collect_ignore_done` (reference: true): keep stepping after a termination up to the horizon;
  - `agent_pair_offbyone` (reference: true in ML-IRL/PIRO): agent pairs (s_{t+1}, a_t);
  - `reward_first_linear` (reference: true): no activation after the reward net's first layer.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Literal

import numpy as np
import torch
from torch import nn

from irlbench.common.seeding import rollout_seed
from irlbench.common.timing import PhaseTimes
from irlbench.core.algorithm import Context, IterationInfo
from irlbench.core.online import OnlineSAC
from irlbench.envs.fixed_horizon import FixedHorizon
from irlbench.sac.agent import SAC
from irlbench.sac.discrete import action_dim, one_hot_actions
from irlbench.sac.networks import mlp


@dataclass(frozen=True)
class IRLConfig:
    """Fields shared by the family; each method's Config extends this."""

    reward_input: Literal["s", "sa"] = "sa"  # "sa": r(s, a); "s": state-only r(s) (learning from observation)
    reward_hidden_sizes: tuple[int, ...] = (64, 64)
    reward_activation: str = "relu"
    reward_first_linear: bool = False  # reference quirk: first layer without activation
    reward_clamp: float = 10.0         # output clamp +-reward_clamp (reference: 10); 0 disables
    reward_lr: float = 1e-4
    reward_weight_decay: float = 1e-3
    reward_beta1: float = 0.9          # Adam beta1 (reference YAML calls it `momentum`)
    policy_steps: int = 5000           # SAC env steps per outer iteration (reference: 5 x T)
    agent_trajs: int = 10              # fresh agent episodes collected per iteration for the reward step
    collect_ignore_done: bool = False  # reference: keep stepping to T after termination
    fixed_horizon: bool = False        # reward-step samples in fixed-horizon episodes (envs/fixed_horizon.py), SAC on
                                       # the terminating env: f-IRL's and rank-game's references; ML-IRL/PIRO: raw env
    agent_pair_offbyone: bool = False  # reference ML-IRL/PIRO quirk: agent pairs (s_{t+1}, a_t)
    lfo: bool = False                  # learning from observation: demos without actions, state-only reward

    def __post_init__(self):
        if self.lfo and self.reward_input != "s":
            object.__setattr__(self, "reward_input", "s")  # LfO implies r(s): there are no expert actions


class RewardNet(nn.Module):
    """r_theta(s) or r_theta(s, a): an MLP with an output clamp. On a Discrete task (`n_actions`) it reads the
    action one-hot (the stored index's), so act_dim is then the number of actions."""

    def __init__(self, obs_dim: int, act_dim: int, cfg: IRLConfig, n_actions: int | None = None):
        super().__init__()
        self.use_action = cfg.reward_input == "sa"
        self.n_actions = n_actions
        in_dim = obs_dim + (act_dim if self.use_action else 0)
        sizes = [in_dim, *cfg.reward_hidden_sizes]
        if cfg.reward_first_linear:
            layers = [nn.Linear(sizes[0], sizes[1]), *mlp(sizes[1:], cfg.reward_activation, out_activation=True)]
        else:
            layers = list(mlp(sizes, cfg.reward_activation, out_activation=True))
        self.body = nn.Sequential(*layers, nn.Linear(sizes[-1], 1))
        self.clamp = float(cfg.reward_clamp)

    def inputs(self, obs: torch.Tensor, act: torch.Tensor | None) -> torch.Tensor:
        if not self.use_action or act is None:
            return obs
        return torch.cat([obs, act if self.n_actions is None else one_hot_actions(act, self.n_actions)], -1)

    def forward(self, obs: torch.Tensor, act: torch.Tensor | None = None) -> torch.Tensor:
        out = self.body(self.inputs(obs, act)).squeeze(-1)
        return out.clamp(-self.clamp, self.clamp) if self.clamp > 0 else out


@dataclass
class Trajectories:
    """Agent episodes padded to a common length: obs (N, L, d), act (N, L, da), next_obs, mask (N, L)."""

    obs: torch.Tensor
    act: torch.Tensor
    next_obs: torch.Tensor
    mask: torch.Tensor            # 1 for real steps, 0 for padding after an episode ended
    returns: np.ndarray           # true-reward return of each episode (diagnostics)
    simulator_steps: int | None = None  # env steps the collection took (a fixed horizon's absorbing steps
                                        # are masked in but step no simulator); None: the masked-in steps

    def flat(self) -> dict[str, torch.Tensor]:
        keep = self.mask.reshape(-1) > 0
        return {"obs": self.obs.reshape(-1, self.obs.shape[-1])[keep],
                "act": self.act.reshape(-1, self.act.shape[-1])[keep],
                "next_obs": self.next_obs.reshape(-1, self.next_obs.shape[-1])[keep]}

    @property
    def n_steps(self) -> int:
        return int(self.mask.sum())


def collect_trajectories(env, agent: SAC, n: int, horizon: int, ignore_done: bool, seed: int) -> Trajectories:
    """n stochastic episodes; with ignore_done the env keeps stepping to the horizon (reference)."""
    obs_dim, act_dim = env.observation_space.shape[0], action_dim(env.action_space)  # a Discrete task: the index
    O, A, N2 = np.zeros((n, horizon, obs_dim), np.float32), np.zeros((n, horizon, act_dim), np.float32), \
        np.zeros((n, horizon, obs_dim), np.float32)
    M, R = np.zeros((n, horizon), np.float32), np.zeros(n)
    simulator_steps = 0
    for i in range(n):
        obs, _ = env.reset(seed=seed + i)
        for t in range(horizon):
            action = agent.act(obs)
            nxt, r, terminated, truncated, info = env.step(action)
            simulator_steps += not info.get("absorbing", False)
            O[i, t], A[i, t], N2[i, t], M[i, t] = obs, action, nxt, 1.0
            R[i] += r
            obs = nxt
            if truncated or (terminated and not ignore_done):
                # pad with the last state, as the fixed-horizon wrappers of the reference do
                O[i, t + 1:], N2[i, t + 1:], A[i, t + 1:] = nxt, nxt, 0.0
                break
    return Trajectories(torch.from_numpy(O), torch.from_numpy(A), torch.from_numpy(N2), torch.from_numpy(M), R,
                        simulator_steps)


def expert_trajectories(ctx: Context, fixed_horizon: bool = False) -> Trajectories:
    """The expert demos as padded trajectories (same layout as agent samples); with `fixed_horizon` an
    episode that terminated early counts its terminal state on to the horizon, as agent samples do."""
    d = ctx.expert_demos
    # padded to the horizon with the last state (fixed-horizon convention), like agent samples
    L = max(int(d.episode_lengths.max()), ctx.task.horizon)
    n = d.n_episodes
    trans = d.transitions()
    if "act" not in trans:  # observation-only demos: NaN actions, so any use of them shows up as NaN
        trans["act"] = np.full((d.n_transitions, ctx.act_dim), np.nan, np.float32)
    O, A, N2, M = (np.zeros((n, L, ctx.obs_dim), np.float32), np.zeros((n, L, ctx.act_dim), np.float32),
                   np.zeros((n, L, ctx.obs_dim), np.float32), np.zeros((n, L), np.float32))
    start = 0
    for i, length in enumerate(d.episode_lengths):
        sl = slice(start, start + length)
        O[i, :length], A[i, :length], N2[i, :length], M[i, :length] = trans["obs"][sl], trans["act"][sl], trans["next_obs"][sl], 1
        O[i, length:] = N2[i, length:] = trans["next_obs"][start + length - 1]
        if fixed_horizon and d.terminations[start + length - 1]:
            M[i, length:ctx.task.horizon] = 1.0
        start += length
    return Trajectories(torch.from_numpy(O), torch.from_numpy(A), torch.from_numpy(N2), torch.from_numpy(M),
                        d.episode_returns())


class SampleBasedIRL(OnlineSAC):
    """The outer loop of the family. Subclasses implement `update_reward(agent, expert) -> metrics`."""

    has_policy_reward = True
    supports_lfo = True  # lfo=true: a state-only reward r(s)
    checkpointed: ClassVar[tuple[str, ...]] = ("reward_net", "reward_opt", "steps_in_iteration", "outer_iterations")

    def __init__(self, cfg: IRLConfig, ctx: Context, env=None):
        """`env`: the policy's training env in place of the task's (FILTER's expert-state resets)."""
        # The policy's SAC trains on the task's own terminating env even with `fixed_horizon`: the references'
        # SAC (f-IRL's and rank-game's spinning-up copies) stores done at the true termination and resets, so
        # no padded terminal state enters its buffer; only the trajectories handed to the reward step are
        # fixed-horizon ones (the collection env below, and the expert trajectories).
        super().__init__(cfg, ctx, env=ctx.env if env is None else env)
        self.reward_net = RewardNet(ctx.obs_dim, self.action_width, cfg, n_actions=ctx.n_actions)
        self.reward_opt = torch.optim.Adam(self.reward_net.parameters(), lr=cfg.reward_lr,
                                           betas=(cfg.reward_beta1, 0.999), weight_decay=cfg.reward_weight_decay)
        self.expert = expert_trajectories(ctx, fixed_horizon=cfg.fixed_horizon)
        self.expert_flat = self.expert.flat()
        collect_env = ctx.new_env()  # its own env: collection never disturbs the SAC episode
        self.collect_env = FixedHorizon(collect_env, ctx.task.horizon) if cfg.fixed_horizon else collect_env
        self.steps_in_iteration = 0
        self.outer_iterations = 0

    # the reward every SAC minibatch is relabelled with
    def reward(self, obs: torch.Tensor, act: torch.Tensor, next_obs: torch.Tensor) -> torch.Tensor:
        return self.reward_net(obs, act)

    def policy_reward(self, batch: dict) -> torch.Tensor:
        return self.reward(batch["obs"], batch["act"], batch["next_obs"])

    def agent_pairs(self, agent: Trajectories) -> dict[str, torch.Tensor]:
        flat = agent.flat()
        if self.cfg.agent_pair_offbyone:
            flat = {**flat, "obs": flat["next_obs"]}  # reference ML-IRL/PIRO: (s_{t+1}, a_t)
        return flat

    def train_iteration(self, max_steps: int) -> IterationInfo:
        n = min(self.cfg.policy_steps - self.steps_in_iteration, max_steps)
        times = PhaseTimes()
        update = self.update
        with times.phase("policy"):
            metrics = self.stepper.step(n, update=times.timed("policy_updates", update))
        self.steps_in_iteration += n
        env_steps = n
        if self.steps_in_iteration >= self.cfg.policy_steps:
            with times.phase("rollouts"):
                agent = collect_trajectories(self.collect_env, self.sac, self.cfg.agent_trajs, self.ctx.task.horizon,
                                             self.cfg.collect_ignore_done,
                                             seed=rollout_seed(self.ctx.seed, self.outer_iterations))
            with times.phase("reward_step"):
                metrics.update(self.update_reward(agent, self.expert))
            metrics["agent_return"] = float(agent.returns.mean())
            env_steps += agent.n_steps if agent.simulator_steps is None else agent.simulator_steps
            self.steps_in_iteration = 0
            self.outer_iterations += 1
        phases = times.pop()
        phases["time_policy_env_steps_s"] = phases.pop("time_policy_s") - phases.get("time_policy_updates_s", 0.0)
        metrics.update(phases)
        return IterationInfo(steps=n, env_steps=env_steps, updates=self.stepper.last_updates, metrics={k: float(v) for k, v in metrics.items()})

    def update_reward(self, agent: Trajectories, expert: Trajectories) -> dict[str, float]:
        raise NotImplementedError

    def reward_step(self, loss: torch.Tensor) -> None:
        self.reward_opt.zero_grad(set_to_none=True)
        loss.backward()
        self.reward_opt.step()
