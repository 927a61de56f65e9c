# CSIL (reference: google-deepmind/csil run_csil.py flags, sil/config.py::CoherentConfig, sil/learning.py).
# KL weight to pi_BC fixed at 0.01 (entropy_coefficient); the pretrained policy collects from the first
# step (no uniform-random warm-up: random actions give the reward refinement huge KL-estimator terms).
default:
  policy: stationary        # HETSTATTRI: MLP 256-256 -> 12 -> 256 triangle-wave features, prior variance 0.75
  bc_steps: 25000
  critic_pretrain_steps: 5000
  reward_scaling: 1.0
  refine_reward: true
  reward_lr: 1.0e-3
  grad_norm_scale: 1.0
  sac: {alpha: 0.01, learn_alpha: false, lr: 3.0e-4, batch_size: 256, random_warmup: false}
# Cheap tasks: reward refinement off. Measured on Pendulum-v1 (seed 0, normalised, BC start 0.94): with it
# 0.16 (reward_lr 1e-3) or -0.06 (1e-4) at 2k env steps, 0.02 at 8k with actor_lr 3e-5 (expert rewards fall as
# the KL-estimator term pulls off-policy rewards up); without it 0.92, 0.19, 0.72 at 2k/4k/6k, and
# 0.21, 0.76, 0.92, 0.75 at 2k-8k with actor_lr 3e-5. Neither holds the BC start yet (issue 9).
Pendulum-v1: {bc_steps: 10000, critic_pretrain_steps: 5000, refine_reward: false}
InvertedPendulum-v4: {bc_steps: 10000, critic_pretrain_steps: 5000, refine_reward: false}
