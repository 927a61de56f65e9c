"""MM / FILTER / HyPE and DAgger: losses and schedules by hand, resets to expert states, smoke runs."""

import math
import numpy as np
import pytest
import torch

from irlbench.algorithms.dagger import DAggerConfig, beta
from irlbench.algorithms.moment.core import OAdam, hybrid_ratio, moment_loss
from irlbench.trainer import Trainer, run_experiment
from irlbench.resolve import resolve_config

FAST = {"policy_steps": 100, "agent_trajs": 1, "f_batch_size": 64,
        "sac": {"learning_starts": 50, "batch_size": 16, "hidden_sizes": [16, 16]},
        "run": {"eval_every": 100, "eval_episodes": 1}}


def test_moment_loss_and_hybrid_schedule():
    assert moment_loss(torch.tensor([1.0, 3.0]), torch.tensor([5.0])).item() == pytest.approx(2.0 - 5.0)
    schedule = ((0.2, 0.1, 100), (0.1, 0.01, 1000))
    assert hybrid_ratio(schedule, 0) == pytest.approx(0.2)
    assert hybrid_ratio(schedule, 50) == pytest.approx(0.15)
    assert hybrid_ratio(schedule, 550) == pytest.approx(0.1 + (0.01 - 0.1) * 450 / 900)
    assert hybrid_ratio(schedule, 5000) == pytest.approx(0.01)


def test_oadam_first_steps_by_hand():
    p = torch.nn.Parameter(torch.tensor([1.0]))
    opt = OAdam([p], lr=0.1)
    for g in (2.0, -1.0):
        p.grad = torch.tensor([g])
        opt.step()
    # step 1: u1 = m1_hat / sqrt(v1_hat) = 1 (sign of g); p = 1 - 0.1 * 2 * 1
    # step 2: m2 = 0.9*0.2 - 0.1 = 0.08, v2 = 0.999*0.004 + 0.001 = 0.004996
    m2_hat, v2_hat = 0.08 / (1 - 0.81), 0.004996 / (1 - 0.998001)
    u2 = m2_hat / (np.sqrt(v2_hat) + 1e-8)
    assert p.item() == pytest.approx(1 - 0.2 - 0.1 * (2 * u2 - 1.0), rel=1e-5)


def test_dagger_beta_schedules():
    linear = DAggerConfig(beta_rounds=4)
    assert [beta(linear, i) for i in range(6)] == [1.0, 0.75, 0.5, 0.25, 0.0, 0.0]
    expo = DAggerConfig(beta_schedule="exponential", beta_decay=0.5)
    assert [beta(expo, i) for i in range(3)] == [1.0, 0.5, 0.25]


def test_filter_resets_to_expert_states(tmp_path):
    cfg = resolve_config("filter", "InvertedPendulum-v4", 0, {**FAST, "reset_prob": 1.0})
    algo = Trainer(cfg, tmp_path, progress=False)._build()
    obs, _ = algo.ctx.env.reset(seed=3)
    demos = algo.ctx.demos
    assert any(np.allclose(obs, o, atol=1e-6) for o in demos.observations)  # an expert state


def test_filter_without_simulator_states_is_refused(tmp_path):
    from irlbench.errors import UserError
    from tests.conftest import make_demos

    path = tmp_path / "no_state.npz"
    make_demos().save(path)
    cfg = resolve_config("filter", "Pendulum-v1", 0, {**FAST, "run": {"demos": str(path), "eval_every": 100,
                                                                       "eval_episodes": 1, "n_expert_trajs": 3}})
    with pytest.raises(UserError, match="hold no simulator states"):
        Trainer(cfg, tmp_path / "run", progress=False)._build()


def test_hype_mixes_expert_transitions(tmp_path):
    cfg = resolve_config("hype", "Pendulum-v1", 0, {**FAST, "hybrid_schedule": [[0.5, 0.5, 10]]})
    algo = Trainer(cfg, tmp_path, progress=False)._build()
    algo.stepper.step(60, update=lambda: {})
    seen = {}
    original = algo.sac.update

    def spy(batch, reward_fn=None):
        seen["obs"] = batch["obs"]
        return original(batch, reward_fn)

    algo.sac.update = spy
    algo.update()
    expert_obs = algo.hybrid_expert["obs"]
    from_expert = [(expert_obs == row).all(1).any().item() for row in seen["obs"]]
    assert len(from_expert) == 16 and all(from_expert[8:])  # half of the minibatch, appended after the agent's


