"""Behavioural cloning (Pomerleau 1991; the `imitation` library's loss).

loss = -E[log pi(a|s)] - ent_weight * H(pi(.|s)) + l2_weight * ||theta||^2 over expert (s, a).
Offline: the budget counts gradient updates and the environment is touched only to evaluate.

Deviations from the reference (imitation's bc.py): L2 over weights only and without a 1/2 factor
(l2_weight w is Adam weight decay 2w); a plain (unsquashed) Gaussian whose actions are clipped to the
bounds; the defaults (256x256 ReLU, lr 1e-3, batch 256) are imitation-like.

What the PIRO authors' BC ran (PolynomialTime/PIRO 689bf3f, baselines/BC/bc_imitation_trainer.py:253-264, read
again): `imitation.algorithms.bc.BC` given only batch_size, lr, ent_weight (default 1e-3) and l2_weight (default 0)
from its config, and no policy, so imitation's FeedForward32Policy: SB3's ActorCriticPolicy with [32, 32] tanh
layers, a state-independent log-std starting at 0 and SB3's orthogonal initialisation. The config's
hidden_sizes [64, 64], activation relu and weight_decay 1e-3 (baselines/BC/configs/bc_*.yml) are never read.
tables/table1.yaml gives BC that: [32, 32] tanh, init_log_std 0, orthogonal_init, lr 1e-4, batch 100, no L2;
50000 epochs over the 1 demo at batch 100 are its 500k updates. The reference evaluates 20 episodes; irlbench's
evaluator its own (run.eval_episodes).

On a Discrete task the policy is categorical (irlbench.sac.discrete.CategoricalPolicy: the same widths and
activation, logits over the actions) and the loss the same with its exact log pi(a|s) and entropy: imitation's
BC on a Discrete space (SB3's categorical distribution); orthogonal_init gives its logits layer gain 0.01 as SB3
gives its action net.

Reference budget: the PIRO authors' BC ran 50000 epochs over its 1 demo at batch 100, 500k updates
(tables/table1.yaml's BC budget); bc.yaml's own budgets are 10k updates (Hopper 50k).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import torch

from irlbench.common.seeding import torch_generator
from irlbench.core.algorithm import Algorithm, Context, IterationInfo
from irlbench.sac.discrete import CategoricalPolicy
from irlbench.sac.networks import GaussianPolicy


@dataclass(frozen=True)
class BCConfig:
    hidden_sizes: tuple[int, ...] = (256, 256)  # policy MLP widths
    activation: str = "relu"
    lr: float = 1e-3                # Adam learning rate
    batch_size: int = 256           # expert transitions per gradient step
    ent_weight: float = 1e-3        # entropy bonus weight
    l2_weight: float = 0.0          # L2 penalty on the weights
    updates_per_iteration: int = 500  # gradient steps between trainer callbacks
    init_log_std: float = -0.5      # initial state-independent log-std
    orthogonal_init: bool = False   # SB3 ActorCriticPolicy's init (imitation's default BC policy): see sb3_init


def sb3_init(policy: GaussianPolicy | CategoricalPolicy) -> None:
    """SB3's ActorCriticPolicy initialisation (ortho_init): orthogonal weights with gain sqrt(2) in the hidden
    layers and 0.01 on the action head (the Gaussian's mean, the categorical's logits), zero biases."""
    if isinstance(policy, CategoricalPolicy):
        *hidden, head = [m for m in policy.logits if isinstance(m, torch.nn.Linear)]
    else:
        hidden, head = [m for m in policy.trunk if isinstance(m, torch.nn.Linear)], policy.mean_head
    for layer in hidden:
        torch.nn.init.orthogonal_(layer.weight, gain=2 ** 0.5)
        torch.nn.init.zeros_(layer.bias)
    torch.nn.init.orthogonal_(head.weight, gain=0.01)
    torch.nn.init.zeros_(head.bias)


def cloning_policy(ctx: Context, hidden_sizes: tuple[int, ...], activation: str,
                   init_log_std: float) -> GaussianPolicy | CategoricalPolicy:
    """The policy BC and DAgger fit: categorical on a Discrete task, else an unsquashed Gaussian with a
    state-independent log-std whose actions are clipped to the bounds."""
    if ctx.n_actions:
        return CategoricalPolicy(ctx.obs_dim, ctx.n_actions, hidden_sizes, activation)
    return GaussianPolicy(ctx.obs_dim, ctx.act_dim, hidden_sizes, activation, squash=False, state_dependent_std=False,
                          action_low=ctx.action_low, action_high=ctx.action_high, init_log_std=init_log_std)


@torch.inference_mode()
def policy_action(policy: GaussianPolicy | CategoricalPolicy, obs: np.ndarray, deterministic: bool) -> np.ndarray:
    """A policy's action for one observation or a batch: a Discrete task's index (a 0-d array for one), else the
    Gaussian's (mean when deterministic)."""
    if isinstance(policy, CategoricalPolicy):
        index = policy.choose(torch.as_tensor(np.atleast_2d(obs), dtype=torch.float32), deterministic)
        return index.numpy() if np.ndim(obs) > 1 else index.numpy()[0]
    a, _ = policy(torch.as_tensor(obs, dtype=torch.float32), deterministic=deterministic, with_log_prob=False)
    return a.numpy()


