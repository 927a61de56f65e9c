// The layer loops of irlbench's hand-derived SAC update (irlbench/sac/update.py) in C++, fp32, ReLU.
//
// Why: on one CPU thread the update's matrix products run near the machine's GEMM speed; what is left is
// passes over the (n, B, H) activations between them and per-op dispatch from Python. Here each hidden
// layer is one GEMM written straight into its output (no bias pre-fill, no beta=1 read-back) and one fused
// pass adding the bias and applying ReLU; each backward layer is one GEMM and one fused pass applying
// ReLU's mask and summing the bias gradient; output layers of width 1 are matrix-vector products. The
// maths is sac_update.py's, term for term (tests/test_sac.py checks both against the autograd update).
//
// Layouts (those of irlbench.networks): critic layers EnsembleLinear, weight (n, in, out), bias (n, 1, out);
// actor layers nn.Linear, weight (out, in), bias (out). Gradient tensors are views into the flat grad
// buffers (irlbench/sac/flat.py) and are overwritten, never accumulated into.
#include <torch/extension.h>

#include <cmath>
#include <vector>

using at::Tensor;
using TensorList = std::vector<Tensor>;

namespace {

// h[r, j] = relu(h[r, j] + b[j]); NaN stays NaN (as torch.relu)
void bias_relu_(Tensor& h, const Tensor& b) {
  float* __restrict__ hp = h.data_ptr<float>();
  const float* __restrict__ bp = b.data_ptr<float>();
  const int64_t width = h.size(-1), rows = h.numel() / width;
  for (int64_t r = 0; r < rows; ++r) {
    float* __restrict__ hr = hp + r * width;
    for (int64_t j = 0; j < width; ++j) {
      const float v = hr[j] + bp[j];
      hr[j] = v < 0.f ? 0.f : v;
    }
  }
}

// g[r, j] = 0 where out[r, j] <= 0 (ReLU's backward from its output, as aten::threshold_backward);
// bias_grad[j] = sum_r g[r, j] when given
void relu_mask_colsum_(Tensor& g, const Tensor& out, float* __restrict__ bias_grad) {
  float* __restrict__ gp = g.data_ptr<float>();
  const float* __restrict__ op = out.data_ptr<float>();
  const int64_t width = g.size(-1), rows = g.numel() / width;
  if (bias_grad != nullptr) std::fill(bias_grad, bias_grad + width, 0.f);
  for (int64_t r = 0; r < rows; ++r) {
    float* __restrict__ gr = gp + r * width;
    const float* __restrict__ orow = op + r * width;
    for (int64_t j = 0; j < width; ++j) gr[j] = orow[j] <= 0.f ? 0.f : gr[j];
    if (bias_grad != nullptr)
      for (int64_t j = 0; j < width; ++j) bias_grad[j] += gr[j];
  }
}

constexpr int64_t kLanes = 16;
// up to this many output columns the per-row kernels below beat BLAS (measured, 512 x 256 input: 25 vs 53 us
// at 3 columns, 51 vs 54 at 6, 73 vs 59 at 8, 405 vs 94 at 48); wider heads (Ant, Humanoid, pen) use BLAS
constexpr int64_t kNarrow = 6;  // one AVX-512 register of floats: independent partial sums the compiler vectorises

// out[r, k] (+)= sum_j h[r, j] w[k, j] (+ bias[k]): a product with few output columns (Q heads, policy heads,
// dL/d(action)) as per-row dot products; BLAS packs the whole (R, H) input for those and runs 2-4x slower
void rows_dot_(const float* __restrict__ h, const float* __restrict__ w, const float* __restrict__ bias,
               float* __restrict__ out, int64_t rows, int64_t width, int64_t k_out, bool accumulate) {
  const int64_t body = width - width % kLanes;
  for (int64_t r = 0; r < rows; ++r) {
    const float* __restrict__ hr = h + r * width;
    for (int64_t k = 0; k < k_out; ++k) {
      const float* __restrict__ wk = w + k * width;
      float acc[kLanes] = {};
      for (int64_t j = 0; j < body; j += kLanes)
        for (int64_t l = 0; l < kLanes; ++l) acc[l] += hr[j + l] * wk[j + l];
      float sum = 0.f;
      for (int64_t l = 0; l < kLanes; ++l) sum += acc[l];
      for (int64_t j = body; j < width; ++j) sum += hr[j] * wk[j];
      if (bias != nullptr) sum += bias[k];
      out[r * k_out + k] = accumulate ? out[r * k_out + k] + sum : sum;
    }
  }
}

// Backward of a linear layer with few outputs (k_out) over a ReLU layer, in one pass over its input `h`
// (R, H, the ReLU's output): w_grad[k, j] = sum_r g[r, k] h[r, j] (when given), and
// g_in[r, j] = sum_k g[r, k] w[k, j] masked where h <= 0, bias_grad[j] = sum_r g_in[r, j] (when given).
void skinny_backward_(const float* __restrict__ g, const float* __restrict__ h, const float* __restrict__ w,
                      float* __restrict__ w_grad, float* __restrict__ g_in, float* __restrict__ bias_grad,
                      int64_t rows, int64_t width, int64_t k_out) {
  if (w_grad != nullptr) std::fill(w_grad, w_grad + k_out * width, 0.f);
  if (bias_grad != nullptr) std::fill(bias_grad, bias_grad + width, 0.f);
  for (int64_t r = 0; r < rows; ++r) {
    const float* __restrict__ hr = h + r * width;
    const float* __restrict__ gr = g + r * k_out;
    float* __restrict__ out = g_in + r * width;
    for (int64_t j = 0; j < width; ++j) out[j] = 0.f;
    for (int64_t k = 0; k < k_out; ++k) {
      const float gk = gr[k];
      const float* __restrict__ wk = w + k * width;
      for (int64_t j = 0; j < width; ++j) out[j] += gk * wk[j];
      if (w_grad != nullptr) {
        float* __restrict__ wg = w_grad + k * width;
        for (int64_t j = 0; j < width; ++j) wg[j] += gk * hr[j];
      }
    }
    for (int64_t j = 0; j < width; ++j) out[j] = hr[j] <= 0.f ? 0.f : out[j];
    if (bias_grad != nullptr)
      for (int64_t j = 0; j < width; ++j) bias_grad[j] += out[j];
  }
}

// a @ b where b is a bf16 shadow of the fp32 weight (mixed precision: `sac.precision=bf16`): a cast to bf16,
// the product on the bf16 units (AMX here), the result back in fp32
Tensor mm_low(const Tensor& a, const Tensor& b_low) { return at::mm(a.to(at::kBFloat16), b_low).to(at::kFloat); }

void check_float_contiguous(const Tensor& t, const char* what) {
  TORCH_CHECK(t.scalar_type() == at::kFloat && t.is_contiguous(), "sac_native: ", what, " must be contiguous fp32");
}

}  // namespace

