"""GAIL, AIRL, DAC and IQ-Learn: losses on tiny batches by hand, absorbing states, smoke runs."""

import math

import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from irlbench.algorithms.adversarial.core import discriminator_loss, gradient_penalty, reward_from_logits
from irlbench.algorithms.iq_learn import iq_loss
from irlbench.core.resolve import resolve_config
from irlbench.envs.absorbing import absorbing_state, absorbing_transitions, with_indicator
from irlbench.run.build import build_algorithm
from irlbench.run.trainer import run_experiment

FAST = {"sac": {"learning_starts": 50, "batch_size": 16, "hidden_sizes": [16, 16]},
        "run": {"chunk": 100, "eval_every": 100, "eval_episodes": 1}}


def build(algo, tmp_path, task="Pendulum-v1", **over):
    cfg = resolve_config(algo, task, 0, {**FAST, **over})
    return build_algorithm(cfg).algorithm


def test_policy_rewards_from_logits():
    l = torch.tensor([-2.0, 0.0, 3.0])
    d = torch.sigmoid(l)
    assert torch.allclose(reward_from_logits(l, "gail"), -torch.log(1 - d), atol=1e-6)
    assert torch.allclose(reward_from_logits(l, "log_d"), torch.log(d), atol=1e-6)
    assert torch.equal(reward_from_logits(l, "logit"), l)


def test_discriminator_bce_by_hand():
    e, a = torch.tensor([2.0, -1.0]), torch.tensor([0.5])
    sig = lambda x: 1 / (1 + math.exp(-x))
    expected = -(math.log(sig(2.0)) + math.log(sig(-1.0)) + math.log(1 - sig(0.5))) / 3
    assert discriminator_loss(e, a).item() == pytest.approx(expected, rel=1e-6)


def test_gradient_penalty_of_a_linear_discriminator():
    w = torch.tensor([3.0, 4.0])
    disc = lambda x: (x * w).sum(-1, keepdim=True)
    gp = gradient_penalty(disc, torch.randn(8, 2), torch.randn(8, 2), torch.Generator().manual_seed(0))
    assert gp.item() == pytest.approx((5.0 - 1.0) ** 2)  # ||grad|| = ||w|| = 5 at every interpolate


def test_absorbing_transitions_constructed():
    t = {"obs": np.array([[1.0], [2.0], [3.0]], np.float32), "act": np.array([[0.1], [0.2], [0.3]], np.float32),
         "next_obs": np.array([[2.0], [3.0], [4.0]], np.float32), "terminated": np.array([False, False, True])}
    out = absorbing_transitions(t)
    s_abs = absorbing_state(2)
    assert out["obs"].shape == (4, 2) and (out["obs"][:3, 1] == 0).all()
    assert np.array_equal(out["next_obs"][2], s_abs)           # the termination leads to s_abs
    assert np.array_equal(out["obs"][3], s_abs) and np.array_equal(out["next_obs"][3], s_abs)
    assert out["act"][3, 0] == 0 and not out["terminated"].any()  # s_abs loops, never terminal
    assert np.array_equal(out["next_obs"][1], with_indicator(t["next_obs"][1]))


def test_stepper_absorbing_bookkeeping_on_a_terminating_task(tmp_path):
    algo = build("dac", tmp_path, task="InvertedPendulum-v4")
    algo.stepper.step(60, update=lambda: {})  # random actions: the pole falls several times
    buf = algo.sac.buffer
    n = buf.size
    is_abs = buf.obs[:n, -1] == 1
    assert is_abs.any() and buf.terminated[:n].sum() == 0
    assert torch.all(buf.next_obs[:n][is_abs][:, -1] == 1) and torch.all(buf.act[:n][is_abs] == 0)