@pytest.mark.parametrize("algo,task", [("mm", "Pendulum-v1"), ("hype", "Pendulum-v1"),
                                       ("filter", "InvertedPendulum-v4"), ("dagger", "Pendulum-v1")])
def test_smoke_runs(algo, task, results):
    over = {"round_steps": 100, "bc_updates": 20, "run": {"eval_every": 100, "eval_episodes": 1}} if algo == "dagger" else FAST
    _, rows = run_experiment(algo, task, 0, over, 200, "smoke", results, progress=False)
    assert len(rows) == 3


def test_p2il_loss_by_hand():
    from irlbench.algorithms.p2il import p2il_loss

    r_pol, r_exp = torch.tensor([1.0, 2.0]), torch.tensor([0.5, 1.5])
    q_pol, y_pol = torch.tensor([0.3, 0.1]), torch.tensor([0.2, 0.4])
    v_exp, y_exp = torch.tensor([1.0, 2.0]), torch.tensor([0.5, 0.5])
    delta = r_pol - q_pol + y_pol
    w = torch.exp(2 * delta) / torch.exp(2 * delta).sum()
    common = -r_exp.mean() + (w * r_pol).sum() + (w * (y_pol - q_pol)).sum() + (v_exp - y_exp).mean()
    chi_expert = (r_exp ** 2).mean() / 2                       # 1 / (4 * 0.5) E_E[r^2]
    chi_both = (torch.cat([r_exp, r_pol]) ** 2).mean() / 2      # on expert and policy rewards
    q_exp = torch.tensor([0.7, -0.2])
    q_both = (torch.cat([q_exp, q_pol]) ** 2).mean() / 2        # the reference's + 1/(4 alpha) E[Q^2] (regularize)
    loss, _ = p2il_loss(r_pol, r_exp, q_pol, y_pol, v_exp, y_exp, tau=2.0, chi_alpha=0.5, regularize=False, q_exp=q_exp)
    assert loss.item() == pytest.approx((common + chi_expert).item(), rel=1e-6)
    loss, _ = p2il_loss(r_pol, r_exp, q_pol, y_pol, v_exp, y_exp, tau=2.0, chi_alpha=0.5, regularize=True, q_exp=q_exp)
    assert loss.item() == pytest.approx((common + chi_both + q_both).item(), rel=1e-6)


def test_p2il_sil_port_loss_by_hand():
    from irlbench.algorithms.p2il import p2il_sil_port_loss

    # combined batch: two expert samples then two policy samples
    r_all = torch.tensor([1.0, 0.5, -0.5, 0.2], requires_grad=True)
    q_all = torch.tensor([3.0, 2.0, 1.0, 0.0], requires_grad=True)
    y_all = torch.tensor([2.5, 1.0, 2.0, -1.0])
    v_exp = torch.tensor([4.0, 2.0])
    loss, _ = p2il_sil_port_loss(r_all, q_all, y_all, r_all[:2], v_exp, gamma=0.9, tau=0.5)
    delta = torch.tensor([0.5, 0.5, 0.5, 0.8])  # |r + y - q|
    w = torch.exp(0.5 * delta) / torch.exp(0.5 * delta).sum()
    expected = -0.75 + (w * delta).sum() + 0.1 * 3.0 + 0.5 * (torch.tensor([1.0, 0.25, 0.25, 0.04]).mean())
    assert loss.item() == pytest.approx(expected.item(), rel=1e-6)
    loss.backward()
    # the reward gets no gradient through the Bellman error: only -E_E[r] and the squared penalty
    want_r = torch.tensor([-0.5, -0.5, 0.0, 0.0]) + r_all.detach() / 4
    assert torch.allclose(r_all.grad, want_r, atol=1e-6)
    # Q is pulled towards r + y with the importance weights (sign of q - (r + y))
    assert torch.allclose(q_all.grad, w * torch.tensor([-1.0, 1.0, -1.0, 1.0]), atol=1e-6)


