# P2IL (references: lviano/P2IL deep_PPIL README; google-deepmind/csil sil/config.py::ProximalPointConfig, run_ppil.py).
# Method settings are P2ILConfig's defaults (algorithms/p2il.py); this file holds only deviations.
# objective: sil_port is the default: on Pendulum-v1 (seed 0) it reaches 0.94 normalised at 10k env steps with one
# critic step per actor step, while the official ppil_loss stayed below 0 up to 12k steps with or without
# use_target, 1 or 5 critic steps, and chi^2 on the policy rewards (notes of issue 9; measured before the official
# loss gained the reference's 1/(4 alpha) E[Q^2] term, issue 49). `--set objective=official`
# runs it. critic_steps 1 (reference: 20 critic/reward steps per actor step, run_ppil critic_actor_update_ratio).
default:
  sac: {alpha: 0.01, learn_alpha: false, n_critics: 1, lr: 3.0e-4, batch_size: 256, learning_starts: 1280}
# MuJoCo: the reference's actor learning rate 3e-5 (critic 3e-4).
Hopper-v4: {sac: {actor_lr: 3.0e-5}}
Walker2d-v4: {sac: {actor_lr: 3.0e-5}}
HalfCheetah-v4: {sac: {actor_lr: 3.0e-5}}
Ant-v4: {sac: {actor_lr: 3.0e-5}}
Humanoid-v4: {sac: {actor_lr: 3.0e-5}}
