"""Discrete action spaces end to end: the task specs say which tasks have them, the online base trains the discrete
SAC there, and every method either runs such a task or refuses it in one line before a run folder is written."""

import numpy as np
import pytest

from irlbench.common.errors import UserError
from irlbench.core import registry
from irlbench.core.resolve import resolve_config
from irlbench.envs import get_task, make_env, task_names
from irlbench.run.build import build_algorithm
from irlbench.run.folder import read_rows
from irlbench.run.trainer import run_experiment
from irlbench.sac.discrete import DiscreteSAC, n_discrete_actions

CHEAP = ["Pendulum-v1", "InvertedPendulum-v4", "CartPole-v1", "Acrobot-v1", "GridWorld-v0", "LunarLanderContinuous-v3"]
DISCRETE = [n for n in task_names() if get_task(n).discrete]


@pytest.mark.parametrize("task", CHEAP)
def test_a_task_declares_the_action_space_its_env_has(task):
    spec = get_task(task)
    assert spec.discrete == (n_discrete_actions(make_env(spec).action_space) is not None)


def test_the_discrete_tasks_include_cartpole_and_acrobot():
    assert {"CartPole-v1", "Acrobot-v1"} <= set(DISCRETE)


def test_an_unknown_action_space_kind_in_a_task_spec_is_one_line():
    from irlbench.envs import TaskSpec

    with pytest.raises(UserError, match=r"^task T: actions must be one of box, discrete, got 'multi'$"):
        TaskSpec(name="T", actions="multi")


@pytest.mark.parametrize("algo", [n for n in registry.algorithm_names() if not registry.ALGORITHMS[n].tabular])
def test_every_method_runs_a_discrete_task_or_refuses_it_in_one_line(algo):
    entry = registry.ALGORITHMS[algo]
    if entry.discrete:
        assert resolve_config(algo, "CartPole-v1", 0).task.discrete
        return
    with pytest.raises(UserError) as info:
        resolve_config(algo, "CartPole-v1", 0)
    message = str(info.value)
    assert "\n" not in message and f"{algo} does not run on a Discrete action space like CartPole-v1's" in message
    takers = [n for n in registry.algorithm_names() if registry.ALGORITHMS[n].discrete]
    assert message.endswith(f"methods that do: {', '.join(takers)}") and {"bc", "sac"} <= set(takers)


def test_the_online_base_builds_the_discrete_sac_on_a_discrete_task_and_acts_with_indices():
    built = build_algorithm(resolve_config("sac", "CartPole-v1", 0))
    agent = built.algorithm.sac
    assert isinstance(agent, DiscreteSAC) and agent.n_actions == 2
    assert built.algorithm.ctx.act_dim == 1 and built.algorithm.ctx.n_actions == 2
    one = built.algorithm.act(np.zeros(4, np.float32), True)
    assert one.shape == () and int(one) in (0, 1)
    assert built.algorithm.act(np.zeros((3, 4), np.float32), False).shape == (3,)


def test_sac_learns_to_balance_cartpole_and_its_run_resumes_identically(results, interrupt):
    """3000 env steps (1000 random): the return rises well past the random policy's ~9 (125 here); a run stopped
    after its second iteration resumes to the same rows."""
    over = {"run": {"eval_every": 1000, "eval_episodes": 5, "chunk": 500, "checkpoint_every": 500}}
    _, rows = run_experiment("sac", "CartPole-v1", 0, over, 3000, "ref", results, progress=False)
    returns = [float(r["return_mean"]) for r in rows]
    assert returns[0] < 20 and returns[-1] > 60, returns
    interrupt("sac", "CartPole-v1", over, 3000, "crash", results, at=5)  # past the checkpoint at 2000 env steps
    folder, resumed = run_experiment("sac", "CartPole-v1", 0, over, 3000, "crash", results, progress=False)
    strip = [{k: v for k, v in r.items() if k != "wall_s"} for r in rows]
    assert [{k: v for k, v in r.items() if k != "wall_s"} for r in resumed] == strip
    assert len(read_rows(folder / "evals.csv")) == len(rows)