def bc_loss(policy: GaussianPolicy | CategoricalPolicy, obs: torch.Tensor, act: torch.Tensor, ent_weight: float,
            l2_weight: float) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
    nll = -policy.log_prob(obs, act).mean()
    entropy = policy.entropy_estimate(obs).mean()
    l2 = sum(((p ** 2).sum() for n, p in policy.named_parameters() if n.endswith("weight")), torch.zeros(()))
    loss = nll - ent_weight * entropy + l2_weight * l2
    return loss, {"nll": nll.detach(), "entropy": entropy.detach(), "l2": l2.detach()}


class BC(Algorithm):
    name = "bc"
    batch_act = True  # the policy network acts on a batch of observations
    Config = BCConfig
    offline = True
    supports_discrete = True  # a categorical policy on a Discrete task
    checkpointed: ClassVar[tuple[str, ...]] = ("policy", "opt", "generator", "updates")

    def __init__(self, cfg: BCConfig, ctx: Context):
        super().__init__(cfg, ctx)
        self.policy = cloning_policy(ctx, cfg.hidden_sizes, cfg.activation, cfg.init_log_std)
        if cfg.orthogonal_init:
            sb3_init(self.policy)
        self.opt = torch.optim.Adam(self.policy.parameters(), lr=cfg.lr)
        expert = ctx.expert_tensors()
        self.obs, self.actions = expert["obs"], expert["act"]
        self.generator = torch_generator(ctx.seed, "bc_batches")
        self.updates = 0

    def train_iteration(self, max_steps: int) -> IterationInfo:
        n = min(self.cfg.updates_per_iteration, max_steps)
        totals: dict[str, torch.Tensor] = {}
        for _ in range(n):
            idx = torch.randint(0, len(self.obs), (self.cfg.batch_size,), generator=self.generator)
            loss, parts = bc_loss(self.policy, self.obs[idx], self.actions[idx], self.cfg.ent_weight, self.cfg.l2_weight)
            self.opt.zero_grad(set_to_none=True)
            loss.backward()
            self.opt.step()
            for k, v in {"loss": loss.detach(), **parts}.items():
                totals[k] = totals.get(k, 0) + v
        self.updates += n
        return IterationInfo(steps=n, updates=n, metrics={k: float(v) / n for k, v in totals.items()})

    def act(self, obs: np.ndarray, deterministic: bool) -> np.ndarray:
        return policy_action(self.policy, obs, deterministic)
