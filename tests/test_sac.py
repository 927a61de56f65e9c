import math

import numpy as np
import pytest
import torch

from irlbench.sac.agent import SAC, SACConfig
from irlbench.sac.networks import EnsembleQ, GaussianPolicy


def small_sac(**kw):
    cfg = SACConfig(hidden_sizes=(8, 8), batch_size=4, buffer_size=64, learn_alpha=kw.pop("learn_alpha", False), **kw)
    return SAC(3, 2, np.array([-2.0, -1.0]), np.array([2.0, 1.0]), cfg, seed=0)


def batch(seed=0, n=4):
    g = torch.Generator().manual_seed(seed)
    return {"obs": torch.randn(n, 3, generator=g), "act": torch.rand(n, 2, generator=g) - 0.5,
            "next_obs": torch.randn(n, 3, generator=g), "env_reward": torch.randn(n, generator=g),
            "terminated": torch.tensor([0.0, 1.0, 0.0, 0.0])[:n]}


def test_squashed_log_prob_matches_change_of_variables():
    torch.manual_seed(0)
    pol = GaussianPolicy(3, 2, (8,), action_low=np.array([-2.0, -1.0]), action_high=np.array([2.0, 1.0]))
    obs = torch.randn(5, 3)
    action, logp = pol(obs)
    assert torch.allclose(pol.log_prob(obs, action), logp, atol=1e-4)
    # brute force: log N(u) - log|d a / d u|, a = tanh(u) * scale + bias
    mean, log_std = pol.distribution_params(obs)
    y = action / torch.tensor([2.0, 1.0])
    u = torch.atanh(y)
    base = torch.distributions.Normal(mean, log_std.exp()).log_prob(u).sum(-1)
    jac = torch.log(torch.tensor([2.0, 1.0]) * (1 - y ** 2)).sum(-1)
    assert torch.allclose(base - jac, logp, atol=1e-3)
    assert (action.abs() <= torch.tensor([2.0, 1.0])).all()


def test_unsquashed_policy_clips_and_scores_like_normal():
    torch.manual_seed(0)
    pol = GaussianPolicy(3, 2, (8,), squash=False, state_dependent_std=False, init_log_std=-1.0)
    obs, act = torch.randn(4, 3), torch.rand(4, 2) - 0.5
    mean, log_std = pol.distribution_params(obs)
    ref = torch.distributions.Normal(mean, log_std.exp()).log_prob(act).sum(-1)
    assert torch.allclose(pol.log_prob(obs, act), ref, atol=1e-5)
    assert torch.allclose(pol.entropy_estimate(obs), torch.distributions.Normal(mean, log_std.exp()).entropy().sum(-1))


def test_ensemble_critic_equals_two_separate_mlps():
    torch.manual_seed(0)
    q = EnsembleQ(3, 2, (4,), n=2)
    obs, act = torch.randn(6, 3), torch.randn(6, 2)
    x = torch.cat([obs, act], -1)
    w1, b1, w2, b2 = q.net[0].weight, q.net[0].bias, q.net[2].weight, q.net[2].bias
    for i in range(2):
        ref = torch.relu(x @ w1[i] + b1[i]) @ w2[i] + b2[i]
        assert torch.allclose(q(obs, act)[i], ref.squeeze(-1), atol=1e-6)


def test_critic_loss_hand_computed():
    sac = small_sac(gamma=0.9, alpha=0.5)
    b = batch()
    reward = torch.tensor([1.0, 2.0, 3.0, 4.0])
    torch.manual_seed(7)
    loss = sac.critic_loss(b, reward)
    torch.manual_seed(7)
    with torch.no_grad():
        a2, logp2 = sac.actor(b["next_obs"])
        qn = sac.critic_target(b["next_obs"], a2)
        target = reward + 0.9 * (1 - b["terminated"]) * (torch.minimum(qn[0], qn[1]) - 0.5 * logp2)
    q = sac.critic(b["obs"], b["act"])
    expected = ((q[0] - target) ** 2).mean() + ((q[1] - target) ** 2).mean()
    assert torch.allclose(loss, expected, atol=1e-6)


def test_terminated_rows_do_not_bootstrap():
    sac = small_sac(gamma=0.99)
    b = batch()
    with torch.no_grad():
        for p in sac.critic_target.parameters():
            p.add_(100.0)  # huge next-state values: only non-terminal rows may see them
    reward = torch.zeros(4)
    q = sac.critic(b["obs"], b["act"]).detach()
    torch.manual_seed(0)
    loss_terminal_only = sac.critic_loss({**b, "terminated": torch.ones(4)}, reward)
    assert torch.allclose(loss_terminal_only, (q ** 2).mean(1).sum(), atol=1e-5)


