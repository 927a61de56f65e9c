"""The SAC backend learns a cheap task with its true reward."""

import numpy as np
import pytest

from irlbench.envs import get_task, make_env
from irlbench.evaluate import evaluate
from irlbench.sac import SAC, EnvStepper, SACConfig


def test_sac_learns_pendulum_with_true_reward():
    # Random policy scores about -1250 on Pendulum-v1; a learned swing-up scores above -400. Measured with the
    # hand-derived update, seeds 0-4: -192/-197/-194/-197/-197 at 6000 steps; at 5000 some seeds have not
    # swung up yet (-859/-197/-440/-350/-577; the autograd update: -196/-198/-197/-194/-1051).
    task = get_task("Pendulum-v1")
    env, eval_env = make_env(task), make_env(task)
    cfg = SACConfig(hidden_sizes=(64, 64), lr=1e-3, batch_size=64, learning_starts=500, buffer_size=20_000)
    agent = SAC(3, 1, env.action_space.low, env.action_space.high, cfg, seed=0)
    EnvStepper(env, agent, seed=0).step(6000)
    result = evaluate(lambda o, d: agent.act(o, d), eval_env, 5)
    assert result.return_mean > -400, result.returns


@pytest.mark.slow
def test_bf16_sac_learns_like_fp32():
    """bf16 matrix products (sac.precision=bf16) are kept only if learning is unchanged: same seeds, same
    budget, both precisions learn the swing-up, and their mean scores agree within seed noise.
    Measured at 7000 steps, seeds 0-2: fp32 -194.1/-194.5/-193.9, bf16 -194.4/-195.5/-322.8 (seeds 0-7 at
    8000: fp32 -190.9..-195.3, bf16 -192.3..-194.7 but seed 2 at -318.3; both dip on the same seeds on the
    way, e.g. seed 6 at 6000: fp32 -1469.7, bf16 -1276.1)."""
    from irlbench.sac import SACConfig as Cfg

    task = get_task("Pendulum-v1")
    scores = {"fp32": [], "bf16": []}
    for seed in range(3):
        for precision in scores:
            env, eval_env = make_env(task), make_env(task)
            cfg = Cfg(lr=1e-3, batch_size=64, learning_starts=500, buffer_size=20_000, precision=precision)
            agent = SAC(3, 1, env.action_space.low, env.action_space.high, cfg, seed=seed)
            EnvStepper(env, agent, seed=seed).step(7000)
            scores[precision].append(evaluate(lambda o, d: agent.act(o, d), eval_env, 5).return_mean)
    assert min(scores["bf16"]) > -400 and min(scores["fp32"]) > -400, scores
    # seed noise: the larger of the fp32 seeds' spread and a 5-episode mean's spread at a learned swing-up
    # (episode returns spread ~55 there, so ~25 for the mean of 5)
    noise = max(np.std(scores["fp32"]), 25.0)
    assert abs(np.mean(scores["bf16"]) - np.mean(scores["fp32"])) <= 3 * noise, scores
