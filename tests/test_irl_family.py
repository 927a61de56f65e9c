"""Losses of ML-IRL, PIRO, f-IRL and rank-game against hand computations, and their shared loop."""

import copy
import math

import numpy as np
import pytest
import torch

from irlbench.algorithms.irl.core import collect_trajectories
from irlbench.algorithms.irl.f_irl import firl_reward_loss
from irlbench.algorithms.irl.ml_irl import ml_irl_loss
from irlbench.algorithms.irl.piro import adapt_mu, proximal_distance
from irlbench.algorithms.irl.rank_game import shaping_targets
from irlbench.common.errors import UserError
from irlbench.core.resolve import resolve_config
from irlbench.run.build import build_algorithm
from irlbench.run.trainer import run_experiment

TINY = {"policy_steps": 100, "agent_trajs": 1, "sac": {"learning_starts": 50, "batch_size": 16, "hidden_sizes": [16, 16]},
        "run": {"eval_every": 100, "eval_episodes": 1}}


def build(algo, tmp_path, **over):
    cfg = resolve_config(algo, "Pendulum-v1", 0, {**TINY, **over})
    return build_algorithm(cfg).algorithm


def test_ml_irl_loss_hand_computed():
    r_agent, r_expert = torch.tensor([1.0, 2.0, 3.0]), torch.tensor([0.5, 1.5])
    assert ml_irl_loss(r_agent, r_expert, 200).item() == pytest.approx(200 * (2.0 - 1.0))


def test_mu_schedule_on_constructed_distances():
    mu, seen = 0.01, []
    for d in [1.0, 1.0, 0.5, 0.1, 0.1, 0.1, 100.0]:  # target 0.5, x = y = 1.5: up above 0.75, down below 1/3
        mu = adapt_mu(mu, d, 0.5, 1.5, 1.5, 1e-3, 10.0)
        seen.append(mu)
    expected = [0.015, 0.0225, 0.0225, 0.015, 0.01, 0.01 / 1.5, 0.01]
    assert seen == pytest.approx(expected)
    assert adapt_mu(9.0, 5.0, 0.5, 1.5, 1.5, 1e-3, 10.0) == 10.0      # clipped above
    assert adapt_mu(1e-3, 0.0, 0.5, 1.5, 1.5, 1e-3, 10.0) == 1e-3     # clipped below
    assert proximal_distance(torch.tensor([3.0, 0.0]), torch.tensor([0.0, 4.0])).item() == pytest.approx(5.0)


def _reward_steps(algo, agent):
    before = copy.deepcopy(algo.reward_net.state_dict())
    metrics = algo.update_reward(agent, algo.expert)
    after = algo.reward_net.state_dict()
    return before, after, metrics


def _fake_agent(algo, seed=0):
    return collect_trajectories(algo.collect_env, algo.sac, 1, 200, False, seed)


def test_piro_intended_penalty_acts_and_released_is_ml_irl(tmp_path):
    intended = build("piro", tmp_path, reward_steps=4, mu_init=5.0, mu_max=10.0, reward_lr=1e-2)
    released = build("piro", tmp_path / "r", variant="as_released", reward_steps=4, mu_init=5.0, reward_lr=1e-2)
    ml = build("ml_irl", tmp_path / "m", reward_steps=4, reward_lr=1e-2)
    for other in (released, ml):
        other.reward_net.load_state_dict(intended.reward_net.state_dict())
    agent = _fake_agent(intended)
    _, w_int, m_int = _reward_steps(intended, agent)
    _, w_rel, m_rel = _reward_steps(released, agent)
    _, w_ml, _ = _reward_steps(ml, agent)
    # as released: the distance is zero at every step and the parameters follow ML-IRL exactly
    assert m_rel["distance"] == 0.0
    assert all(torch.allclose(w_rel[k], w_ml[k]) for k in w_ml)
    assert released.mu == pytest.approx(5.0 / 1.5 ** 4)  # mu only decays
    # as intended: the reward moved, the penalty was non-zero and changed the update
    assert m_int["distance"] > 0
    assert not all(torch.allclose(w_int[k], w_ml[k]) for k in w_ml)