def test_actor_step_leaves_critic_untouched_and_relabels_reward():
    sac = small_sac()
    b = batch()
    seen = {}

    def reward_fn(b):
        seen["called"] = True
        return b["obs"].sum(-1)

    critic_before = [p.clone() for p in sac.critic.parameters()]
    sac.critic_opt.step = lambda: None  # isolate: only the actor may move
    out = sac.update(b, reward_fn)
    assert seen["called"]
    assert torch.allclose(out["reward_mean"], b["obs"].sum(-1).mean())
    for p, q in zip(sac.critic.parameters(), critic_before):
        assert torch.equal(p, q)
    assert all(p.requires_grad for p in sac.critic.parameters())


def test_learned_alpha_moves_towards_target_entropy():
    sac = small_sac(learn_alpha=True, alpha=1.0, lr=0.05)
    for _ in range(20):
        sac.update(batch())
    assert sac.alpha.item() != pytest.approx(1.0)
    fixed = small_sac(alpha=0.2)
    fixed.update(batch())
    assert fixed.alpha.item() == pytest.approx(0.2)


def test_target_polyak_step():
    sac = small_sac(tau=0.25)
    before_t = [p.clone() for p in sac.critic_target.parameters()]
    sac.update(batch())
    for t0, t1, c in zip(before_t, sac.critic_target.parameters(), sac.critic.parameters()):
        assert torch.allclose(t1, t0 + 0.25 * (c - t0), atol=1e-6)


def test_full_state_roundtrip():
    sac = small_sac()
    for i in range(6):
        sac.buffer.add(np.ones(3) * i, np.zeros(2), 1.0, np.ones(3), False)
    sac.train_step()
    state = sac.state_dict_full()
    other = small_sac()
    other.load_state_dict_full(state)
    torch.manual_seed(3)
    a = sac.train_step()
    torch.manual_seed(3)
    b = other.train_step()
    assert math.isclose(float(a["critic_loss"]), float(b["critic_loss"]), rel_tol=1e-6)


@pytest.mark.parametrize("random_warmup", [True, False])
def test_warmup_actions_random_or_from_the_policy(random_warmup):
    import gymnasium as gym

    from irlbench.sac.agent import EnvStepper

    env = gym.make("Pendulum-v1")
    agent = SAC(3, 1, np.array([-2.0]), np.array([2.0]),
                SACConfig(hidden_sizes=(8, 8), batch_size=4, learning_starts=50, random_warmup=random_warmup), seed=0)
    with torch.no_grad():  # a policy that always pushes hard left: tanh(-10) * 2 ~ -2
        agent.actor.mean_head.weight.zero_()
        agent.actor.mean_head.bias.fill_(-10.0)
        agent.actor.log_std_head.weight.zero_()
        agent.actor.log_std_head.bias.fill_(-10.0)
    stepper = EnvStepper(env, agent, seed=0)
    stepper.step(20)
    acts = agent.buffer.act[:20].numpy()
    if random_warmup:
        assert acts.std() > 0.3      # uniform on [-2, 2]
    else:
        assert np.allclose(acts, -2.0, atol=1e-3)
    assert agent.n_updates == 0 and stepper.last_updates == 0  # no updates before learning_starts either way


def _plain_critics(ensemble: EnsembleQ) -> list[torch.nn.Sequential]:
    """Two ordinary nn.Linear MLPs holding copies of the ensemble's weights."""
    layers = [m for m in ensemble.net if hasattr(m, "weight")]
    nets = []
    for i in range(layers[0].weight.shape[0]):
        mods = []
        for k, layer in enumerate(layers):
            lin = torch.nn.Linear(layer.weight.shape[1], layer.weight.shape[2])
            with torch.no_grad():
                lin.weight.copy_(layer.weight[i].T)
                lin.bias.copy_(layer.bias[i, 0])
            mods.append(lin)
            if k < len(layers) - 1:
                mods.append(torch.nn.ReLU())
        nets.append(torch.nn.Sequential(*mods))
    return nets