def test_csil_coherent_reward_and_refinement_by_hand():
    import math

    from irlbench.algorithms.csil import MAX_REWARD, coherent_reward, refine_loss
    from irlbench.networks import GaussianPolicy

    torch.manual_seed(0)
    pol = GaussianPolicy(3, 2, (8,), action_low=np.array([-2.0, -1.0]), action_high=np.array([2.0, 1.0]))
    obs, act = torch.randn(4, 3), torch.rand(4, 2) - 0.5
    log_prior = -math.log(4.0) - math.log(2.0)  # uniform on [-2, 2] x [-1, 1]
    r = coherent_reward(pol, obs, act, 0.5, log_prior)
    expected = 0.5 * (pol.log_prob(obs, act) - log_prior).clamp(-40, 2 * MAX_REWARD)
    assert torch.allclose(r, expected)
    re, rp = torch.tensor([1.0, 2.0]), torch.tensor([-7.0, 0.5])
    want = -1.5 + ((torch.exp(torch.tensor([5.0, -0.5])) - 1 + rp).mean())
    assert refine_loss(re, rp, 1.0).item() == pytest.approx(want.item(), rel=1e-6)


def test_csil_critic_pretraining_is_sarsa_on_the_demos_next_actions(tmp_path):
    cfg = resolve_config("csil", "Pendulum-v1", 0, {"bc_steps": 5, "critic_pretrain_steps": 3,
                                                     "sac": {"hidden_sizes": [16, 16]}})
    algo = Trainer(cfg, tmp_path / "csil", progress=False)._build()
    demos = algo.ctx.demos
    # rows ending in a truncation have no next action and are left out; the rest pair a_t with a_{t+1}
    assert len(algo.sarsa["obs"]) == demos.n_transitions - demos.n_episodes
    assert torch.equal(algo.sarsa["next_act"][0], torch.as_tensor(demos.actions[1]))
    assert torch.equal(algo.sarsa["obs"][demos.episode_lengths[0] - 1],
                       torch.as_tensor(demos.observations[demos.episode_lengths[0] + 1]))  # episode 1's first
    batch = {k: v[:8] for k, v in algo.sarsa.items()}
    with torch.no_grad():
        r = algo.alpha_r * (algo.sac.actor.log_prob(batch["obs"], batch["act"]) - algo.log_prior)
        q_next = torch.minimum(*algo.sac.critic_target(batch["next_obs"], batch["next_act"]))
        target = r + 0.99 * q_next  # Pendulum never terminates
        q1, q2 = algo.sac.critic(batch["obs"], batch["act"])
        want_sq = 0.5 * (((q1 - target) ** 2).mean() + ((q2 - target) ** 2).mean())
    penalty = algo._action_grad_norm(batch).detach()
    assert algo.sarsa_loss(batch).item() == pytest.approx((want_sq + penalty).item(), rel=1e-5)
    assert penalty.item() > 0


def test_csil_cached_prior_equals_pi_bc_recomputed_in_every_update(tmp_path):
    """pi_BC's parameters are kept per expert and replay row (filled as the buffer grows, wrapping round):
    they equal the frozen prior's own outputs, and training that reads them takes the steps that the
    recomputing form (pi_BC on every batch's obs and next_obs) takes."""
    cfg = resolve_config("csil", "Pendulum-v1", 0, {
        "bc_steps": 5, "critic_pretrain_steps": 3, "refine_reward": True,
        "sac": {"hidden_sizes": [16, 16], "learning_starts": 40, "batch_size": 16, "buffer_size": 70}})
    def trained(name: str, recompute: bool):  # one after the other: each build seeds the global RNG
        run = Trainer(cfg, tmp_path / name, progress=False)._build()
        if recompute:
            bc = run.bc_policy

            def recomputed(data: dict, idx: torch.Tensor) -> dict:
                return {"prior_obs": bc.distribution_params(data["obs"][idx]),
                        "prior_next": bc.distribution_params(data["next_obs"][idx])}

            run.prior.replay_rows = lambda buffer, idx: recomputed({"obs": buffer.obs, "next_obs": buffer.next_obs}, idx)
            run.prior.expert_rows = lambda idx: recomputed(run.expert, idx)
        done = 0
        while done < 150:  # past the buffer's capacity: the cache is refilled where the buffer wrapped round
            done += run.train_iteration(150 - done).steps
        return run

    algo, twin = trained("cached", False), trained("recomputed", True)
    buf = algo.sac.buffer
    assert buf.size == buf.capacity and buf.pos != 0 and algo.sac.n_updates > 100
    every = torch.arange(buf.size)
    for key, obs in (("prior_obs", buf.obs), ("prior_next", buf.next_obs)):
        for got, want in zip(algo.prior.replay_rows(buf, every)[key], algo.bc_policy.distribution_params(obs)):
            torch.testing.assert_close(got, want, rtol=1e-5, atol=1e-6)
    for mine, theirs in zip([*algo.sac.actor.parameters(), *algo.sac.critic.parameters()],
                            [*twin.sac.actor.parameters(), *twin.sac.critic.parameters()]):
        torch.testing.assert_close(mine, theirs, rtol=1e-4, atol=1e-5)


