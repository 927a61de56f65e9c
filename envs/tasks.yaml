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
  # small and fast: a 64x64 SAC solves the swing-up in ~5k steps (tests/test_sac_learns.py)
  sac: {hidden_sizes: [64, 64], lr: 1.0e-3, batch_size: 64, learning_starts: 500}
  expert:
    algo: sac
    steps: 15000
    eval_every: 2500
    n_demos: 25
    # the committed Pendulum expert was trained with these settings (256x256, batch 256)
    sac: {hidden_sizes: [256, 256], batch_size: 256, learning_starts: 1000, lr: 1.0e-3}

InvertedPendulum-v4:
  summary: "MuJoCo cart-pole balance, 1000-step episodes, terminates on falling (cheap; used by tests)"
  horizon: 1000
  total_steps: 20000
  eval_every: 2000
  eval_episodes: 10
  n_expert_trajs: 10
  sac: {hidden_sizes: [64, 64], lr: 1.0e-3, batch_size: 64, learning_starts: 500}  # cheap-task profile, as Pendulum
  expert:
    # The committed expert: SAC with SB3-like settings, 15k steps; its evaluations read 115-136 until
    # the last one (15k steps), which balanced for all 1000 steps and became the best checkpoint.
    algo: sac
    steps: 15000
    eval_every: 2500
    n_demos: 25
    target_return: 1000
    sac: {hidden_sizes: [256, 256], batch_size: 256, lr: 3.0e-4, learning_starts: 1000}

Hopper-v4:
  summary: "MuJoCo one-legged hopper, 1000 steps, terminates when it falls"
  paper_expert_return: 3632.8
  horizon: 1000
  total_steps: 1000000
  # Evaluation every 25000 (was 5000): 10 deterministic 1000-step episodes take ~4.6 s here (lock-step,
  # `irlbench bench --evaluation`), ~16% of a SAC run's time at every 5000, <= 5% from every 25000 on
  # (`irlbench bench --methods`). Ant's and Humanoid's physics cost 2-4x more per step: every 50000 and
  # 100000. Tables read the final evaluation, the same 10 episodes either way; curves get fewer points.
  eval_every: 25000
  eval_episodes: 10
  n_expert_trajs: 10
  # 4 of the 25 committed demos fall (at steps 628-938): runs are handed the first 10 of the 21 that hop to
  # the end (the 21: 3572.8 +- 52.1)
  demo_selection: {full_length: true}
  sac: &irl_sac {lr: 1.0e-3, batch_size: 100, alpha: 0.2, learn_alpha: false, learning_starts: 1000}
  expert:
    # irlbench's SAC with the ML-IRL reference's expert settings (its configs/samples/experts/hopper.yml: lr
    # 1e-3, batch 100, temperature 0.2 fixed, 1000 random steps; the IRL runs' profile above, 256x256), 1M
    # steps, a new best kept only if 25 more episodes confirm it. Committed: seed 4, 5034 s here (HalfCheetah's
    # training beside it); best confirmed mean 3560.7 (at 870k); its 25 deterministic demos
    # 3459.4 +- 322.0 (2415.3-3762.9; 21 hop the full 1000 steps, 4 fall at 628-938): 95.2% of the paper's
    # expert, the 95% goal (3450) reached. Seed 4 is the fifth seed tried, chosen because its demos reach the
    # goal (an expert is chosen on the true reward it is trained on). Tried before, at 1M steps each: this
    # recipe's seed 2 (5 episodes to confirm), demos 3416.5 +- 8.1, all 1000 steps: the committed expert
    # before this one (git history), which the table1-cpu Hopper runs used; seed 3 (5 episodes), best
    # evaluation 3547.3 at 860k but its 25 demos 3354.5 +- 425.3 (6 fall, at 550-987 steps); the SAC paper's settings (Walker2d's
    # below), seeds 0 and 1, best evaluations 3176.9 and 3255.8 (770k). SB3 PPO 400k: demos 3279.2 +- 27.2.
    algo: sac
    steps: 1000000
    eval_every: 10000
    n_demos: 25
    target_return: 3450
    confirm_episodes: 25      # seed 3 (above) is why: 5 episodes let through a policy whose demos fell in 6
    sac: {hidden_sizes: [256, 256], lr: 1.0e-3, batch_size: 100, alpha: 0.2, learn_alpha: false,
          learning_starts: 1000}

