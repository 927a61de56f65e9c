"""The one evaluator: episodes on the task's true reward, deterministic (mean action) by default.

Evaluation episodes use fixed reset seeds (`EVAL_SEED_BASE + i`), so every evaluation of every
method starts from the same states and repeated runs give identical rows.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

EVAL_SEED_BASE = 1_000_003
ActFn = Callable[[np.ndarray, bool], np.ndarray]


@dataclass(frozen=True)
class EvalResult:
    returns: np.ndarray
    lengths: np.ndarray
    deterministic: bool

    @property
    def return_mean(self) -> float:
        return float(self.returns.mean())

    @property
    def return_std(self) -> float:
        return float(self.returns.std())


def evaluate(act: ActFn, env, n_episodes: int, deterministic: bool = True, seed_base: int = EVAL_SEED_BASE,
             record_state: bool = False) -> EvalResult:
    """Run n episodes of `act(obs, deterministic)` in `env` on its true reward."""
    returns, lengths = np.zeros(n_episodes), np.zeros(n_episodes, dtype=np.int64)
    for i in range(n_episodes):
        obs, _ = env.reset(seed=seed_base + i)
        done, total, steps = False, 0.0, 0
        while not done:
            obs, reward, terminated, truncated, _ = env.step(act(obs, deterministic))
            total += float(reward)
            steps += 1
            done = terminated or truncated
        returns[i], lengths[i] = total, steps
    return EvalResult(returns, lengths, deterministic)


def normalised_score(ret: float, random_return: float | None, expert_return: float | None) -> float:
    """(return - random) / (expert - random): 0 is the random policy, 1 the expert; NaN if unknown."""
    if random_return is None or expert_return is None or expert_return == random_return:
        return float("nan")
    return (ret - random_return) / (expert_return - random_return)


def random_policy_return(env, n_episodes: int = 10, seed: int = 0) -> EvalResult:
    env.action_space.seed(seed)
    return evaluate(lambda obs, det: env.action_space.sample(), env, n_episodes, deterministic=False,
                    seed_base=EVAL_SEED_BASE + 50_000)
