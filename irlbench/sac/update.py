"""The SAC update with hand-derived gradients: the same losses as `SAC.critic_loss`/`SAC.actor_loss`
and the same Adam, about 150 tensor ops per update instead of ~1,300 through autograd.

Why: at the reference IRL sizes (batch 100, 256x256) the update's matrix products take ~2 ms and
everything else (autograd's graph, per-op dispatch, per-tensor Adam) ~7 ms on one CPU thread. Here
every gradient is a few matrix products written straight into the flat grad buffer (irlbench.sac.flat),
and each Adam step is one fused kernel per network. `tests/test_sac.py` checks it against the autograd update on the
same batch and seed; `SACConfig.manual_gradients: false` runs the autograd update instead.

For ReLU agents the same update runs in C++ where it is built (irlbench/sac/native.cpp via irlbench/sac/native.py:
`_native_update`, two calls with Adam and the polyak step between); the methods below are then used for
acting only, and they are the Python-op fallback and the reference the C++ update is tested against.

`precision="bf16"` (optional; fp32 is the reference): in the C++ update the hidden-to-hidden products run
in bfloat16 from bf16 shadows of the weights (`shadows`), all else fp32; in the Python ops below every
hidden layer's matrix products run in bfloat16 (AMX/AVX512-BF16 CPUs do them 4-6x faster than fp32 here), from bf16 copies of the fp32
weights made once per step; the output layers, the losses, the distribution math, the gradients'
accumulation and Adam stay fp32. Output layers stay fp32 because a Q-value of a few hundred would
lose its units digit in bf16's 8-bit mantissa.

Derivation notes (B batch rows, n critics, A action dims; everything else is the chain rule):
- critic: L = sum_i mean_b (Q_i - y)^2, so dL/dQ_i = 2 (Q_i - y) / B; back through each critic's
  layers with one batched matmul per layer.
- actor: L = mean_b (alpha log pi(a|s) - min_i Q_i(s, a)), a = tanh(u) * scale + bias,
  u = mean + std * eps. The Gaussian term of log pi does not depend on (mean, std) along the
  reparameterised path (its two partial derivatives cancel), so d log pi / d log_std = -1 per
  dimension and d log pi / du = 2 tanh(u) (the squashing correction). The critic's weights get no
  gradient in the actor step (as `SAC.actor_step` freezes them).
- alpha: L = -mean_b log_alpha (log pi + target_entropy), dL/dlog_alpha = -mean_b(log pi + H_target).
"""

from __future__ import annotations

import math

import torch
from torch import nn
from torch.nn import functional as F

from irlbench.envs.absorbing import is_absorbing
from irlbench.sac.flat import FlatParameters
from irlbench.sac.native import kernels as native_kernels
from irlbench.sac.networks import _LOG_2PI, LOG_STD_MAX, EnsembleQ, GaussianPolicy

# activation applied in place, and its backward in place on the incoming grad, written in terms of the
# activation's *output* (in place: one pass over memory less, and no fresh (n, B, H) buffer per layer)
ACTIVATIONS = {
    "relu": (torch.relu_, lambda g, out: torch.ops.aten.threshold_backward.grad_input(g, out, 0.0, grad_input=g)),
    "tanh": (torch.tanh_, lambda g, out: torch.ops.aten.tanh_backward.grad_input(g, out, grad_input=g)),
    "elu": (lambda x: F.elu(x, inplace=True),
            lambda g, out: torch.ops.aten.elu_backward.grad_input(g, 1.0, 1, 1, True, out, grad_input=g)),
}
PRECISIONS = {"fp32": torch.float32, "bf16": torch.bfloat16}


def supports(actor: nn.Module, critic: nn.Module, activation: str, critic_layer_norm: bool) -> bool:
    """Whether the hand-derived update covers this agent (else the autograd update runs)."""
    return bool(type(actor) is GaussianPolicy and actor.arch["squash"] and actor.arch["state_dependent_std"]
                and type(critic) is EnsembleQ and not critic_layer_norm and activation in ACTIVATIONS)