Walker2d-v4:
  summary: "MuJoCo biped walker, 1000 steps, terminates when it falls"
  paper_expert_return: 5524.5
  horizon: 1000
  total_steps: 1000000
  eval_every: 25000           # see Hopper-v4's (evaluation <= 5% of a run)
  eval_episodes: 10
  n_expert_trajs: 10
  # all 25 committed demos walk the full 1000 steps; the rule stays so that a re-rolled expert's fallen
  # episode is never handed to a run (seed 0's expert had one: at step 310, 1270.4)
  demo_selection: {full_length: true}
  sac: *irl_sac
  expert:
    # `expert.sac`: what `irlbench expert --algo sac` trains with on this and the other MuJoCo tasks but
    # Hopper: the SAC paper's settings (Haarnoja et al. 2018b: 256x256, lr 3e-4, batch 256, learned
    # temperature, 10k uniform-random steps first). The temperature starts at 0.2 (softlearning's starts
    # at 1; it is learned either way).
    # Committed: irlbench's SAC at those settings, seed 1, a new best kept only if 25 more episodes confirm it;
    # stopped at 1.17M steps (of 2M planned) once a best held: at 1.15M its 5 screening episodes 5292.2 +- 65.3
    # and 25 confirming ones 5307.7, all 1000 steps (at 1.17M: 5354 screened, 5151 confirmed, not kept). One
    # warm start (no replay buffer, at 840k: a move to a fresh machine; training.json `warm_starts`). Its 25
    # deterministic demos 5302.5 +- 36.5 (5226.8-5365.2, all 1000 steps); 96.0% of the paper's 5524.5.
    # Recorded wall time 14203 s of one core over two machines. Before (in git history): seed 0 at these
    # settings without confirmation, 2M steps, demos 5091.2 +- 781.1 (one falls at 310); SB3 PPO 1M, 30 min,
    # demos 4624.5 +- 667.6.
    algo: sac
    steps: 1170000
    eval_every: 10000
    n_demos: 25
    state_dtype: float32      # 25 demos with float64 states: 7.3 MB; float32: 5.0 MB (this expert's)
    target_return: 5250         # issue 18: 95% of the paper's expert (5524.5)
    confirm_episodes: 25      # a new best must hold over 25 more episodes (see Hopper-v4)
    sac: &paper_sac {hidden_sizes: [256, 256], lr: 3.0e-4, batch_size: 256, alpha: 0.2, learn_alpha: true,
                     learning_starts: 10000}
    ppo: {normalize_obs: true}

HalfCheetah-v4:
  summary: "MuJoCo cheetah, 1000 steps, never terminates"
  paper_expert_return: 12266.1
  horizon: 1000
  total_steps: 1000000
  eval_every: 25000           # see Hopper-v4's (evaluation <= 5% of a run)
  eval_episodes: 10
  n_expert_trajs: 10
  sac: *irl_sac
  expert:
    # Committed: irlbench's SAC at the SAC paper's settings (Walker2d-v4's), seed 0, 3M steps, a new best kept
    # only if 25 more episodes confirm it; 41841 s of training over three machines, with two warm starts (no replay
    # buffer: at 720k, where it also went from bf16 to fp32, and at 790k; training.json `warm_starts`); extended
    # from 1M to 1.9M and then 3M from its checkpoints. Best confirmed mean 11816.7 (at 2.98M); its 25
    # deterministic demos 11824.5 +- 22.1, all 1000 steps (11767.0-11865.7): 96.4% of the paper's 12266.1, the
    # goal (11650) reached. Before (in git history): the same training at 1.9M, demos 10036.8 +- 30.8; SAC 1M,
    # demos 8601.7 +- 132.5; SB3 PPO 1M, 25 min, demos 1847.2 +- 26.4.
    algo: sac
    steps: 3000000
    eval_every: 10000
    n_demos: 25
    state_dtype: float32      # as Walker2d's (float64 states: ~7.3 MB for 25 SAC demos; float32: 4.0 MB, this one)
    target_return: 11650        # 95% of the paper's 12266.1
    sac: *paper_sac
    confirm_episodes: 25      # --algo sac: a new best must hold over 25 more episodes (see Hopper-v4)
    ppo: {normalize_obs: true}

