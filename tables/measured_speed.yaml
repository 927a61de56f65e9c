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
    Hopper-v4: 113.5
  csil:
    Hopper-v4: 13.7
  dac:
    Hopper-v4: 85.8
  dagger:
    Hopper-v4: 398.9
  f_irl:
    Hopper-v4: 165.1
  filter:
    Hopper-v4: 179.8
  gail:
    Hopper-v4: 160.1
  hype:
    Hopper-v4: 219.6
  iq_learn:
    Hopper-v4: 52.5
  ml_irl:
    Hopper-v4: 190.4
  mm:
    Hopper-v4: 181.3
  p2il:
    Hopper-v4: 45.3
  piro:
    Hopper-v4: 183.0
  piro_released:
    Hopper-v4: 140.9
  rank_pal:
    Hopper-v4: 130.8
  rank_ral:
    Hopper-v4: 151.3
  sqil:
    Hopper-v4: 177.5
method_speeds_commit: c16bd5f07aaaf7bfe1ed60a03f041cbe81d2ec88
