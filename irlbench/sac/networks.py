"""Networks shared by every method: one Gaussian policy class, one twin-critic ensemble."""

from __future__ import annotations

import math

import torch
from torch import nn
from torch.nn import functional as F

from irlbench.common.config import ACTIVATION_NAMES

ACTIVATIONS = {"relu": nn.ReLU, "tanh": nn.Tanh, "elu": nn.ELU, "leaky_relu": nn.LeakyReLU}
assert tuple(sorted(ACTIVATIONS)) == ACTIVATION_NAMES  # the names a config is checked against
LOG_STD_MIN, LOG_STD_MAX = -20.0, 2.0
_LOG_2PI = math.log(2 * math.pi)
# GaussianPolicy.log_prob: the last fraction of the (normalised) action range read as "at the bound"
ACTION_EDGE = 1e-3
_U_EDGE = math.atanh(1 - ACTION_EDGE)


def mlp(sizes: list[int], activation: str = "relu", out_activation: bool = False) -> nn.Sequential:
    """A multilayer perceptron with `activation` between the layers of `sizes`."""
    layers: list[nn.Module] = []
    for i in range(len(sizes) - 1):
        layers.append(nn.Linear(sizes[i], sizes[i + 1]))
        if i < len(sizes) - 2 or out_activation:
            layers.append(ACTIVATIONS[activation]())
    return nn.Sequential(*layers)


class RunningNorm(nn.Module):
    """Inputs standardised by the running mean and variance of every batch given to `update_stats` (imitation's
    RunningNorm: Chan et al.'s pairwise update, eps 1e-5; the identity until the first update). The statistics
    are buffers, so they travel with the module's state_dict (checkpoints)."""

    running_mean: torch.Tensor
    running_var: torch.Tensor
    count: torch.Tensor

    def __init__(self, num_features: int, eps: float = 1e-5):
        super().__init__()
        self.eps = eps
        self.register_buffer("running_mean", torch.zeros(num_features))
        self.register_buffer("running_var", torch.ones(num_features))
        self.register_buffer("count", torch.zeros((), dtype=torch.int64))

    @torch.no_grad()
    def update_stats(self, batch: torch.Tensor) -> None:
        """Merge a (n, features) batch's mean and variance into the running ones."""
        mean, var, n = batch.mean(0), batch.var(0, unbiased=False), batch.shape[0]
        total = self.count + n
        delta = mean - self.running_mean
        self.running_mean += delta * n / total
        self.running_var.mul_(self.count).add_(var * n + delta ** 2 * self.count * n / total).div_(total)
        self.count += n

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """x standardised by the running statistics (not updated here)."""
        return (x - self.running_mean) / torch.sqrt(self.running_var + self.eps)


