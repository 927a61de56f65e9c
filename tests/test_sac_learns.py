"""The SAC backend learns a cheap task with its true reward."""

import numpy as np

from irlbench.envs import get_task, make_env
from irlbench.evaluate import evaluate
from irlbench.sac import SAC, EnvStepper, SACConfig


def test_sac_learns_pendulum_with_true_reward():
    # Random policy scores about -1250 on Pendulum-v1; a learned swing-up scores above -400.
    task = get_task("Pendulum-v1")
    env, eval_env = make_env(task), make_env(task)
    cfg = SACConfig(hidden_sizes=(64, 64), lr=1e-3, batch_size=64, learning_starts=500, buffer_size=20_000)
    agent = SAC(3, 1, env.action_space.low, env.action_space.high, cfg, seed=0)
    EnvStepper(env, agent, seed=0).step(5000)
    result = evaluate(lambda o, d: agent.act(o, d), eval_env, 5)
    assert result.return_mean > -400, result.returns
