"""The one adversarial imitation core: GAIL, AIRL and DAC are small subclasses.

Online loop on the shared SAC backend: every env step one SAC update whose batch rewards come
from the current discriminator; every `disc_every` SAC updates, `disc_steps` discriminator updates
(binary cross-entropy, expert = 1, agent = 0) on expert transitions against agent transitions
from the replay buffer (all of it, or the most recent `agent_window`). Options shared by all
three: a gradient penalty on interpolates (DAC) and absorbing states (DAC's fix for the
termination bias of adversarial rewards; GAIL and AIRL can switch it on too).

Deviation from the papers, on purpose: the policy optimiser is irlbench's SAC for every method
(GAIL and AIRL used TRPO/PPO, DAC used TD3), so methods differ only in their own losses.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Literal

import numpy as np
import torch
from torch.nn import functional as F

from irlbench.common.seeding import torch_generator
from irlbench.core.algorithm import Context
from irlbench.core.online import OnlineSAC
from irlbench.envs.absorbing import AbsorbingIndicator, absorbing_state, absorbing_transitions, with_indicator
from irlbench.sac.networks import RunningNorm, mlp


@dataclass(frozen=True)
class AdversarialConfig:
    reward_type: Literal["gail", "log_d", "logit"] = "gail"  # gail: -log(1 - D) >= 0; log_d: log D <= 0; logit: log D - log(1 - D)
    disc_hidden_sizes: tuple[int, ...] = (256, 256)
    disc_activation: str = "tanh"
    disc_lr: float = 3e-4
    disc_batch_size: int = 256         # expert and agent samples each
    disc_every: int = 1000             # SAC updates between discriminator rounds (1: every step, DAC)
    disc_steps: int = 8                # discriminator updates per round
    agent_window: int = 10000          # agent samples: the most recent N transitions (0: the whole buffer)
    disc_input_norm: bool = False      # imitation's RunningNorm on D's inputs, updated on each discriminator batch
    grad_penalty: float = 0.0          # weight of (||grad D(x_hat)|| - 1)^2 on expert/agent interpolates
    absorbing: bool = False            # absorbing states for true terminations
    lfo: bool = False                  # learning from observation: D(s, s') on demos without actions


def reward_from_logits(logits: torch.Tensor, reward_type: str) -> torch.Tensor:
    if reward_type == "gail":
        return F.softplus(logits)          # -log(1 - sigmoid(l))
    if reward_type == "log_d":
        return -F.softplus(-logits)        # log sigmoid(l)
    return logits


def discriminator_loss(expert_logits: torch.Tensor, agent_logits: torch.Tensor) -> torch.Tensor:
    """BCE with expert labelled 1 and agent 0 (mean over both sides)."""
    logits = torch.cat([expert_logits, agent_logits])
    labels = torch.cat([torch.ones_like(expert_logits), torch.zeros_like(agent_logits)])
    return F.binary_cross_entropy_with_logits(logits, labels)


def gradient_penalty(disc, expert_x: torch.Tensor, agent_x: torch.Tensor, generator: torch.Generator,
                     target: float = 1.0) -> torch.Tensor:
    """E[(||grad_x D(x_hat)||_2 - target)^2], x_hat = a expert + (1 - a) agent, a ~ U(0, 1) per row
    (WGAN-GP and DAC: target 1; the moment-matching family: 0.4)."""
    alpha = torch.rand(len(expert_x), 1, generator=generator)
    x_hat = (alpha * expert_x + (1 - alpha) * agent_x).requires_grad_(True)
    grad, = torch.autograd.grad(disc(x_hat).sum(), x_hat, create_graph=True)
    return ((grad.norm(dim=1) - target) ** 2).mean()


class AdversarialImitation(OnlineSAC):
    Config = AdversarialConfig
    uses_raw_actions = False  # AIRL: expert batches carry the actions' tanh preimages where the demos hold them
    has_policy_reward = True
    # last_disc: the last discriminator update's metrics, logged every iteration until the next update
    checkpointed: ClassVar[tuple[str, ...]] = ("disc_opt", "gen", "sac_updates", "last_disc")  # and the discriminator's networks, disc_module_names

    def __init__(self, cfg: AdversarialConfig, ctx: Context):
        self.obs_dim = ctx.obs_dim + (1 if cfg.absorbing else 0)
        env = AbsorbingIndicator(ctx.env) if cfg.absorbing else ctx.env
        super().__init__(cfg, ctx, self.obs_dim, env, absorbing=cfg.absorbing)
        expert = ctx.expert_demos.transitions()
        raw = ctx.expert_demos.raw_actions() if self.uses_raw_actions else None
        if raw is not None:
            expert["raw_act"] = raw
        expert = absorbing_transitions(expert) if cfg.absorbing else {
            "obs": expert["obs"], "next_obs": expert["next_obs"], "terminated": expert["terminated"].astype(np.float32),
            **{k: expert[k] for k in ("act", "raw_act") if k in expert}}
        self.expert = {k: torch.as_tensor(v, dtype=torch.float32) for k, v in expert.items()}
        self.disc_norm: RunningNorm | None = None  # build_discriminator's input normalisation, if it makes one
        self.build_discriminator()
        # fused: one kernel for all the discriminator's tensors (a resumed run keeps the kind its checkpoint saved)
        self.disc_opt = torch.optim.Adam(self.disc_parameters(), lr=cfg.disc_lr, fused=True)
        self.gen = torch_generator(ctx.seed, "discriminator")
        self.sac_updates = 0
        self.last_disc: dict[str, float] = {}

    # -- the discriminator: subclasses may replace these four ---------------------------------
    disc_module_names: tuple[str, ...] = ("disc",)  # its networks (checkpointed)

    def build_discriminator(self) -> None:
        second = self.obs_dim if self.cfg.lfo else self.action_width
        width = self.obs_dim + second
        self.disc = mlp([width, *self.cfg.disc_hidden_sizes, 1], self.cfg.disc_activation)
        self.disc_norm = RunningNorm(width) if self.cfg.disc_input_norm else None
        if self.disc_norm is not None:  # imitation's BasicRewardNet(normalize_input_layer=RunningNorm)
            self.disc = torch.nn.Sequential(self.disc_norm, *self.disc)

    def update_input_stats(self, exp: dict, ag: dict) -> None:
        """The running input normalisation learns from the discriminator's training batches only (as imitation's,
        which updates in training mode): the rewards SAC reads between rounds use fixed statistics."""
        if self.disc_norm is not None:
            self.disc_norm.update_stats(torch.cat([self.disc_input(exp), self.disc_input(ag)]))

    def disc_parameters(self):
        return self.disc.parameters()

    def disc_input(self, b: dict) -> torch.Tensor:
        """(s, a) (a one-hot on a Discrete task), or (s, s') when learning from observation."""
        return torch.cat([b["obs"], b["next_obs"] if self.cfg.lfo else self.action_features(b["act"])], -1)

    def logits(self, b: dict) -> torch.Tensor:
        return self.disc(self.disc_input(b)).squeeze(-1)

    def policy_reward(self, b: dict) -> torch.Tensor:
        """What SAC maximises, recomputed from the current discriminator for every batch."""
        return reward_from_logits(self.logits(b), self.cfg.reward_type)

    # -- updates -------------------------------------------------------------------------------
    def agent_batch(self, n: int) -> dict:
        buf = self.sac.buffer
        if self.cfg.agent_window and buf.size > self.cfg.agent_window:
            offsets = torch.randint(0, self.cfg.agent_window, (n,), generator=self.gen)
            idx = (buf.pos - 1 - offsets) % buf.capacity
            return {k: getattr(buf, k)[idx] for k in ("obs", "act", "next_obs", "terminated")}
        return buf.sample(n, self.gen)

    def expert_batch(self, n: int) -> dict:
        idx = torch.randint(0, len(self.expert["obs"]), (n,), generator=self.gen)
        return {k: v[idx] for k, v in self.expert.items()}

    def pair_logits(self, exp: dict, ag: dict) -> tuple[torch.Tensor, torch.Tensor]:
        """Expert and agent logits, from one discriminator pass over both batches where they hold the same fields
        (AIRL's expert rows may carry raw actions the agent's lack: then one pass each)."""
        if exp.keys() != ag.keys():
            return self.logits(exp), self.logits(ag)
        n = len(exp["obs"])
        both = self.logits({k: torch.cat([exp[k], ag[k]]) for k in exp})
        return both[:n], both[n:]

    def disc_update(self) -> dict[str, float]:
        b = self.cfg.disc_batch_size
        exp, ag = self.expert_batch(b), self.agent_batch(b)
        self.update_input_stats(exp, ag)
        e_logits, a_logits = self.pair_logits(exp, ag)
        loss = discriminator_loss(e_logits, a_logits)
        gp = torch.zeros(())
        if self.cfg.grad_penalty > 0:
            gp = gradient_penalty(self.disc, self.disc_input(exp), self.disc_input(ag), self.gen)
        total = loss + self.cfg.grad_penalty * gp
        self.disc_opt.zero_grad(set_to_none=True)
        total.backward()
        self.disc_opt.step()
        with torch.no_grad():
            acc = 0.5 * ((e_logits > 0).float().mean() + (a_logits < 0).float().mean())
        return {"disc_loss": loss.item(), "grad_penalty": gp.item(), "disc_accuracy": acc.item()}

    def update(self) -> dict:
        """`disc_steps` discriminator updates every `disc_every` SAC updates, then SAC's step on the policy reward."""
        if self.sac_updates % self.cfg.disc_every == 0:
            for _ in range(self.cfg.disc_steps):
                self.last_disc = self.disc_update()
        self.sac_updates += 1
        return self.sac.train_step(self.policy_reward)

    def iteration_metrics(self) -> dict[str, float]:
        return self.last_disc

    # -- what users and the evaluator see ---------------------------------------------------------
    def agent_obs(self, obs: np.ndarray) -> np.ndarray:
        return with_indicator(obs) if self.cfg.absorbing else obs

    def reward(self, obs: torch.Tensor, act: torch.Tensor, next_obs: torch.Tensor) -> torch.Tensor:
        b = {"obs": torch.as_tensor(self.agent_obs(obs.numpy())), "act": act,
             "next_obs": torch.as_tensor(self.agent_obs(next_obs.numpy())), "terminated": torch.zeros(len(obs))}
        with torch.no_grad():
            return self.user_reward(b)

    def user_reward(self, b: dict) -> torch.Tensor:
        return self.policy_reward(b)

    def termination_reward(self, obs: torch.Tensor, act: torch.Tensor) -> tuple[torch.Tensor, float] | None:
        """With absorbing states, what ending an episode is worth to the learned reward: r(s, a, s_abs) for each
        terminating (obs, act) and r(s_abs, 0, s_abs), received at s_abs every step after; without them, None
        (termination is worth 0 after, as the SAC's done mask treats it)."""
        if not self.cfg.absorbing:
            return None
        s_abs = torch.as_tensor(absorbing_state(self.obs_dim))
        into = {"obs": torch.as_tensor(self.agent_obs(obs.numpy())), "act": act,
                "next_obs": s_abs.expand(len(obs), -1), "terminated": torch.zeros(len(obs))}
        loop = {"obs": s_abs[None], "act": torch.zeros_like(act[:1]), "next_obs": s_abs[None],
                "terminated": torch.zeros(1)}
        with torch.no_grad():
            return self.user_reward(into), float(self.user_reward(loop).reshape(-1)[0])

    @classmethod
    def checkpointed_attributes(cls) -> list[str]:
        return [*super().checkpointed_attributes(), *cls.disc_module_names]
