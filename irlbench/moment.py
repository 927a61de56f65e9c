"""The moment-matching core of MM, FILTER and HyPE (Swamy, Ren et al., ICML 2023 / 2024).

An integral-probability-metric critic f(s, a) is a *cost*: each outer iteration, after `policy_steps`
SAC steps on r = -f (rewards relabelled per minibatch, irlbench.irl's loop), `agent_trajs` fresh
learner episodes are compared with the demos and f takes `f_steps` steps on
    L_f = E_E[f] - E_learner[f] + gp_weight * E_x[(||grad_x f(x)|| - gp_target)^2],
x interpolating expert and learner (s, a) (GP target 0.4, weight 10), with learning rate f_lr / k at the
k-th f-step and (by default) optimistic Adam. FILTER resets training episodes to expert states with
probability `reset_prob` (needs qpos/qvel in the demos); HyPE fills a share of every SAC minibatch with
expert transitions, the share annealed piecewise-linearly.
Deviation: SAC is irlbench's backend with the task's settings (the reference used SB3 SAC with
gamma 0.98, 64 updates every 64 steps and trembling-hand noise).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from irlbench.adversarial import gradient_penalty
from irlbench.irl import IRLConfig, SampleBasedIRL, Trajectories
from irlbench.networks import mlp


class OAdam(torch.optim.Optimizer):
    """Optimistic Adam (Daskalakis et al. 2018): theta -= lr (2 m_t/sqrt(v_t) - m_{t-1}/sqrt(v_{t-1}))."""

    def __init__(self, params, lr: float = 1e-3, betas=(0.9, 0.999), eps: float = 1e-8):
        super().__init__(params, dict(lr=lr, betas=betas, eps=eps))

    @torch.no_grad()
    def step(self, closure=None):
        for group in self.param_groups:
            b1, b2 = group["betas"]
            for p in group["params"]:
                if p.grad is None:
                    continue
                state = self.state[p]
                if not state:
                    state["step"] = 0
                    state["m"], state["v"] = torch.zeros_like(p), torch.zeros_like(p)
                    state["prev"] = torch.zeros_like(p)
                state["step"] += 1
                t = state["step"]
                state["m"].mul_(b1).add_(p.grad, alpha=1 - b1)
                state["v"].mul_(b2).addcmul_(p.grad, p.grad, value=1 - b2)
                update = (state["m"] / (1 - b1 ** t)) / ((state["v"] / (1 - b2 ** t)).sqrt() + group["eps"])
                p.add_(group["lr"] * (-2 * update + state["prev"]))
                state["prev"] = update
        return None


@dataclass(frozen=True)
class MomentConfig(IRLConfig):
    policy_steps: int = 5000           # env steps between f-steps (reference train_every: 5000 Hopper)
    agent_trajs: int = 4               # learner episodes per f-step (num_sample_trajectories)
    f_hidden_sizes: tuple[int, ...] = (256, 256)
    f_lr: float = 8e-4                 # f learning rate; the k-th f-step uses f_lr / k
    f_lr_decay: bool = True
    f_steps: int = 1
    f_batch_size: int = 4096           # per side
    gp_weight: float = 10.0
    gp_target: float = 0.4
    optimistic: bool = True            # OAdam (reference) or Adam
    reset_prob: float = 0.0            # FILTER: reset training episodes to expert states
    hybrid: bool = False               # HyPE: expert transitions in SAC minibatches
    hybrid_schedule: tuple[tuple[float, float, int], ...] = ((0.2, 0.1, 200_000), (0.1, 0.01, 1_000_000))


def moment_loss(f_expert: torch.Tensor, f_agent: torch.Tensor) -> torch.Tensor:
    """E_E[f] - E_learner[f]: minimised, f learns to cost the learner's behaviour."""
    return f_expert.mean() - f_agent.mean()


def hybrid_ratio(schedule, t: int) -> float:
    """Expert share of a SAC minibatch after t gradient steps: linear within each (start, end, until) piece."""
    begin = 0
    for start, end, until in schedule:
        if t < until:
            return start + (end - start) * (t - begin) / max(until - begin, 1)
        begin = until
    return schedule[-1][1]


class ExpertStateReset:
    """FILTER's reset wrapper: with probability p an episode starts from a random expert state."""

    def __init__(self, env, qpos: np.ndarray, qvel: np.ndarray, p: float, seed: int):
        self.env, self.qpos, self.qvel, self.p = env, qpos, qvel, p
        self.rng = np.random.default_rng(seed)

    def __getattr__(self, name):
        return getattr(self.env, name)

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        if self.rng.random() < self.p:
            from irlbench.envs import set_sim_state

            i = int(self.rng.integers(len(self.qpos)))
            obs = set_sim_state(self.env, self.qpos[i], self.qvel[i])
        return obs, info

    def step(self, action):
        return self.env.step(action)


