"""IQ-Learn: inverse soft-Q learning (Garg et al., NeurIPS 2021), on the shared SAC backend.

No reward network: the critic Q is trained with the inverse soft-Q objective on a batch of
policy samples (replay buffer) and expert samples; the actor takes SAC's usual step.
    V(s)  = Q(s, a ~ pi) - alpha log pi(a|s)            (one sample)
    y     = (1 - done) gamma V_target(s')              (target critic)
    r_hat = Q(s, a) - y                                 (the implicit reward)
    loss  = -E_E[r_hat]                                 (chi^2 / default phi' = 1)
          + value term:  'v0':    (1 - gamma) E_E[V(s)]
                         'value': E_{E u pi}[V(s) - y]
          + 1 / (4 alpha_chi) E_{E u pi}[r_hat^2]       ('regularize', alpha_chi = 0.5)
The recovered reward r(s, a) = Q(s, a) - gamma E V(s') is exposed like any other method's reward (Q(s, a) on
a move that ends the episode: its target has no next value).
Temperature fixed (learn_temp false, as the authors advise).

Deviations from the reference (Div99/IQ-Learn iq.py, run_mujoco.sh): the actor learning rate is
sac.lr (3e-4) by default where the official MuJoCo runs use 3e-5 (tables/table1.yaml sets 3e-5);
uniform-random warm-up for sac.learning_starts steps (reference: none; `sac.random_warmup=false` lets the
policy act); the log-std is clamped to [-20, 2] (reference: tanh-rescaled to [-5, 2]; `log_std_min=-5` clamps
to the reference's range).

Discrete tasks (issue 52): the reference's own discrete form, its `softq` agent (agent/softq.py): no actor, V(s) =
alpha logsumexp(Q(s, .) / alpha), the policy softmax(Q / alpha) at the fixed temperature (irlbench/sac/soft_q.py).
Deviation there: polyak targets at sac.tau where the reference copies its target net every 4 updates, and the
task's SAC learning rate (reference critic_lr 1e-4).

Reference budget: the official MuJoCo runs take learn_steps 5e5 (Div99/IQ-Learn run_mujoco.sh); the PIRO
authors' harness 1e5 (baselines/IQ-Learn/iq_learn/conf/env/hopper.yaml). irlbench: the task's budget (1M on
MuJoCo), 2-10x theirs.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Literal

import torch

from irlbench.common.seeding import torch_generator
from irlbench.core.algorithm import Context
from irlbench.core.online import OnlineSAC


@dataclass(frozen=True)
class SoftQConfig:
    """What IQ-Learn and P2IL share."""

    chi_alpha: float = 0.5             # weight 1 / (4 chi_alpha) of the chi^2 regulariser
    use_target: bool = True            # V(s') of the Bellman target from the target critic (no gradient)


@dataclass(frozen=True)
class IQLearnConfig(SoftQConfig):
    loss: Literal["v0", "value"] = "v0"  # value term: (1 - gamma) E_E[V(s)] or E[V(s) - y]
    regularize: bool = True            # chi^2 on expert and policy samples
    log_std_min: float | None = None   # the actor's log-std floor (None: the backend's -20; the reference's is -5)


def iq_loss(q: torch.Tensor, v: torch.Tensor, y: torch.Tensor, is_expert: torch.Tensor, gamma: float,
            loss: str, regularize: bool, chi_alpha: float) -> tuple[torch.Tensor, dict]:
    """The inverse soft-Q critic objective on a concatenated (policy, expert) batch."""
    r_hat = q - y
    e = is_expert.bool()
    total = -r_hat[e].mean()
    if loss == "v0":
        value = (1 - gamma) * v[e].mean()
    else:
        value = (v - y).mean()
    total = total + value
    reg = torch.zeros(())
    if regularize:
        reg = (r_hat ** 2).mean() / (4 * chi_alpha)
        total = total + reg
    return total, {"iq_loss": total.detach(), "value_term": value.detach(), "chi2": reg.detach(),
                   "expert_r_hat": r_hat[e].mean().detach()}


class SoftQImitation(OnlineSAC):
    """The soft-Q machinery IQ-Learn and P2IL share: V(s) from a critic, the target's V(s'), expert minibatches.
    On a Discrete task the agent is the actor-free soft Q-learner (irlbench/sac/soft_q.py, the IQ-Learn
    reference's `softq`): V(s) = alpha logsumexp(Q(s, .) / alpha) exactly, the policy softmax(Q / alpha), no
    actor step."""

    checkpointed: ClassVar[tuple[str, ...]] = ("gen",)
    supports_discrete = True
    discrete_soft_q = True

    def __init__(self, cfg: SoftQConfig, ctx: Context):
        super().__init__(cfg, ctx)
        self.expert = {k: v for k, v in ctx.expert_tensors().items() if k in ("obs", "act", "next_obs", "terminated")}
        self.gen = torch_generator(ctx.seed, "expert_batches")
        self.discrete = ctx.n_actions is not None

    def expert_batch(self, n: int) -> dict[str, torch.Tensor]:
        """n expert transitions, drawn with replacement."""
        idx = torch.randint(0, len(self.expert["obs"]), (n,), generator=self.gen)
        return {k: v[idx] for k, v in self.expert.items()}

    def q_value(self, obs: torch.Tensor, act: torch.Tensor) -> torch.Tensor:
        """Q_i(s, a) of every critic, (n_critics, batch)."""
        return self.sac.q_taken(obs, act) if self.discrete else self.sac.critic(obs, act)

    def value(self, obs: torch.Tensor, target: bool = False) -> torch.Tensor:
        """V(s): on a Discrete task alpha logsumexp(Q(s, .) / alpha); else Q(s, a) - alpha log pi(a|s), one action
        a ~ pi. The sample carries no gradient to the policy: the actor takes its own step (SAC's), and its grads
        from a critic loss were discarded anyway."""
        if self.discrete:
            return self.sac.soft_value(obs, target)
        with torch.no_grad():
            act, logp = self.sac.actor(obs)
        critic = self.sac.critic_target if target else self.sac.critic
        return critic(obs, act).min(0).values - self.sac.alpha * logp

    def target_value(self, next_obs: torch.Tensor) -> torch.Tensor:
        """V(s') from the target critic, no gradient (by hand where SAC's hand-derived update runs)."""
        if not self.discrete and self.sac._manual is not None:
            return self.sac._manual.soft_value(next_obs, target=True)
        with torch.no_grad():
            return self.value(next_obs, target=True)

    def next_value(self, next_obs: torch.Tensor) -> torch.Tensor:
        """V(s') for the target y: from the target critic without gradient (use_target), or, as the reference
        does without a target, from the online critic with its gradient (the value term then telescopes)."""
        return self.target_value(next_obs) if self.cfg.use_target else self.value(next_obs)

    def critic_rows(self, obs: torch.Tensor, act: torch.Tensor, value_obs: torch.Tensor):
        """(Q(obs, act) averaged over the critics, V(value_obs) from the online critic, rows) from one critic pass
        over both inputs. Where SAC's hand-derived update runs, q and v are leaves of that pass (`rows`, whose
        grads `critic_step` takes back through the critics by hand), else autograd's (rows None): the same
        values and gradients either way (tests/test_adversarial.py checks them against the plain form)."""
        if self.discrete:
            return self.q_value(obs, act).mean(0), self.value(value_obs), None
        if self.sac._manual is not None and self.cfg.use_target:
            rows = self.sac._manual.critic_rows(obs, act, value_obs)
            return rows.q, rows.v, rows
        with torch.no_grad():
            pi_act, logp = self.sac.actor(value_obs)
        q = self.sac.critic(torch.cat([obs, value_obs]), torch.cat([act, pi_act]))
        n = len(obs)
        return q[:, :n].mean(0), q[:, n:].min(0).values - self.sac.alpha * logp, None

    def actor_step(self, obs: torch.Tensor) -> dict[str, torch.Tensor]:
        """SAC's actor step on obs (continuous); the soft-Q agent has no actor (its policy is softmax(Q / alpha))."""
        if self.discrete:
            return {}
        pi_loss, _ = self.sac.actor_step(obs)
        return {"actor_loss": pi_loss.detach()}

    def critic_step(self, loss: torch.Tensor, rows, *others) -> None:
        """One Adam step of the critic (and of `others`, e.g. P2IL's reward) on loss."""
        optimisers = (self.sac.critic_opt, *others)
        for opt in optimisers:
            opt.zero_grad(set_to_none=True)
        loss.backward()
        if rows is not None:
            rows.write_grads()
        for opt in optimisers:
            opt.step()


class IQLearn(SoftQImitation):
    name = "iq_learn"
    Config = IQLearnConfig

    def __init__(self, cfg: IQLearnConfig, ctx: Context):
        super().__init__(cfg, ctx)
        if cfg.log_std_min is not None and not self.discrete:
            self.sac.actor.log_std_min = cfg.log_std_min

    def update(self) -> dict:
        sac, B = self.sac, self.sac.cfg.batch_size
        pol = sac.buffer.sample(B, sac.generator)
        exp = self.expert_batch(B)
        b = {k: torch.cat([pol[k], exp[k]]) for k in ("obs", "act", "next_obs", "terminated")}
        is_expert = torch.cat([torch.zeros(B), torch.ones(B)])
        gamma = sac.cfg.gamma
        y = (1 - b["terminated"]) * gamma * self.next_value(b["next_obs"])
        q, v, rows = self.critic_rows(b["obs"], b["act"], b["obs"])  # q: n_critics 1 (reference SingleQCritic) or the mean
        loss, metrics = iq_loss(q, v, y, is_expert, gamma, self.cfg.loss, self.cfg.regularize, self.cfg.chi_alpha)
        self.critic_step(loss, rows)

        actor_metrics = self.actor_step(b["obs"])
        sac.soft_update_targets()
        sac.n_updates += 1
        return {**metrics, **actor_metrics}

    def reward(self, obs: torch.Tensor, act: torch.Tensor, next_obs: torch.Tensor) -> torch.Tensor:
        """r(s, a) = Q(s, a) - gamma V(s') (one-sample estimate of E V(s')), for a move that does not end the
        episode; termination_reward gives the one that does."""
        with torch.no_grad():
            q = self.q_value(obs, act).mean(0)
            return q - self.sac.cfg.gamma * self.value(next_obs)

    def termination_reward(self, obs: torch.Tensor, act: torch.Tensor) -> tuple[torch.Tensor, float]:
        """A move that ends the episode has no next value in the critic's target (y = (1 - done) gamma V'), so its
        recovered reward is Q(s, a) itself, and nothing is paid after (a done mask). V of the terminal state, which
        the objective never trains, is not read."""
        with torch.no_grad():
            return self.q_value(obs, act).mean(0), 0.0