@pytest.mark.parametrize("absorbing", [False, True])
def test_airl_logit_is_shaped_reward_minus_log_pi(tmp_path, absorbing):
    algo = build("airl", tmp_path, absorbing=absorbing)
    if absorbing:  # the policy and discriminator see the indicator entry; users' reward() takes raw obs
        b = {"obs": torch.randn(5, 4), "act": torch.rand(5, 1) * 2 - 1, "next_obs": torch.randn(5, 4),
             "terminated": torch.zeros(5)}
        b["obs"][:, -1] = b["next_obs"][:, -1] = 0.0
        g = algo.g(torch.cat([b["obs"], b["act"]], -1)).squeeze(-1)
        f = g + 0.99 * algo.h(b["next_obs"]).squeeze(-1) - algo.h(b["obs"]).squeeze(-1)
        assert torch.allclose(algo.logits(b), f - algo.sac.actor.log_prob(b["obs"], b["act"]), atol=1e-5)
        assert torch.allclose(algo.reward(b["obs"][:, :3], b["act"], b["next_obs"][:, :3]), g, atol=1e-6)
        # at the absorbing state the action is not the policy's: no log pi term there
        from irlbench.envs.absorbing import absorbing_state

        s_abs = torch.as_tensor(absorbing_state(4)).expand(2, 4)
        ab = {"obs": s_abs, "act": torch.zeros(2, 1), "next_obs": s_abs, "terminated": torch.zeros(2)}
        assert torch.allclose(algo.logits(ab), algo.shaped(ab), atol=1e-6)
        return
    b = {"obs": torch.randn(5, 3), "act": torch.rand(5, 1) * 2 - 1, "next_obs": torch.randn(5, 3),
         "terminated": torch.tensor([0.0, 0.0, 1.0, 0.0, 0.0])}
    g = algo.g(torch.cat([b["obs"], b["act"]], -1)).squeeze(-1)
    h, h_next = algo.h(b["obs"]).squeeze(-1), algo.h(b["next_obs"]).squeeze(-1)
    f = g + 0.99 * (1 - b["terminated"]) * h_next - h
    log_pi = algo.sac.actor.log_prob(b["obs"], b["act"])
    assert torch.allclose(algo.logits(b), f - log_pi, atol=1e-5)
    assert torch.allclose(algo.reward(b["obs"], b["act"], b["next_obs"]), g, atol=1e-6)  # users get g


def test_iq_loss_by_hand():
    q = torch.tensor([1.0, 2.0, 3.0, 4.0])
    v = torch.tensor([0.5, 1.0, 1.5, 2.0])
    y = torch.tensor([0.2, 0.4, 0.6, 0.8])
    is_expert = torch.tensor([0.0, 0.0, 1.0, 1.0])
    r_hat = q - y
    v0, _ = iq_loss(q, v, y, is_expert, 0.99, "v0", True, 0.5)
    expected = -(r_hat[2:].mean()) + 0.01 * v[2:].mean() + (r_hat ** 2).mean() / 2
    assert v0.item() == pytest.approx(expected.item(), rel=1e-6)
    value, _ = iq_loss(q, v, y, is_expert, 0.99, "value", False, 0.5)
    assert value.item() == pytest.approx((-(r_hat[2:].mean()) + (v - y).mean()).item(), rel=1e-6)

def test_iq_learn_log_std_floor_is_the_references_when_asked(tmp_path):
    """`log_std_min=-5` (the reference's bound) floors the sampled actions' spread; the default keeps -20."""
    spreads = {}
    for name, over in (("default", {}), ("reference", {"log_std_min": -5.0})):
        actor = build("iq_learn", tmp_path / name, **over).sac.actor
        with torch.no_grad():
            for head in (actor.mean_head, actor.log_std_head):
                head.weight.zero_()
            actor.mean_head.bias.zero_()
            actor.log_std_head.bias.fill_(-12.0)  # a head below the reference's floor, above the default's
            actions, _ = actor(torch.zeros(4000, actor.arch["obs_dim"]))
        spreads[name] = actions.std().item() / 2.0  # Pendulum's actions are 2 tanh(u): ~2 u near u = 0
    assert spreads["reference"] == pytest.approx(math.exp(-5.0), rel=0.1)
    assert spreads["default"] == pytest.approx(math.exp(-12.0), rel=0.1)



