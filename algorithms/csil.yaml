# CSIL (reference: google-deepmind/csil run_csil.py / CoherentConfig): entropy weight fixed at 0.01.
default:
  bc_steps: 25000
  critic_pretrain_steps: 5000
  reward_scaling: 1.0
  refine_reward: true
  reward_lr: 1.0e-3
  sac: {alpha: 0.01, learn_alpha: false, lr: 3.0e-4, batch_size: 256}
Pendulum-v1: {bc_steps: 2000, critic_pretrain_steps: 500, sac: {lr: 1.0e-3, batch_size: 64}}
InvertedPendulum-v4: {bc_steps: 2000, critic_pretrain_steps: 500, sac: {lr: 1.0e-3, batch_size: 64}}