// Q-values (n, B) of n critics on input x (B, in). Returns {q, hidden outputs...} (the hidden outputs only
// when keep: what critic_backward needs).
// `low`: empty (fp32), or bf16 shadows of the weights of layers 1.. (index 0 unused), whose hidden-to-hidden
// products then run in bf16 (the first layer, the output layer, biases and everything else stay fp32).
TensorList critic_forward(const Tensor& x, const TensorList& weights, const TensorList& biases, const Tensor& w_out,
                          const Tensor& b_out, bool keep, const TensorList& low) {
  check_float_contiguous(x, "critic input");
  const int64_t n = weights[0].size(0), rows = x.size(0);
  TensorList out{Tensor()};
  Tensor h = at::empty({n, rows, weights[0].size(2)}, x.options());
  for (int64_t c = 0; c < n; ++c) {
    Tensor hc = h[c];
    at::mm_out(hc, x, weights[0][c]);
  }
  for (size_t l = 0;; ++l) {
    for (int64_t c = 0; c < n; ++c) {
      Tensor hc = h[c];
      bias_relu_(hc, biases[l][c]);
    }
    if (keep) out.push_back(h);
    if (l + 1 == weights.size()) break;
    if (low.empty()) {
      Tensor next = at::empty({n, rows, weights[l + 1].size(2)}, x.options());
      at::bmm_out(next, h, weights[l + 1]);
      h = next;
    } else {
      h = at::bmm(h.to(at::kBFloat16), low[l + 1]).to(at::kFloat);
    }
  }
  Tensor q = at::empty({n, rows}, x.options());
  const int64_t width = h.size(2);
  for (int64_t c = 0; c < n; ++c)
    rows_dot_(h[c].data_ptr<float>(), w_out[c].data_ptr<float>(), b_out[c].data_ptr<float>(),
              q[c].data_ptr<float>(), rows, width, 1, false);
  out[0] = q;
  return out;
}

