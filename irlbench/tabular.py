"""Exact tabular solvers: soft and hard value iteration, occupancy measures, policy evaluation.

Conventions: state reward R[s] is received at each step in s (the goal is absorbing with 0); a reward may
also be an (S, A, S) table R[s, a, s'] (a learned r(s, a, s') tabulated), received on leaving s; discounted occupancy d(s, a) = sum_t gamma^t Pr(s_t = s, a_t = a) from p0 (sums to 1/(1-gamma)).
"""

from __future__ import annotations

import numpy as np
from scipy.special import logsumexp

from irlbench.envs.gridworld import TabularMDP


def step_reward(mdp: TabularMDP, reward: np.ndarray) -> np.ndarray:
    """Expected reward r(s, a) of one step: a state reward R[s] broadcast over actions, or an (S, A, S) table
    averaged over the next state, sum_s' P(s'|s, a) R[s, a, s']; zero at the absorbing goal."""
    reward = np.asarray(reward, dtype=np.float64)
    if reward.shape == (mdp.n_states,):
        r_sa = np.broadcast_to(reward[:, None], (mdp.n_states, mdp.n_actions))
    elif reward.shape == mdp.P.shape:
        r_sa = (mdp.P * reward).sum(2)
    else:
        raise ValueError(f"a reward of shape {reward.shape}: expected ({mdp.n_states},) or {mdp.P.shape}")
    return np.where(mdp.terminal[:, None], 0.0, r_sa)


def soft_value_iteration(mdp: TabularMDP, reward: np.ndarray, temperature: float = 1.0, tol: float = 1e-10,
                         max_iter: int = 10_000, q_init: np.ndarray | None = None, iterations: int | None = None):
    """Soft-optimal Q, V and policy pi(a|s) = exp((Q - V)/temperature) for a state or (S, A, S) reward.
    `iterations` caps the number of backups (partial policy improvement, as ML-IRL uses)."""
    r = step_reward(mdp, reward)
    Q = np.zeros((mdp.n_states, mdp.n_actions)) if q_init is None else q_init.copy()
    for _ in range(iterations or max_iter):
        V = temperature * logsumexp(Q / temperature, axis=1)
        V = np.where(mdp.terminal, 0.0, V)  # absorbing goal: no reward, no entropy
        Q_new = r + mdp.gamma * mdp.P @ V
        done = np.max(np.abs(Q_new - Q)) < tol
        Q = Q_new
        if done and iterations is None:
            break
    V = temperature * logsumexp(Q / temperature, axis=1)
    pi = np.exp((Q - V[:, None]) / temperature)
    return Q, np.where(mdp.terminal, 0.0, V), pi / pi.sum(1, keepdims=True)


def value_iteration(mdp: TabularMDP, reward: np.ndarray, tol: float = 1e-10, max_iter: int = 10_000):
    """Hard-optimal Q and a deterministic greedy policy (one-hot rows), for a state or (S, A, S) reward."""
    r = step_reward(mdp, reward)
    Q = np.zeros((mdp.n_states, mdp.n_actions))
    for _ in range(max_iter):
        V = np.where(mdp.terminal, 0.0, Q.max(1))
        Q_new = r + mdp.gamma * mdp.P @ V
        if np.max(np.abs(Q_new - Q)) < tol:
            Q = Q_new
            break
        Q = Q_new
    pi = np.zeros_like(Q)
    pi[np.arange(len(Q)), Q.argmax(1)] = 1.0
    return Q, pi


def demonstrator_policy(mdp: TabularMDP, temperature: float | None = None) -> np.ndarray:
    """A tabular task's expert: greedy on the true reward (shortest paths), or with a temperature the
    Boltzmann-rational demonstrator, soft-optimal for the true reward at that temperature."""
    if temperature is None:
        return value_iteration(mdp, mdp.R)[1]
    return soft_value_iteration(mdp, mdp.R, temperature=temperature)[2]


def occupancy(mdp: TabularMDP, pi: np.ndarray) -> np.ndarray:
    """Exact discounted state-action occupancy d(s, a) of pi from p0 (absorbing goal excluded)."""
    live = (~mdp.terminal).astype(float)
    P_pi = np.einsum("sa,sat->st", pi, mdp.P) * live[:, None]  # no flow out of the goal
    d_s = np.linalg.solve(np.eye(mdp.n_states) - mdp.gamma * P_pi.T, mdp.p0)
    return (d_s * live)[:, None] * pi


def state_visitation(mdp: TabularMDP, pi: np.ndarray) -> np.ndarray:
    """Discounted state visitation of pi from the start distribution."""
    return occupancy(mdp, pi).sum(1)