def test_optimised_update_equals_a_plain_reference_update():
    """SAC.update (batched twin critics, foreach Adam and lerp targets, frozen critics in the actor step)
    against the textbook update written with separate critics and per-parameter Adam, same batch and seed."""
    import copy

    sac = small_sac(learn_alpha=True, gamma=0.9, tau=0.1)
    actor = copy.deepcopy(sac.actor)
    critics, targets = _plain_critics(sac.critic), _plain_critics(sac.critic_target)
    log_alpha = torch.nn.Parameter(sac.log_alpha.detach().clone())
    lr = sac.cfg.lr
    actor_opt = torch.optim.Adam(actor.parameters(), lr=lr, foreach=False)
    critic_opt = torch.optim.Adam([p for c in critics for p in c.parameters()], lr=lr, foreach=False)
    alpha_opt = torch.optim.Adam([log_alpha], lr=lr, foreach=False)
    b = batch()
    for step in range(3):
        torch.manual_seed(100 + step)
        sac.update(b)
        torch.manual_seed(100 + step)
        alpha = log_alpha.detach().exp()
        with torch.no_grad():
            a2, logp2 = actor(b["next_obs"])
            x2 = torch.cat([b["next_obs"], a2], -1)
            q_next = torch.minimum(targets[0](x2), targets[1](x2)).squeeze(-1)
            y = b["env_reward"] + 0.9 * (1 - b["terminated"]) * (q_next - alpha * logp2)
        x = torch.cat([b["obs"], b["act"]], -1)
        q_loss = sum(((c(x).squeeze(-1) - y) ** 2).mean() for c in critics)
        critic_opt.zero_grad()
        q_loss.backward()
        critic_opt.step()
        a, logp = actor(b["obs"])
        xa = torch.cat([b["obs"], a], -1)
        pi_loss = (alpha * logp - torch.minimum(critics[0](xa), critics[1](xa)).squeeze(-1)).mean()
        actor_opt.zero_grad()
        pi_loss.backward()  # also fills critic grads, which the next critic step zeroes first
        actor_opt.step()
        alpha_loss = -(log_alpha * (logp.detach() + sac.target_entropy)).mean()
        alpha_opt.zero_grad()
        alpha_loss.backward()
        alpha_opt.step()
        with torch.no_grad():
            for c, t in zip(critics, targets):
                for p, tp in zip(c.parameters(), t.parameters()):
                    tp.mul_(0.9).add_(0.1 * p)
    for got, want in zip(sac.actor.parameters(), actor.parameters()):
        assert torch.allclose(got, want, atol=1e-6)
    for mine, ref in ((sac.critic, critics), (sac.critic_target, targets)):
        for got, want in zip(_plain_critics(mine), ref):
            for p, q in zip(got.parameters(), want.parameters()):
                assert torch.allclose(p, q, atol=1e-6)
    assert torch.allclose(sac.log_alpha, log_alpha, atol=1e-6)


def test_ensemble_layer_norm_equals_one_layer_norm_per_critic():
    from irlbench.sac.networks import EnsembleLayerNorm

    torch.manual_seed(0)
    ln = EnsembleLayerNorm(2, 5)
    with torch.no_grad():
        ln.weight.normal_()
        ln.bias.normal_()
    x = torch.randn(2, 4, 5)
    for i in range(2):
        ref = torch.nn.LayerNorm(5)
        with torch.no_grad():
            ref.weight.copy_(ln.weight[i, 0])
            ref.bias.copy_(ln.bias[i, 0])
        assert torch.allclose(ln(x)[i], ref(x[i]), atol=1e-6)


def test_layer_norm_critic_is_acmes_layer_norm_mlp():
    """Linear -> LayerNorm -> tanh, then Linear -> ELU -> Linear (CSIL's reference critic)."""
    from irlbench.sac.networks import EnsembleLinear, EnsembleQ

    torch.manual_seed(0)
    q = EnsembleQ(3, 2, (8, 8), n=2, activation="elu", layer_norm=True)
    obs, act = torch.randn(5, 3), torch.randn(5, 2)
    x = torch.cat([obs, act], -1)
    lin = [m for m in q.net if isinstance(m, EnsembleLinear)]
    ln = q.net[1]
    for i in range(2):
        h = torch.tanh(torch.nn.functional.layer_norm(x @ lin[0].weight[i] + lin[0].bias[i], (8,))
                       * ln.weight[i, 0] + ln.bias[i, 0])
        h = torch.nn.functional.elu(h @ lin[1].weight[i] + lin[1].bias[i])
        want = (h @ lin[2].weight[i] + lin[2].bias[i]).squeeze(-1)
        assert torch.allclose(q(obs, act)[i], want, atol=1e-5)