Ant-v4:
  summary: "MuJoCo quadruped, 1000 steps, terminates when unhealthy"
  paper_expert_return: 5926.2
  horizon: 1000
  total_steps: 1000000
  eval_every: 50000           # see Hopper-v4's (evaluation <= 5% of a run)
  eval_episodes: 10
  n_expert_trajs: 10
  # The rule was set for the PPO expert (5 of its 15 demos fell or stalled) and kept, not tuned to the SAC demos:
  # all 25 of those walk the full 1000 steps (5586.5-6079.5), so runs get the first 10
  demo_selection: {full_length: true, min_return: 4000}
  sac: *irl_sac
  expert:
    # irlbench's SAC at the SAC paper's settings, seed 0, confirm 25 (issue 18): `irlbench expert --env Ant-v4
    # --steps 1080000 --work <dir> --out <dir>` (extended from 1M at 370k: it stood at the ~1000 alive plateau to
    # ~390k; stopped at 1080k so it ends within a session, and a later `--steps 3000000` on its work folder
    # goes on from its checkpoint). 25 demos in replay storage (arrays with float64 states: ~8.7 MB; see
    # Humanoid-v4). Before it: SB3 PPO 1M (38 min, 15 demos 3526.2 +- 1465.2, 5 of 15 fall or stall), whose
    # training folder (ppo-seed0) AntHeading-v0 warm-starts from (`--algo ppo --steps 1000000`).
    algo: sac
    steps: 1080000
    eval_every: 10000
    n_demos: 25
    demo_storage: replay
    target_return: 5600         # 95% of the paper's 5926.2
    sac: *paper_sac
    confirm_episodes: 25      # a new best must hold over 25 more episodes (see Hopper-v4)
    ppo: {normalize_obs: true}  # --algo ppo (the walker's warm start)

Humanoid-v4:
  summary: "MuJoCo humanoid, 1000 steps, terminates when it falls"
  paper_expert_return: 5501.0
  horizon: 1000
  total_steps: 1000000
  eval_every: 100000           # see Hopper-v4's (evaluation <= 5% of a run)
  eval_episodes: 10
  n_expert_trajs: 10
  sac: *irl_sac
  expert:
    # Committed: irlbench's SAC at the SAC paper's settings (Walker2d-v4's), seed 0, a new best kept only if 25
    # more episodes confirm it; stopped at 510k steps (of 3M planned) once a best held: at 500k its 5 screening
    # episodes 5311.1 +- 14.1 and 25 confirming ones 5314.1, all 1000 steps (at 510k: 5502 screened, 5108
    # confirmed, not kept). Its 25 deterministic demos 5320.2 +- 31.4 (5256.6-5434.6, all 1000 steps); 96.7% of
    # the paper's 5501.0. Recorded wall time 17007 s, of which ~88 min a pause (SIGSTOP, at 230-240k) while
    # another training had the core. Before (in git history): SB3 PPO 500k, 19 min, demos 616.9 +- 125.8, all
    # falling within 88-176 steps (a placeholder).
    algo: sac
    steps: 510000
    eval_every: 10000
    n_demos: 25
    target_return: 5200         # 95% of the paper's 5501.0
    sac: *paper_sac
    confirm_episodes: 25      # a new best must hold over 25 more episodes (see Hopper-v4)
    # 376-dim observations: 25 full episodes with observations and states stored would be ~40 MB; replay storage
    # keeps the actions (executed, sampled, raw means), rewards and flags, and a load rebuilds the rest (data.py).
    demo_storage: replay
    ppo: {normalize_obs: true}

# The v5 MuJoCo tasks: the versions Minari's mujoco/<env>/expert-v0 datasets were recorded on (Minari
# records env_spec.id; `--set run.demos=minari:<id>` is refused on a task of another version). Default v5
# settings, as those datasets use: Ant-v5 observes its contact forces (105 dims, v4: 27), Humanoid-v5 348
# (v4: 376). No committed demos: bring a Minari dataset, or train an expert (`irlbench expert --env Hopper-v5`,
# SB3 PPO with the v4 tasks' settings).
Hopper-v5:
  summary: "MuJoCo one-legged hopper (v5), 1000 steps, terminates when it falls"
  horizon: 1000
  total_steps: 1000000
  eval_every: 25000           # see Hopper-v4's (evaluation <= 5% of a run)
  eval_episodes: 10
  n_expert_trajs: 10
  sac: *irl_sac
  expert: {algo: ppo, steps: 400000, eval_every: 10000, n_demos: 25, target_return: 3000, ppo: {normalize_obs: true},
           sac: *paper_sac}

