"""irlbench/sac/networks.py: the triangle wave, the stationary policy's loss, BC's SB3 initialisation."""

import math

import numpy as np
import pytest
import torch


def test_triangle_wave_is_periodic_odd_and_bounded():
    from irlbench.sac.networks import triangle_wave

    x = torch.linspace(-10, 10, 401)
    assert torch.allclose(triangle_wave(x + 2 * math.pi), triangle_wave(x), atol=1e-5)
    assert torch.allclose(triangle_wave(-x), -triangle_wave(x), atol=1e-5)
    assert triangle_wave(torch.tensor(math.pi / 2)).item() == pytest.approx(1.1107207345 * math.pi / 2, rel=1e-6)
    assert triangle_wave(x).abs().max().item() <= 1.1107207345 * math.pi / 2 + 1e-5


def test_stationary_policy_faithful_loss_cuts_the_nll_from_the_mean():
    from irlbench.sac.networks import StationaryHeteroscedasticPolicy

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
    from irlbench.sac.networks import GaussianPolicy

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