def test_piro_intended_penalty_shrinks_the_step(tmp_path):
    strong = build("piro", tmp_path / "s", reward_steps=5, mu_init=10.0, mu_min=10.0, reward_lr=1e-2)
    weak = build("piro", tmp_path / "w", reward_steps=5, mu_init=1e-3, mu_max=1e-3, reward_lr=1e-2)
    weak.reward_net.load_state_dict(strong.reward_net.state_dict())
    agent = _fake_agent(strong)
    d_strong = strong.update_reward(agent, strong.expert)["distance"]
    d_weak = weak.update_reward(agent, weak.expert)["distance"]
    assert d_strong < d_weak


def test_firl_covariance_loss_hand_computed():
    logits = torch.tensor([[0.0, 1.0], [2.0, 0.0]])
    rewards = torch.tensor([[1.0, 2.0], [3.0, 4.0]])
    for div, h in [("fkl", np.exp), ("rkl", lambda l: l), ("js", lambda l: np.log1p(np.exp(l)))]:
        t1 = -np.array([h(0.0) + h(1.0), h(2.0) + h(0.0)])
        t2 = np.array([3.0, 7.0])
        expected = ((t1 * t2).mean() - t1.mean() * t2.mean()) / 2
        assert firl_reward_loss(logits, rewards, div, 2).item() == pytest.approx(expected, rel=1e-5)


def test_rank_targets_exp_beta_closed_form():
    assert shaping_targets("exp-n1", 10, 6) == pytest.approx([-10, -4.26, 0.43, 4.28, 7.42, 10], abs=0.01)
    assert shaping_targets("exp-n2", 10, 6) == pytest.approx([-10, -2.37, 2.74, 6.16, 8.46, 10], abs=0.01)
    assert list(np.trunc(shaping_targets("exp-n1", 10, 6))) == [-10, -4, 0, 4, 7, 10]
    assert shaping_targets("linear", 10, 3) == pytest.approx([-10, 0, 10])
    beta = 2.0
    lam = np.linspace(0, 1, 4)
    closed = -10 * (1 + math.e ** beta) / (math.e ** beta - 1) + 20 / (math.e ** beta - 1) * np.exp(beta * lam)
    assert shaping_targets("exp-2", 10, 4) == pytest.approx(closed)
    with pytest.raises(UserError, match="unknown shaping"):
        shaping_targets("cubic", 10, 3)


def test_rank_mixup_interpolates_time_aligned(tmp_path):
    algo = build("rank_pal", tmp_path)
    agent = _fake_agent(algo)
    x_agent = algo.inputs(agent)
    x, y = algo.mixup(x_agent, 2000)
    # every mixed row lies on a segment between an agent state and an expert state at the same t
    assert x.shape == (2000, 3) and set(np.round(y.numpy(), 2)) <= set(np.round(algo.targets.numpy(), 2))
    lo = torch.minimum(x_agent.min(1).values.min(0).values, algo.inputs(algo.expert).min(1).values.min(0).values)
    hi = torch.maximum(x_agent.max(1).values.max(0).values, algo.inputs(algo.expert).max(1).values.max(0).values)
    assert ((x >= lo - 1e-5) & (x <= hi + 1e-5)).all()
    vanilla = build("rank_pal", tmp_path / "v", ranking="vanilla")
    assert vanilla.targets.tolist() == [-10.0, 10.0]


def test_collection_pads_after_termination_unless_ignoring_done(tmp_path):
    from irlbench.envs import get_task, make_env
    from irlbench.sac.agent import SAC, SACConfig

    task = get_task("InvertedPendulum-v4")
    env = make_env(task)
    agent = SAC(4, 1, env.action_space.low, env.action_space.high, SACConfig(hidden_sizes=(8,), buffer_size=10), seed=0)
    padded = collect_trajectories(env, agent, 2, 50, ignore_done=False, seed=0)
    assert padded.obs.shape == (2, 50, 4)
    n = int(padded.mask[0].sum())
    assert n < 50  # a random policy drops the pole quickly
    assert torch.equal(padded.obs[0, n:], padded.next_obs[0, n - 1].expand(50 - n, 4))
    ignoring = collect_trajectories(env, agent, 1, 50, ignore_done=True, seed=0)
    assert int(ignoring.mask.sum()) == 50


