# IQ-Learn (reference: Div99/IQ-Learn, scripts/run_mujoco.sh). Temperature fixed at 0.01, one Q critic.
default:
  loss: v0                 # Hopper/Walker2d/Humanoid: v0; HalfCheetah/Ant: value
  regularize: true
  chi_alpha: 0.5
  use_target: true
  sac: {alpha: 0.01, learn_alpha: false, n_critics: 1, lr: 3.0e-4, batch_size: 256, learning_starts: 1280}
HalfCheetah-v4: {loss: value}
Ant-v4: {loss: value, sac: {alpha: 0.001}}
Humanoid-v4: {sac: {alpha: 1.0}}
