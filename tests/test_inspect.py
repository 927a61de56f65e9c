"""`irlbench inspect`: a finished run's learned reward along its own evaluation episodes and along its demos."""

import re

import numpy as np
import pytest
import torch

from irlbench.cli import main
from irlbench.data.evaluate import evaluate, lockstep_envs
from irlbench.envs import get_task, make_env
from irlbench.report.inspect import ending_worth, reward_along, with_endings


def test_reward_along_gives_per_step_and_discounted_means():
    along = reward_along([np.array([1.0, 1.0, 1.0]), np.array([2.0])], gamma=0.5)
    assert along.steps == 4 and along.per_step == pytest.approx(1.25)
    assert along.discounted == pytest.approx(((1 + 0.5 + 0.25) + 2.0) / 2)  # mean over episodes of sum gamma^t r_t
    ended = reward_along([np.array([1.0, 1.0, 1.0]), np.array([2.0])], gamma=0.5, endings=np.array([-8.0, 0.0]))
    assert ended.discounted == pytest.approx(((1 + 0.5 + 0.25 - 8.0 * 0.125) + 2.0) / 2)  # gamma^T x what ending is worth


def test_a_terminating_move_and_the_steps_after_are_read_as_the_method_learned_them():
    class Absorbing:  # DAC: r(s_T, a_T, s_abs) = -1 for the move that ends it, 0.5 a step at s_abs after
        def termination_reward(self, obs, act):
            return torch.full((len(obs),), -1.0), 0.5

    class NoNextValue:  # IQ-Learn: Q(s_T, a_T) = obs[0] + 7 for that move, 0 after (a done mask)
        def termination_reward(self, obs, act):
            return obs[:, 0] + 7.0, 0.0

    class DoneMask:
        def termination_reward(self, obs, act):
            return None

    eps = [{"obs": np.full((3, 2), float(i)), "act": np.zeros((3, 1))} for i in range(2)]
    rewards = [np.array([1.0, 2.0, 3.0]), np.array([4.0, 5.0, 6.0])]
    ended = np.array([True, False])
    got, stay = with_endings(Absorbing(), eps, rewards, ended)
    np.testing.assert_allclose(got[0], [1.0, 2.0, -1.0])  # the last move leads to s_abs, not to s_T
    np.testing.assert_allclose(got[1], [4.0, 5.0, 6.0])   # cut by the time limit: its last move stands
    assert stay == 0.5
    np.testing.assert_allclose(ending_worth(ended, stay, gamma=0.9), [0.5 / 0.1, 0.0])
    along = reward_along(got, 0.9, ending_worth(ended, stay, 0.9))
    # s_abs pays from step T = 3 on: gamma^3 * 0.5 / (1 - gamma), after the move into it at step 2
    assert along.discounted == pytest.approx(((1 + 0.9 * 2 - 0.81 * 1 + 0.729 * 5.0) + (4 + 0.9 * 5 + 0.81 * 6)) / 2)
    got, stay = with_endings(NoNextValue(), eps, rewards, ended)
    np.testing.assert_allclose(got[0], [1.0, 2.0, 7.0])
    assert stay is None and ending_worth(ended, stay, 0.9) is None
    assert rewards[0][-1] == 3.0  # the caller's arrays are left as they were
    assert with_endings(DoneMask(), eps, rewards, ended) == (rewards, None)
    assert with_endings(Absorbing(), eps, rewards, np.array([False, False])) == (rewards, None)


def test_iq_learns_terminating_move_is_its_q_without_a_next_value():
    from irlbench.core.resolve import resolve_config
    from irlbench.run.build import build_algorithm

    algo = build_algorithm(resolve_config("iq_learn", "Pendulum-v1", 0, {"sac": {"hidden_sizes": [8, 8]}})).algorithm
    obs, act = torch.randn(5, 3), torch.rand(5, 1) * 2 - 1
    into, stay = algo.termination_reward(obs, act)
    with torch.no_grad():
        q = torch.stack(list(algo.sac.critic(obs, act))).mean(0)
    torch.testing.assert_close(into, q)
    assert stay == 0.0
    # a move that continues pays Q - gamma V(s'), which differs: V of the next state is read there
    assert not torch.allclose(algo.reward(obs, act, obs + 1.0), into)