// Back through the critics from dL/dQ (n, B); `kept`: critic_forward's hidden outputs, x its input.
// With grads (weight_grads, bias_grads, w_out_grad, b_out_grad given): writes every weight's gradient,
// returns an empty tensor. Without (empty lists): returns dL/d(x[:, act_from:]) (B, in - act_from) only.
Tensor critic_backward(const Tensor& dq, const Tensor& x, const TensorList& kept, const TensorList& weights,
                       const Tensor& w_out, const TensorList& weight_grads, const TensorList& bias_grads,
                       Tensor w_out_grad, Tensor b_out_grad, int64_t act_from, const TensorList& low) {
  check_float_contiguous(dq, "dL/dQ");
  const bool grads = !weight_grads.empty();
  const int64_t n = dq.size(0);
  const size_t L = weights.size();
  const Tensor& last = kept[L - 1];
  if (grads) at::sum_out(b_out_grad, dq.unsqueeze(-1), {1}, true);
  Tensor g = at::empty_like(last);
  const int64_t rows = dq.size(1), width = last.size(2);
  for (int64_t c = 0; c < n; ++c)
    skinny_backward_(dq[c].data_ptr<float>(), last[c].data_ptr<float>(), w_out[c].data_ptr<float>(),
                     grads ? w_out_grad[c].data_ptr<float>() : nullptr, g[c].data_ptr<float>(),
                     grads ? bias_grads[L - 1][c].data_ptr<float>() : nullptr, rows, width, 1);
  for (size_t l = L; l-- > 0;) {
    const bool lp = !low.empty() && l > 0;  // this layer's products in bf16
    Tensor g_low = lp ? g.to(at::kBFloat16) : Tensor();
    if (grads) {
      Tensor in_low = lp ? kept[l - 1].to(at::kBFloat16) : Tensor();
      for (int64_t c = 0; c < n; ++c) {
        Tensor gwc = weight_grads[l][c];
        if (lp)
          gwc.copy_(at::mm(in_low[c].t(), g_low[c]));
        else
          at::mm_out(gwc, (l > 0 ? kept[l - 1][c] : x).t(), g[c]);
      }
    }
    if (l == 0) break;
    Tensor prev = lp ? at::bmm(g_low, low[l].transpose(1, 2)).to(at::kFloat) : at::empty_like(kept[l - 1]);
    for (int64_t c = 0; c < n; ++c) {
      Tensor pc = prev[c];
      if (!lp) at::mm_out(pc, g[c], weights[l][c].t());
      relu_mask_colsum_(pc, kept[l - 1][c], grads ? bias_grads[l - 1][c].data_ptr<float>() : nullptr);
    }
    g = prev;
  }
  if (grads) return Tensor();
  const int64_t n_act = x.size(1) - act_from, width0 = g.size(2);
  if (n_act > kNarrow) {  // dL/dx = g W0^T; the action's columns are W0's rows act_from..
    Tensor grad_act = at::mm(g[0], weights[0][0].narrow(0, act_from, n_act).t());
    for (int64_t c = 1; c < n; ++c) grad_act.addmm_(g[c], weights[0][c].narrow(0, act_from, n_act).t());
    return grad_act;
  }
  Tensor grad_act = at::empty({rows, n_act}, x.options());
  for (int64_t c = 0; c < n; ++c)
    rows_dot_(g[c].data_ptr<float>(), weights[0][c].data_ptr<float>() + act_from * width0, nullptr,
              grad_act.data_ptr<float>(), rows, width0, n_act, c > 0);
  return grad_act;
}

