# written by `irlbench bench --speed` (env_steps_per_s: SAC per task) and `irlbench bench --methods
# --update-estimates` (method_env_steps_per_s: budget steps/s of each method, evaluation included)
env_steps_per_s:
  InvertedPendulum-v4: 697.4
  Pendulum-v1: 1039.6
  Hopper-v4: 204.8
  Walker2d-v4: 235.7
  HalfCheetah-v4: 297.4
  Ant-v4: 267.7
  Humanoid-v4: 181.8
  GridWorld-v0: 1146.2
  PendulumHeavy-v1: 1438.3
  LunarLanderContinuous-v3: 174.2
  LunarLanderWind-v3: 171.7
  AntMaze_UMazeDense-v4: 133.6
  AntMaze_MediumDense-v4: 131.0
  AntMaze_LargeDense-v4: 133.9
  AdroitHandPen-v1: 125.7
  AntHeading-v0: 146.1
machine: x86_64
commit: ce9f3a5b116d80300cf21e2245eaa36eee648b28-dirty
versions:
  python: 3.11.7
  irlbench: 0.1.0
  torch: 2.13.0+cpu
  numpy: 2.4.6
  gymnasium: 1.4.0
  mujoco: 3.3.7
  stable-baselines3: 2.9.2
  minari: 0.5.4
method_env_steps_per_s:
  airl:
    Hopper-v4: 88.6
  csil:
    Hopper-v4: 5.1
  dac:
    Hopper-v4: 45.1
  dagger:
    Hopper-v4: 132.9
  f_irl:
    Hopper-v4: 55.3
  filter:
    Hopper-v4: 86.9
  gail:
    Hopper-v4: 110.8
  hype:
    Hopper-v4: 86.1
  iq_learn:
    Hopper-v4: 15.8
  ml_irl:
    Hopper-v4: 79.9
  mm:
    Hopper-v4: 90.2
  p2il:
    Hopper-v4: 13.7
  piro:
    Hopper-v4: 70.7
  piro_released:
    Hopper-v4: 105.8
  rank_pal:
    Hopper-v4: 102.5
  rank_ral:
    Hopper-v4: 101.1
method_speeds_commit: cdaecfb92de7da9c694607faacd8f830bc1cdc4f-dirty