def test_a_ppo_expert_of_a_discrete_task_is_exported_as_the_categorical_policy_sb3_acts_with(tmp_path):
    from dataclasses import replace

    import torch
    from stable_baselines3 import PPO

    from irlbench.experts.pipeline import ensure_expert
    from irlbench.experts.ppo_expert import _ppo_policy_export
    from irlbench.sac.discrete import CategoricalPolicy

    env = make_env(get_task("Acrobot-v1"))
    model = PPO("MlpPolicy", env, seed=0, device="cpu", policy_kwargs=dict(net_arch=dict(pi=[16, 16], vf=[16, 16])))
    policy = _ppo_policy_export(model, None, env)
    assert isinstance(policy, CategoricalPolicy) and policy.arch["n_actions"] == 3
    obs = np.random.default_rng(0).uniform(-1, 1, (64, 6)).astype(np.float32)
    ours = policy.choose(torch.as_tensor(obs), deterministic=True).numpy()
    assert (ours == model.predict(obs, deterministic=True)[0]).all()
    task = get_task("CartPole-v1")
    small = replace(task, expert=replace(task.expert, algo="ppo", steps=2048, eval_every=2048, n_demos=2,
                                         confirm_episodes=0, ppo={"n_steps": 512, "batch_size": 64}))
    demos = ensure_expert(small, out=tmp_path / "expert", progress=False, work_root=tmp_path / "work")  # trains, exports
    assert demos.actions.shape[1] == 1 and set(np.unique(demos.actions)) <= {0.0, 1.0}
    normalised = replace(small, expert=replace(small.expert, ppo={"normalize_obs": True}))
    with pytest.raises(UserError, match="normalize_obs is for box tasks"):
        ensure_expert(normalised, out=tmp_path / "other", progress=False, work_root=tmp_path / "work2")
    assert not (tmp_path / "other").exists() and not (tmp_path / "work2").exists()


def test_the_committed_cartpole_expert_is_a_categorical_policy_whose_demos_hold_indices():
    from irlbench.data.files import load_demos
    from irlbench.data.policy_file import load_policy
    from irlbench.sac.discrete import CategoricalPolicy

    task = get_task("CartPole-v1")
    demos = load_demos(str(task.expert_dir / "demos.npz"))
    assert isinstance(load_policy(task.expert_dir), CategoricalPolicy)
    assert demos.actions.shape[1] == 1 and set(np.unique(demos.actions)) <= {0.0, 1.0}
    assert demos.meta["expert_return_mean"] > 450


def test_demos_with_an_action_outside_the_discrete_space_are_refused_in_one_line():
    from irlbench.data.files import load_demos

    demos = load_demos(str(get_task("CartPole-v1").expert_dir / "demos.npz"))
    demos.actions[3, 0] = 2.0
    with pytest.raises(UserError, match=r"actions must be indices 0\.\.1 of task CartPole-v1's 2 discrete actions; "
                                        r"found values 0\.\.2$"):
        demos.check_task("CartPole-v1", 4, 1, n_actions=2)
    demos.actions[3, 0] = 0.5
    with pytest.raises(UserError, match=r"not all whole$"):
        demos.check_task("CartPole-v1", 4, 1, n_actions=2)


def test_gail_reads_a_discrete_action_one_hot_beside_the_state():
    import torch

    gail = build_algorithm(resolve_config("gail", "CartPole-v1", 0)).algorithm
    assert isinstance(gail.sac, DiscreteSAC) and gail.action_width == 2
    batch = {"obs": torch.zeros(3, 4), "act": torch.tensor([[0.0], [1.0], [1.0]]), "next_obs": torch.zeros(3, 4)}
    x = gail.disc_input(batch)
    assert x.shape == (3, 6) and x[:, 4:].tolist() == [[1.0, 0.0], [0.0, 1.0], [0.0, 1.0]]
    assert gail.policy_reward(batch).shape == (3,)
    info = gail.train_iteration(1200)  # past learning_starts: the discrete SAC steps on GAIL's reward
    assert info.updates > 0 and "disc_loss" in info.metrics


def test_airl_reads_g_on_the_one_hot_and_log_pi_exactly_from_the_categorical_policy():
    import torch

    airl = build_algorithm(resolve_config("airl", "CartPole-v1", 0)).algorithm
    assert isinstance(airl.sac, DiscreteSAC) and airl.sac.absorbing and airl.obs_dim == 5
    b = {"obs": torch.zeros(2, 5), "act": torch.tensor([[0.0], [1.0]]), "next_obs": torch.zeros(2, 5),
         "terminated": torch.zeros(2)}
    log_pi = airl.sac.actor(b["obs"]).gather(1, torch.tensor([[0], [1]]))[:, 0]
    assert torch.allclose(airl.logits(b), airl.shaped(b) - log_pi.detach())
    g_in = torch.cat([b["obs"], torch.eye(2)], -1)
    assert torch.allclose(airl.g_value(b), airl.g(g_in).squeeze(-1))