def _filled_sac(seed=0, act_dim=2, **cfg):
    rng = np.random.default_rng(seed)
    cfg = {"batch_size": 16, "hidden_sizes": (16, 16), "buffer_size": 256, **cfg}
    high = np.linspace(2.0, 1.0, act_dim)
    sac = SAC(5, act_dim, -high, high, SACConfig(**cfg), seed=0)
    for i in range(64):
        sac.buffer.add(rng.normal(size=5), rng.uniform(-1, 1, act_dim), rng.normal(), rng.normal(size=5), i % 9 == 0)
    return sac


def test_bench_update_timer_runs_real_updates_in_each_precision():
    from irlbench.suite.bench import update_ms

    agents = {"fp32": _filled_sac(), "bf16": _filled_sac(precision="bf16"), "autograd": _filled_sac(manual_gradients=False)}
    before = {k: [p.detach().clone() for p in a.critic.parameters()] for k, a in agents.items()}
    ms = update_ms(agents, updates=4, rounds=2)
    assert set(ms) == set(agents) and all(v > 0 for v in ms.values())
    for name, agent in agents.items():
        assert agent.n_updates == 14 and all(p.dtype == torch.float32 for p in agent.critic.parameters())
        assert any(not torch.equal(a, b) for a, b in zip(before[name], agent.critic.parameters()))


@pytest.mark.parametrize("cfg", [dict(), dict(learn_alpha=False, alpha=0.3), dict(activation="tanh"),
                                 dict(activation="elu", n_critics=3, hidden_sizes=(16, 8, 12)),
                                 dict(gamma=0.9, tau=0.2, actor_lr=1e-3)])
def test_hand_derived_update_equals_the_autograd_update(cfg):
    """Same batches, same RNG: the hand-derived update (flat buffers, manual backward) against the same
    update through autograd, over several steps (weights, optimiser moments, targets, alpha, metrics)."""
    fast, slow = _filled_sac(**cfg), _filled_sac(manual_gradients=False, **cfg)
    assert fast._manual is not None and slow._manual is None
    _assert_updates_alike(fast, slow)


@pytest.mark.parametrize("cfg", [dict(), dict(n_critics=1, learn_alpha=False, alpha=0.01, actor_lr=3e-5),
                                 dict(activation="elu", n_critics=3, hidden_sizes=(16, 8, 12))])
def test_hand_derived_actor_step_equals_the_autograd_actor_step(cfg):
    """SAC.actor_step, which IQ-Learn and P2IL take after their own critic step: the hand-derived form against
    autograd's on the same observations and RNG, over several steps (loss, log pi, weights, Adam moments)."""
    fast, slow = _filled_sac(**cfg), _filled_sac(manual_gradients=False, **cfg)
    assert fast._manual is not None and slow._manual is None
    for step in range(4):
        obs = torch.as_tensor(np.random.default_rng(step).normal(size=(12, 5)), dtype=torch.float32)
        torch.manual_seed(step)
        loss_fast, logp_fast = fast.actor_step(obs)
        torch.manual_seed(step)
        loss_slow, logp_slow = slow.actor_step(obs)
        assert torch.allclose(loss_fast, loss_slow, rtol=1e-5, atol=1e-6)
        assert torch.allclose(logp_fast, logp_slow.detach(), rtol=1e-5, atol=1e-5)
    for (name, p), (_, q) in zip(fast.actor.state_dict().items(), slow.actor.state_dict().items()):
        assert torch.allclose(p, q, rtol=1e-5, atol=1e-6), name
    for (name, p), (_, q) in zip(fast.critic.state_dict().items(), slow.critic.state_dict().items()):
        assert torch.equal(p, q), name  # frozen in the actor step
    a, b = fast.actor_opt.state_dict()["state"], slow.actor_opt.state_dict()["state"]
    for i in b:
        assert float(a[i]["step"]) == float(b[i]["step"]) == 4.0
        assert torch.allclose(a[i]["exp_avg"], b[i]["exp_avg"], rtol=1e-4, atol=1e-9)