@pytest.mark.parametrize("algo", ["gail", "airl", "dac", "iq_learn"])
def test_smoke_run_and_reward(algo, results, tmp_path):
    _, rows = run_experiment(algo, "Pendulum-v1", 0, FAST, 200, "smoke", results, progress=False)
    assert len(rows) == 3 and int(rows[-1]["env_steps"]) == 200
    a = build(algo, tmp_path)
    obs = torch.randn(4, 3)
    assert a.reward(obs, torch.zeros(4, 1), obs).shape == (4,)


def _absorbing_agent():
    from irlbench.sac.agent import SAC, SACConfig

    cfg = SACConfig(hidden_sizes=(16, 16), batch_size=4, learning_starts=0)
    return SAC(3, 2, -np.ones(2), np.ones(2), cfg, seed=0, absorbing=True)


def _batch_with_absorbing_rows():
    from irlbench.envs.absorbing import absorbing_state, with_indicator

    real = with_indicator(np.array([[0.1, -0.2], [0.3, 0.4]], np.float32))
    s_abs = absorbing_state(3)
    obs = np.concatenate([real, [s_abs]])
    next_obs = np.stack([real[1], s_abs, s_abs])  # row 1: a termination into s_abs; row 2: s_abs loops
    act = np.array([[0.5, -0.5], [0.2, 0.9], [0.0, 0.0]], np.float32)
    t = lambda x: torch.as_tensor(np.asarray(x, np.float32))
    return {"obs": t(obs), "act": t(act), "next_obs": t(next_obs), "terminated": torch.zeros(3)}


def test_dac_target_at_the_absorbing_state_takes_the_zero_action_and_no_entropy():
    """DAC (ddpg_td3.py): the target of a transition into s_abs is r + gamma Q_target(s_abs, 0), with no
    sampled action and no -alpha log pi term (Q(s_abs, .) is only ever trained at a = 0)."""
    agent = _absorbing_agent()
    batch, reward = _batch_with_absorbing_rows(), torch.tensor([1.0, 2.0, 3.0])
    target = agent.td_target(batch, reward)
    with torch.no_grad():
        q_abs = agent.critic_target(batch["next_obs"][1:], torch.zeros(2, 2)).min(0).values
    assert torch.allclose(target[1:], reward[1:] + agent.cfg.gamma * q_abs)
    # a real next state keeps the soft target: it differs from the zero-action value
    with torch.no_grad():
        q_zero = agent.critic_target(batch["next_obs"][:1], torch.zeros(1, 2)).min(0).values
    assert not torch.allclose(target[:1], reward[:1] + agent.cfg.gamma * q_zero)


def test_dac_actor_loss_ignores_absorbing_rows():
    agent = _absorbing_agent()
    batch = _batch_with_absorbing_rows()
    obs = batch["obs"].clone().requires_grad_(True)
    loss, logp = agent.actor_loss(obs)
    loss.backward()
    assert obs.grad[2].abs().sum() == 0 and obs.grad[:2].abs().sum() > 0  # s_abs never shapes the policy
    assert logp.shape == (2,)  # nor the entropy weight


@pytest.mark.parametrize("native", [False, True])
@pytest.mark.parametrize("learn_alpha", [True, False])
def test_absorbing_agents_hand_derived_update_equals_the_autograd_one(learn_alpha, native):
    """The hand-derived update with DAC's absorbing-state masks, as Python ops and as the C++ kernels, against
    SAC's autograd update (td_target / actor_loss, tested above) on batches with absorbing rows: same weights,
    targets, Adam moments and metrics after several steps. The C++ case needs the kernels built (as CI has)."""
    from irlbench.envs.absorbing import absorbing_state
    from irlbench.sac import native as native_module
    from irlbench.sac.agent import SAC, SACConfig
    from irlbench.sac.update import ManualSACUpdate

    if native and not native_module.enabled():  # the user switched the C++ path off (as test_sac's native tests)
        pytest.skip("IRLBENCH_NATIVE=0")

    def agent(manual):
        cfg = SACConfig(hidden_sizes=(16, 16), batch_size=12, learning_starts=0, manual_gradients=manual,
                        learn_alpha=learn_alpha)
        return SAC(3, 2, -np.ones(2), 2 * np.ones(2), cfg, seed=0, absorbing=True)

    fast, ref = agent(True), agent(False)
    fast._manual = ManualSACUpdate(fast, native=native, absorbing=True)
    assert (fast._manual.native is not None) == native and fast._manual.absorbing and ref._manual is None
    rng = np.random.default_rng(0)
    s_abs = absorbing_state(3)
    for i in range(40):
        real, act = np.append(rng.normal(size=2), 0.0), rng.uniform(-1, 2, 2)
        rows = [(real, act, float(rng.normal()), np.append(rng.normal(size=2), 0.0))]
        if i % 4 == 0:  # a termination into s_abs, which then loops on itself with the zero action
            rows = [(real, act, float(rng.normal()), s_abs), (s_abs, np.zeros(2), 0.0, s_abs)]
        for sac in (fast, ref):
            for obs, a, r, nxt in rows:
                sac.buffer.add(obs, a, r, nxt, False)
    from tests.test_sac import _assert_updates_alike

    _assert_updates_alike(fast, ref, steps=6)


