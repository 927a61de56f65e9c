"""irlbench/data/evaluate.py: the one evaluator (deterministic episodes from fixed seeds, lock-step batches) and
the expert-normalised score."""

import math

import numpy as np
import pytest
from hypothesis import example, given
from hypothesis import strategies as st

from irlbench.data.evaluate import evaluate, lockstep_envs, normalised_score
from irlbench.envs import get_task, make_env

finite = st.floats(min_value=-1e6, max_value=1e6, allow_nan=False)


@given(finite, finite, finite)
@example(0.0, 32768.0, 0.001)  # a case that once failed against the drawn gap
def test_the_normalised_score_is_0_at_random_1_at_the_expert_and_linear_between(ret, random, gap):
    if abs(gap) < 1e-3:
        assert math.isnan(normalised_score(ret, random, random))
        return
    expert = random + gap
    assert normalised_score(random, random, expert) == pytest.approx(0.0, abs=1e-9)
    assert normalised_score(expert, random, expert) == pytest.approx(1.0, rel=1e-9)
    # the slope is 1 / (expert - random) as floats hold it: random + gap loses up to half an ulp of random, which
    # against a small gap can exceed 1e-9 relative (hypothesis found random 32768, gap 0.001: 3.4e-9)
    held_gap = expert - random
    assert normalised_score(ret, random, expert) == pytest.approx((ret - random) / held_gap, rel=1e-9, abs=1e-9)
    assert held_gap == pytest.approx(gap, rel=1e-6, abs=1e-9)  # ... and that is the gap drawn, to float precision


def test_an_unknown_normaliser_gives_nan_not_a_number_that_looks_real():
    assert math.isnan(normalised_score(5.0, None, 10.0)) and math.isnan(normalised_score(5.0, 0.0, None))


def _policy(obs, deterministic):
    """A fixed batched controller of the pendulum: torque against the angular velocity."""
    obs = np.atleast_2d(obs)
    act = np.clip(-0.5 * obs[:, 2:3], -2.0, 2.0)
    return act if len(obs) > 1 else act[0]


def test_lock_step_evaluation_is_the_same_episodes_as_one_at_a_time():
    task = get_task("Pendulum-v1")
    env = make_env(task)
    alone = evaluate(_policy, env, 3, seed_base=123)
    envs = lockstep_envs(env, lambda: make_env(task), 3, batch_act=True)
    together = evaluate(_policy, env, 3, seed_base=123, envs=envs)
    assert np.allclose(alone.returns, together.returns, atol=1e-6)
    assert (alone.lengths == together.lengths).all() and (alone.lengths == task.horizon).all()
    again = evaluate(_policy, make_env(task), 3, seed_base=123)
    assert np.array_equal(alone.returns, again.returns)  # fixed reset seeds: the same episodes every time
    assert lockstep_envs(env, lambda: make_env(task), 3, batch_act=False) is None
