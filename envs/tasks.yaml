# Task specs. One block per task. Budgets are in environment steps.
# `sac:` holds the SAC settings every SAC-based algorithm uses on that task (an algorithm's
# YAML or --set sac.<key>=... may still override them). `expert:` says how `irlbench expert`
# trains the expert with the true reward, and how many demonstrations it rolls out.
Pendulum-v1:
  summary: "Classic swing-up, 200-step episodes, no termination (cheap; used by tests)"
  horizon: 200
  total_steps: 20000
  eval_every: 2000
  eval_episodes: 10
  n_expert_trajs: 10
  sac: {learning_starts: 1000}
  expert:
    algo: sac
    steps: 15000
    eval_every: 2500
    n_demos: 25
    sac: {learning_starts: 1000, lr: 1.0e-3}

InvertedPendulum-v4:
  summary: "MuJoCo cart-pole balance, 1000-step episodes, terminates on falling (cheap; used by tests)"
  horizon: 1000
  total_steps: 20000
  eval_every: 2000
  eval_episodes: 10
  n_expert_trajs: 10
  sac: {learning_starts: 1000}
  expert:
    # SAC (15k steps, SB3 defaults) plateaued at 136 here; SB3 PPO with its defaults balances it
    algo: ppo
    steps: 150000
    eval_every: 10000
    n_demos: 25
    target_return: 1000
    ppo: {normalize_obs: false}

Hopper-v4:
  summary: "MuJoCo one-legged hopper, 1000 steps, terminates when it falls"
  horizon: 1000
  total_steps: 1000000
  eval_every: 5000
  eval_episodes: 10
  n_expert_trajs: 10
  sac: &irl_sac {lr: 1.0e-3, batch_size: 100, alpha: 0.2, learn_alpha: false, learning_starts: 1000}
  expert: &ppo_expert
    # SB3 PPO with its default hyperparameters and observation normalisation. (rl-baselines3-zoo's
    # tuned Hopper PPO was tried first: only 977, standing still, after 170k steps here.)
    algo: ppo
    steps: 400000
    eval_every: 10000
    n_demos: 25
    target_return: 3000
    ppo: {normalize_obs: true}

Walker2d-v4:
  summary: "MuJoCo biped walker, 1000 steps, terminates when it falls"
  horizon: 1000
  total_steps: 1000000
  eval_every: 5000
  eval_episodes: 10
  n_expert_trajs: 10
  sac: *irl_sac
  expert: {algo: sac, steps: 1000000, eval_every: 10000, n_demos: 25, target_return: 5000}

HalfCheetah-v4:
  summary: "MuJoCo cheetah, 1000 steps, never terminates"
  horizon: 1000
  total_steps: 1000000
  eval_every: 5000
  eval_episodes: 10
  n_expert_trajs: 10
  sac: *irl_sac
  expert: {algo: sac, steps: 1000000, eval_every: 10000, n_demos: 25, target_return: 11000}

Ant-v4:
  summary: "MuJoCo quadruped, 1000 steps, terminates when unhealthy"
  horizon: 1000
  total_steps: 1000000
  eval_every: 5000
  eval_episodes: 10
  n_expert_trajs: 10
  sac: *irl_sac
  expert: {algo: sac, steps: 1000000, eval_every: 10000, n_demos: 25, target_return: 5000}

Humanoid-v4:
  summary: "MuJoCo humanoid, 1000 steps, terminates when it falls"
  horizon: 1000
  total_steps: 1000000
  eval_every: 5000
  eval_episodes: 10
  n_expert_trajs: 10
  sac: *irl_sac
  expert: {algo: sac, steps: 1000000, eval_every: 10000, n_demos: 25, target_return: 5000}
