"""GAIL, AIRL, DAC and IQ-Learn: losses on tiny batches by hand, absorbing states, smoke runs."""

import math

import numpy as np
import pytest
import torch

from irlbench.absorbing import absorbing_state, absorbing_transitions, with_indicator
from irlbench.adversarial import discriminator_loss, gradient_penalty, reward_from_logits
from irlbench.algorithms.iq_learn import iq_loss
from irlbench.trainer import Trainer, resolve_config, run_experiment

FAST = {"sac": {"learning_starts": 50, "batch_size": 16, "hidden_sizes": [16, 16]}, "chunk": 100,
        "run": {"eval_every": 100, "eval_episodes": 1}}


def build(algo, tmp_path, task="Pendulum-v1", **over):
    cfg = resolve_config(algo, task, 0, {**FAST, **over})
    return Trainer(cfg, tmp_path / algo, progress=False)._build()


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


def test_airl_logit_is_shaped_reward_minus_log_pi(tmp_path):
    algo = build("airl", tmp_path)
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


@pytest.mark.parametrize("algo", ["gail", "airl", "dac", "iq_learn"])
def test_smoke_run_and_reward(algo, results, tmp_path):
    _, rows = run_experiment(algo, "Pendulum-v1", 0, FAST, 200, "smoke", results, progress=False)
    assert len(rows) == 3 and int(rows[-1]["env_steps"]) == 200
    a = build(algo, tmp_path)
    obs = torch.randn(4, 3)
    assert a.reward(obs, torch.zeros(4, 1), obs).shape == (4,)
