"""Exact tabular solvers: soft and hard value iteration, occupancy measures, policy evaluation.

Conventions: state reward R[s] is received at each step in s (the goal is absorbing with 0); a reward may
also be an (S, A, S) table R[s, a, s'] (a learned r(s, a, s') tabulated), received on leaving s; discounted occupancy d(s, a) = sum_t gamma^t Pr(s_t = s, a_t = a) from p0 (sums to 1/(1-gamma)).
"""

from __future__ import annotations

import numpy as np
from scipy.special import logsumexp

from irlbench.envs.gridworld import TabularMDP

# -- exact solvers of a known MDP: soft value iteration, occupancies, likelihoods -------------------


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


def terminal_value(mdp: TabularMDP, terminal_reward: float) -> float:
    """The value of the absorbing goal to a reward that pays `terminal_reward` there every step (a learned
    absorbing state's; 0 for the state rewards, whose goal pays nothing), with no choice and no entropy there."""
    return terminal_reward / (1.0 - mdp.gamma)


def soft_value_iteration(mdp: TabularMDP, reward: np.ndarray, temperature: float = 1.0, tol: float = 1e-10,
                         max_iter: int = 10_000, q_init: np.ndarray | None = None, iterations: int | None = None,
                         terminal_reward: float = 0.0):
    """Soft-optimal Q, V and policy pi(a|s) = exp((Q - V)/temperature) for a state or (S, A, S) reward.
    `iterations` caps the number of backups (partial policy improvement, as ML-IRL uses); `terminal_reward`: the
    reward of each step at the absorbing goal (see terminal_value)."""
    r = step_reward(mdp, reward)
    Q = np.zeros((mdp.n_states, mdp.n_actions)) if q_init is None else q_init.copy()
    v_goal = terminal_value(mdp, terminal_reward)
    for _ in range(iterations or max_iter):
        V = temperature * logsumexp(Q / temperature, axis=1)
        V = np.where(mdp.terminal, v_goal, V)  # absorbing goal: its fixed value, no entropy
        Q_new = r + mdp.gamma * mdp.P @ V
        done = np.max(np.abs(Q_new - Q)) < tol
        Q = Q_new
        if done and iterations is None:
            break
    V = temperature * logsumexp(Q / temperature, axis=1)
    pi = np.exp((Q - V[:, None]) / temperature)
    return Q, np.where(mdp.terminal, v_goal, V), pi / pi.sum(1, keepdims=True)


def value_iteration(mdp: TabularMDP, reward: np.ndarray, tol: float = 1e-10, max_iter: int = 10_000,
                    terminal_reward: float = 0.0):
    """Hard-optimal Q and a deterministic greedy policy (one-hot rows), for a state or (S, A, S) reward;
    `terminal_reward` as in soft_value_iteration."""
    r = step_reward(mdp, reward)
    Q = np.zeros((mdp.n_states, mdp.n_actions))
    v_goal = terminal_value(mdp, terminal_reward)
    for _ in range(max_iter):
        V = np.where(mdp.terminal, v_goal, Q.max(1))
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