def _assert_updates_alike(fast, ref, steps: int = 5):
    """`steps` updates of both agents on the same batches and RNG; then metrics, every weight, target and
    Adam moment agree."""
    for step in range(steps):
        torch.manual_seed(step)
        m_fast = fast.train_step()
        torch.manual_seed(step)
        m_ref = ref.train_step()
        for k in m_ref:
            assert torch.allclose(m_fast[k], m_ref[k], rtol=1e-5, atol=1e-6), k
    for (name, p), (_, q) in zip(fast.state_dict().items(), ref.state_dict().items()):
        assert torch.allclose(p, q, rtol=1e-5, atol=1e-6, equal_nan=True), name
    for opt in ("actor_opt", "critic_opt", "alpha_opt"):
        a, b = getattr(fast, opt).state_dict()["state"], getattr(ref, opt).state_dict()["state"]
        for i in b:
            assert float(a[i]["step"]) == float(b[i]["step"])
            assert torch.allclose(a[i]["exp_avg_sq"], b[i]["exp_avg_sq"], rtol=1e-4, atol=1e-10)


@pytest.mark.parametrize("cfg", [dict(), dict(learn_alpha=False, alpha=0.3),
                                 dict(n_critics=3, hidden_sizes=(16, 8, 12), gamma=0.9, tau=0.2, actor_lr=1e-3),
                                 dict(n_critics=1, hidden_sizes=(24,), batch_size=1),
                                 dict(act_dim=8)])  # wide heads and dL/da: BLAS instead of the per-row kernels
def test_native_kernels_equal_the_python_ops(cfg):
    """The C++ update (irlbench/sac/native.cpp) against the same update as Python tensor ops: same
    batches and RNG, every weight, Adam moment and metric after 5 updates. Needs the kernels built (g++ and
    ninja, as CI has): a failed build fails here rather than passing unseen."""
    from irlbench.sac import native
    from irlbench.sac.update import ManualSACUpdate

    if not native.enabled():  # the user switched the C++ path off for this run: nothing of it to test
        pytest.skip("IRLBENCH_NATIVE=0")
    assert native.kernels() is not None, "the C++ SAC kernels did not build (see the warning above)"
    fast, ref = _filled_sac(**cfg), _filled_sac(**cfg)
    fast._manual, ref._manual = ManualSACUpdate(fast, native=True), ManualSACUpdate(ref, native=False)
    assert fast._manual.native is not None and ref._manual.native is None
    _assert_updates_alike(fast, ref)
    torch.manual_seed(9)
    obs = np.random.default_rng(4).normal(size=(7, 5)).astype(np.float32)
    got = fast._manual.act(torch.as_tensor(obs), deterministic=False)
    torch.manual_seed(9)
    assert torch.allclose(got, ref._manual.act(torch.as_tensor(obs), deterministic=False), atol=1e-6)


def test_native_kernels_off_is_the_python_path(monkeypatch):
    from irlbench.sac import native

    monkeypatch.setenv("IRLBENCH_NATIVE", "0")
    native.kernels.cache_clear()
    try:
        assert _filled_sac()._manual.native is None
    finally:
        monkeypatch.delenv("IRLBENCH_NATIVE")
        native.kernels.cache_clear()


@pytest.mark.parametrize("precision", ["fp32", "bf16"])
def test_fast_act_is_the_policy_forward(precision):
    """SAC.act without autograd or module calls: the policy's own action, same RNG draw, one obs or a batch."""
    sac = _filled_sac(precision=precision)
    assert sac._manual is not None
    tol = 1e-6 if precision == "fp32" else 5e-2
    for obs in (np.random.default_rng(1).normal(size=5), np.random.default_rng(2).normal(size=(7, 5))):
        for deterministic in (True, False):
            torch.manual_seed(3)
            got = sac.act(obs.astype(np.float32), deterministic)
            torch.manual_seed(3)
            with torch.no_grad():
                want, _ = sac.actor(torch.as_tensor(obs, dtype=torch.float32), deterministic=deterministic,
                                    with_log_prob=False)
            assert got.shape == want.shape and np.allclose(got, want.numpy(), atol=tol)