def test_airl_log_pi_of_actions_at_the_bound_is_finite_and_honest():
    """Demo actions clipped to +-1 (PPO experts): log pi there was the density at +-(1 - 1e-6), some -50 to
    -100 per saturated dimension for any policy; now it is the policy's mass in the edge bin over the bin's
    width (checked against sampled actions), and unchanged in the interior."""
    import math

    from irlbench.sac.networks import ACTION_EDGE, GaussianPolicy

    policy = GaussianPolicy(2, 1, (8,), squash=True, action_low=np.array([-2.0]), action_high=np.array([2.0]))
    with torch.no_grad():
        policy.mean_head.weight.zero_()
        policy.mean_head.bias.fill_(math.atanh(0.9995))  # a policy that acts at the bound often
        policy.log_std_head.weight.zero_()
        policy.log_std_head.bias.fill_(math.log(0.3))
    obs = torch.zeros(1, 2)
    lp = lambda y: float(policy.log_prob(obs, torch.tensor([[2.0 * y]])))
    at_bound = lp(1.0)
    assert at_bound > -10, at_bound
    torch.manual_seed(0)
    with torch.no_grad():
        actions, _ = policy(obs.expand(200_000, 2), with_log_prob=False)
    mass = float((actions / 2.0 >= 1 - ACTION_EDGE).float().mean())
    assert abs(math.exp(at_bound) * 2.0 * ACTION_EDGE - mass) < 0.01, (math.exp(at_bound) * 2.0 * ACTION_EDGE, mass)
    assert lp(-1.0) < at_bound - 50  # the far bound stays (honestly) unlikely
    # interior: the tanh-Gaussian density, as before
    u = math.atanh(0.5)
    expected = (-0.5 * ((u - math.atanh(0.9995)) / 0.3) ** 2 - math.log(0.3) - 0.5 * math.log(2 * math.pi)
                - math.log(1 - 0.5 ** 2) - math.log(2.0))
    assert abs(lp(0.5) - expected) < 1e-3


def test_log_pi_through_the_recorded_preimage_is_exact_where_tanh_saturates():
    """A squashed expert's mean action recorded with its tanh preimage u: log pi through u equals the
    tanh-Gaussian density through atanh in the interior, and stays the exact density where tanh(u) rounds
    to the bound in float32 (u = 10), where inverting tanh has nothing left to invert."""
    from irlbench.sac.networks import GaussianPolicy

    torch.manual_seed(0)
    policy = GaussianPolicy(2, 1, (8,), squash=True, action_low=np.array([-2.0]), action_high=np.array([2.0]))
    obs = torch.randn(3, 2)
    u = torch.tensor([[-0.7], [0.2], [1.1]])
    assert torch.allclose(policy.log_prob_pre_squash(obs, u), policy.log_prob(obs, torch.tanh(u) * 2.0), atol=1e-4)
    far = torch.full((3, 1), 10.0)
    assert float(torch.tanh(far[0, 0])) == 1.0
    mean, log_std = policy.distribution_params(obs)
    gauss = torch.distributions.Normal(mean, log_std.exp()).log_prob(far).sum(-1)
    jacobian = torch.log(2.0 * (1 - torch.tanh(far.double()) ** 2)).sum(-1).float()  # d(2 tanh u)/du
    assert torch.allclose(policy.log_prob_pre_squash(obs, far), gauss - jacobian, atol=1e-3)


