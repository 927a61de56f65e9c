# PIRO Table 1 (NeurIPS 2025): algorithms x tasks x seeds. `algos: all` = every registered
# algorithm that runs on continuous-control tasks (new algorithms appear automatically).
description: "Table 1: final deterministic return on the true reward, mean ± std over seeds. Data: 1 expert
  trajectory per task (as the PIRO authors re-ran every baseline; the robotics scales hand 10); budget: the
  task spec's (1M env steps on MuJoCo) unless a scale says otherwise, the same for every method; the paper's rows
  are at their own budgets (PIRO's harness: GAIL 2.1M and AIRL 4.2M env steps on PPO, IQ-Learn 0.1M, PIRO as
  released 2M on Walker2d/HalfCheetah/Ant; each method's docstring names its reference's). Baselines at the
  settings of the PIRO authors' harness (PolynomialTime/PIRO baselines/) where it has one: MM/FILTER/HyPE lr 3e-4,
  an f-step every 1000 steps on 1 sampled trajectory, batch 100, HyPE's expert share 0.2 to 900k updates then to
  0.1 by 3M; BC as its trainer ran ([32, 32] tanh, lr 1e-4, batch 100, no L2, 500k updates on MuJoCo); IQ-Learn's
  actor lr 3e-5 is IQ-Learn's official run_mujoco.sh (the harness config holds 3e-4); rank-game as its
  reference's CLI. piro is PIRO as intended (5 reward steps on expert and agent pairs, 1 agent trajectory, the
  adaptive penalty); piro_released is the code behind the paper's PIRO numbers (penalty identically 0, 1 reward
  step on agent pairs, the reference's quirks); ml_irl takes 1 reward step on 10 agent trajectories (the cpu
  scale: 5 for both, the 1M-step run's 200 reward steps in its 200k, a choice confirmed on Hopper's true return).
  Gain compares piro with the methods that see only the demos"
algos: all
tasks: [Ant-v4, Humanoid-v4, Walker2d-v4, Hopper-v4, HalfCheetah-v4]
groups: {mujoco: [Ant-v4, Humanoid-v4, Walker2d-v4, Hopper-v4, HalfCheetah-v4],
         robotics: [AntMaze_UMazeDense-v4, AntMaze_MediumDense-v4, AntMaze_LargeDense-v4, AdroitHandPen-v1],
         cheap: [Pendulum-v1, InvertedPendulum-v4]}
seeds: [0, 1, 2, 3, 4]
paper: paper_table1.csv        # the paper's numbers, set beside ours
paper_columns: {bc: BC, gail: GAIL, airl: AIRL, dac: DAC, iq_learn: IQ-Learn, ml_irl: ML-IRL, f_irl: f-IRL, piro: PIRO,
                piro_released: PIRO, mm: MM, filter: FILTER, hype: HyPE, csil: CSIL, p2il: P2IL}
# The settings the paper's baselines ran with (../shared/reference/algorithms.md, "PIRO authors' baseline
# harness"); other suites keep irlbench's defaults.
overrides:
  default: {run: {n_expert_trajs: 1}}          # every method: 1 expert trajectory
  iq_learn: {sac: {actor_lr: 3.0e-5}}          # IQ-Learn's official run_mujoco.sh (PIRO's harness config: 3e-4)
  # PIRO's baselines/HyPE/garage/config/overrides/model_free_*.yaml (689bf3f), the same for every task
  mm: &moment_overrides {f_lr: 3.0e-4, policy_steps: 1000, agent_trajs: 1, f_batch_size: 100}
  filter: *moment_overrides
  hype: {f_lr: 3.0e-4, policy_steps: 1000, agent_trajs: 1, f_batch_size: 100,
         hybrid_schedule: [[0.2, 0.2, 900000], [0.2, 0.1, 3000000]]}  # its sampling_schedule, not garage's per task
  # what PIRO's baselines/BC/bc_imitation_trainer.py ran (algorithms/bc.py's docstring): imitation's default policy
  # ([32, 32] tanh, log-std 0, SB3's orthogonal init), lr 1e-4, batch 100, ent_weight 1e-3, no L2 (its config's
  # [64, 64] relu and weight decay are never read); an evaluation every 10k of its 500k updates (steps: below)
  bc: {hidden_sizes: [32, 32], activation: tanh, init_log_std: 0.0, orthogonal_init: true, lr: 1.0e-4, batch_size: 100,
       run: {eval_every: 10000}}
  rank_pal: {patience: 1}                      # the reference CLI's --irl_epochs default
  rank_ral: {max_reward_updates: null}         # one full pass over all past data per iteration
