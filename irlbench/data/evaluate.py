"""The one evaluator: episodes on the task's true reward, deterministic (mean action) by default.

Evaluation episodes use fixed reset seeds (`EVAL_SEED_BASE + i`), so every evaluation of every
method starts from the same states and repeated runs give identical rows.

Lock-step episodes (`envs`: one env per episode run at once): a policy that acts on a batch of
observations is called once per step for all running episodes instead of once per episode step. The
episodes, seeds and actions are those of the one-at-a-time loop; only the matrix products' rounding
differs (a batched product is not bit-identical to row-by-row ones: ~1e-8 in the actions, measured).
Used for deterministic evaluation only: sampled actions would draw the noise in another order.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

EVAL_SEED_BASE = 1_000_003


ActFn = Callable[[np.ndarray, bool], np.ndarray]
# on_step(episode, obs, action, next_obs, terminated): each step of each episode, for a reader that records them
StepFn = Callable[[int, np.ndarray, np.ndarray, np.ndarray, bool], None]


@dataclass(frozen=True)
class EvalResult:
    returns: np.ndarray
    lengths: np.ndarray
    deterministic: bool

    @property
    def return_mean(self) -> float:
        """Mean episode return."""
        return float(self.returns.mean())

    @property
    def return_std(self) -> float:
        """Standard deviation of the episode returns."""
        return float(self.returns.std())


def evaluate(act: ActFn, env, n_episodes: int, deterministic: bool = True, seed_base: int = EVAL_SEED_BASE,
             envs: Sequence | None = None, on_step: StepFn | None = None) -> EvalResult:
    """Run n episodes of `act(obs, deterministic)` in `env` on its true reward. With `envs` (copies of env, e.g.
    from `lockstep_envs`) and deterministic actions, as many episodes run at once, `act` called on their stacked
    observations: the same episodes (seeds, order of results), ~3x cheaper per step on MuJoCo. `on_step` sees
    every step (e.g. `irlbench inspect`, which reads a learned reward along the evaluator's own episodes)."""
    if envs is not None and len(envs) > 1 and deterministic:
        return _evaluate_lockstep(act, list(envs), n_episodes, seed_base, on_step)
    returns, lengths = np.zeros(n_episodes), np.zeros(n_episodes, dtype=np.int64)
    for i in range(n_episodes):
        obs, _ = env.reset(seed=seed_base + i)
        done, total, steps = False, 0.0, 0
        while not done:
            action = act(obs, deterministic)
            next_obs, reward, terminated, truncated, _ = env.step(action)
            if on_step is not None:
                on_step(i, obs, action, next_obs, bool(terminated))
            obs = next_obs
            total += float(reward)
            steps += 1
            done = terminated or truncated
        returns[i], lengths[i] = total, steps
    return EvalResult(returns, lengths, deterministic)


def _evaluate_lockstep(act: ActFn, envs: list, n_episodes: int, seed_base: int,
                       on_step: StepFn | None = None) -> EvalResult:
    """Episodes i, i+1, ... i+len(envs)-1 at once, one batched `act` per step over those still running."""
    returns, lengths = np.zeros(n_episodes), np.zeros(n_episodes, dtype=np.int64)
    for first in range(0, n_episodes, len(envs)):
        episodes = list(range(first, min(first + len(envs), n_episodes)))
        obs = {i: env.reset(seed=seed_base + i)[0] for i, env in zip(episodes, envs)}
        running = dict(zip(episodes, envs))
        while running:
            actions = act(np.stack([obs[i] for i in running]), True)
            for (i, env), action in zip(list(running.items()), actions):
                next_obs, reward, terminated, truncated, _ = env.step(action)
                if on_step is not None:
                    on_step(i, obs[i], action, next_obs, bool(terminated))
                obs[i] = next_obs
                returns[i] += float(reward)
                lengths[i] += 1
                if terminated or truncated:
                    del running[i]
    return EvalResult(returns, lengths, True)


def lockstep_envs(env, make: Callable[[], Any], n_episodes: int, batch_act: bool) -> list | None:
    """The envs `evaluate` runs episodes on at once: `env` and n_episodes - 1 fresh ones from `make`, or None
    where the policy acts on one observation at a time (`Algorithm.batch_act` false) or one episode is run."""
    if not batch_act or n_episodes < 2:
        return None
    return [env] + [make() for _ in range(n_episodes - 1)]


def normalised_score(ret: float, random_return: float | None, expert_return: float | None) -> float:
    """(return - random) / (expert - random): 0 is the random policy, 1 the expert; NaN if unknown."""
    if random_return is None or expert_return is None or expert_return == random_return:
        return float("nan")
    return (ret - random_return) / (expert_return - random_return)


def random_policy_return(env, n_episodes: int = 10, seed: int = 0) -> EvalResult:
    """Mean return of uniform-random actions (the normalisation's zero)."""
    env.action_space.seed(seed)
    return evaluate(lambda obs, det: env.action_space.sample(), env, n_episodes, deterministic=False,
                    seed_base=EVAL_SEED_BASE + 50_000)