// An MLP of nn.Linear layers with ReLU on x (B, in), up to its linear output layer. Returns {output, the
// inputs of every layer...}: x, then each hidden output (what mlp_backward needs).
// `low`: as critic_forward's.
TensorList mlp_forward(const Tensor& x, const TensorList& weights, const TensorList& biases, const Tensor& w_out,
                       const Tensor& b_out, const TensorList& low) {
  check_float_contiguous(x, "policy input");
  TensorList out{Tensor(), x};
  Tensor h = x;
  for (size_t l = 0; l < weights.size(); ++l) {
    h = (!low.empty() && l > 0) ? mm_low(h, low[l].t()) : at::mm(h, weights[l].t());
    bias_relu_(h, biases[l]);
    out.push_back(h);
  }
  check_float_contiguous(w_out, "policy output weight");
  if (w_out.size(0) > kNarrow) {
    out[0] = at::addmm(b_out, h, w_out.t());
    return out;
  }
  Tensor head = at::empty({h.size(0), w_out.size(0)}, x.options());
  rows_dot_(h.data_ptr<float>(), w_out.data_ptr<float>(), b_out.data_ptr<float>(), head.data_ptr<float>(), h.size(0),
            h.size(1), w_out.size(0), false);
  out[0] = head;
  return out;
}

// Back through mlp_forward from dL/d(output) (B, out): writes every weight's gradient. `kept`: the layer
// inputs mlp_forward returned (x, hidden outputs), rows matching grad_out.
void mlp_backward(const Tensor& grad_out, const TensorList& kept, const TensorList& weights, const Tensor& w_out,
                  const TensorList& weight_grads, const TensorList& bias_grads, Tensor w_out_grad, Tensor b_out_grad,
                  const TensorList& low) {
  check_float_contiguous(grad_out, "dL/d(policy output)");
  const size_t L = weights.size();
  const Tensor& last = kept[L];
  at::sum_out(b_out_grad, grad_out, {0});
  Tensor g;
  if (grad_out.size(1) > kNarrow) {
    at::mm_out(w_out_grad, grad_out.t(), last);
    g = at::mm(grad_out, w_out);
    relu_mask_colsum_(g, last, bias_grads[L - 1].data_ptr<float>());
  } else {
    g = at::empty_like(last);
    skinny_backward_(grad_out.data_ptr<float>(), last.data_ptr<float>(), w_out.data_ptr<float>(),
                     w_out_grad.data_ptr<float>(), g.data_ptr<float>(), bias_grads[L - 1].data_ptr<float>(),
                     last.size(0), last.size(1), grad_out.size(1));
  }
  for (size_t l = L; l-- > 0;) {
    if (l + 1 < L) relu_mask_colsum_(g, kept[l + 1], bias_grads[l].data_ptr<float>());
    Tensor gw = weight_grads[l];
    if (!low.empty() && l > 0) {
      Tensor g_low = g.to(at::kBFloat16);
      gw.copy_(at::mm(g_low.t(), kept[l].to(at::kBFloat16)));
      g = at::mm(g_low, low[l]).to(at::kFloat);
    } else {
      at::mm_out(gw, g.t(), kept[l]);
      if (l > 0) g = at::mm(g, weights[l]);
    }
  }
}

