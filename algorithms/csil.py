"""CSIL: coherent soft imitation learning (Watson, Huang, Heess, NeurIPS 2023), on the shared SAC backend.

Reference: google-deepmind/csil (sil/learning.py, sil/config.py::CoherentConfig, run_csil.py).
1. BC pretraining of a heteroscedastic policy pi_BC (SAC's tanh-Gaussian actor, state-dependent std),
   negative log-likelihood of the demos. It is the initial actor, the initial reward policy, and the
   frozen prior of the KL-regularised policy iteration.
2. The coherent reward r(s, a) = alpha_r (log pi_psi(a|s) - log p(a)), p uniform on the action box,
   alpha_r = reward_scaling / |A|, pi_psi initialised as a copy of pi_BC.
3. Critic pretraining on the demos with that reward: SARSA policy evaluation of the demonstrator with the
   demos' next actions and the target critic, plus the action-gradient penalty.
4. Online soft policy iteration with a fixed weight alpha (0.01) on KL(pi || pi_BC), on batches of expert
   and replay samples together:
     V(s)   = min_i Q_i(s, a') - alpha (log pi(a'|s) - log pi_BC(a'|s)),  a' ~ pi
     critic = E_c[(min_i Q_i(c) - (sg r(c) + gamma d min(V_target(s'), r_max / (1 - gamma))))^2]
            + grad_norm_scale sqrt(E_E ||dQ/da||^2)
            - E_E[r] + refine_scale E_pi[exp(-max(r, -5)) - 1 + r]        (reward refinement)
     actor  = E_c[alpha (log pi - log pi_BC)(a|s) - min_i Q_i(s, a)]
   The critic and the reward policy take their own Adam steps on that one loss.
The policy is the reference's stationary heteroscedastic network (HETSTATTRI; `policy: mlp` gives SAC's
tanh-Gaussian MLP instead); the KL weight is fixed (the reference's entropy_coefficient 0.01); online
updates start after `sac.learning_starts` steps collected by pi_BC itself (the reference's Acme replay
starts sampling at min_replay_size 10k); the critic is the reference's LayerNorm MLP (csil.yaml).
Deviations: one actor collects (the reference runs 4 in its distributed mode); the cheap tasks' blocks
turn the reward refinement off (measured there: it pulls the expert rewards down, csil.yaml says how far).
Steps 1 and 3 run once: a resumed run (or a finished one read back) loads pi_BC, pi_psi and the pretrained
critic from its checkpoint instead of pretraining again.

Reference budget: the CSIL reference's 250k env steps (google-deepmind/csil); the PIRO authors' harness
(baselines/CSIL/run_csil.py num_steps) 500k. irlbench: the task's budget (1M on MuJoCo).
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass
from typing import ClassVar, Literal

import numpy as np
import torch

from irlbench.common.seeding import torch_generator
from irlbench.core.algorithm import Context, pretraining_steps
from irlbench.core.online import OnlineSAC
from irlbench.sac.agent import joint_step
from irlbench.sac.networks import StationaryHeteroscedasticPolicy


@dataclass(frozen=True)
class CSILConfig:
    bc_steps: int = 25000              # BC pretraining steps (reference: 25k)
    bc_lr: float = 1e-3
    bc_batch_size: int = 256
    critic_pretrain_steps: int = 5000  # reference: 5k
    critic_pretrain_lr: float = 1e-4
    reward_scaling: float = 1.0        # alpha = reward_scaling / |A|
    refine_reward: bool = True
    refine_scale: float = 1.0
    reward_lr: float = 1e-3
    policy: Literal["stationary", "mlp"] = "stationary"  # reference HETSTATTRI, or SAC's tanh-Gaussian MLP
    bottleneck: int = 12               # stationary policy: MLP -> 12 -> 256 periodic features (reference)
    n_features: int = 256
    prior_variance: float = 0.75
    grad_norm_scale: float = 1.0       # weight of sqrt(E_E ||dQ/da||^2) (reference grad_norm_scale_factor)


MIN_VAR = 1e-5  # variance floor of the policies (reference sil/config.py), which bounds the reward
MAX_REWARD = -0.5 * math.log(MIN_VAR) + math.log(2)  # per action dimension


def coherent_reward(policy, obs, act, alpha: float, log_prior: float) -> torch.Tensor:
    """alpha (log pi(a|s) - log p(a)), the log-ratio bounded to [-20, MAX_REWARD] per action dimension: a
    near-deterministic BC policy otherwise gives -inf to off-support actions and +huge to its mean."""
    dims = act.shape[-1]
    ratio = (policy.log_prob(obs, act) - log_prior).clamp(-20.0 * dims, MAX_REWARD * dims)
    return alpha * ratio


def refine_loss(r_expert: torch.Tensor, r_policy: torch.Tensor, scale: float) -> torch.Tensor:
    """-E_E[r] + scale E_pi[exp(-max(r, -5)) - 1 + r] (a KL estimator that keeps policy rewards honest)."""
    rp = torch.clamp(r_policy, min=-5.0)
    return -r_expert.mean() + scale * (torch.exp(-rp) - 1 + r_policy).mean()


Params = tuple[torch.Tensor, torch.Tensor]  # a Gaussian policy's (mean, log_std) per row


def _cat_params(a: Params, b: Params) -> Params:
    return torch.cat([a[0], b[0]]), torch.cat([a[1], b[1]])


class FrozenPriorRows:
    """pi_BC's Gaussian parameters at each expert and replay row's obs and next_obs, computed once per row:
    the prior is frozen, so recomputing them in every update (two passes of the stationary policy over 512
    rows, 15% of an update's arithmetic on Hopper) repeats the same numbers. Replay rows are filled as the
    buffer grows (the rows added since the last update). The replay rows filled so far are checkpointed with them
    (state_dict): recomputing them on resume in one batch gave other rounding than the row-by-row fills of the
    uninterrupted run (1e-9 apart, so the resumed run was not bit-identical)."""

    CHUNK = 4096

    def __init__(self, policy, expert: dict[str, torch.Tensor]):
        self.policy = policy
        self.expert = {"prior_obs": self._params(expert["obs"]), "prior_next": self._params(expert["next_obs"])}
        self.replay: dict[str, torch.Tensor] | None = None  # (capacity, 2, act_dim) each, allocated on first use
        self.pos, self.size = 0, 0  # the buffer's pos and size when last filled

    def _params(self, obs: torch.Tensor) -> torch.Tensor:
        with torch.no_grad():
            parts = [torch.stack(self.policy.distribution_params(chunk), 1) for chunk in obs.split(self.CHUNK)]
        return torch.cat(parts) if parts else torch.zeros(0, 2, self.policy.arch["act_dim"])

    def expert_rows(self, idx: torch.Tensor) -> dict[str, Params]:
        return {k: _unstack(v[idx]) for k, v in self.expert.items()}

    def replay_rows(self, buffer, idx: torch.Tensor) -> dict[str, Params]:
        self._fill(buffer)
        assert self.replay is not None
        return {k: _unstack(v[idx]) for k, v in self.replay.items()}

    def _fill(self, buffer) -> None:
        if self.replay is None:
            shape = (buffer.capacity, 2, buffer.act_dim)
            self.replay = {"prior_obs": torch.zeros(shape), "prior_next": torch.zeros(shape)}
        if (buffer.pos, buffer.size) == (self.pos, self.size):
            return
        if self.size == 0:
            rows = torch.arange(buffer.size)
        else:  # the rows written since the last fill (fewer than a capacity's worth between two updates)
            rows = (self.pos + torch.arange((buffer.pos - self.pos) % buffer.capacity)) % buffer.capacity
        self.replay["prior_obs"][rows] = self._params(buffer.obs[rows])
        self.replay["prior_next"][rows] = self._params(buffer.next_obs[rows])
        self.pos, self.size = buffer.pos, buffer.size


    def state_dict(self) -> dict:
        """The replay rows filled so far and where the buffer stood (the expert rows are recomputed: once, alike)."""
        filled = {k: v[: self.size].clone() for k, v in (self.replay or {}).items()}
        return {"replay": filled, "pos": self.pos, "size": self.size}

    def load_state_dict(self, state: dict, buffer) -> None:
        """Restore the filled replay rows (a checkpoint without them: they are recomputed at the next update)."""
        if not state.get("size"):
            return
        shape = (buffer.capacity, 2, buffer.act_dim)
        self.replay = {"prior_obs": torch.zeros(shape), "prior_next": torch.zeros(shape)}
        for k, v in state["replay"].items():
            self.replay[k][: len(v)] = v
        self.pos, self.size = int(state["pos"]), int(state["size"])


def _unstack(params: torch.Tensor) -> Params:
    return params[:, 0], params[:, 1]


class CSIL(OnlineSAC):
    name = "csil"
    Config = CSILConfig
    discrete_refusal = ("its coherent reward is the log-ratio of a stationary Gaussian policy to its prior over a "
                        "continuous action box (the reference defines no categorical form)")
    checkpointed: ClassVar[tuple[str, ...]] = ("gen", "bc_policy", "reward_policy", "reward_opt")

    def __init__(self, cfg: CSILConfig, ctx: Context):
        stationary = None
        if cfg.policy == "stationary":
            def stationary():
                return StationaryHeteroscedasticPolicy(
                    ctx.obs_dim, ctx.act_dim, tuple(ctx.sac.hidden_sizes), cfg.bottleneck, cfg.n_features,
                    cfg.prior_variance, action_low=ctx.action_low, action_high=ctx.action_high)
        super().__init__(cfg, ctx, actor_factory=stationary)
        self.expert = {k: v for k, v in ctx.expert_tensors().items() if k in ("obs", "act", "next_obs", "terminated")}
        self.sarsa = self._sarsa_transitions(ctx)
        self.alpha_r = cfg.reward_scaling / ctx.act_dim
        self.log_prior = -float(np.log(ctx.action_high - ctx.action_low).sum())
        self.max_value = cfg.reward_scaling * MAX_REWARD / (1 - self.sac.cfg.gamma)  # bounds rogue target values
        self.gen = torch_generator(ctx.seed, "csil")
        if cfg.policy == "mlp":
            self.sac.actor.log_std_min = 0.5 * math.log(MIN_VAR)
        # pi_BC (the frozen prior) and pi_psi (refined online) start as copies of the actor; prepare() pretrains
        # the actor and copies it into both, a restored run loads all three from its checkpoint
        self.bc_policy = copy.deepcopy(self.sac.actor).requires_grad_(False)
        self.reward_policy = copy.deepcopy(self.sac.actor)
        self.reward_opt = torch.optim.Adam(self.reward_policy.parameters(), lr=cfg.reward_lr)
        self._read_prior()

    def prepare(self, progress: bool = False) -> None:
        """BC pretraining of the actor into pi_BC, pi_psi starting from it, then critic pretraining (~5 min
        on Hopper), each with a progress bar when `progress`."""
        self._pretrain(progress)
        for copy_of_actor in (self.bc_policy, self.reward_policy):
            copy_of_actor.load_state_dict(self.sac.actor.state_dict())
        self._read_prior()
        self._critic_pretrain(progress)

    def _read_prior(self) -> None:
        """What is read off pi_BC once it is set: its parameters at the demo rows and its bc_nll."""
        self.prior = FrozenPriorRows(self.bc_policy, self.expert)
        self.pretrain_metrics = self._bc_metrics()

    def _sarsa_transitions(self, ctx: Context) -> dict:
        """Demo transitions with the demo's next action (the reference's SARSA dataset). Rows that end in a
        truncation have no next action and no target, so they are left out; terminal rows need none."""
        next_act, has_next = ctx.expert_demos.next_actions()
        keep = torch.as_tensor(has_next) | self.expert["terminated"].bool()
        return {**{k: v[keep] for k, v in self.expert.items()},
                "next_act": torch.as_tensor(next_act, dtype=torch.float32)[keep]}

    def _expert_indices(self, n: int, data: dict | None = None) -> torch.Tensor:
        return torch.randint(0, len((self.expert if data is None else data)["obs"]), (n,), generator=self.gen)

    def _expert_batch(self, n: int, data: dict | None = None) -> dict:
        data = self.expert if data is None else data
        idx = self._expert_indices(n, data)
        return {k: v[idx] for k, v in data.items()}

    def _pretrain(self, progress: bool = False) -> None:
        opt = torch.optim.Adam(self.sac.actor.parameters(), lr=self.cfg.bc_lr)
        for _ in pretraining_steps(self.cfg.bc_steps, "csil BC pretraining", progress):
            b = self._expert_batch(self.cfg.bc_batch_size)
            actor = self.sac.actor
            if isinstance(actor, StationaryHeteroscedasticPolicy):
                loss = actor.faithful_loss(b["obs"], b["act"])
            else:
                loss = -actor.log_prob(b["obs"], b["act"]).mean()
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()

    def _bc_metrics(self) -> dict:
        """pi_BC's negative log-likelihood of the demo, logged with every iteration."""
        with torch.no_grad():
            return {"bc_nll": -self.bc_policy.log_prob(self.expert["obs"], self.expert["act"]).mean().item()}

    def _prior_log_prob(self, params: tuple[torch.Tensor, torch.Tensor]):
        """log pi_BC(a|s) at the rows whose prior parameters are given (the actor step's log_prior)."""
        return lambda _obs, act: self.bc_policy.log_prob_given(*params, act)

    def soft_value(self, critic, obs: torch.Tensor, prior: tuple[torch.Tensor, torch.Tensor]) -> torch.Tensor:
        act, logp = self.sac.actor(obs)
        return critic(obs, act).min(0).values - self.sac.alpha * (logp - self.bc_policy.log_prob_given(*prior, act))

    def _bellman_error(self, batch: dict, reward: torch.Tensor) -> torch.Tensor:
        with torch.no_grad():
            v_next = self.soft_value(self.sac.critic_target, batch["next_obs"], batch["prior_next"])
            v_next = v_next.clamp(max=self.max_value)
            target = reward + self.sac.cfg.gamma * (1 - batch["terminated"]) * v_next
        return ((self.sac.critic(batch["obs"], batch["act"]).min(0).values - target) ** 2).mean()

    def sarsa_loss(self, batch: dict) -> torch.Tensor:
        """Critic pretraining (reference sil/pretraining.py::critic_pretraining): policy evaluation of the
        demonstrator on the demos, E[(Q(s,a) - (r + gamma d min_i Q_target_i(s', a'_demo)))^2] with the
        coherent reward of pi_BC, plus the same sqrt(E||dQ/da||^2) penalty as online."""
        with torch.no_grad():
            r = self.reward(batch["obs"], batch["act"], batch["next_obs"])
            q_next = self.sac.critic_target(batch["next_obs"], batch["next_act"]).min(0).values
            target = r + self.sac.cfg.gamma * (1 - batch["terminated"]) * q_next
        sq_error = ((self.sac.critic(batch["obs"], batch["act"]) - target) ** 2).mean()
        return sq_error + self.cfg.grad_norm_scale * self._action_grad_norm(batch)

    def _critic_pretrain(self, progress: bool = False) -> None:
        opt = torch.optim.Adam(self.sac.critic.parameters(), lr=self.cfg.critic_pretrain_lr)
        for _ in pretraining_steps(self.cfg.critic_pretrain_steps, "csil critic pretraining", progress):
            loss = self.sarsa_loss(self._expert_batch(self.sac.cfg.batch_size, self.sarsa))
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
            self.sac.soft_update_targets()

    def _relabel(self, batch: dict) -> torch.Tensor:
        return coherent_reward(self.reward_policy, batch["obs"], batch["act"], self.alpha_r, self.log_prior)

    def _action_grad_norm(self, exp: dict) -> torch.Tensor:
        act = exp["act"].clone().requires_grad_(True)
        q = self.sac.critic(exp["obs"], act).min(0).values
        (grad,) = torch.autograd.grad(q.sum(), act, create_graph=True)
        return torch.sqrt((grad ** 2).sum(-1).mean() + 1e-12)

    def critic_objective(self, exp: dict, pol: dict) -> tuple[torch.Tensor, dict]:
        batch: dict = {k: torch.cat([exp[k], pol[k]]) for k in ("obs", "act", "next_obs", "terminated")}
        batch["prior_next"] = _cat_params(exp["prior_next"], pol["prior_next"])
        r = self._relabel(batch)
        sbe = self._bellman_error(batch, r.detach())
        loss = sbe
        metrics = {"sq_bellman_error": sbe.detach()}
        if self.cfg.refine_reward:
            n = len(exp["obs"])
            refine = refine_loss(r[:n], r[n:], self.cfg.refine_scale)
            loss = loss + refine
            metrics["refine_loss"] = refine.detach()
        if self.cfg.grad_norm_scale:
            gn = self._action_grad_norm(exp)
            loss = loss + self.cfg.grad_norm_scale * gn
            metrics["critic_action_grad_norm"] = gn.detach()
        metrics.update(expert_reward=r[: len(exp["obs"])].mean().detach(), online_reward=r[len(exp["obs"]):].mean().detach())
        return loss, metrics

    def update(self) -> dict:
        sac, B = self.sac, self.sac.cfg.batch_size
        exp_idx = self._expert_indices(B)
        exp: dict = {**{k: v[exp_idx] for k, v in self.expert.items()}, **self.prior.expert_rows(exp_idx)}
        pol_idx = sac.buffer.sample_indices(B, sac.generator)
        pol: dict = {**sac.buffer.rows(pol_idx), **self.prior.replay_rows(sac.buffer, pol_idx)}
        loss, metrics = self.critic_objective(exp, pol)
        joint_step(loss, sac.critic_opt, self.reward_opt)
        sac.soft_update_targets()
        prior_obs = _cat_params(exp["prior_obs"], pol["prior_obs"])
        pi_loss, _ = sac.actor_step(torch.cat([exp["obs"], pol["obs"]]), log_prior=self._prior_log_prob(prior_obs))
        sac.n_updates += 1
        return {**metrics, "critic_loss": loss.detach(), "actor_loss": pi_loss.detach()}

    def state_dict(self) -> dict:
        return {**super().state_dict(), "prior_rows": self.prior.state_dict()}

    def load_state_dict(self, state: dict) -> None:
        super().load_state_dict(state)
        self._read_prior()  # the restored pi_BC's
        self.prior.load_state_dict(state.get("prior_rows", {}), self.sac.buffer)

    def iteration_metrics(self) -> dict[str, float]:
        return self.pretrain_metrics

    def reward(self, obs: torch.Tensor, act: torch.Tensor, next_obs: torch.Tensor) -> torch.Tensor:
        with torch.no_grad():
            return coherent_reward(self.reward_policy, obs, act, self.alpha_r, self.log_prior)