def test_agent_pair_offbyone_option(tmp_path):
    algo = build("ml_irl", tmp_path, agent_pair_offbyone=True)
    agent = _fake_agent(algo)
    pairs = algo.agent_pairs(agent)
    assert torch.equal(pairs["obs"], agent.flat()["next_obs"])


@pytest.mark.parametrize("algo", ["ml_irl", "piro", "f_irl", "rank_pal", "rank_ral"])
def test_smoke_run_each_method(algo, results):
    over = {**TINY, "disc_steps": 5} if algo == "f_irl" else TINY
    _, rows = run_experiment(algo, "Pendulum-v1", 0, over, 200, "smoke", results, progress=False)
    assert len(rows) == 3 and int(rows[-1]["env_steps"]) == 200 + 2 * 200  # policy + collection steps


def test_rank_pal_pref_builds_offline_levels(tmp_path):
    algo = build("rank_pal", tmp_path, ranking="pref", pref_levels=3, pref_episodes_per_level=1)
    assert len(algo.pref) == 3
    assert [k for _, k, _ in algo.pref] == pytest.approx(list(shaping_targets("exp-n1", 10, 4)[:-1]))
    assert algo.pref_loss().item() > 0


def test_learned_reward_is_exposed(tmp_path):
    algo = build("piro", tmp_path)
    obs, act = torch.randn(4, 3), torch.randn(4, 1)
    assert algo.reward(obs, act, obs).shape == (4,)
    with pytest.raises(NotImplementedError):
        build_algorithm(resolve_config("bc", "Pendulum-v1", 0)).algorithm.reward(obs, act, obs)


def test_iteration_reports_its_phases(tmp_path):
    algo = build("ml_irl", tmp_path)
    info = algo.train_iteration(algo.cfg.policy_steps)  # one full outer iteration
    phases = {k: v for k, v in info.metrics.items() if k.startswith("time_")}
    assert set(phases) == {"time_policy_updates_s", "time_policy_env_steps_s", "time_rollouts_s", "time_reward_step_s"}
    assert all(v >= 0 for v in phases.values()) and phases["time_policy_updates_s"] > 0


def test_phase_times_accumulate_and_reset():
    import time

    from irlbench.common.timing import PhaseTimes

    t = PhaseTimes()
    f = t.timed("work", lambda x: time.sleep(0.01) or x + 1)
    assert f(1) == 2 and f(2) == 3
    with t.phase("other"):
        pass
    out = t.pop()
    assert out["time_work_s"] >= 0.02 and set(out) == {"time_work_s", "time_other_s"} and t.pop() == {}


def test_fixed_horizon_wrapper_repeats_the_terminal_state_to_the_horizon():
    import numpy as np

    from irlbench.envs import get_task, make_env
    from irlbench.envs.fixed_horizon import FixedHorizon

    env = FixedHorizon(make_env(get_task("Hopper-v4")), horizon=300)
    obs, _ = env.reset(seed=0)
    env.action_space.seed(0)
    t, terminal, flags = 0, None, []
    while True:
        obs, reward, terminated, truncated, info = env.step(np.ones(3))  # full torque: the hopper falls
        t += 1
        flags.append(terminated)
        if info.get("absorbing"):
            terminal = obs if terminal is None else terminal
            assert reward == 0.0 and np.array_equal(obs, terminal)
        if truncated:
            break
    assert t == 300 and not any(flags) and terminal is not None


def test_fixed_horizon_samples_count_only_the_steps_that_stepped_the_simulator():
    import numpy as np

    from irlbench.algorithms.irl.core import collect_trajectories
    from irlbench.envs import get_task, make_env
    from irlbench.envs.fixed_horizon import FixedHorizon

    falls = type("FullTorque", (), {"act": lambda self, obs: np.ones(3)})()  # the hopper falls within ~100 steps
    samples = collect_trajectories(FixedHorizon(make_env(get_task("Hopper-v4")), 300), falls, 2, 300, False, seed=0)
    assert samples.n_steps == 600  # the reward step sees every episode to the horizon
    assert 0 < samples.simulator_steps < 300  # but the budget counts only the steps before each fall