def actor_parameter_order(actor: GaussianPolicy) -> list[torch.Tensor]:
    """Trunk layers, then both heads' weights side by side, then both heads' biases: the two heads
    become one (2A, H) matrix in the flat buffer."""
    trunk = [p for layer in actor.trunk if isinstance(layer, nn.Linear) for p in (layer.weight, layer.bias)]
    return trunk + [actor.mean_head.weight, actor.log_std_head.weight, actor.mean_head.bias, actor.log_std_head.bias]


class _Net:
    """Views of one network's layers in its flat buffers: hidden layers in the compute dtype (the flat
    fp32 buffer itself, or a bf16 copy of its hidden part), the output layer always fp32."""

    def __init__(self, flat: FlatParameters, hidden: list[tuple[torch.Tensor, torch.Tensor]],
                 out_weight: tuple[torch.Tensor, torch.Tensor], out_bias: tuple[torch.Tensor, torch.Tensor],
                 dtype: torch.dtype):
        self.flat, self.dtype = flat, dtype
        self.hidden_end = flat.offset_of(hidden[-1][1]) + hidden[-1][1].numel()  # hidden params come first
        if dtype == flat.data.dtype:
            self.data, self.grad = flat.data, flat.grad
        else:
            self.data = torch.empty(self.hidden_end, dtype=dtype)
            self.grad = torch.empty(self.hidden_end, dtype=dtype)
        self.w: list[torch.Tensor] = []
        self.b: list[torch.Tensor] = []
        self.gw: list[torch.Tensor] = []
        self.gb: list[torch.Tensor] = []
        for weight, bias in hidden:
            for p, values, grads in ((weight, self.w, self.gw), (bias, self.b, self.gb)):
                start = flat.offset_of(p)
                values.append(self.data[start:start + p.numel()].view(p.shape))
                grads.append(self.grad[start:start + p.numel()].view(p.shape))
        self.w_out, self.gw_out = out_weight
        self.b_out, self.gb_out = out_bias
        # transposed views, made once: they stay views of the buffers, which every step updates in place
        self.w_t = [w.transpose(-1, -2) for w in self.w]
        self.w_out_t = self.w_out.transpose(-1, -2)

    def refresh(self) -> None:
        """Re-cast the hidden weights after an optimiser step (bf16 only)."""
        if self.data is not self.flat.data:
            self.data.copy_(self.flat.data[:self.hidden_end])

    def commit_grads(self) -> None:
        """Hand the hidden layers' grads to the fp32 flat grad that Adam reads (bf16 only)."""
        if self.grad is not self.flat.grad:
            self.flat.grad[:self.hidden_end].copy_(self.grad)


def _critic_net(flat: FlatParameters, critic: EnsembleQ, dtype: torch.dtype) -> _Net:
    layers: list = [m for m in critic.net if hasattr(m, "weight")]  # EnsembleLinear layers
    *hidden, out = layers
    return _Net(flat, [(m.weight, m.bias) for m in hidden], flat.views(out.weight), flat.views(out.bias), dtype)


