"""Gymnasium Robotics tasks: dict observations flattened one documented way, in envs and in demos."""

import gymnasium as gym
import numpy as np
import pytest

from irlbench.data.files import flatten_dict_observations
from irlbench.envs import get_task, is_mujoco, make_env


@pytest.mark.parametrize("name,obs_dim,act_dim,horizon", [
    ("AntMaze_UMazeDense-v4", 31, 8, 700), ("AntMaze_MediumDense-v4", 31, 8, 1000),
    ("AntMaze_LargeDense-v4", 31, 8, 1000), ("AdroitHandPen-v1", 45, 24, 200)])
def test_robotics_tasks_build_flat(name, obs_dim, act_dim, horizon):
    env = make_env(get_task(name))
    assert env.observation_space.shape == (obs_dim,) and env.action_space.shape == (act_dim,)
    assert env.spec.max_episode_steps == horizon
    assert is_mujoco(env)  # FILTER-style state resets stay possible
    obs, _ = env.reset(seed=0)
    obs, reward, *_ = env.step(env.action_space.sample())
    assert obs.shape == (obs_dim,) and np.isfinite(reward)


def test_antmaze_flattening_is_goal_first_then_observation():
    import gymnasium_robotics

    gym.register_envs(gymnasium_robotics)
    flat, _ = make_env(get_task("AntMaze_UMazeDense-v4")).reset(seed=3)
    raw, _ = gym.make("AntMaze_UMazeDense-v4").reset(seed=3)  # the same state, as a dict
    want = np.concatenate([raw["achieved_goal"], raw["desired_goal"], raw["observation"]])
    assert np.allclose(flat, want)


def test_demo_flattening_matches_gymnasium_flatten():
    space = gym.spaces.Dict({"observation": gym.spaces.Box(-1, 1, (3,)), "achieved_goal": gym.spaces.Box(-1, 1, (2,)),
                             "desired_goal": gym.spaces.Box(-1, 1, (2,))})
    steps = [space.sample() for _ in range(4)]
    batch = {k: np.stack([s[k] for s in steps]) for k in space.spaces}
    ours = flatten_dict_observations(space, batch)
    want = np.stack([gym.spaces.flatten(space, s) for s in steps])
    assert np.allclose(ours, want) and ours.shape == (4, 7)