class GaussianPolicy(nn.Module):
    """Diagonal Gaussian policy over a box action space.

    `squash=True` is SAC's tanh-squashed Gaussian (actions mapped affinely onto [low, high]);
    `squash=False` is a plain Gaussian whose actions are clipped to the box (PPO experts, BC).
    The log-std is a linear head (`state_dependent_std`) or one free parameter per dimension.
    Observations pass through a fixed affine normaliser (identity unless an expert set one).
    """

    # buffers (register_buffer): typed here so the type checker knows they are tensors
    action_low: torch.Tensor
    action_high: torch.Tensor
    obs_mean: torch.Tensor
    obs_std: torch.Tensor
    obs_clip: torch.Tensor

    def __init__(self, obs_dim: int, act_dim: int, hidden_sizes: tuple[int, ...] = (256, 256),
                 activation: str = "relu", squash: bool = True, state_dependent_std: bool = True,
                 action_low=None, action_high=None, init_log_std: float = 0.0):
        super().__init__()
        self.arch = dict(obs_dim=obs_dim, act_dim=act_dim, hidden_sizes=list(hidden_sizes),
                         activation=activation, squash=squash, state_dependent_std=state_dependent_std)
        self.trunk = mlp([obs_dim, *hidden_sizes], activation, out_activation=True)
        self.mean_head = nn.Linear(hidden_sizes[-1], act_dim)
        if state_dependent_std:
            self.log_std_head = nn.Linear(hidden_sizes[-1], act_dim)
        else:
            self.log_std = nn.Parameter(torch.full((act_dim,), float(init_log_std)))
        low = torch.as_tensor(action_low if action_low is not None else -torch.ones(act_dim), dtype=torch.float32)
        high = torch.as_tensor(action_high if action_high is not None else torch.ones(act_dim), dtype=torch.float32)
        self.register_buffer("action_low", low.clone())
        self.register_buffer("action_high", high.clone())
        self.register_buffer("obs_mean", torch.zeros(obs_dim))
        self.register_buffer("obs_std", torch.ones(obs_dim))
        self.register_buffer("obs_clip", torch.tensor(float("inf")))
        self.log_std_min = LOG_STD_MIN  # CSIL raises it: a variance floor bounds its log-likelihood reward

    @property
    def _scale(self) -> torch.Tensor:
        return (self.action_high - self.action_low) / 2

    @property
    def _bias(self) -> torch.Tensor:
        return (self.action_high + self.action_low) / 2

    def distribution_params(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Mean and log-std of the (pre-squash) Gaussian at obs."""
        x = ((obs - self.obs_mean) / self.obs_std).clamp(-self.obs_clip, self.obs_clip)
        h = self.trunk(x)
        mean = self.mean_head(h)
        if self.arch["state_dependent_std"]:
            log_std = self.log_std_head(h).clamp(self.log_std_min, LOG_STD_MAX)
        else:
            log_std = self.log_std.clamp(self.log_std_min, LOG_STD_MAX).expand_as(mean)
        return mean, log_std

    def forward(self, obs: torch.Tensor, deterministic: bool = False,
                with_log_prob: bool = True) -> tuple[torch.Tensor, torch.Tensor | None]:
        """Sample (or take the mean action); returns (action in env units, log-prob or None)."""
        mean, log_std = self.distribution_params(obs)
        std = log_std.exp()
        u = mean if deterministic else mean + std * torch.randn_like(mean)
        log_prob: torch.Tensor | None = None
        if with_log_prob:
            log_prob = (-0.5 * ((u - mean) / std) ** 2 - log_std - 0.5 * _LOG_2PI).sum(-1)
        if self.arch["squash"]:
            if log_prob is not None:
                # log|d tanh(u)/du| = 2 (log 2 - u - softplus(-2u)), numerically stable
                log_prob = log_prob - (2 * (math.log(2) - u - F.softplus(-2 * u))).sum(-1)
                log_prob = log_prob - torch.log(self._scale).sum()
            action = torch.tanh(u) * self._scale + self._bias
        else:
            action = torch.maximum(torch.minimum(u, self.action_high), self.action_low)
        return action, log_prob

    def log_prob(self, obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        """Log-density of given env-unit actions. Squashed: inverted through tanh; an action in the last
        `ACTION_EDGE` of the range (a demo action clipped to the bound, as PPO experts' are) gets the
        policy's mass in that edge bin divided by the bin's width, i.e. the density averaged over the bin.
        It stays finite and tells how likely the policy is to act at the bound, where the density at
        +-(1 - 1e-6) (the earlier clamp) was about -100 per saturated dimension for any policy."""
        return self.log_prob_given(*self.distribution_params(obs), action)

    def log_prob_given(self, mean: torch.Tensor, log_std: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        """log_prob from the Gaussian's parameters at the observations (a frozen policy's, computed once)."""
        if not self.arch["squash"]:
            return (-0.5 * ((action - mean) / log_std.exp()) ** 2 - log_std - 0.5 * _LOG_2PI).sum(-1)
        y = (action - self._bias) / self._scale
        u = torch.atanh(y.clamp(-1 + ACTION_EDGE, 1 - ACTION_EDGE))
        interior = (-0.5 * ((u - mean) / log_std.exp()) ** 2 - log_std - 0.5 * _LOG_2PI
                    - 2 * (math.log(2) - u - F.softplus(-2 * u)))
        side = torch.where(y >= 0, 1.0, -1.0)
        edge_mass = torch.special.log_ndtr((side * mean - _U_EDGE) / log_std.exp())  # P(side * u >= u_edge)
        at_edge = y.abs() >= 1 - ACTION_EDGE
        per_dim = torch.where(at_edge, edge_mass - math.log(ACTION_EDGE), interior)
        return per_dim.sum(-1) - torch.log(self._scale).sum()

    def log_prob_pre_squash(self, obs: torch.Tensor, u: torch.Tensor) -> torch.Tensor:
        """Exact log-density of the squashed action tanh(u) (env units) given its preimage u, as a squashed
        expert's demos record it: no tanh inversion, so a mean action at the bound is no special case."""
        if not self.arch["squash"]:
            raise ValueError("log_prob_pre_squash is defined for tanh-squashed policies only")
        mean, log_std = self.distribution_params(obs)
        per_dim = (-0.5 * ((u - mean) / log_std.exp()) ** 2 - log_std - 0.5 * _LOG_2PI
                   - 2 * (math.log(2) - u - F.softplus(-2 * u)))
        return per_dim.sum(-1) - torch.log(self._scale).sum()

    def entropy_estimate(self, obs: torch.Tensor) -> torch.Tensor:
        """Entropy of the pre-squash Gaussian (exact for squash=False)."""
        _, log_std = self.distribution_params(obs)
        return (log_std + 0.5 * (1 + _LOG_2PI)).sum(-1)


class EnsembleLinear(nn.Module):
    """n independent linear layers evaluated as one batched matmul (both SAC critics at once)."""

    def __init__(self, n: int, in_features: int, out_features: int):
        super().__init__()
        self.weight = nn.Parameter(torch.empty(n, in_features, out_features))
        self.bias = nn.Parameter(torch.empty(n, 1, out_features))
        bound = 1 / math.sqrt(in_features)  # same init range as nn.Linear
        nn.init.uniform_(self.weight, -bound, bound)
        nn.init.uniform_(self.bias, -bound, bound)

    def forward(self, x: torch.Tensor) -> torch.Tensor:  # x: (n, B, in) or (B, in)
        """The ensemble's members applied to their own input slices (E, B, in) -> (E, B, out)."""
        if x.dim() == 2:
            x = x.unsqueeze(0).expand(self.weight.shape[0], -1, -1)
        return torch.baddbmm(self.bias, x, self.weight)


class EnsembleLayerNorm(nn.Module):
    """LayerNorm over features with its own scale and offset per ensemble member: input (n, B, d)."""

    def __init__(self, n: int, features: int):
        super().__init__()
        self.weight = nn.Parameter(torch.ones(n, 1, features))
        self.bias = nn.Parameter(torch.zeros(n, 1, features))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """Layer normalisation per ensemble member."""
        return F.layer_norm(x, x.shape[-1:]) * self.weight + self.bias


class EnsembleQ(nn.Module):
    """n Q-functions Q_i(s, a); forward returns (n, B). `layer_norm`: Acme's LayerNormMLP, CSIL's critic:
    Linear -> LayerNorm -> tanh, then Linear -> activation ... (Acme pairs it with ELU)."""

    def __init__(self, obs_dim: int, act_dim: int, hidden_sizes: tuple[int, ...] = (256, 256),
                 n: int = 2, activation: str = "relu", layer_norm: bool = False):
        super().__init__()
        sizes = [obs_dim + act_dim, *hidden_sizes, 1]
        layers: list[nn.Module] = []
        for i in range(len(sizes) - 1):
            layers.append(EnsembleLinear(n, sizes[i], sizes[i + 1]))
            if i == 0 and layer_norm:
                layers += [EnsembleLayerNorm(n, sizes[1]), nn.Tanh()]
            elif i < len(sizes) - 2:
                layers.append(ACTIVATIONS[activation]())
        self.net = nn.Sequential(*layers)

    def forward(self, obs: torch.Tensor, act: torch.Tensor) -> torch.Tensor:
        """Q_i(s, a) for every critic i: shape (n_critics, batch)."""
        return self.net(torch.cat([obs, act], dim=-1)).squeeze(-1)


def triangle_wave(x: torch.Tensor) -> torch.Tensor:
    """Periodic piecewise-linear activation (period 2 pi, unit variance under wide inputs)."""
    z = torch.floor(x / math.pi + 0.5)
    sign = 1.0 - 2.0 * torch.remainder(z, 2.0)
    return 1.1107207345 * (x - math.pi * z) * sign


class StationaryHeteroscedasticPolicy(GaussianPolicy):
    """CSIL's stationary heteroscedastic tanh-Gaussian policy (Watson et al. 2023, 'hetstattri').

    An ELU MLP down to a bottleneck, then periodic (triangle-wave) random features of learnt length
    scales, a linear mean and a variance  prior_var tanh^2(sqrt(eps + ||f L_d||^2))  per action dimension
    (L_d lower triangular): away from the data the features decorrelate, so the policy falls back towards
    its wide prior instead of extrapolating a confident action. That keeps CSIL's log-likelihood reward
    near zero off the demonstrations.
    """

    def __init__(self, obs_dim: int, act_dim: int, hidden_sizes: tuple[int, ...] = (256, 256),
                 bottleneck: int = 12, n_features: int = 256, prior_variance: float = 0.75,
                 action_low=None, action_high=None):
        super().__init__(obs_dim, act_dim, (*hidden_sizes, bottleneck), "elu", squash=True,
                         action_low=action_low, action_high=action_high)
        del self.mean_head, self.log_std_head
        self.arch.update(kind="stationary", bottleneck=bottleneck, n_features=n_features,
                         prior_variance=prior_variance)
        self.prior_std = math.sqrt(prior_variance)
        self.random_weights = nn.Parameter(torch.randn(bottleneck, n_features // 2))
        self.log_lengthscales = nn.Parameter(torch.full((bottleneck,), -5.0))
        self.loc_weights = nn.Parameter(torch.zeros(n_features, act_dim))
        self.scale_tril = nn.Parameter(torch.eye(n_features).repeat(act_dim, 1, 1))
        self.faithful = False  # BC pretraining: variance fitted on detached features and mean

    def features(self, obs: torch.Tensor) -> torch.Tensor:
        """The periodic (triangle-wave) features of the bottleneck."""
        x = ((obs - self.obs_mean) / self.obs_std).clamp(-self.obs_clip, self.obs_clip)
        wx = (self.trunk(x) * self.log_lengthscales.exp()) @ self.random_weights
        f = torch.cat([triangle_wave(wx + math.pi / 4), triangle_wave(wx - math.pi / 4)], -1)
        return f / math.sqrt(f.shape[-1])

    def distribution_params(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Mean and log-std of the Gaussian at obs."""
        f = self.features(obs)
        mean = f @ self.loc_weights
        f_var = f.detach() if self.faithful else f
        v = torch.einsum("dij,bi->bdj", torch.tril(self.scale_tril), f_var.reshape(-1, f.shape[-1]))
        var = (v ** 2).sum(-1).reshape(*f.shape[:-1], -1)
        std = self.prior_std * torch.tanh(torch.sqrt(1e-5 + var))
        if self.faithful:
            mean = mean.detach()
        return mean, torch.log(std)

    def faithful_loss(self, obs: torch.Tensor, act: torch.Tensor) -> torch.Tensor:
        """'Faithful' heteroscedastic regression: MSE of the mode plus the NLL with mean and variance
        features cut (reference sil/pretraining.py::faithful_loss)."""
        self.faithful = False
        mean, _ = self.distribution_params(obs)
        target = ((act - self._bias) / self._scale).clamp(-1.0, 1.0)
        mse = ((torch.tanh(mean) - target) ** 2).mean()
        self.faithful = True
        try:
            nll = -self.log_prob(obs, act).mean()
        finally:
            self.faithful = False
        return mse + nll
