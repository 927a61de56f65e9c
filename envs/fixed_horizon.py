"""Fixed-horizon episodes, as f-IRL's and rank-game's reference code trains in (`*FH-v0`, mujocoFH.py).

After the first true termination every further step returns the terminal observation, reward 0 and no
termination, until the horizon truncates the episode: the terminal state becomes an absorbing state
whose *learned* reward decides what ending early is worth, instead of an implicit 0 that a reward loss
leaving a constant offset free (f-IRL's covariance loss, rank-game's regression) cannot pin down.
Used for the agent samples handed to the reward step only. The policy's SAC trains on the task's own
terminating env, as the references' SAC does: their wrapper returns done at the true termination, and
their spinning-up SAC stores it (no bootstrap) and resets, so the padded terminal state never enters its
replay buffer (f-IRL common/sac.py `learn_mujoco`, rank-game policy_agent/sac.py). Evaluation stays on
the task's own terminating env and true reward.
"""

from __future__ import annotations

import gymnasium as gym


class FixedHorizon(gym.Wrapper):
    def __init__(self, env, horizon: int):
        super().__init__(env)
        self.horizon = int(horizon)
        self._t = 0
        self._terminal_obs = None

    def reset(self, **kwargs):
        self._t, self._terminal_obs = 0, None
        return self.env.reset(**kwargs)

    def step(self, action):
        self._t += 1
        if self._terminal_obs is not None:  # absorbing: the simulator is not stepped again
            return self._terminal_obs, 0.0, False, self._t >= self.horizon, {"absorbing": True}
        obs, reward, terminated, truncated, info = self.env.step(action)
        if terminated:
            self._terminal_obs = obs
        return obs, reward, False, bool(truncated) or self._t >= self.horizon, info