class MomentMatching(SampleBasedIRL):
    Config = MomentConfig

    def __init__(self, cfg: MomentConfig, ctx):
        if cfg.reset_prob > 0:
            if ctx.expert_demos.qpos is None:
                from irlbench.errors import UserError
                raise UserError(f"{self.name} resets to expert states, but the {ctx.task.name} demos hold no simulator "
                                f"states (qpos/qvel); re-roll them with `irlbench expert --env {ctx.task.name} --rollout-only`")
            ctx.env = ExpertStateReset(ctx.env, ctx.expert_demos.qpos, ctx.expert_demos.qvel, cfg.reset_prob, ctx.seed + 17)
        super().__init__(cfg, ctx)
        self.f = mlp([ctx.obs_dim + ctx.act_dim, *cfg.f_hidden_sizes, 1], "relu")
        self.f_updates = 0
        self.f_gen = torch.Generator().manual_seed(ctx.seed + 23)
        self.f_opt = self._f_optimizer()
        if cfg.hybrid:
            self._step_update = self._hybrid_update  # the SAC update the shared loop calls

    def _f_optimizer(self):
        lr = self.cfg.f_lr / (self.f_updates + 1) if self.cfg.f_lr_decay else self.cfg.f_lr
        return (OAdam if self.cfg.optimistic else torch.optim.Adam)(self.f.parameters(), lr=lr)

    def cost(self, obs: torch.Tensor, act: torch.Tensor) -> torch.Tensor:
        return self.f(torch.cat([obs, act], -1)).squeeze(-1)

    def reward(self, obs: torch.Tensor, act: torch.Tensor, next_obs: torch.Tensor) -> torch.Tensor:
        return -self.cost(obs, act)

    def update_reward(self, agent: Trajectories, expert: Trajectories) -> dict[str, float]:
        cfg, b = self.cfg, self.cfg.f_batch_size
        ag, ex = agent.flat(), self.expert_flat
        for _ in range(cfg.f_steps):
            self.f_opt = self._f_optimizer()  # re-created each step with lr / k, as the reference does
            ie = torch.randint(0, len(ex["obs"]), (b,), generator=self.f_gen)
            ia = torch.randint(0, len(ag["obs"]), (b,), generator=self.f_gen)
            xe = torch.cat([ex["obs"][ie], ex["act"][ie]], -1)
            xa = torch.cat([ag["obs"][ia], ag["act"][ia]], -1)
            loss = moment_loss(self.f(xe).squeeze(-1), self.f(xa).squeeze(-1))
            gp = gradient_penalty(self.f, xe, xa, self.f_gen, target=cfg.gp_target)
            total = loss + cfg.gp_weight * gp
            self.f_opt.zero_grad(set_to_none=True)
            total.backward()
            self.f_opt.step()
            self.f_updates += 1
        return {"f_loss": loss.item(), "grad_penalty": gp.item()}

    def _hybrid_update(self) -> dict:
        """HyPE: a share of the minibatch from the expert, relabelled with -f like the rest."""
        sac = self.sac
        B = sac.cfg.batch_size
        n_exp = int(round(B * hybrid_ratio(self.cfg.hybrid_schedule, sac.n_updates)))
        batch = sac.buffer.sample(B - n_exp, sac.generator)
        if n_exp:
            idx = torch.randint(0, len(self.hybrid_expert["obs"]), (n_exp,), generator=sac.generator)
            batch = {k: torch.cat([v, self.hybrid_expert[k][idx]]) for k, v in batch.items()}
        return sac.update(batch, self.relabel)

    @property
    def hybrid_expert(self) -> dict:
        if not hasattr(self, "_hybrid_expert"):
            t = self.ctx.expert_demos.transitions()
            self._hybrid_expert = {"obs": torch.as_tensor(t["obs"]), "act": torch.as_tensor(t["act"]),
                                   "next_obs": torch.as_tensor(t["next_obs"]),
                                   "env_reward": torch.as_tensor(t["rew"], dtype=torch.float32),
                                   "terminated": torch.as_tensor(t["terminated"], dtype=torch.float32)}
        return self._hybrid_expert

    def extra_state(self) -> dict:
        import json

        out = {"f": self.f.state_dict(), "f_updates": self.f_updates, "f_gen": self.f_gen.get_state()}
        if isinstance(self.ctx.env, ExpertStateReset):  # FILTER's reset coin flips resume exactly too
            out["reset_rng"] = json.dumps(self.ctx.env.rng.bit_generator.state)
        return out

    def load_extra_state(self, state: dict) -> None:
        import json

        if "reset_rng" in state:
            self.ctx.env.rng.bit_generator.state = json.loads(state["reset_rng"])
        self.f.load_state_dict(state["f"])
        self.f_updates = int(state["f_updates"])
        self.f_gen.set_state(state["f_gen"])
        self.f_opt = self._f_optimizer()