// The tanh-Gaussian policy's sample from its heads (R, 2A) (mean, then raw log-std) and noise eps (R, A),
// as sac_update.ManualSACUpdate._actor_forward: log_std = clamp(raw), u = mean + exp(log_std) eps,
// action = offset + tanh(u) scale, log pi = -const - sum_d [eps^2/2 + log_std - 2 (u + softplus(-2u))].
// Returns {action, log_prob, noise = exp(log_std) eps, t = tanh(u), free = 1 where the clamp left log_std}.
// exp, tanh and softplus run as torch's vectorised kernels, the rest as plain loops.
TensorList actor_sample(const Tensor& heads, const Tensor& eps, double log_std_min, double log_std_max,
                        const Tensor& scale, const Tensor& offset, double log_prob_const) {
  check_float_contiguous(heads, "policy heads");
  check_float_contiguous(eps, "policy noise");
  const int64_t rows = eps.size(0), A = eps.size(1);
  Tensor log_std = heads.narrow(1, A, A).clamp(log_std_min, log_std_max);
  Tensor free = at::empty_like(eps), noise = log_std.exp();
  Tensor u = at::empty_like(eps);
  const float *hp = heads.data_ptr<float>(), *ep = eps.data_ptr<float>(), *lp_std = log_std.data_ptr<float>();
  float *np = noise.data_ptr<float>(), *up = u.data_ptr<float>(), *fp = free.data_ptr<float>();
  for (int64_t r = 0; r < rows; ++r) {
    for (int64_t d = 0; d < A; ++d) {
      const int64_t i = r * A + d;
      np[i] *= ep[i];
      up[i] = hp[r * 2 * A + d] + np[i];
      fp[i] = lp_std[i] == hp[r * 2 * A + A + d] ? 1.f : 0.f;
    }
  }
  Tensor t = u.tanh(), softplus = at::softplus(u * -2.0, 1.0, 20.0);
  Tensor action = at::empty_like(eps), log_prob = at::empty({rows}, eps.options());
  const float *tp = t.data_ptr<float>(), *spp = softplus.data_ptr<float>();
  const float *sp = scale.data_ptr<float>(), *op = offset.data_ptr<float>();
  float *ap = action.data_ptr<float>(), *lp = log_prob.data_ptr<float>();
  for (int64_t r = 0; r < rows; ++r) {
    float sum = 0.f;
    for (int64_t d = 0; d < A; ++d) {
      const int64_t i = r * A + d;
      sum += (lp_std[i] + 0.5f * ep[i] * ep[i]) - 2.f * (up[i] + spp[i]);
      ap[i] = op[d] + tp[i] * sp[d];
    }
    lp[r] = static_cast<float>(-log_prob_const) - sum;
  }
  return {action, log_prob, noise, t, free};
}

// dL/d(heads) (B, 2A) of the actor loss mean_b(alpha log pi - min Q) from dL/d(action) (B, A), with
// c = alpha / B: dL/du = dL/da scale (1 - t^2) + 2 c t; dL/dlog_std = (dL/du noise - c) where free, else 0.
// `row_weight` (B,) scales c per row (absorbing rows weigh 0); empty: every row weighs 1.
Tensor actor_grad_heads(const Tensor& grad_act, const Tensor& noise, const Tensor& t, const Tensor& free,
                        const Tensor& scale, double c, const Tensor& row_weight) {
  check_float_contiguous(grad_act, "dL/d(action)");
  const int64_t rows = grad_act.size(0), A = grad_act.size(1);
  Tensor out = at::empty({rows, 2 * A}, grad_act.options());
  const float *gp = grad_act.data_ptr<float>(), *np = noise.data_ptr<float>(), *tp = t.data_ptr<float>();
  const float *fp = free.data_ptr<float>(), *sp = scale.data_ptr<float>();
  float* o = out.data_ptr<float>();
  const float* wp = row_weight.numel() > 0 ? row_weight.data_ptr<float>() : nullptr;
  for (int64_t r = 0; r < rows; ++r) {
    const float cf = static_cast<float>(c) * (wp != nullptr ? wp[r] : 1.f);
    for (int64_t d = 0; d < A; ++d) {
      const int64_t i = r * A + d;
      const float th = tp[i];
      const float grad_u = gp[i] * sp[d] * (1.f - th * th) + 2.f * cf * th;
      o[r * 2 * A + d] = grad_u;
      o[r * 2 * A + A + d] = (grad_u * np[i] - cf) * fp[i];
    }
  }
  return out;
}

// ---- the two halves of one SAC update (sac_update.ManualSACUpdate._native_update runs them, with the
// critic's Adam and polyak steps in between) ----------------------------------------------------------

