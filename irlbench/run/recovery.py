"""Reward recovery on exactly known MDPs (EPIC, correlations, the policy optimal for a learned reward,
under the far start and the slip) and zone visitation in the arena: what a run of a reward learner logs
besides its returns."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import torch

from irlbench.envs.arena import policy_visitation, table_visitation, visitation_error
from irlbench.envs.tabular import (
    demonstrator_policy,
    expected_return,
    log_likelihood,
    occupancy,
    soft_value_iteration,
    value_iteration,
)


# -- reward recovery (tasks whose true reward is known exactly, e.g. the grid world) -----------
def epic_distance(r1: np.ndarray, r2: np.ndarray, P: np.ndarray, gamma: float) -> float:
    """EPIC pseudometric (Gleave et al. 2021) between two state rewards R(s), exact on a tabular MDP.

    Coverage: s and a uniform, s' ~ P(.|s, a). Canonical form (definition):
    C(R)(s,a,s') = R(s,a,s') + E[gamma R(s',A,S') - R(s,A,S') - gamma R(S,A,S')], S, S' ~ uniform,
    which for a current-state reward R(s,a,s') = r(s) is gamma (r(s') - E r).
    Returns sqrt((1 - pearson(C(R1), C(R2))) / 2) under the coverage weights, in [0, 1].
    """
    S, A, _ = P.shape

    def _pearson(x, y, w):
        mx, my = (w * x).sum(), (w * y).sum()
        cov = (w * (x - mx) * (y - my)).sum()
        vx, vy = (w * (x - mx) ** 2).sum(), (w * (y - my) ** 2).sum()
        return cov / np.sqrt(vx * vy) if vx > 0 and vy > 0 else 0.0

    w = P / (S * A)
    c1, c2 = _canon(r1, gamma, S, A), _canon(r2, gamma, S, A)
    rho = float(np.clip(_pearson(c1, c2, w), -1.0, 1.0))
    return float(np.sqrt((1 - rho) / 2))


def epic_distance_transitions(r1: np.ndarray, r2: np.ndarray, P: np.ndarray, gamma: float) -> float:
    """EPIC between two rewards R(s, a, s') given as (S, A, S) tables (a state reward r(s) broadcast): the same
    coverage and canonical form as epic_distance, for rewards that read the action and the next state, so a
    learned reward that is the truth plus potential shaping (gamma phi(s') - phi(s)) is at distance 0.
    C(R)(s,a,s') = R(s,a,s') + gamma m(s') - m(s) - gamma E m, m(x) = E_{A,S'} R(x, A, S'), A and S' uniform."""
    S, A, _ = P.shape

    def canon(R: np.ndarray) -> np.ndarray:
        m = R.mean(axis=(1, 2))
        return R + gamma * m[None, None, :] - m[:, None, None] - gamma * m.mean()

    w = (P / (S * A)).reshape(-1)
    x, y = canon(np.asarray(r1, float)).reshape(-1), canon(np.asarray(r2, float)).reshape(-1)
    mx, my = (w * x).sum(), (w * y).sum()
    vx, vy = (w * (x - mx) ** 2).sum(), (w * (y - my) ** 2).sum()
    rho = (w * (x - mx) * (y - my)).sum() / np.sqrt(vx * vy) if vx > 0 and vy > 0 else 0.0
    return float(np.sqrt((1 - float(np.clip(rho, -1.0, 1.0))) / 2))


def _canon(r: np.ndarray, gamma: float, S: int, A: int) -> np.ndarray:
    """C(R)(s,a,s') for R(s,a,s') = r(s): r(s) + E[gamma r(s') - r(s) - gamma r(S)] = gamma (r(s') - E r)."""
    return np.broadcast_to(gamma * (r[None, None, :] - r.mean()), (S, A, S))


def reward_recovery(learned: np.ndarray, true: np.ndarray, P: np.ndarray, gamma: float,
                    mask: np.ndarray | None = None) -> dict[str, float]:
    """Pearson, Spearman and EPIC distance of a learned state reward against the true one."""
    from scipy.stats import pearsonr, spearmanr

    m = np.ones(len(true), bool) if mask is None else mask
    if np.std(learned[m]) == 0:
        pearson = spearman = 0.0
    else:
        pearson, spearman = float(pearsonr(learned[m], true[m])[0]), float(spearmanr(learned[m], true[m])[0])
    return {"pearson": pearson, "spearman": spearman, "epic": epic_distance(learned, true, P, gamma)}


def learned_state_reward(algo, grid, expert_pi: np.ndarray | None = None) -> np.ndarray | None:
    """The algorithm's reward on every cell: a tabular method's table, or a network reward r(s, a, s') read
    where the demos define it, under the expert's actions: r(s) = sum_a pi_E(a|s) r(s, a, s'_a), with a the
    move's index and s'_a its successor cell. (Reading it at the zero action, the "stay" move the
    demos never take, measured an extrapolation: Pearson 0.03 for runs whose imitation return was 0.97.)
    For a state-only reward network this is r(s). `expert_pi`: the demonstrator's policy (default: greedy on
    the true reward, the grid's optimal expert)."""
    if hasattr(algo, "state_reward"):
        return algo.state_reward()
    mdp = grid.mdp
    pi_expert = demonstrator_policy(mdp) if expert_pi is None else expert_pi
    obs = torch.as_tensor(grid.all_observations())
    reward = np.zeros(mdp.n_states)
    try:
        with torch.no_grad():
            for a in range(mdp.n_actions):
                successors = mdp.P[:, a].argmax(1)  # the move's most likely next cell
                acts = torch.full((mdp.n_states, 1), float(a))  # the stored form of an action: its index
                r_a = algo.reward(obs, acts, obs[successors]).reshape(-1).numpy().astype(np.float64)
                reward += pi_expert[:, a] * r_a
    except NotImplementedError:
        return None
    return reward


def learned_transition_reward(algo, grid) -> np.ndarray | None:
    """The learned reward on every (s, a, s') of the grid as an (S, A, S) table: a tabular method's state reward
    broadcast, or the network on each cell, each move (its index) and each cell as next state."""
    S, A = grid.mdp.n_states, grid.mdp.n_actions
    if hasattr(algo, "state_reward"):
        return np.broadcast_to(np.asarray(algo.state_reward(), float)[:, None, None], (S, A, S)).copy()
    obs = torch.as_tensor(grid.all_observations())
    s_idx, a_idx, n_idx = (t.reshape(-1) for t in np.meshgrid(np.arange(S), np.arange(A), np.arange(S), indexing="ij"))
    acts = torch.as_tensor(a_idx[:, None], dtype=torch.float32)
    try:
        with torch.no_grad():
            r = algo.reward(obs[s_idx], acts, obs[n_idx]).reshape(-1).numpy().astype(np.float64)
    except NotImplementedError:
        return None
    return r.reshape(S, A, S)


def learned_termination(algo, grid) -> tuple[np.ndarray, float] | None:
    """What reaching the grid's goal is worth to a method that learns it (DAC's absorbing states, DAC's and AIRL's
    default): the (S, A) rewards r(s, a, s_abs) of each move taken as the one that ends the episode, and the
    reward of each step at s_abs after it. None for a method whose episode end is worth 0 after it (a done mask):
    the tabular goal's convention already. Planning such a reward with the goal worth 0 instead plans a reward the
    method did not learn: AIRL's GridWorld-v0 seed 1 scored 1.00 that way, 0.81 with its own s_abs reward (-0.35 a
    step, less than waiting beside the goal pays)."""
    S, A = grid.mdp.n_states, grid.mdp.n_actions
    obs = torch.as_tensor(grid.all_observations()).repeat_interleave(A, dim=0)
    acts = torch.arange(A, dtype=torch.float32).repeat(S)[:, None]  # the stored form of an action: its index
    learned = algo.termination_reward(obs, acts) if hasattr(algo, "termination_reward") else None
    if learned is None:
        return None
    into, at_absorbing = learned
    return into.reshape(S, A).numpy().astype(np.float64), float(at_absorbing)


# The transfers of a recovered reward (issue 24): the policy optimal for it, planned exactly, under a start
# distribution the demos do not follow and under other dynamics. Potential shaping leaves the optimal policy
# unchanged in any dynamics; a reward that only reproduces the expert's choices in the training MDP need not.
TRANSFER_SLIP = 0.2


def far_start(mdp) -> np.ndarray:
    """The start distribution of the far-start transfer: every episode begins in the live cell farthest from
    the goal (lowest true reward), where the demos' uniform starts put 1/48 of their weight."""
    live_reward = np.where(mdp.terminal, np.inf, mdp.R)
    p0 = np.zeros(mdp.n_states)
    p0[int(np.argmin(live_reward))] = 1.0
    return p0


def planned_return(mdp, reward: np.ndarray, horizon: int, terminal_reward: float = 0.0) -> float:
    """True return, from the MDP's start distribution, of the policy optimal (hard value iteration) for
    `reward`, a state reward or an (S, A, S) table, that pays `terminal_reward` each step at the goal."""
    return expected_return(mdp, value_iteration(mdp, reward, terminal_reward=terminal_reward)[1], mdp.R, horizon)


def transfer_scores(mdp, reward: np.ndarray, horizon: int, terminal_reward: float = 0.0) -> dict[str, float]:
    """The true return of the policy optimal for `reward` in `mdp`, with the optimum's and the uniform random
    policy's in the same MDP, and the normalised (learned - uniform) / (optimum - uniform)."""
    learned = planned_return(mdp, reward, horizon, terminal_reward)
    optimum = planned_return(mdp, mdp.R, horizon)
    uniform = expected_return(mdp, np.full((mdp.n_states, mdp.n_actions), 1.0 / mdp.n_actions), mdp.R, horizon)
    span = optimum - uniform
    return {"return": learned, "optimum": optimum, "uniform": uniform,
            "normalised": (learned - uniform) / span if span > 0 else 0.0}


def grid_recovery_report(algo, grid, horizon: int, temperature: float | None = None) -> dict[str, float] | None:
    """Reward-recovery metrics on a tabular task: correlations and EPIC of the state projection, EPIC on the
    reward as the method defines it (s, a, s'; the headline: invariant to potential shaping), the true return
    of the policy optimal for the learned reward (vs the optimum's and the demonstrator's) in the training MDP,
    from the far start and under slip 0.2, and the demonstrator's log-likelihood under the learned reward's
    soft-optimal policy. `temperature`: the demonstrator's (expert.temperature; None: the greedy optimum)."""
    mdp = grid.mdp
    pi_demonstrator = demonstrator_policy(mdp, temperature)
    learned = learned_state_reward(algo, grid, pi_demonstrator)
    if learned is None:
        return None
    report = reward_recovery(learned, mdp.R, mdp.P, mdp.gamma, mask=~mdp.terminal)
    table = learned_transition_reward(algo, grid)
    termination = None if table is None else learned_termination(algo, grid)
    terminal_reward = 0.0
    if table is not None and termination is not None:  # moves into the goal lead to s_abs, the goal's steps are s_abs's
        into, terminal_reward = termination
        table[:, :, mdp.terminal] = into[:, :, None]
        table[mdp.terminal] = terminal_reward
    planned = learned if table is None else table  # plan on the reward as the method defines it
    if table is not None:  # shaping-invariant, on the reward as the method defines it (state, action, next state)
        truth = np.broadcast_to(np.asarray(mdp.R, float)[:, None, None], table.shape)
        report["epic_transitions"] = epic_distance_transitions(table, truth, mdp.P, mdp.gamma)
    slipped = type(grid)(size=grid.size, goal=grid.goal, slip=TRANSFER_SLIP, gamma=grid.gamma).mdp
    for name, target in (("", mdp), ("far_start_", replace(mdp, p0=far_start(mdp))), ("slip_", slipped)):
        scores = transfer_scores(target, planned, horizon, terminal_reward)
        report[f"{name}return_optimal_for_learned"] = scores["return"]
        report[f"{name}normalised_optimal_for_learned"] = scores["normalised"]
        report[f"{name}return_expert"] = scores["optimum"]
    report["return_demonstrator"] = expected_return(mdp, pi_demonstrator, mdp.R, horizon)
    report["expert_log_likelihood"] = log_likelihood(occupancy(mdp, pi_demonstrator),
                                                     soft_value_iteration(mdp, planned, terminal_reward=terminal_reward)[2])
    return report


# -- behaviour modelling (issue 24, part 3): the zone arena of real trajectories ---------------------------
VISITATION_EPISODES = 200  # Monte-Carlo episodes of a network policy's zone visitation map


def visitation_report(algo, arena, seed: int = 0) -> dict:
    """The zone visitation map of the algorithm's (stochastic) policy in the arena, beside the real animals',
    and its weighted mean error: exact for a tabular policy table (`pi`), else Monte Carlo over
    VISITATION_EPISODES episodes with the global torch RNG restored afterwards (training is not perturbed)."""
    pi = getattr(algo, "pi", None)
    if isinstance(pi, np.ndarray) and pi.shape == (arena.mdp.n_states, arena.mdp.n_actions):
        model = table_visitation(pi, arena)
    else:
        with torch.random.fork_rng():
            model = policy_visitation(algo.act, arena, VISITATION_EPISODES, seed)
    real = arena.real_visitation()
    return {"visitation_error": visitation_error(model, real), "visitation": model.round(6).tolist(),
            "real_visitation": real.round(6).tolist()}