def test_a_step_reader_sees_every_step_and_changes_no_result():
    task = get_task("InvertedPendulum-v4")
    env = make_env(task)
    rng = np.random.default_rng(0)
    weights = rng.normal(size=(4, 1))

    def act(obs, deterministic):
        return np.tanh(np.asarray(obs) @ weights) * 3.0

    seen: dict[int, int] = {}
    plain = evaluate(act, env, 3)
    for envs in (None, lockstep_envs(env, lambda: make_env(task), 3, True)):
        seen.clear()
        read = evaluate(act, env, 3, envs=envs, on_step=lambda i, *rest: seen.__setitem__(i, seen.get(i, 0) + 1))
        assert [seen[i] for i in range(3)] == list(read.lengths)
        np.testing.assert_allclose(read.returns, plain.returns, rtol=1e-6)


def test_inspect_reproduces_the_last_evaluation_and_reads_the_reward(results, capsys):
    assert main(["run", "--algo", "gail", "--env", "Pendulum-v1", "--steps", "1500", "--set", "run.eval_every=500",
                 "--set", "run.eval_episodes=3", "--results", str(results), "--no-progress"]) == 0
    folder = results / "runs" / "gail" / "Pendulum-v1" / "seed0"
    final = float((folder / "evals.csv").read_text().splitlines()[-1].split(",")[10])
    capsys.readouterr()
    assert main(["inspect", str(folder), "--episodes", "3"]) == 0
    out = capsys.readouterr().out
    assert float(re.search(r"normalised (-?\d+\.\d+)", out).group(1)) == pytest.approx(final, abs=5e-4)
    own = float(re.search(r"along them: learned reward per step (-?\d+\.\d+)", out).group(1))
    demo = float(re.search(r"the demos it was handed \(10 episodes, 2000 steps\): learned reward per step (-?\d+\.\d+)",
                           out).group(1))
    assert "ending is worth 0 after (a done mask)" in out  # Pendulum never terminates; GAIL has no absorbing state
    own_disc = float(re.search(r"along them: .*?discounted (-?\d+\.\d+) per episode", out).group(1))
    demo_disc = float(re.search(r"the demos it was handed .*?discounted (-?\d+\.\d+) per episode", out).group(1))
    assert ("ranks the demos above" in out) == (demo_disc > own_disc)
    first, second = (demo, own) if demo_disc > own_disc else (own, demo)  # the verdict names its first side first
    assert f"per step {first:.3f} against {second:.3f}" in out
    assert main(["inspect", str(folder), "--episodes", "5"]) == 0  # more episodes: the first 3 are the evaluation's
    first = float(re.search(r"its first 3, the run's last evaluation: (-?\d+\.\d+)", capsys.readouterr().out).group(1))
    assert first == pytest.approx(final, abs=5e-4)


def test_inspect_of_a_method_without_a_reward_and_bad_input(results, capsys):
    assert main(["run", "--algo", "bc", "--env", "Pendulum-v1", "--steps", "100", "--set", "updates_per_iteration=100",
                 "--set", "run.eval_every=100", "--set", "run.eval_episodes=2", "--results", str(results),
                 "--no-progress"]) == 0
    folder = results / "runs" / "bc" / "Pendulum-v1" / "seed0"
    capsys.readouterr()
    assert main(["inspect", str(folder), "--episodes", "2"]) == 0
    assert "bc learns no reward: nothing more to read" in capsys.readouterr().out
    assert main(["inspect", str(folder), "--episodes", "0"]) == 2
    assert "--episodes must be a positive integer, got 0" in capsys.readouterr().err
    assert main(["inspect", str(results / "nowhere")]) == 2
    assert "not a run folder" in capsys.readouterr().err