@pytest.mark.parametrize("algo", ["p2il", "csil"])
def test_smoke_p2il_csil(algo, results):
    over = {"sac": {"learning_starts": 50, "batch_size": 16, "hidden_sizes": [16, 16]},
            "run": {"chunk": 100, "eval_every": 100, "eval_episodes": 1}}
    if algo == "csil":
        over.update(bc_steps=20, critic_pretrain_steps=10)
    _, rows = run_experiment(algo, "Pendulum-v1", 0, over, 200, "smoke", results, progress=False)
    assert len(rows) == 3


def test_triangle_wave_is_periodic_odd_and_bounded():
    from irlbench.networks import triangle_wave

    x = torch.linspace(-10, 10, 401)
    assert torch.allclose(triangle_wave(x + 2 * math.pi), triangle_wave(x), atol=1e-5)
    assert torch.allclose(triangle_wave(-x), -triangle_wave(x), atol=1e-5)
    assert triangle_wave(torch.tensor(math.pi / 2)).item() == pytest.approx(1.1107207345 * math.pi / 2, rel=1e-6)
    assert triangle_wave(x).abs().max().item() <= 1.1107207345 * math.pi / 2 + 1e-5


def test_stationary_policy_faithful_loss_cuts_the_nll_from_the_mean():
    from irlbench.networks import StationaryHeteroscedasticPolicy

    torch.manual_seed(0)
    pol = StationaryHeteroscedasticPolicy(3, 2, (16, 16), bottleneck=4, n_features=8,
                                          action_low=np.array([-2.0, -1.0]), action_high=np.array([2.0, 1.0]))
    with torch.no_grad():
        pol.loc_weights.normal_()
        pol.log_lengthscales.zero_()
    obs, act = torch.randn(32, 3), torch.rand(32, 2) - 0.5
    pol.faithful_loss(obs, act).backward()
    grads = {n: p.grad.clone() for n, p in pol.named_parameters()}
    pol.zero_grad()
    mean, _ = pol.distribution_params(obs)
    target = (act - pol._bias) / pol._scale
    ((torch.tanh(mean) - target) ** 2).mean().backward()  # the MSE part alone
    for name in ("loc_weights", "random_weights", "log_lengthscales"):
        assert torch.allclose(grads[name], dict(pol.named_parameters())[name].grad, atol=1e-6), name
    assert grads["scale_tril"].abs().sum() > 0  # the variance is fitted by the (cut) NLL only
    # the predictive std never exceeds the prior's
    _, log_std = pol.distribution_params(100 * torch.randn(64, 3))
    assert (log_std.exp() <= math.sqrt(0.75) + 1e-6).all()


def test_bc_sb3_init_is_orthogonal_with_sb3s_gains_and_zero_biases():
    from irlbench.algorithms.bc import sb3_init
    from irlbench.networks import GaussianPolicy

    torch.manual_seed(0)
    policy = GaussianPolicy(11, 3, (32, 32), "tanh", squash=False, state_dependent_std=False)
    sb3_init(policy)
    hidden = [m for m in policy.trunk if isinstance(m, torch.nn.Linear)]
    assert [tuple(m.weight.shape) for m in hidden] == [(32, 11), (32, 32)]
    first = hidden[0].weight  # orthogonal rows (32 > 11: the columns are orthonormal) times sqrt(2)
    assert torch.allclose(first.T @ first, 2 * torch.eye(11), atol=1e-5)
    head = policy.mean_head.weight
    assert torch.allclose(head @ head.T, 1e-4 * torch.eye(3), atol=1e-8)
    assert all(float(m.bias.detach().abs().max()) == 0.0 for m in [*hidden, policy.mean_head])