Walker2d-v5:
  summary: "MuJoCo biped walker (v5), 1000 steps, terminates when it falls"
  horizon: 1000
  total_steps: 1000000
  eval_every: 25000           # see Hopper-v4's (evaluation <= 5% of a run)
  eval_episodes: 10
  n_expert_trajs: 10
  sac: *irl_sac
  expert: {algo: ppo, steps: 1000000, eval_every: 10000, n_demos: 25, target_return: 5000, ppo: {normalize_obs: true},
           sac: *paper_sac}

HalfCheetah-v5:
  summary: "MuJoCo cheetah (v5), 1000 steps, never terminates"
  horizon: 1000
  total_steps: 1000000
  eval_every: 25000           # see Hopper-v4's (evaluation <= 5% of a run)
  eval_episodes: 10
  n_expert_trajs: 10
  sac: *irl_sac
  expert: {algo: ppo, steps: 1000000, eval_every: 10000, n_demos: 25, target_return: 11000, ppo: {normalize_obs: true},
           sac: *paper_sac}

Ant-v5:
  summary: "MuJoCo quadruped (v5, contact forces observed), 1000 steps, terminates when unhealthy"
  horizon: 1000
  total_steps: 1000000
  eval_every: 50000           # see Hopper-v4's (evaluation <= 5% of a run)
  eval_episodes: 10
  n_expert_trajs: 10
  sac: *irl_sac
  expert: {algo: ppo, steps: 1000000, eval_every: 10000, n_demos: 25, target_return: 5000, ppo: {normalize_obs: true},
           sac: *paper_sac}

Humanoid-v5:
  summary: "MuJoCo humanoid (v5), 1000 steps, terminates when it falls"
  horizon: 1000
  total_steps: 1000000
  eval_every: 100000           # see Hopper-v4's (evaluation <= 5% of a run)
  eval_episodes: 10
  n_expert_trajs: 10
  sac: *irl_sac
  expert: {algo: ppo, steps: 500000, eval_every: 10000, n_demos: 25, target_return: 5000, ppo: {normalize_obs: true},
           sac: *paper_sac}

GridWorld-v0:
  summary: "7x7 grid, random start, fixed goal, state-only reward -distance to goal: exact reward recovery"
  gym_id: irlbench/GridWorld-v0
  actions: discrete
  env_kwargs: {size: 7, slip: 0.0, gamma: 0.9, observation: onehot}
  horizon: 50
  total_steps: 20000
  eval_every: 2000
  eval_episodes: 20
  n_expert_trajs: 25
  sac: {hidden_sizes: [64, 64], lr: 1.0e-3, batch_size: 64, learning_starts: 500, gamma: 0.9, decoupled_entropy: true}
  expert: {algo: exact, n_demos: 50}

# The paper's noisy-expert case (PIRO, Fig. 5: the learned reward's policy beats the demonstrator, -8.48 vs
# -9.24): the same grid, demos sampled from a Boltzmann-rational demonstrator, soft-optimal for the true
# reward at temperature 0.75 (exact expected return -23.85 against the optimum's -19.47, horizon 50).
GridWorldNoisy-v0:
  summary: "The 7x7 grid with demos from a Boltzmann-rational (soft-optimal, temperature 0.75) demonstrator"
  gym_id: irlbench/GridWorld-v0
  actions: discrete
  env_kwargs: {size: 7, slip: 0.0, gamma: 0.9, observation: onehot}
  horizon: 50
  total_steps: 20000
  eval_every: 2000
  eval_episodes: 20
  n_expert_trajs: 25
  sac: {hidden_sizes: [64, 64], lr: 1.0e-3, batch_size: 64, learning_starts: 500, gamma: 0.9, decoupled_entropy: true}
  expert: {algo: exact, n_demos: 50, temperature: 0.75, deterministic_demos: false}