def test_airl_reads_the_expert_preimages_when_the_demos_hold_them(tmp_path):
    from irlbench.data.policy_file import policy_step_fn
    from irlbench.data.rollout import rollout_demos
    from irlbench.experts.pipeline import _finish_demos
    from irlbench.sac.networks import GaussianPolicy

    task = __import__("irlbench.envs", fromlist=["get_task"]).get_task("Pendulum-v1")
    torch.manual_seed(1)
    expert = GaussianPolicy(3, 1, (8,), action_low=np.array([-2.0]), action_high=np.array([2.0])).eval()
    demos = rollout_demos(policy_step_fn(expert, 0), task, 1, 0, True)
    _finish_demos(demos, task, 0, 1, True, {"algo": "sac", "steps": 0, "seed": 0, "best_return": None, "wall_s": 0.0,
                                            "target_return": None}, expert)
    demos.save(tmp_path / "demos.npz")
    for absorbing in (False, True):
        algo = build("airl", tmp_path / str(absorbing), absorbing=absorbing,
                     run={**FAST.get("run", {}), "demos": str(tmp_path / "demos.npz"), "n_expert_trajs": 1})
        assert torch.allclose(algo.expert["raw_act"][:200], torch.as_tensor(demos.raw_means))
        b = algo.expert_batch(16)
        f = algo.shaped(b)
        want = f - algo.sac.actor.log_prob_pre_squash(b["obs"], b["raw_act"])
        assert torch.allclose(algo.logits(b), want, atol=1e-5)
    # the sampled actions' demos carry no preimage of their actions: the bin-aware log pi then
    sampled_run = build("airl", tmp_path / "sampled", run={**FAST.get("run", {}), "demos": str(tmp_path / "demos.npz"),
                                                         "n_expert_trajs": 1, "demo_actions": "sampled"})
    assert "raw_act" not in sampled_run.expert


def _plain_iq_learn_update(algo) -> None:
    """IQ-Learn's update as first written (autograd everywhere, two critic passes, the actor's V(s) sample with
    its discarded gradient): the reference the faster form is checked against."""
    from irlbench.algorithms.iq_learn import iq_loss

    sac, B = algo.sac, algo.sac.cfg.batch_size
    pol, exp = sac.buffer.sample(B, sac.generator), algo.expert_batch(B)
    b = {k: torch.cat([pol[k], exp[k]]) for k in ("obs", "act", "next_obs", "terminated")}
    is_expert = torch.cat([torch.zeros(B), torch.ones(B)])
    with torch.no_grad():
        next_act, next_logp = sac.actor(b["next_obs"])
        v_next = sac.critic_target(b["next_obs"], next_act).min(0).values - sac.alpha * next_logp
    y = (1 - b["terminated"]) * sac.cfg.gamma * v_next
    q = sac.critic(b["obs"], b["act"]).mean(0)
    act, logp = sac.actor(b["obs"])
    v = sac.critic(b["obs"], act).min(0).values - sac.alpha * logp
    loss, _ = iq_loss(q, v, y, is_expert, sac.cfg.gamma, algo.cfg.loss, algo.cfg.regularize, algo.cfg.chi_alpha)
    sac.critic_opt.zero_grad(set_to_none=True)
    sac.actor_opt.zero_grad(set_to_none=True)
    loss.backward()
    sac.critic_opt.step()
    sac.critic.requires_grad_(False)
    act, logp = sac.actor(b["obs"])
    pi_loss = (sac.alpha * logp - sac.critic(b["obs"], act).min(0).values).mean()
    sac.actor_opt.zero_grad(set_to_none=True)
    pi_loss.backward()
    sac.actor_opt.step()
    sac.critic.requires_grad_(True)
    sac.soft_update_targets()