@pytest.mark.parametrize("native", [True, False], ids=["cpp", "python"])
def test_bf16_update_stays_close_to_fp32(native):
    """bf16 matrix products perturb each step slightly (8-bit mantissa), not systematically: the C++ update
    (hidden-to-hidden products in bf16) and the Python ops (every hidden layer in bf16)."""
    from irlbench.sac import native as native_module
    from irlbench.sac.update import ManualSACUpdate

    if native and not native_module.enabled():  # C++ path switched off for this run; the python case still runs
        pytest.skip("IRLBENCH_NATIVE=0")
    fast, ref = _filled_sac(precision="bf16"), _filled_sac()
    fast._manual = ManualSACUpdate(fast, "bf16", native=native)
    assert (fast._manual.native is not None) == native and bool(fast._manual.shadows) == native
    torch.manual_seed(0)
    m_bf16 = fast.train_step()
    torch.manual_seed(0)
    m_fp32 = ref.train_step()
    for k in ("critic_loss", "actor_loss"):
        assert torch.allclose(m_bf16[k], m_fp32[k], rtol=2e-2, atol=1e-3), k
    for p, q in zip(fast.critic.parameters(), ref.critic.parameters()):
        assert (p - q).abs().max() <= 2 * fast.cfg.lr + 1e-7  # one Adam step moves a weight by at most ~lr
    assert any(not torch.equal(p, q) for p, q in zip(fast.critic.parameters(), ref.critic.parameters()))


def test_flat_adam_is_torch_fused_adam_and_shares_its_state_format():
    from irlbench.sac.flat import FlatAdam, FlatParameters

    torch.manual_seed(0)
    net, ref = torch.nn.Linear(4, 3), torch.nn.Linear(4, 3)
    ref.load_state_dict(net.state_dict())
    flat_opt = FlatAdam(FlatParameters(list(net.parameters())), lr=1e-2)
    torch_opt = torch.optim.Adam(ref.parameters(), lr=1e-2, fused=True)
    for _ in range(4):
        x = torch.randn(8, 4)
        for model, opt in ((net, flat_opt), (ref, torch_opt)):
            opt.zero_grad(set_to_none=True)
            model(x).pow(2).sum().backward()
            opt.step()
    for p, q in zip(net.parameters(), ref.parameters()):
        assert torch.equal(p, q)  # the same kernel
    assert net.weight.grad.data_ptr() == flat_opt.flat.grad.data_ptr()  # autograd wrote into the flat grad
    other = FlatAdam(FlatParameters(list(torch.nn.Linear(4, 3).parameters())), lr=1.0)
    other.load_state_dict(torch_opt.state_dict())  # a torch Adam checkpoint loads into FlatAdam ...
    assert other.steps == 4 and other.lr == 1e-2
    assert torch.equal(other.exp_avg, flat_opt.exp_avg)
    torch.optim.Adam(ref.parameters()).load_state_dict(flat_opt.state_dict())  # ... and the other way


def test_checkpoints_of_the_torch_adam_era_load():
    """A SAC checkpoint written when the optimisers were torch Adam on module.parameters() (the policy's
    heads interleaved weight, bias, weight, bias) loads into the flat optimisers parameter by parameter."""
    sac = _filled_sac()
    old_opt = torch.optim.Adam(sac.actor.parameters(), lr=sac.cfg.lr)
    for p in sac.actor.parameters():
        p.grad = torch.randn_like(p)
    old_opt.step()
    want = {name: old_opt.state[p]["exp_avg"].clone() for name, p in sac.actor.named_parameters()}
    state = sac.state_dict_full()
    state["actor_opt"] = old_opt.state_dict()
    fresh = _filled_sac()
    fresh.load_state_dict_full(state)
    got = fresh.actor_opt.state_dict()["state"]
    for i, (name, _) in enumerate(fresh.actor.named_parameters()):
        assert torch.equal(got[i]["exp_avg"], want[name]), name
    assert fresh.actor_opt.steps == 1
    fresh.train_step()  # and it trains on


def test_bad_precision_is_a_clear_error():
    from irlbench.common.errors import UserError

    with pytest.raises(UserError, match="sac.precision 'fp16' is not one of"):
        SACConfig(precision="fp16")
    with pytest.raises(UserError, match="needs the hand-derived update"):
        SACConfig(precision="bf16", critic_layer_norm=True)


def test_stepper_reports_the_gradient_steps_it_made():
    import gymnasium as gym

    from irlbench.sac.agent import EnvStepper

    env = gym.make("Pendulum-v1")
    agent = SAC(3, 1, env.action_space.low, env.action_space.high,
                SACConfig(hidden_sizes=(8, 8), batch_size=4, learning_starts=10, gradient_steps=2), seed=0)
    stepper = EnvStepper(env, agent, seed=0)
    stepper.step(15)  # updates after steps 10..15: 6 rounds of 2 gradient steps
    assert stepper.last_updates == 12 == agent.n_updates
    stepper.step(3)
    assert stepper.last_updates == 6 and agent.n_updates == 18