# Behaviour modelling on real trajectories (issue 24, part 3): 15 tracked juvenile zebrafish (trajectorytools'
# packaged data, GPLv3; envs/arena.py) in a 6x6 zone arena, sampled every 16 frames (0.5 s at 32 fps), one
# 60-step episode per fish (14: one track has a gap). No true reward: runs are judged by their policy's zone visitation (visitation.jsonl).
FishArena-v0:
  summary: "Real zebrafish tracks (trajectorytools, idtracker.ai) in a 6x6 zone arena: behaviour modelling, no true reward"
  gym_id: irlbench/ZoneArena-v0
  actions: discrete
  env_kwargs: {source: "trajectorytools:trajectories_with_points", zones: 6, frame_step: 16, horizon: 60, gamma: 0.9}
  horizon: 60
  total_steps: 20000
  eval_every: 5000
  eval_episodes: 5
  n_expert_trajs: 14
  sac: {hidden_sizes: [64, 64], lr: 1.0e-3, batch_size: 64, learning_starts: 500, gamma: 0.9, decoupled_entropy: true}
  expert: {algo: tracks, n_demos: 14, deterministic_demos: false}

# Reward-transfer pairs: the reward is learned on the first task, a fresh policy trained on it in the second.
PendulumHeavy-v1:
  summary: "Pendulum with gravity 15 instead of 10: the cheap reward-transfer target (no demos needed)"
  gym_id: Pendulum-v1
  env_kwargs: {g: 15.0}
  horizon: 200
  total_steps: 20000
  eval_every: 2000
  eval_episodes: 10
  obs_labels: [cos theta, sin theta]
  sac: {hidden_sizes: [64, 64], lr: 1.0e-3, batch_size: 64, learning_starts: 500}
  expert: {algo: sac, steps: 15000, eval_every: 2500, n_demos: 25, sac: {hidden_sizes: [256, 256], batch_size: 256, learning_starts: 1000, lr: 1.0e-3}}

CartPole-v1:
  summary: "Cart-pole balance with two discrete pushes, 500 steps, terminates on falling (cheap discrete task)"
  actions: discrete
  horizon: 500
  total_steps: 20000
  eval_every: 2000
  eval_episodes: 10
  sac: {hidden_sizes: [64, 64], lr: 1.0e-3, batch_size: 64, learning_starts: 1000, decoupled_entropy: true}
  expert:
    # the discrete SAC on the true reward (the runs' settings, decoupled_entropy included), the best of its
    # evaluations kept only if 10 more episodes confirm it. Committed: seed 0, 25 demos 500.0 +- 0.0 (all 500 steps),
    # ~1 min of training here. (With the coupled target, before issue 52's fix: seeds 0 / 1 / 2 gave 461.0 / 496.0 /
    # 469.5.)
    algo: sac
    steps: 30000
    eval_every: 2000
    confirm_episodes: 10
    n_demos: 25
    target_return: 500

Acrobot-v1:
  summary: "Two-link swing-up with three discrete torques, 500 steps, terminates at the goal height (discrete)"
  actions: discrete
  horizon: 500
  total_steps: 50000
  eval_every: 5000
  eval_episodes: 10
  sac: {hidden_sizes: [64, 64], lr: 1.0e-3, batch_size: 64, learning_starts: 1000, decoupled_entropy: true}
  # The discrete SAC on the true reward never reaches the goal here: -500 at every deterministic evaluation to
  # 50k env steps with the target entropy 0.98 log 3 (coupled), to 30k with 0.3 and 0.7, and to 50k with
  # decoupled_entropy (seed 0; the random policy's first evaluation -437): with -1 per step every action's Q is
  # ~-100 and the argmax holds one torque. Its expert is SB3 PPO (SB3's defaults, one env), exported as the
  # categorical policy; gymnasium's solved threshold is -100. Committed: seed 0, best evaluation -77 (10 episodes),
  # 25 demos -88.0 +- 20.0 (all end at the goal, 65-169 steps), ~10 min of training here beside other runs.
  expert:
    algo: ppo
    steps: 200000
    eval_every: 10000
    n_demos: 25
    target_return: -100

LunarLanderContinuous-v3:
  summary: "Box2D lander, continuous thrust, 1000 steps, no wind (PIRO's reward-transfer source)"
  gym_id: LunarLander-v3
  env_kwargs: {continuous: true}
  horizon: 1000
  total_steps: 500000
  eval_every: 5000
  eval_episodes: 10
  n_expert_trajs: 10
  obs_labels: [x, y]
  sac: {lr: 3.0e-4, batch_size: 256, learning_starts: 10000}
  expert: &lunar_ppo
    # SB3 PPO with rl-baselines3-zoo's LunarLanderContinuous settings, one env (SAC is ~80 steps/s here).
    # Committed (400k steps, 6 min each): no wind, best evaluation 261, 25 demos 226.4 +- 66.7; with wind
    # (trained directly in the windy task), best 244, 25 demos 154.7 +- 126.3.
    algo: ppo
    steps: 400000
    eval_every: 10000
    n_demos: 25
    target_return: 200
    ppo: {n_steps: 1024, batch_size: 64, gae_lambda: 0.98, gamma: 0.999, n_epochs: 4, ent_coef: 0.01}