class ManualSACUpdate:
    """Binds to one SAC agent's flat buffers; `__call__(batch, reward)` is one full SAC update."""

    def __init__(self, sac, precision: str = "fp32", native: bool | None = None, absorbing: bool = False):
        """`native`: the update in C++ (irlbench/sac/native.py; ReLU agents). None: wherever the kernels are
        built (IRLBENCH_NATIVE=0 turns them off); False: Python tensor ops only. With bf16 the C++ update runs
        the hidden-to-hidden products in bf16 (first layers, biases and the rest fp32); the Python ops run
        every hidden layer in bf16. `absorbing`: DAC's absorbing states as SAC.td_target / actor_loss treat
        them (zero action and no entropy term in the target at s_abs; s_abs rows out of the actor and alpha
        losses), in the C++ kernels as in the Python ops (both take the masks)."""
        cfg = sac.cfg
        self.sac, self.cfg = sac, cfg
        self.dtype = PRECISIONS[precision]
        self.absorbing = absorbing
        self.native = None
        if native is not False and cfg.activation == "relu":
            self.native = native_kernels()
            if native and self.native is None:
                raise RuntimeError("the C++ SAC kernels are not available on this machine (see the warning)")
        self.activation, self.act_grad = ACTIVATIONS[cfg.activation]
        actor = self.actor_module = sac.actor  # the tanh-Gaussian MLP it is bound to
        linears = [m for m in actor.trunk if isinstance(m, nn.Linear)]
        self.A, H = actor.arch["act_dim"], linears[-1].out_features
        self.obs_dim = actor.arch["obs_dim"]
        heads_w = sac.actor_flat.span(actor.mean_head.weight, actor.log_std_head.weight, (2 * self.A, H))
        heads_b = sac.actor_flat.span(actor.mean_head.bias, actor.log_std_head.bias, (2 * self.A,))
        net_dtype = torch.float32 if self.native is not None else self.dtype  # C++: fp32 views, bf16 shadows
        self.actor = _Net(sac.actor_flat, [(m.weight, m.bias) for m in linears], heads_w, heads_b, net_dtype)
        self.critic = _critic_net(sac.critic_flat, sac.critic, net_dtype)
        self.target = _critic_net(sac.target_flat, sac.critic_target, net_dtype)
        self.critic_w_act_t = self.critic.w[0][:, self.obs_dim:, :].transpose(1, 2)  # the action's rows only
        self.low_precision = net_dtype != torch.float32  # the Python ops' bf16 path
        # the C++ bf16 path: bf16 copies of the weights of layers 1.. (index 0 unused), refreshed each step
        self.shadows = {} if self.native is None or self.dtype == torch.float32 else {
            id(net): [torch.empty(0)] + [w.to(self.dtype) for w in net.w[1:]] for net in (self.actor, self.critic, self.target)}

    def _squash_constants(self) -> None:
        """Action scale and offset, the log-prob's constant and the observation clip, from the policy's
        buffers; recomputed only when a buffer changed (load_state_dict writes them in place)."""
        actor = self.actor_module
        key = tuple((id(b), b._version) for b in (actor.action_high, actor.action_low, actor.obs_clip))
        if key == getattr(self, "_constants_key", None):
            return
        self.scale, self.offset = actor._scale, actor._bias
        self.log_prob_const = float(self.A * (0.5 * _LOG_2PI + 2 * math.log(2)) + torch.log(self.scale).sum())
        self.obs_clip = float(actor.obs_clip)
        self._constants_key = key

    # -- forward passes ---------------------------------------------------------------------------
    def _actor_heads(self, obs: torch.Tensor, keep: list | None) -> torch.Tensor:
        """The policy network up to its (B, 2A) fp32 heads output (mean, then raw log-std). `keep` gets
        each layer's input: the hidden layers' in the compute dtype, then the output layer's in fp32."""
        actor, net = self.actor_module, self.actor
        x = ((obs - actor.obs_mean) / actor.obs_std).clamp(-actor.obs_clip, actor.obs_clip)
        if self.native is not None and keep is None:  # acting (the C++ update runs its own policy pass)
            return self.native.mlp_forward(x, net.w, net.b, net.w_out, net.b_out, [])[0]
        x = self._hidden_layers(x, torch.addmm, net.w_t, net.b, keep)
        return torch.addmm(net.b_out, x, net.w_out_t)

    def _hidden_layers(self, x: torch.Tensor, matmul, weights: list, biases: list, keep: list | None) -> torch.Tensor:
        """activation(matmul(b, x, w)) layer by layer in the compute dtype; returns the last hidden output in
        fp32. `keep` gets each layer's input, then the last hidden output (compute dtype) and its fp32 copy."""
        if self.low_precision:
            x = x.to(self.dtype)
        for w, b in zip(weights, biases):
            if keep is not None:
                keep.append(x)
            x = self.activation(matmul(b, x, w))
        if keep is not None:
            keep.append(x)
        if self.low_precision:
            x = x.float()
        if keep is not None:
            keep.append(x)
        return x

    def act(self, obs: torch.Tensor, deterministic: bool) -> torch.Tensor:
        """Acting without autograd or module calls: the same action (and RNG draw) as GaussianPolicy."""
        actor = self.actor_module
        if self.low_precision:
            self.actor.refresh()
        head = self._actor_heads(obs.reshape(-1, obs.shape[-1]), None)
        mean = head[:, :self.A]
        if not deterministic:
            std = head[:, self.A:].clamp(actor.log_std_min, LOG_STD_MAX).exp()
            mean = mean + std * torch.randn_like(mean)
        return (torch.tanh(mean) * actor._scale + actor._bias).reshape(*obs.shape[:-1], self.A)

    def _actor_forward(self, obs: torch.Tensor, keep: list | None, parts: int = 1):
        """Sampled action, log-prob (as GaussianPolicy.forward) and the distribution's part of what the
        backward pass needs (`_grad_heads` reads it); `keep` collects the layers' part. `parts`: obs stacks
        that many equal batches, whose noise is drawn one batch at a time, so the random numbers are those
        of as many separate GaussianPolicy calls (torch's normal sampler fills a tensor in blocks whose
        values depend on its size)."""
        head = self._actor_heads(obs, keep)
        rows = head.shape[0] // parts
        eps = torch.randn(rows, self.A) if parts == 1 else torch.cat([torch.randn(rows, self.A) for _ in range(parts)])
        mean, log_std_raw = head[:, :self.A], head[:, self.A:]
        log_std = log_std_raw.clamp(self.actor_module.log_std_min, LOG_STD_MAX)
        noise = log_std.exp() * eps
        u = mean + noise
        # log pi = sum_d [-eps^2/2 - log_std - log(2 pi)/2 - 2 (log 2 - u - softplus(-2u))] - sum log scale
        # ((u - mean) / std is eps), gathered as -sum_d [eps^2/2 + log_std - 2 (u + softplus(-2u))] - const
        per_dim = torch.addcmul(log_std, eps, eps, value=0.5).sub_(u + F.softplus(-2 * u), alpha=2)
        log_prob = torch.sub(-self.log_prob_const, per_dim.sum(-1))
        t = torch.tanh(u)
        action = torch.addcmul(self.offset, t, self.scale)
        return action, log_prob, [noise, t, log_std == log_std_raw]

    def _grad_heads(self, grad_act: torch.Tensor, tail: list, c: float | torch.Tensor) -> torch.Tensor:
        """dL/d(mean, raw log-std) (B, 2A) of the actor loss from dL/d(action), c = dL/dlog pi per row (one
        number, or a (B, 1) column where rows weigh differently)."""
        noise, t, free = tail
        grad_u = torch.ops.aten.tanh_backward(grad_act * self.scale, t)
        grad_u = grad_u.add_(t, alpha=2 * c) if isinstance(c, float) else grad_u.addcmul_(t, c, value=2.0)
        # d/dlog_std: through u = mean + exp(log_std) eps, and -1 from log pi; none where the clamp held it
        grad_log_std = (grad_u * noise).sub_(c).mul_(free)
        return torch.cat([grad_u, grad_log_std], 1)

    def _critic_forward(self, net: _Net, obs: torch.Tensor, action: torch.Tensor, keep: list | None):
        """(n, B) fp32 Q-values; `keep` gets each layer's input as in `_actor_heads`."""
        x = torch.cat([obs, action], -1).expand(net.w[0].shape[0], -1, -1)  # one input, n critics
        h = self._hidden_layers(x, torch.baddbmm, net.w, net.b, keep)
        return torch.baddbmm(net.b_out, h, net.w_out).squeeze(-1)

    # -- backward passes --------------------------------------------------------------------------
    def _critic_backward(self, grad_q: torch.Tensor, keep: list, weights: bool) -> torch.Tensor | None:
        """Back through the critics from dL/dQ (n, B). weights=True: write the critics' weight grads
        (critic step) and return None; False: return dL/d(action) (B, A) only (actor step)."""
        net = self.critic
        g = grad_q.unsqueeze(-1)
        if weights:
            torch.bmm(keep[-1].transpose(1, 2), g, out=net.gw_out)
            torch.sum(g, 1, keepdim=True, out=net.gb_out)
        g = g * net.w_out_t  # (n, B, 1) x (n, 1, H): an outer product, no GEMM
        if self.low_precision:
            g = g.to(self.dtype)
        for i in range(len(net.w) - 1, -1, -1):
            g = self.act_grad(g, keep[i + 1])
            if weights:
                torch.bmm(keep[i].transpose(1, 2), g, out=net.gw[i])
                torch.sum(g, 1, keepdim=True, out=net.gb[i])
            if i > 0:
                g = torch.bmm(g, net.w_t[i])
        if weights:
            net.commit_grads()
            return None
        grad_act = torch.bmm(g, self.critic_w_act_t).sum(0)
        return grad_act.float() if self.low_precision else grad_act

    def _actor_backward(self, grad_heads: torch.Tensor, keep: list) -> None:
        """Back through the policy network from dL/d(mean, raw log-std) (B, 2A), into the flat grads."""
        net = self.actor
        torch.mm(grad_heads.t(), keep[-1], out=net.gw_out)
        torch.sum(grad_heads, 0, out=net.gb_out)
        g = torch.mm(grad_heads, net.w_out)
        if self.low_precision:
            g = g.to(self.dtype)
        for i in range(len(net.w) - 1, -1, -1):
            g = self.act_grad(g, keep[i + 1])
            torch.mm(g.t(), keep[i], out=net.gw[i])
            torch.sum(g, 0, out=net.gb[i])
            if i > 0:
                g = torch.mm(g, net.w[i])
        net.commit_grads()

    # -- pieces for methods with critic losses of their own (IQ-Learn, P2IL) ------------------------
    def soft_value(self, obs: torch.Tensor, target: bool) -> torch.Tensor:
        """V(s) = min_i Q_i(s, a) - alpha log pi(a|s), a ~ pi (the policy's RNG draw), from the target critics or
        the online ones; no gradient."""
        self._prepare(self.target if target else self.critic)
        with torch.no_grad():
            act, logp, _ = self._actor_forward(obs, None)
            q = self._critic_forward(self.target if target else self.critic, obs, act, None)
            return q.min(0).values - float(self.sac.log_alpha.detach().exp()) * logp

    def critic_rows(self, obs: torch.Tensor, act: torch.Tensor, value_obs: torch.Tensor) -> CriticRows:
        """One pass of the online critics over (obs, act) and (value_obs, a ~ pi): q = mean_i Q_i(obs, act) and
        v = V(value_obs) as leaves that a loss's backward fills with grads; `CriticRows.write_grads` then
        takes them back through the critics into their flat grads (no autograd graph through the networks)."""
        self._prepare(self.critic)
        with torch.no_grad():
            pi_act, logp, _ = self._actor_forward(value_obs, None)
            keep: list = []
            q_all = self._critic_forward(self.critic, torch.cat([obs, value_obs]), torch.cat([act, pi_act]), keep)
        n = obs.shape[0]
        q_min, which = q_all[:, n:].min(0)
        alpha = float(self.sac.log_alpha.detach().exp())
        return CriticRows(self, q_all[:, :n].mean(0).requires_grad_(), (q_min - alpha * logp).requires_grad_(),
                          which, q_all.shape, keep)

    def _prepare(self, net: _Net) -> None:
        self._squash_constants()
        for each in (self.actor, net):
            each.refresh()

    # -- the update -------------------------------------------------------------------------------
    def _actor_step_from(self, obs: torch.Tensor, act: torch.Tensor, logp: torch.Tensor, actor_keep: list,
                         tail: list, alpha: float) -> torch.Tensor:
        """The actor's Adam step on mean_b (alpha log pi - min_i Q_i)(s_b, a_b) from its policy pass (`act`,
        `logp`, the layers' inputs `actor_keep`, the distribution's `tail`); the critics get no grads."""
        n_rows = obs.shape[0]
        critic_keep: list = []
        q_pi = self._critic_forward(self.critic, obs, act, critic_keep)
        q_min, which = q_pi.min(0)
        c: float | torch.Tensor  # dL/dlog pi per row
        if self.absorbing:  # s_abs rows weigh 0: the mean over the other rows
            weight = (~is_absorbing(obs)).float()
            weight = weight / weight.sum().clamp_min(1.0)
            pi_loss = (weight * (alpha * logp - q_min)).sum()
            grad_q = torch.zeros_like(q_pi).scatter_(0, which.unsqueeze(0), -weight.unsqueeze(0))
            c = (alpha * weight).unsqueeze(-1)
        else:
            pi_loss = (alpha * logp - q_min).mean()
            grad_q = torch.zeros_like(q_pi).scatter_(0, which.unsqueeze(0), -1.0 / n_rows)
            c = alpha / n_rows
        grad_act = self._critic_backward(grad_q, critic_keep, weights=False)
        assert grad_act is not None  # asked for (weights=False)
        self._actor_backward(self._grad_heads(grad_act, tail, c), actor_keep)
        self.sac.actor_opt.step()
        return pi_loss

    def actor_step(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """`SAC.actor_step(obs)` (no prior, no absorbing rows) in hand-derived form: the same policy sample (RNG
        draws), loss and Adam step; returns (loss, log pi of the sampled actions). For methods that take SAC's
        actor step after a critic step of their own (IQ-Learn, P2IL)."""
        self._squash_constants()
        for net in (self.actor, self.critic):
            net.refresh()
        alpha = float(self.sac.log_alpha.detach().exp())
        with torch.no_grad():
            keep: list = []
            act, logp, tail = self._actor_forward(obs, keep)
            return self._actor_step_from(obs, act, logp, keep, tail, alpha), logp

    def _refreshed_shadows(self, net: _Net) -> list[torch.Tensor]:
        """The bf16 copies of `net`'s weights, re-cast from the fp32 ones; [] in fp32."""
        shadows = self.shadows.get(id(net), [])
        for low, w in zip(shadows[1:], net.w[1:]):
            low.copy_(w)
        return shadows

    def _native_update(self, batch: dict[str, torch.Tensor], reward: torch.Tensor, alpha: float) -> dict:
        """The update below in two C++ calls (irlbench/sac/native.cpp), Adam and the polyak step between."""
        sac, cfg, actor, critic, target, policy = self.sac, self.cfg, self.actor, self.critic, self.target, self.actor_module
        a_low, c_low, t_low = (self._refreshed_shadows(net) for net in (actor, critic, target))
        native = self.native
        assert native is not None  # called only where the kernels were built
        no_mask = torch.empty(0)
        with torch.no_grad():
            next_abs = is_absorbing(batch["next_obs"]).float() if self.absorbing else no_mask
            keep = (~is_absorbing(batch["obs"])).float() if self.absorbing else no_mask
            q_loss, *for_actor = native.critic_step(
                batch["obs"], batch["act"], batch["next_obs"], batch["terminated"].float().contiguous(),
                reward.float().contiguous(), policy.obs_mean, policy.obs_std, self.obs_clip, actor.w, actor.b,
                actor.w_out, actor.b_out, policy.log_std_min, LOG_STD_MAX, self.scale, self.offset, self.log_prob_const,
                critic.w, critic.b, critic.w_out, critic.b_out, critic.gw, critic.gb, critic.gw_out, critic.gb_out,
                target.w, target.b, target.w_out, target.b_out, alpha, cfg.gamma, a_low, c_low, t_low, next_abs)
            sac.critic_opt.step()
            sac.target_flat.data.lerp_(sac.critic_flat.data, cfg.tau)
            pi_loss, logp_mean, kept_rows = native.actor_step(
                batch["obs"], for_actor, critic.w, critic.b, critic.w_out, critic.b_out, actor.w, actor.w_out,
                actor.gw, actor.gb, actor.gw_out, actor.gb_out, self.scale, alpha, self._refreshed_shadows(critic),
                a_low, keep)
            sac.actor_opt.step()
            if cfg.learn_alpha and kept_rows > 0:  # no alpha step on a batch of s_abs rows only, as the Python ops
                torch.add(logp_mean, sac.target_entropy, out=sac.log_alpha.grad).neg_()
                sac.alpha_opt.step()
        return {"critic_loss": q_loss, "actor_loss": pi_loss, "alpha": sac.alpha, "reward_mean": reward.mean()}

    def __call__(self, batch: dict[str, torch.Tensor], reward: torch.Tensor) -> dict[str, torch.Tensor]:
        sac, cfg = self.sac, self.cfg
        alpha = float(sac.log_alpha.detach().exp())
        self._squash_constants()
        if self.native is not None:
            return self._native_update(batch, reward, alpha)
        for net in (self.actor, self.critic, self.target):
            net.refresh()
        with torch.no_grad():
            # critic step: y = r + gamma (1 - done) (min_i Q'_i(s', a') - alpha log pi(a'|s'))
            # One policy pass serves both steps: a' ~ pi(.|s') for the target and a ~ pi(.|s) for the actor step
            # (the policy does not change in between; the noise is drawn in the same order as two passes)
            n_rows = batch["obs"].shape[0]
            both_keep: list = []
            both_act, both_logp, both_tail = self._actor_forward(torch.cat([batch["next_obs"], batch["obs"]]), both_keep,
                                                                 parts=2)
            next_act, next_logp = both_act[:n_rows], both_logp[:n_rows]
            if self.absorbing:  # at s_abs: Q(s_abs, 0), the action it is trained at, and no entropy bonus
                at_abs = is_absorbing(batch["next_obs"])
                next_act = torch.where(at_abs.unsqueeze(-1), torch.zeros_like(next_act), next_act)
                next_logp = torch.where(at_abs, torch.zeros_like(next_logp), next_logp)
            q_next = self._critic_forward(self.target, batch["next_obs"], next_act, None).min(0).values
            discount = torch.mul(1 - batch["terminated"], cfg.gamma)
            target = torch.addcmul(reward, discount, torch.sub(q_next, next_logp, alpha=alpha))
            keep: list = []
            q = self._critic_forward(self.critic, batch["obs"], batch["act"], keep)
            diff = q - target
            q_loss = diff.square().sum() / diff.shape[1]  # sum over critics of each MSE
            self._critic_backward(diff * (2.0 / diff.shape[1]), keep, weights=True)
            sac.critic_opt.step()
            # polyak step now, while the critic's weights are in cache (the actor step does not change them)
            sac.target_flat.data.lerp_(sac.critic_flat.data, cfg.tau)
            self.critic.refresh()

            # actor step (critics frozen: no weight grads)
            logp = both_logp[n_rows:]
            pi_loss = self._actor_step_from(batch["obs"], both_act[n_rows:], logp, [x[n_rows:] for x in both_keep],
                                            [x[n_rows:] for x in both_tail], alpha)

            if self.absorbing:
                logp = logp[~is_absorbing(batch["obs"])]
            if cfg.learn_alpha and logp.numel():
                torch.add(logp.mean(), sac.target_entropy, out=sac.log_alpha.grad).neg_()
                sac.alpha_opt.step()
        return {"critic_loss": q_loss, "actor_loss": pi_loss, "alpha": sac.alpha, "reward_mean": reward.mean()}


class CriticRows:
    """q (mean over the critics at the given actions) and v (V at the value rows) of one critic pass, as grad-
    requiring leaves; `write_grads()` after the loss's backward: dL/dQ_i = dL/dq / n_critics on the q rows and
    dL/dv at the minimising critic on the v rows, back through the critics (weights written, not added)."""

    def __init__(self, update: ManualSACUpdate, q: torch.Tensor, v: torch.Tensor, which: torch.Tensor,
                 shape: torch.Size, keep: list):
        self.update, self.q, self.v, self.which, self.shape, self.keep = update, q, v, which, shape, keep

    def write_grads(self) -> None:
        """Take the leaves' grads back through the critics into their flat grads (zero where a leaf got none)."""
        n_critics, rows = self.shape
        n = self.q.shape[0]
        grad = torch.zeros(n_critics, rows)
        if self.q.grad is not None:
            grad[:, :n] = self.q.grad / n_critics
        if self.v.grad is not None:
            grad[:, n:].scatter_(0, self.which.unsqueeze(0), self.v.grad.unsqueeze(0))
        with torch.no_grad():
            self.update._critic_backward(grad, self.keep, weights=True)
