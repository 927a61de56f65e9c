"""`irlbench inspect`: a finished run's learned reward along its own evaluation episodes and along its demos."""

import re

import numpy as np
import pytest
import torch

from irlbench.cli import main
from irlbench.data.evaluate import evaluate, lockstep_envs
from irlbench.envs import get_task, make_env
from irlbench.report.inspect import ending_worth, reward_along


def test_reward_along_gives_per_step_and_discounted_means():
    along = reward_along([np.array([1.0, 1.0, 1.0]), np.array([2.0])], gamma=0.5)
    assert along.steps == 4 and along.per_step == pytest.approx(1.25)
    assert along.discounted == pytest.approx(((1 + 0.5 + 0.25) + 2.0) / 2)  # mean over episodes of sum gamma^t r_t
    ended = reward_along([np.array([1.0, 1.0, 1.0]), np.array([2.0])], gamma=0.5, endings=np.array([-8.0, 0.0]))
    assert ended.discounted == pytest.approx(((1 + 0.5 + 0.25 - 8.0 * 0.125) + 2.0) / 2)  # gamma^T x what ending is worth


def test_ending_is_worth_what_the_method_learned_for_its_absorbing_state():
    class Absorbing:
        def termination_reward(self, obs, act):
            return torch.full((len(obs),), -1.0), 0.5  # r(s_T, a_T, s_abs) and the reward at s_abs each step

    class DoneMask:
        def termination_reward(self, obs, act):
            return None

    eps = [{"obs": np.zeros((3, 2)), "act": np.zeros((3, 1))} for _ in range(2)]
    ended = np.array([True, False])
    np.testing.assert_allclose(ending_worth(Absorbing(), eps, ended, gamma=0.9), [-1.0 + 0.9 * 0.5 / 0.1, 0.0])
    assert ending_worth(DoneMask(), eps, ended, gamma=0.9) is None
    assert ending_worth(Absorbing(), eps, np.array([False, False]), gamma=0.9) is None  # no episode terminated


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
    assert ("ranks the demos above" in out) == (demo_disc > own_disc) and f"per step {demo:.3f} against {own:.3f}" in out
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