def test_iq_learn_on_a_discrete_task_is_the_actor_free_soft_q_form():
    import torch

    from irlbench.sac.soft_q import SoftQAgent

    iq = build_algorithm(resolve_config("iq_learn", "CartPole-v1", 0)).algorithm
    assert isinstance(iq.sac, SoftQAgent) and not hasattr(iq.sac, "actor")
    obs = torch.randn(5, 4)
    q = iq.sac.critics[0](obs)
    alpha = float(iq.sac.alpha)
    assert torch.allclose(iq.value(obs), alpha * torch.logsumexp(q / alpha, -1))
    act = torch.tensor([[0.0], [1.0], [1.0], [0.0], [1.0]])
    assert torch.allclose(iq.reward(obs, act, obs), q.gather(1, act.long())[:, 0] - iq.sac.cfg.gamma * iq.value(obs))
    iq.train_iteration(1000)
    info = iq.train_iteration(1000)  # past learning_starts (1280): critic steps, no actor step
    assert info.updates > 0 and "iq_loss" in info.metrics and "actor_loss" not in info.metrics


def test_p2il_on_a_discrete_task_is_its_objective_over_the_soft_q_values_by_hand():
    """P2IL's sil_port loss on the soft-Q agent: r_w on (s, one-hot a), Q(s, a) read off the critic's row,
    V = alpha logsumexp(Q / alpha) of the expert states, y = (1 - d) gamma V_target(s'); then the objective
    -E_E[r] + sum_c w_c delta_c + (1 - gamma) E_E[V] + 0.5 E_c[r^2], w = softmax(tau delta), written out here."""
    import torch

    from irlbench.sac.soft_q import SoftQAgent

    p2il = build_algorithm(resolve_config("p2il", "CartPole-v1", 0)).algorithm
    assert isinstance(p2il.sac, SoftQAgent) and p2il.action_width == 2
    g = torch.Generator().manual_seed(0)
    batch = lambda n: {"obs": torch.randn(n, 4, generator=g), "act": torch.tensor([[0.0], [1.0], [1.0]][:n]),
                       "next_obs": torch.randn(n, 4, generator=g), "terminated": torch.tensor([0.0, 1.0, 0.0][:n])}
    exp, pol = batch(2), batch(3)
    loss, metrics, _ = p2il._sil_port_loss(pol, exp)

    c = {k: torch.cat([exp[k], pol[k]]) for k in exp}
    alpha, gamma, tau = float(p2il.sac.alpha), p2il.sac.cfg.gamma, p2il.cfg.tau
    one_hot = torch.nn.functional.one_hot(c["act"][:, 0].long(), 2).float()
    r = p2il.r(torch.cat([c["obs"], one_hot], -1))[:, 0]
    q = torch.stack([critic(c["obs"]) for critic in p2il.sac.critics]).mean(0).gather(1, c["act"].long())[:, 0]
    q_next = torch.stack([critic(c["next_obs"]) for critic in p2il.sac.critic_targets])
    v_target = (alpha * torch.logsumexp(q_next / alpha, -1)).min(0).values
    q_exp = torch.stack([critic(exp["obs"]) for critic in p2il.sac.critics]).mean(0)
    v_exp = alpha * torch.logsumexp(q_exp / alpha, -1)
    delta = ((r + (1 - c["terminated"]) * gamma * v_target) - q).abs()
    w = torch.softmax(tau * delta, 0)
    by_hand = -r[:2].mean() + (w * delta).sum() + (1 - gamma) * v_exp.mean() + 0.5 * (r ** 2).mean()
    assert torch.allclose(loss, by_hand, atol=1e-6), (float(loss), float(by_hand))
    assert torch.allclose(metrics["value_term"], (1 - gamma) * v_exp.mean(), atol=1e-6)


def test_rank_game_ranks_one_hot_actions_beside_the_next_state_on_a_discrete_task():
    import torch

    from irlbench.algorithms.irl.core import Trajectories

    rank = build_algorithm(resolve_config("rank_pal", "CartPole-v1", 0, overrides={"reward_input": "sa"})).algorithm
    traj = Trajectories(obs=torch.zeros(1, 2, 4), act=torch.tensor([[[1.0], [0.0]]]), next_obs=torch.ones(1, 2, 4),
                        mask=torch.ones(1, 2), returns=np.zeros(1))
    assert rank.inputs(traj).tolist() == [[[1.0] * 4 + [0.0, 1.0], [1.0] * 4 + [1.0, 0.0]]]