def _plain_p2il_update(algo) -> None:
    """P2IL's (sil_port) update as first written: separate critic passes, autograd actor step."""
    from irlbench.algorithms.p2il import p2il_sil_port_loss
    from irlbench.sac.agent import joint_step

    sac, B = algo.sac, algo.sac.cfg.batch_size
    pol, exp = sac.buffer.sample(B, sac.generator), algo.expert_batch(B)
    c = {k: torch.cat([exp[k], pol[k]]) for k in ("obs", "act", "next_obs", "terminated")}
    with torch.no_grad():
        next_act, next_logp = sac.actor(c["next_obs"])
        y = (1 - c["terminated"]) * sac.cfg.gamma * (
            sac.critic_target(c["next_obs"], next_act).min(0).values - sac.alpha * next_logp)
    r_all = algo.reward_value(c["obs"], c["act"])
    q_all = sac.critic(c["obs"], c["act"]).mean(0)
    act, logp = sac.actor(exp["obs"])
    v_exp = sac.critic(exp["obs"], act).min(0).values - sac.alpha * logp
    loss, _ = p2il_sil_port_loss(r_all, q_all, y, r_all[:B], v_exp, sac.cfg.gamma, algo.cfg.tau)
    joint_step(loss, sac.critic_opt, algo.r_opt)
    obs = torch.cat([sac.buffer.sample(B, sac.generator)["obs"], algo.expert_batch(B)["obs"]])
    sac.critic.requires_grad_(False)
    act, logp = sac.actor(obs)
    pi_loss = (sac.alpha * logp - sac.critic(obs, act).min(0).values).mean()
    sac.actor_opt.zero_grad(set_to_none=True)
    pi_loss.backward()
    sac.actor_opt.step()
    sac.critic.requires_grad_(True)
    sac.soft_update_targets()


@pytest.mark.parametrize("algo,plain", [("iq_learn", _plain_iq_learn_update), ("p2il", _plain_p2il_update)])
@pytest.mark.parametrize("n_critics", [1, 2])
def test_soft_q_updates_equal_their_plain_autograd_form(algo, plain, n_critics, tmp_path):
    """IQ-Learn's and P2IL's update (one critic pass over Q and V rows, no policy gradient from V's sample, SAC's
    hand-derived actor step) against the same update written plainly through autograd: same batches and RNG,
    then every weight of critic, target and actor (and P2IL's reward) agrees."""
    over = {"sac": {**FAST["sac"], "n_critics": n_critics, "learning_starts": 0}}
    fast, slow = build(algo, tmp_path / "fast", **over), build(algo, tmp_path / "slow", **over)
    rng = np.random.default_rng(0)
    for agent in (fast, slow):
        for i in range(64):
            agent.sac.buffer.add(rng.normal(size=3), rng.uniform(-2, 2, 1), rng.normal(), rng.normal(size=3), i % 9 == 0)
        rng = np.random.default_rng(0)
    assert fast.sac._manual is not None
    for step in range(4):
        torch.manual_seed(step)
        fast.update()
        torch.manual_seed(step)
        plain(slow)
    for net in ("actor", "critic", "critic_target"):
        for (name, p), (_, q) in zip(getattr(fast.sac, net).state_dict().items(), getattr(slow.sac, net).state_dict().items()):
            assert torch.allclose(p, q, rtol=1e-5, atol=1e-6), f"{net}.{name}"
    if algo == "p2il":
        for p, q in zip(fast.r.parameters(), slow.r.parameters()):
            assert torch.allclose(p, q, rtol=1e-5, atol=1e-6)


@pytest.mark.parametrize("algo", ["gail", "airl", "dac"])
def test_one_discriminator_pass_over_expert_and_agent_rows_gives_the_same_logits(algo, tmp_path):
    """disc_update's single pass over the stacked expert and agent batches: each side's logits as from its own pass."""
    a = build(algo, tmp_path)
    rng = np.random.default_rng(0)
    for _ in range(64):
        obs = rng.normal(size=a.obs_dim)
        a.sac.buffer.add(obs, rng.uniform(-2, 2, 1), rng.normal(), rng.normal(size=a.obs_dim), False)
    exp, ag = a.expert_batch(32), a.agent_batch(32)
    e_logits, a_logits = a.pair_logits(exp, ag)
    assert torch.allclose(e_logits, a.logits(exp), atol=1e-6) and torch.allclose(a_logits, a.logits(ag), atol=1e-6)
    assert e_logits.shape == a_logits.shape == (32,)