// The critic step's gradients: y = r + gamma (1 - done) (min_i Q'_i(s', a') - alpha log pi(a'|s')),
// L = sum_i mean_b (Q_i(s, a) - y)^2, written into the critic's grads. One policy pass over [s'; s] serves
// the target and the actor step (noise drawn as two (B, A) blocks, as two policy calls would).
// `next_abs` (B,) fp32, 1 where s' is the absorbing state: there a' = 0 and no entropy term (DAC's target;
// SAC.td_target); empty: no absorbing states.
// Returns {L, then for the actor step: a ~ pi(.|s), log pi, noise, tanh(u), free, the policy's layer inputs}.
TensorList critic_step(const Tensor& obs, const Tensor& act, const Tensor& next_obs, const Tensor& terminated,
                       const Tensor& reward, const Tensor& obs_mean, const Tensor& obs_std, double obs_clip,
                       const TensorList& aw, const TensorList& ab, const Tensor& aw_out, const Tensor& ab_out,
                       double log_std_min, double log_std_max, const Tensor& scale, const Tensor& offset,
                       double log_prob_const, const TensorList& cw, const TensorList& cb, const Tensor& cw_out,
                       const Tensor& cb_out, const TensorList& cgw, const TensorList& cgb, Tensor cgw_out,
                       Tensor cgb_out, const TensorList& tw, const TensorList& tb, const Tensor& tw_out,
                       const Tensor& tb_out, double alpha, double gamma, const TensorList& a_low,
                       const TensorList& c_low, const TensorList& t_low, const Tensor& next_abs) {
  const int64_t rows = obs.size(0), A = act.size(1);
  const bool masked = next_abs.numel() > 0;
  TORCH_CHECK(!masked || (next_abs.numel() == rows && next_abs.is_contiguous() &&
                          next_abs.scalar_type() == at::kFloat),
              "sac_native: next_abs must be contiguous fp32 with one value per batch row (", rows, ")");
  TORCH_CHECK(reward.numel() == rows && terminated.numel() == rows && reward.is_contiguous() &&
                  terminated.is_contiguous() && reward.scalar_type() == at::kFloat &&
                  terminated.scalar_type() == at::kFloat,
              "sac_native: reward and terminated must be contiguous fp32 with one value per batch row (", rows,
              "), got ", reward.numel(), " and ", terminated.numel());
  Tensor x = at::cat({next_obs, obs}).sub_(obs_mean).div_(obs_std).clamp_(-obs_clip, obs_clip);
  TensorList policy = mlp_forward(x, aw, ab, aw_out, ab_out, a_low);
  Tensor eps = at::cat({at::randn({rows, A}, obs.options()), at::randn({rows, A}, obs.options())});
  TensorList sample = actor_sample(policy[0], eps, log_std_min, log_std_max, scale, offset, log_prob_const);
  const Tensor& action = sample[0];
  const Tensor& log_prob = sample[1];

  Tensor next_action = action.narrow(0, 0, rows);
  if (masked) next_action = next_action.mul(next_abs.neg().add_(1.f).unsqueeze(1));  // the zero action at s_abs
  Tensor q_next = critic_forward(at::cat({next_obs, next_action}, 1), tw, tb, tw_out, tb_out, false, t_low)[0];
  Tensor x_c = at::cat({obs, act}, 1);
  TensorList critic = critic_forward(x_c, cw, cb, cw_out, cb_out, true, c_low);
  const Tensor& q = critic[0];
  const int64_t n = q.size(0);
  Tensor dq = at::empty_like(q);
  const float *qn = q_next.data_ptr<float>(), *qp = q.data_ptr<float>(), *rp = reward.data_ptr<float>();
  const float *dp = terminated.data_ptr<float>(), *lp = log_prob.data_ptr<float>();
  const float* mp = masked ? next_abs.data_ptr<float>() : nullptr;
  float* gp = dq.data_ptr<float>();
  const float a = static_cast<float>(alpha), g = static_cast<float>(gamma), scale_dq = 2.f / rows;
  double loss = 0.0;
  for (int64_t r = 0; r < rows; ++r) {
    float q_min = qn[r];
    for (int64_t c = 1; c < n; ++c) q_min = qn[c * rows + r] < q_min ? qn[c * rows + r] : q_min;
    const float next_log_prob = mp != nullptr && mp[r] != 0.f ? 0.f : lp[r];
    const float y = rp[r] + (1.f - dp[r]) * g * (q_min - a * next_log_prob);
    for (int64_t c = 0; c < n; ++c) {
      const float diff = qp[c * rows + r] - y;
      loss += static_cast<double>(diff) * diff;
      gp[c * rows + r] = diff * scale_dq;
    }
  }
  TensorList kept(critic.begin() + 1, critic.end());
  critic_backward(dq, x_c, kept, cw, cw_out, cgw, cgb, cgw_out, cgb_out, 0, c_low);

  TensorList out{at::scalar_tensor(loss / rows, obs.options())};
  for (size_t i = 0; i < 5; ++i) out.push_back(sample[i].narrow(0, rows, rows));
  for (size_t i = 1; i < policy.size(); ++i) out.push_back(policy[i].narrow(0, rows, rows));
  return out;
}

