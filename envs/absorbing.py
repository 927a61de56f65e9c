"""Absorbing states (Kostrikov et al., DAC, ICLR 2019): unbiased rewards on terminating tasks.

Observations get one indicator dimension (0 for real states). A true termination (not a time
limit) leads to the absorbing state s_abs = [0, ..., 0, 1], which transitions to itself with a
zero action and is never terminal, so its learned reward decides what ending an episode is
worth instead of an implicit zero. The env side is `AbsorbingIndicator` below plus the
stepper's `absorbing=True` bookkeeping; the expert side is `absorbing_transitions`.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import torch


def with_indicator(obs: np.ndarray) -> np.ndarray:
    """Observations with the absorbing-state indicator appended (0: a real state)."""
    obs = np.asarray(obs, dtype=np.float32)
    return np.concatenate([obs, np.zeros(obs.shape[:-1] + (1,), np.float32)], -1)


def is_absorbing(obs: torch.Tensor) -> torch.Tensor:
    """Rows that are the absorbing state (indicator entry, the last, set)."""
    return obs[..., -1] > 0.5


def absorbing_state(dim: int) -> np.ndarray:
    """The absorbing state for observations of `dim` entries (indicator included)."""
    s = np.zeros(dim, np.float32)
    s[-1] = 1.0
    return s


def absorbing_transitions(t: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Expert transitions with indicators; terminated ones lead to s_abs, plus one (s_abs, 0, s_abs) each."""
    obs, nxt = with_indicator(t["obs"]), with_indicator(t["next_obs"])
    term = t["terminated"].astype(bool)
    s_abs = absorbing_state(obs.shape[1])
    nxt[term] = s_abs
    k = int(term.sum())
    out = {"obs": np.concatenate([obs, np.tile(s_abs, (k, 1))]),
           "next_obs": np.concatenate([nxt, np.tile(s_abs, (k, 1))]),
           "terminated": np.zeros(len(obs) + k, dtype=np.float32)}
    for key in ("act", "raw_act"):  # observation-only demos have no actions; raw_act: see ExpertDemos.raw_actions
        if key in t:
            out[key] = np.concatenate([t[key], np.zeros((k, t[key].shape[1]), np.float32)])
    return out


class AbsorbingIndicator(gym.ObservationWrapper):
    """Appends the absorbing-state indicator (0) to the env's observations and widens its space."""

    def __init__(self, env):
        super().__init__(env)
        low, high = env.observation_space.low, env.observation_space.high
        self.observation_space = gym.spaces.Box(np.append(low, 0.0).astype(np.float32),
                                                np.append(high, 1.0).astype(np.float32), dtype=np.float32)

    def observation(self, observation):
        """The env's observation with indicator 0."""
        return with_indicator(observation)