def expected_return(mdp: TabularMDP, pi: np.ndarray, reward: np.ndarray, horizon: int,
                    discounted: bool = False) -> float:
    """E[sum_{t<horizon} (gamma^t) R(s_t)] from p0 under pi, exact (finite-horizon forward pass)."""
    live = ~mdp.terminal
    dist, total = mdp.p0.copy(), 0.0
    P_pi = np.einsum("sa,sat->st", pi, mdp.P)
    for t in range(horizon):
        total += (mdp.gamma ** t if discounted else 1.0) * float((dist * np.where(live, reward, 0.0)).sum())
        dist = dist @ P_pi
    return total


def log_likelihood(expert_occupancy: np.ndarray, pi: np.ndarray) -> float:
    """Normalised expert log-likelihood E_{rho_E}[log pi(a|s)] (the ML-IRL objective)."""
    w = expert_occupancy / expert_occupancy.sum()
    return float((w * np.log(np.clip(pi, 1e-300, None))).sum())


# -- the shared base of tabular reward learners ------------------------------------------------
from dataclasses import dataclass  # noqa: E402
from typing import ClassVar

import torch  # noqa: E402

from irlbench.algorithm import Algorithm, Context, IterationInfo  # noqa: E402
from irlbench.seeding import numpy_generator
from irlbench.envs.gridworld import ACTION_VECTORS, action_index  # noqa: E402


@dataclass(frozen=True)
class TabularConfig:
    iterations_per_call: int = 10      # reward iterations between trainer callbacks
    expert_occupancy: str = "demos"    # "demos": discounted counts of the demos; "exact": the expert policy's
    reward_bound: float = 10.0         # |r(s)| <= R (also the R in TRRO's bound C)


def demo_occupancy(ctx: Context, grid, gamma: float) -> np.ndarray:
    """Discounted state-action counts of the demos, averaged over episodes."""
    d = np.zeros((grid.mdp.n_states, grid.mdp.n_actions))
    t_all = ctx.expert_demos.transitions()
    start = 0
    for length in ctx.expert_demos.episode_lengths:
        for t in range(length):
            s = grid.decode(t_all["obs"][start + t])
            d[s, action_index(t_all["act"][start + t])] += gamma ** t
        start += length
    return d / ctx.expert_demos.n_episodes


class TabularIRL(Algorithm):
    """Tabular reward learners on an exactly known MDP: the reward is a table theta[s]."""

    offline = True
    checkpointed: ClassVar[tuple[str, ...]] = ("theta", "pi", "iterations", "rng")

    def __init__(self, cfg, ctx: Context):
        super().__init__(cfg, ctx)
        self.grid = ctx.eval_env.unwrapped
        self.mdp: TabularMDP = self.grid.mdp
        if cfg.expert_occupancy == "exact":
            self.rho_E = occupancy(self.mdp, demonstrator_policy(self.mdp, ctx.task.expert.temperature))
        else:
            self.rho_E = demo_occupancy(ctx, self.grid, self.mdp.gamma)
        self.mu_E = self.rho_E.sum(1)
        self.theta = np.zeros(self.mdp.n_states)
        self.pi = np.full((self.mdp.n_states, self.mdp.n_actions), 1.0 / self.mdp.n_actions)
        self.rng = numpy_generator(ctx.seed, "tabular_actions")
        self.iterations = 0

    def iterate(self) -> dict[str, float]:
        """One reward iteration of the method; returns its metrics."""
        raise NotImplementedError

    def train_iteration(self, max_steps: int) -> IterationInfo:
        """`iterations_per_call` reward iterations (at most max_steps)."""
        n = min(self.cfg.iterations_per_call, max_steps)
        for _ in range(n):
            metrics = self.iterate()
            self.theta = np.clip(self.theta, -self.cfg.reward_bound, self.cfg.reward_bound)
            self.iterations += 1
        metrics["log_likelihood"] = log_likelihood(self.rho_E, soft_value_iteration(self.mdp, self.theta)[2])
        return IterationInfo(steps=n, updates=n, metrics=metrics)

    def act(self, obs: np.ndarray, deterministic: bool) -> np.ndarray:
        """The current policy's action (its most likely move when deterministic)."""
        s = self.grid.decode(obs)
        a = int(self.pi[s].argmax()) if deterministic else int(self.rng.choice(self.mdp.n_actions, p=self.pi[s]))
        return ACTION_VECTORS[a].copy()

    def state_reward(self) -> np.ndarray:
        """The learned state reward theta (a copy)."""
        return self.theta.copy()

    def reward(self, obs: torch.Tensor, act: torch.Tensor, next_obs: torch.Tensor) -> torch.Tensor:
        """theta at each observation's cell."""
        idx = [self.grid.decode(o) for o in obs.numpy()]
        return torch.as_tensor(self.theta[idx], dtype=torch.float32)


def trro_bound(n_actions: int, gamma: float, reward_bound: float) -> float:
    """TRRO's constant C (PIRO slides): with it the expert likelihood improves monotonically."""
    A, g, R = n_actions, gamma, reward_bound
    return 2 * A / (1 - g) ** 2 + ((5 - g) * A * R + (g - g ** 2 + 2) * A * np.log(A)) / (1 - g) ** 4