def test_f_irl_and_rank_game_hand_the_reward_step_fixed_horizon_samples_and_train_sac_on_terminations(tmp_path):
    # the references' SAC stores done at the true termination and resets (f-IRL common/sac.py, rank-game
    # policy_agent/sac.py): only the reward step's samples are fixed-horizon ones
    from irlbench.core.resolve import resolve_config
    from irlbench.envs.fixed_horizon import FixedHorizon

    def build(algo, **over):
        return build_algorithm(resolve_config(algo, "Hopper-v4", 0, over)).algorithm

    for algo in ("f_irl", "rank_pal", "rank_ral"):
        a = build(algo)
        assert isinstance(a.collect_env, FixedHorizon) and not isinstance(a.stepper.env, FixedHorizon), algo
        a.stepper.step(300)  # uniform-random warm-up actions: the hopper falls within a few dozen steps
        terminated = a.sac.buffer.terminated[: len(a.sac.buffer)]
        assert terminated.sum() >= 2, algo  # each fall is stored as a termination, and the episode restarts
    for algo, over in (("ml_irl", {}), ("piro", {}), ("f_irl", {"fixed_horizon": False})):
        a = build(algo, **over)
        assert not isinstance(a.stepper.env, FixedHorizon) and not isinstance(a.collect_env, FixedHorizon), algo


def test_expert_trajectories_count_an_early_terminal_state_to_the_horizon_in_fixed_horizon_mode():
    import dataclasses

    import numpy as np

    from irlbench.algorithms.irl.core import expert_trajectories
    from irlbench.envs import get_task
    from tests.conftest import make_demos

    demos = make_demos(n_eps=2, T=5)
    demos.terminations[4] = True  # the first episode falls at its last step
    ctx = type("Ctx", (), {"demos": demos, "expert_demos": demos, "task": dataclasses.replace(get_task("Pendulum-v1"), horizon=8),
                           "obs_dim": 3, "act_dim": 1})()
    raw, fixed = expert_trajectories(ctx), expert_trajectories(ctx, fixed_horizon=True)
    assert raw.mask[0].tolist() == [1] * 5 + [0] * 3 and fixed.mask[0].tolist() == [1] * 8
    assert fixed.mask[1].tolist() == [1] * 5 + [0] * 3  # a time-limit end is no termination
    assert np.array_equal(fixed.obs[0, 7].numpy(), demos.observations[5])  # the terminal state repeats


def test_firl_reward_step_raises_the_reward_where_the_discriminator_sees_the_expert(tmp_path):
    # the whole update (discriminator, its logits, the covariance step), not only the loss formula: after it the
    # reward of expert states must rise relative to the agent's (a sign error in the density ratio lowers it)
    algo = build("f_irl", tmp_path, disc_steps=20, reward_steps=5, reward_lr=1e-2)
    agent = _fake_agent(algo)
    expert_states = algo.expert.next_obs.reshape(-1, algo.expert.next_obs.shape[-1])

    def gap():
        with torch.no_grad():
            r_e = algo.reward_net(expert_states, torch.zeros(len(expert_states), 1)).mean()
            r_a = algo.reward_net(agent.flat()["next_obs"], agent.flat()["act"]).mean()
        return (r_e - r_a).item()

    before = gap()
    algo.update_reward(agent, algo.expert)
    assert gap() > before + 1.0  # measured: -0.12 -> 2.98; with the density ratio's sign flipped -> -4.44


@pytest.mark.parametrize("algo", ["rank_pal", "rank_ral"])
def test_rank_game_reward_step_ranks_the_expert_above_the_agent(tmp_path, algo):
    # the regression towards the ranking targets (agent -> -bound, expert -> +bound) through the whole update
    learner = build(algo, tmp_path, max_epochs=40, patience=40, epochs=40, batch_size=256, reward_lr=1e-2)
    agent = _fake_agent(learner)
    learner.update_reward(agent, learner.expert)
    with torch.no_grad():
        expert_x = learner.inputs(learner.expert)
        r_expert = learner.reward_net.body(expert_x.reshape(-1, expert_x.shape[-1]))
        r_agent = learner.reward_net.body(agent.flat()["next_obs"])
    # measured: expert 7.5 / 6.9, agent -6.7 / -5.8 (pal / ral); towards the negated targets the order reverses
    assert r_expert.mean() > r_agent.mean() + 5
