# PIRO Table 1 (NeurIPS 2025): algorithms x tasks x seeds. `algos: all` = every registered
# algorithm that runs on continuous-control tasks (new algorithms appear automatically).
description: "Table 1: final deterministic return on the true reward, mean ± std over seeds"
algos: all
tasks: [Ant-v4, Humanoid-v4, Walker2d-v4, Hopper-v4, HalfCheetah-v4]
groups: {mujoco: [Ant-v4, Humanoid-v4, Walker2d-v4, Hopper-v4, HalfCheetah-v4],
         robotics: [AntMaze_UMazeDense-v4, AntMaze_MediumDense-v4, AntMaze_LargeDense-v4, AdroitHandPen-v1],
         cheap: [Pendulum-v1, InvertedPendulum-v4]}
seeds: [0, 1, 2, 3, 4]
paper: paper_table1.csv        # the paper's numbers, set beside ours
paper_columns: {bc: BC, gail: GAIL, airl: AIRL, dac: DAC, iq_learn: IQ-Learn, ml_irl: ML-IRL, f_irl: f-IRL, piro: PIRO}
highlight: piro                # the Gain column: this algorithm minus the best other one
scales:
  full: {}                     # task-spec budgets (1M env steps), algorithm YAML budgets for offline methods
  small:                       # ~3 h with 2 workers here (irlbench sweep --suite table1 --scale small --dry-run)
    steps: {default: 30000, bc: 10000}
    seeds: [0, 1]
  robotics:                    # the table's lower half: AntMaze and pen at the task-spec budgets
    tasks: [AntMaze_UMazeDense-v4, AntMaze_MediumDense-v4, AntMaze_LargeDense-v4, AdroitHandPen-v1]
  robotics-small:
    tasks: [AntMaze_UMazeDense-v4, AntMaze_MediumDense-v4, AntMaze_LargeDense-v4, AdroitHandPen-v1]
    steps: {default: 30000, bc: 10000}
    seeds: [0, 1]
  smoke:
    tasks: [Pendulum-v1, InvertedPendulum-v4]
    steps: {default: 2000, bc: 1000}
    seeds: [0, 1]