LunarLanderWind-v3:
  summary: "The lander with stochastic wind and turbulence (enable_wind): PIRO's reward-transfer target"
  gym_id: LunarLander-v3
  env_kwargs: {continuous: true, enable_wind: true, wind_power: 15.0, turbulence_power: 1.5}
  horizon: 1000
  total_steps: 500000
  eval_every: 5000
  eval_episodes: 10
  n_expert_trajs: 10
  obs_labels: [x, y]
  sac: {lr: 3.0e-4, batch_size: 256, learning_starts: 10000}
  expert: *lunar_ppo

# The discrete lander (four engines: none, left, main, right) and its windy form: the discrete reward-transfer pair.
LunarLander-v3:
  summary: "Box2D lander, four discrete engine choices, 1000 steps, no wind (the discrete reward-transfer source)"
  actions: discrete
  horizon: 1000
  total_steps: 200000
  eval_every: 10000
  eval_episodes: 10
  n_expert_trajs: 10
  obs_labels: [x, y]
  sac: {hidden_sizes: [256, 256], lr: 3.0e-4, batch_size: 256, learning_starts: 10000, decoupled_entropy: true}
  expert:
    # SB3 PPO with rl-baselines3-zoo's LunarLander settings (n_steps 1024, batch 64, gae 0.98, gamma 0.999,
    # 4 epochs, entropy 0.01) and its 1M steps, one env instead of the zoo's 16, exported as the categorical policy.
    # Committed: seed 0, 1M steps (7 min here), best evaluation 272 (10 episodes), 25 demos 245.2 +- 53.0 (13.3..296.1,
    # all land before 1000 steps; random -234.5). At 500k: best 229, demos 195.9 +- 77.3.
    algo: ppo
    steps: 1000000
    eval_every: 10000
    n_demos: 25
    target_return: 200
    ppo: &lunar_discrete_ppo {n_steps: 1024, batch_size: 64, gae_lambda: 0.98, gamma: 0.999, n_epochs: 4, ent_coef: 0.01}

LunarLanderDiscreteWind-v3:
  summary: "The discrete lander with stochastic wind and turbulence (enable_wind): the discrete transfer target"
  gym_id: LunarLander-v3
  actions: discrete
  env_kwargs: {enable_wind: true, wind_power: 15.0, turbulence_power: 1.5}
  horizon: 1000
  total_steps: 200000
  eval_every: 10000
  eval_episodes: 10
  n_expert_trajs: 10
  obs_labels: [x, y]
  sac: {hidden_sizes: [256, 256], lr: 3.0e-4, batch_size: 256, learning_starts: 10000, decoupled_entropy: true}
  expert:
    # the same PPO settings, trained directly in the wind for twice the steps. Committed: seed 0, 2M steps (17 min),
    # best evaluation 218, 25 demos 136.0 +- 107.6 (-57.7..266.7; random -285.3): short of 200, as the continuous
    # windy expert is (154.7); a transfer target needs no demos, only this normaliser. At 500k: demos -28.1 +- 120.3.
    algo: ppo
    steps: 2000000
    eval_every: 10000
    n_demos: 25
    target_return: 200
    ppo: *lunar_discrete_ppo

# The AntMaze experts' walker (envs/maze_walker.py): Ant-v4 tracking 1.5 m/s along a commanded heading that
# turns at random times, observation rotated into the heading's frame. Not a benchmark task.
AntHeading-v0:
  summary: "Ant-v4 tracking a commanded heading (the AntMaze experts' walker), 1000 steps"
  gym_id: irlbench/AntHeading-v0
  horizon: 1000
  total_steps: 1000000
  eval_every: 5000
  eval_episodes: 10
  n_expert_trajs: 10
  expert:
    # SB3 PPO as Ant-v4, warm-started from Ant-v4's PPO checkpoint (the same 27-dim observation): the committed
    # walker from its 1M-step PPO training (`irlbench expert --env Ant-v4 --algo ppo --steps 1000000 --out <dir>`)
    algo: ppo
    steps: 600000
    eval_every: 50000
    eval_episodes: 5
    warm_start: Ant-v4
    n_demos: 1         # nothing imitates this task; its policy is what the mazes use
    ppo: {normalize_obs: true}