// The actor step's gradients of L = mean_b (alpha log pi(a|s) - min_i Q_i(s, a)), a ~ pi(.|s) from critic_step
// (`from_critic_step`: its outputs after L), through the updated critics (no critic weight grads), into the
// policy's grads. `keep` (B,) fp32 row weights (0 at s_abs rows: out of the actor and alpha losses, the
// mean over the rest, as SAC.actor_loss); empty: every row. Returns {L, the kept rows' mean log pi (for the
// entropy weight's step), the number of kept rows}.
TensorList actor_step(const Tensor& obs, const TensorList& from_critic_step, const TensorList& cw, const TensorList& cb,
                      const Tensor& cw_out, const Tensor& cb_out, const TensorList& aw, const Tensor& aw_out,
                      const TensorList& agw, const TensorList& agb, Tensor agw_out, Tensor agb_out,
                      const Tensor& scale, double alpha, const TensorList& c_low, const TensorList& a_low,
                      const Tensor& keep) {
  const Tensor &act = from_critic_step[0], &log_prob = from_critic_step[1];
  const int64_t rows = obs.size(0);
  const bool masked = keep.numel() > 0;
  TORCH_CHECK(!masked || (keep.numel() == rows && keep.is_contiguous() && keep.scalar_type() == at::kFloat),
              "sac_native: keep must be contiguous fp32 with one value per batch row (", rows, ")");
  const float* kp = masked ? keep.data_ptr<float>() : nullptr;
  double kept_rows = rows;
  if (masked) {
    kept_rows = 0.0;
    for (int64_t r = 0; r < rows; ++r) kept_rows += kp[r];
  }
  const double denom = kept_rows > 1.0 ? kept_rows : 1.0;  // SAC.actor_loss: weight.sum().clamp_min(1)
  Tensor x_c = at::cat({obs, act}, 1);
  TensorList critic = critic_forward(x_c, cw, cb, cw_out, cb_out, true, c_low);
  const Tensor& q = critic[0];
  const int64_t n = q.size(0);
  Tensor grad_q = at::zeros_like(q);
  const float* qp = q.data_ptr<float>();
  const float* lp = log_prob.data_ptr<float>();
  float* gp = grad_q.data_ptr<float>();
  double loss = 0.0, log_prob_sum = 0.0;
  for (int64_t r = 0; r < rows; ++r) {
    int64_t which = 0;  // the first critic of the smallest value, as torch.min
    for (int64_t c = 1; c < n; ++c) which = qp[c * rows + r] < qp[which * rows + r] ? c : which;
    const float w = kp != nullptr ? kp[r] : 1.f;
    gp[which * rows + r] = static_cast<float>(-w / denom);
    loss += w * (static_cast<double>(alpha) * lp[r] - qp[which * rows + r]);
    log_prob_sum += w * lp[r];
  }
  TensorList kept(critic.begin() + 1, critic.end());
  Tensor grad_act = critic_backward(grad_q, x_c, kept, cw, cw_out, {}, {}, Tensor(), Tensor(), obs.size(1), c_low);
  Tensor grad_heads = actor_grad_heads(grad_act, from_critic_step[2], from_critic_step[3], from_critic_step[4], scale,
                                       alpha / denom, keep);
  TensorList policy_kept(from_critic_step.begin() + 5, from_critic_step.end());
  mlp_backward(grad_heads, policy_kept, aw, aw_out, agw, agb, agw_out, agb_out, a_low);
  return {at::scalar_tensor(loss / denom, obs.options()), at::scalar_tensor(log_prob_sum / denom, obs.options()),
          at::scalar_tensor(kept_rows, obs.options())};
}

PYBIND11_MODULE(TORCH_EXTENSION_NAME, m) {
  m.def("mlp_forward", &mlp_forward);
  m.def("critic_step", &critic_step);
  m.def("actor_step", &actor_step);
}