@settings(max_examples=30, deadline=None)
@given(st.lists(st.integers(1, 7), min_size=1, max_size=5), st.integers(0, 10_000))
def test_running_norm_statistics_equal_those_of_all_batches_together(sizes, seed):
    from irlbench.sac.networks import RunningNorm

    rng = np.random.default_rng(seed)
    batches = [torch.as_tensor(rng.normal(3.0, 2.0, (n, 3)), dtype=torch.float32) for n in sizes]
    norm = RunningNorm(3)
    x = torch.zeros(1, 3)
    assert torch.allclose(norm(x), x / math.sqrt(1 + 1e-5))  # the identity (up to eps) before any update
    for b in batches:
        norm.update_stats(b)
    every = torch.cat(batches).double()
    assert int(norm.count) == len(every)
    assert torch.allclose(norm.running_mean.double(), every.mean(0), atol=1e-4)
    assert torch.allclose(norm.running_var.double(), every.var(0, unbiased=False), atol=1e-3)


def test_gails_input_normalisation_learns_from_discriminator_batches_only(tmp_path):
    algo = build("gail", tmp_path, disc_input_norm=True, disc_hidden_sizes=[8, 8], disc_batch_size=4)
    algo.train_iteration(60)  # past learning_starts: the buffer holds agent rows
    norm = algo.disc[0]
    count = int(norm.count)
    batch = algo.sac.buffer.sample(16, algo.sac.generator)
    algo.policy_reward(batch)  # rewards SAC reads: the statistics stay fixed
    assert int(norm.count) == count
    algo.disc_update()  # 4 expert + 4 agent rows
    assert int(norm.count) == count + 8
    restored = build("gail", tmp_path / "again", disc_input_norm=True, disc_hidden_sizes=[8, 8], disc_batch_size=4)
    restored.load_state_dict(algo.state_dict())  # the statistics are checkpointed with the discriminator
    assert torch.equal(restored.disc[0].running_mean, norm.running_mean) and int(restored.disc[0].count) == count + 8


def test_airl_refuses_an_input_normalisation_it_does_not_have(tmp_path):
    from irlbench.common.errors import UserError

    with pytest.raises(UserError, match="airl: disc_input_norm is not supported"):
        build("airl", tmp_path, disc_input_norm=True)


@pytest.mark.parametrize("algo_name, absorbing", [("gail", False), ("dac", True), ("airl", True)])
def test_termination_reward_is_the_learned_reward_into_and_at_the_absorbing_state(tmp_path, algo_name, absorbing):
    """What ending an episode is worth to a method with absorbing states (DAC's and AIRL's default): its reward on
    (s, a, s_abs) and on (s_abs, 0, s_abs); None without them (GAIL's default: a done mask, worth 0 after)."""
    from irlbench.envs.absorbing import absorbing_state, with_indicator

    algo = build(algo_name, tmp_path)
    obs, act = torch.randn(4, 3), torch.rand(4, 1) * 2 - 1
    out = algo.termination_reward(obs, act)
    if not absorbing:
        assert out is None
        return
    into, at_absorbing = out
    s_abs = torch.as_tensor(absorbing_state(4))
    by_hand = algo.user_reward({"obs": torch.as_tensor(with_indicator(obs.numpy())), "act": act,
                                "next_obs": s_abs.expand(4, -1), "terminated": torch.zeros(4)})
    with torch.no_grad():
        loop = algo.user_reward({"obs": s_abs[None], "act": torch.zeros(1, 1), "next_obs": s_abs[None],
                                 "terminated": torch.zeros(1)})
    assert into.shape == (4,) and torch.allclose(into, by_hand)
    assert at_absorbing == pytest.approx(float(loop[0]))