# Gymnasium Robotics tasks of PIRO's Table 1 (v4 ids as in the paper). Dict observations are flattened by
# make_env with gymnasium.spaces.flatten: achieved_goal (2), desired_goal (2), observation (27) -> 31 dims.
# Experts: planner-led for the mazes, SB3 PPO for pen (below); the IRL methods' SAC as the PIRO reference for Adroit/AntMaze: lr 3e-5, batch 256.
AntMaze_UMazeDense-v4:
  summary: "Ant in the U-maze, dense reward (exp of minus the goal distance), 700 steps"
  paper_expert_return: 35.6
  horizon: 700
  total_steps: 1000000
  eval_every: 25000           # see Hopper-v4's (evaluation <= 5% of a run)
  eval_episodes: 10
  n_expert_trajs: 1
  sac: &robotics_sac {lr: 3.0e-5, batch_size: 256, alpha: 0.2, learn_alpha: false, learning_starts: 1000}
  expert: &maze_expert
    # Planner-led (envs/maze_walker.py): shortest paths on the maze grid steer the AntHeading-v0 walker. PPO
    # trained on the maze's own reward (1M steps, 64 min) was weak here (demos 25.1 +- 55.9) and never reached
    # the medium and large mazes' goals on this CPU budget; D4RL made its AntMaze data the same planner way.
    # Checked on 12 episodes each with mean actions: UMaze 287.2, medium 282.4, large 280.2 (sampled walker
    # actions: medium 227.3, large 209.9; capping the turn at 90 degrees from the yaw: 202-210 / 174).
    algo: maze_walker
    walker: AntHeading-v0
    n_demos: 10        # the paper's runs use 1
    target_return: 35.6

AntMaze_MediumDense-v4:
  summary: "Ant in the medium maze, dense reward, 1000 steps"
  paper_expert_return: 26.9
  horizon: 1000
  total_steps: 1000000
  eval_every: 25000           # see Hopper-v4's (evaluation <= 5% of a run)
  eval_episodes: 10
  # The paper hands 1 demo; our first Medium demo is one of the expert's four stalls (0.0), so all 10 (140.1).
  n_expert_trajs: 10
  sac: *robotics_sac
  # PPO on the maze's reward (1M steps, 51 min): demos 1.6 +- 4.5 (random 0.2); planner-led as UMaze instead.
  expert: {<<: *maze_expert, target_return: 26.9}

AntMaze_LargeDense-v4:
  summary: "Ant in the large maze, dense reward, 1000 steps"
  paper_expert_return: 11.5
  horizon: 1000
  total_steps: 1000000
  eval_every: 25000           # see Hopper-v4's (evaluation <= 5% of a run)
  eval_episodes: 10
  # The paper hands 1 demo; our first Large demo is one of the expert's two stalls (0.0), so all 10 (285.6).
  n_expert_trajs: 10
  sac: *robotics_sac
  # PPO on the maze's reward stayed at 0.0 (random level) for 250k steps; planner-led as UMaze instead.
  expert: {<<: *maze_expert, target_return: 11.5}

AdroitHandPen-v1:
  summary: "Adroit hand reorienting a pen, dense reward, 200 steps (demos: minari:D4RL/pen/human-v2 where present)"
  paper_expert_return: 1062.5
  horizon: 200
  total_steps: 1000000
  eval_every: 10000           # 200-step episodes: see Hopper-v4's (evaluation <= 5% of a run)
  eval_episodes: 10
  n_expert_trajs: 10
  sac: *robotics_sac
  expert:
    # SB3 PPO (defaults + observation and reward normalisation), as the MuJoCo tasks. Committed: 300k steps
    # in 11 min here (evaluations swing 170-2356 from 40k steps on: 5 episodes with random goal orientations);
    # its 25 deterministic demos 975.6 +- 1777.3 (6 of 25 score 1700-7500 holding the goal orientation, most
    # others -130..800). The paper's pen expert (D4RL) reads 1062.5.
    algo: ppo
    steps: 300000
    eval_every: 10000
    n_demos: 25
    target_return: 1062.5
    ppo: {normalize_obs: true}