# BC's budget, in gradient updates: the PIRO authors' BC ran 50000 epochs over its 1 demo (1000 transitions,
# batch 100), i.e. 500k updates (bc.yaml's MuJoCo budgets are 10k, Hopper 50k). The robotics scales keep 10k.
steps: {bc: 500000}
highlight: piro                # the Gain column: this algorithm minus the best other one
# ... other than PIRO's own released form, and the methods that see more than the demos: sac trains on the true
# reward (the evaluation signal itself), dagger queries the expert on the states it visits
gain_excludes: [piro_released, sac, dagger]
scales:
  full: {}                     # task-spec budgets (1M env steps), algorithm YAML budgets for offline methods
  small:                       # ~3 h with 2 workers here (irlbench sweep --suite table1 --scale small --dry-run)
    steps: {default: 30000, bc: 10000}
    seeds: [0, 1]
    overrides: {bc: {run: {eval_every: 1000}}}  # bc.yaml's interval at this scale's 10k updates
  robotics:                    # the table's lower half: AntMaze and pen at the task-spec budgets
    tasks: [AntMaze_UMazeDense-v4, AntMaze_MediumDense-v4, AntMaze_LargeDense-v4, AdroitHandPen-v1]
    steps: {bc: 10000}         # bc.yaml's budget and evaluation interval (10 demos here, not the paper's 1)
    # all 10 demos: the first AntMaze Medium/Large demos stall (README, expert table); the paper hands 1
    overrides: {default: {run: {n_expert_trajs: 10}}, bc: {run: {eval_every: 1000}}}
  robotics-small:
    tasks: [AntMaze_UMazeDense-v4, AntMaze_MediumDense-v4, AntMaze_LargeDense-v4, AdroitHandPen-v1]
    overrides: {default: {run: {n_expert_trajs: 10}}, bc: {run: {eval_every: 1000}}}
    steps: {default: 30000, bc: 10000}
    seeds: [0, 1]
  cpu:                         # the published cpu-scale evidence (issue 50): Hopper-v4, the paper's 5 seeds, 200k env steps
    # One task: at 200k env steps SAC on the true reward (`sac`) reaches its expert on Hopper only (the cpu-ceiling
    # scale below measures Walker2d-v4 and HalfCheetah-v4, where it stays near 0.2-0.3 and so cannot separate methods).
    tasks: [Hopper-v4]
    steps: {default: 200000, bc: 500000}  # BC: the suite's, in updates (above)
    seeds: [0, 1, 2, 3, 4]
    note: "The cpu scale: 200k env steps (BC 500k updates), the paper's 5 seeds, Hopper-v4 alone, because at 200k
      only there does SAC on the true reward reach its expert (tables/table1-cpu-ceiling.md: sac on Walker2d-v4 and
      HalfCheetah-v4)"
    # ML-IRL and PIRO as released take 1 reward step per 5000 SAC steps: 200 in the reference's 1M-step run,
    # 40 in this scale's 200k, after which ML-IRL's reward has barely moved from its initialisation (Hopper,
    # seed 0: weights 2-5% from init, 0.48 final, a hopper that stands). 5 steps per iteration give them the
    # reference's 200. Informed by the evaluation signal: the choice was confirmed on Hopper's true return
    # (ML-IRL seed 0: 0.48 -> 0.87; results/diagnosis/ml-irl-reward-steps). piro already takes 5 (its own K).
    overrides: {ml_irl: {reward_steps: 5}, piro_released: {reward_steps: 5}}
  cpu-ceiling:                 # what 200k env steps allow elsewhere: SAC on the true reward, the reason cpu has one task
    algos: [sac]
    tasks: [Walker2d-v4, HalfCheetah-v4]
    steps: {default: 200000}
    seeds: [0, 1, 2]
    note: "The ceiling of the cpu scale's budget: SAC on the true reward at 200k env steps"
  smoke:
    tasks: [Pendulum-v1, InvertedPendulum-v4]
    steps: {default: 2000, bc: 1000}
    seeds: [0, 1]
    overrides: {bc: {run: {eval_every: 1000}}}
