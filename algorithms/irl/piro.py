"""PIRO: Proximal Inverse Reward Optimization (Chen, Zou, et al., NeurIPS 2025).

Per outer iteration, after the shared policy phase (k SAC steps on r_old):
    r_old  = the reward at the start of the iteration (its values on the iteration's pairs)
    for n reward steps:  loss = L_ML(theta) + mu * D(theta),
                         D = || r_theta(x) - r_old(x) ||_2 over x in expert pairs U agent pairs
    then the adaptive penalty, as an adaptive trust region:
        D > target * x  ->  mu *= y ;   D < target / x  ->  mu /= y ;   mu clipped to [mu_min, mu_max]
`variant: as_released` reproduces the released code (PolynomialTime/PIRO trainPIRO.py): r_old is
copied right before each single step, so D == 0, the penalty adds neither value nor gradient,
D is taken on agent pairs only, and mu decays to mu_min.

Reference budget: the released configs (configs/samples/agents/*.yml: n_itrs x 5 SAC epochs x T 1000) run
1M env steps on Hopper and Humanoid and 2M on Walker2d, HalfCheetah and Ant. irlbench: the task's budget (1M on
MuJoCo), half the released one on those three.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Literal

import torch

from irlbench.algorithms.irl.core import Trajectories
from irlbench.algorithms.irl.ml_irl import MLIRL, MLIRLConfig


@dataclass(frozen=True)
class PIROConfig(MLIRLConfig):
    variant: Literal["as_intended", "as_released"] = "as_intended"  # as_released: penalty identically zero
    agent_trajs: int = 1               # PIRO configs collect 1 agent trajectory per iteration
    reward_steps: int = 5              # n > 1 reward steps so the proximal term acts (as released: 1)
    mu_init: float = 0.01              # initial penalty weight (adaptive_constraint_weight)
    target_distance: float = 0.5       # epsilon (target_reward_l2_norm)
    scale_threshold: float = 1.5       # x (l2_coef_scale_up)
    scale_factor: float = 1.5          # y (l2_coef_scale_down)
    mu_min: float = 1e-3
    mu_max: float = 10.0


def adapt_mu(mu: float, distance: float, target: float, x: float, y: float, lo: float, hi: float) -> float:
    if distance > target * x:
        mu *= y
    elif distance < target / x:
        mu /= y
    return min(max(mu, lo), hi)


def proximal_distance(r_new: torch.Tensor, r_old: torch.Tensor) -> torch.Tensor:
    """|| r_new - r_old ||_2 over the pairs (the L2 norm, not a mean, as in the reference)."""
    return torch.linalg.vector_norm(r_new - r_old)


class PIRO(MLIRL):
    name = "piro"
    Config = PIROConfig
    checkpointed: ClassVar[tuple[str, ...]] = ("mu",)

    def __init__(self, cfg: PIROConfig, ctx):
        super().__init__(cfg, ctx)
        self.mu = cfg.mu_init

    def update_reward(self, agent: Trajectories, expert: Trajectories) -> dict[str, float]:
        cfg = self.cfg
        ag, ex = self.agent_pairs(agent), self.expert_flat
        if cfg.variant == "as_released":
            steps = []
            for _ in range(cfg.reward_steps):
                with torch.no_grad():
                    r_old = self.reward_net(ag["obs"], ag["act"])  # copied right before the step
                distance = proximal_distance(self.reward_net(ag["obs"], ag["act"]), r_old)
                self.mu = adapt_mu(self.mu, distance.item(), cfg.target_distance, cfg.scale_threshold,
                                   cfg.scale_factor, cfg.mu_min, cfg.mu_max)
                loss = self.likelihood_loss(ag, ex) + self.mu * distance
                self.reward_step(loss)
                steps.append(distance.item())
            return {"reward_loss": loss.item(), "mu": self.mu, "distance": steps[-1]}
        obs = torch.cat([ex["obs"], ag["obs"]])
        act = torch.cat([ex["act"], ag["act"]])
        with torch.no_grad():
            r_old = self.reward_net(obs, act)  # the reward the policy phase just optimised
        for _ in range(cfg.reward_steps):
            distance = proximal_distance(self.reward_net(obs, act), r_old)
            loss = self.likelihood_loss(ag, ex) + self.mu * distance
            self.reward_step(loss)
        with torch.no_grad():
            final = float(proximal_distance(self.reward_net(obs, act), r_old))
        self.mu = adapt_mu(self.mu, final, cfg.target_distance, cfg.scale_threshold, cfg.scale_factor,
                           cfg.mu_min, cfg.mu_max)
        return {"reward_loss": loss.item(), "mu": self.mu, "distance": final}
