"""Task specs (envs/tasks.yaml) and the one way to build a task's environment."""

from __future__ import annotations

import json
import warnings
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from gymnasium.wrappers import TimeLimit

from irlbench.common.config import build_dataclass, load_yaml, positive
from irlbench.common.errors import UserError, did_you_mean

TASKS_FILE = Path(__file__).with_name("tasks.yaml")
EXPERTS_DIR = Path(__file__).with_name("experts")


EXPERT_ALGOS = ("sac", "ppo", "exact", "maze_walker", "tracks")
TABULAR_EXPERTS = ("exact", "tracks")  # tasks whose MDP is an exact table
DEMO_STORAGES = ("arrays", "replay")  # how a task's demo file holds its episodes (ExpertSpec.demo_storage)


# the keys of a task's demo_selection rule (irlbench.data.demos.select_episodes applies them)
SELECTION_KEYS = ("full_length", "min_return")
ACTION_SPACES = ("box", "discrete")


@dataclass(frozen=True)
class ExpertSpec:
    """How `irlbench expert` trains a task's expert with the true reward."""

    algo: str = "sac"                 # "sac" (irlbench's backend), "ppo" (stable-baselines3), "exact" (tabular optimum),
                                      # "maze_walker" (AntMaze: a planner steering the `walker` task's expert),
                                      # "tracks" (the zone arena: the real animals' episodes are the demos)
    steps: int = 1_000_000            # env steps of expert training
    eval_every: int = 10_000          # env steps between evaluations; the best checkpoint is kept
    eval_episodes: int = 5            # deterministic episodes per expert evaluation
    confirm_episodes: int = 0         # sac: an evaluation that beats the best becomes the best only if this many
                                      # further deterministic episodes (other start states) beat it too; the best is
                                      # then their mean. 0: no confirmation (how the committed experts were chosen).
                                      # Like `sac`, read by SAC trainings only (`--algo sac` on a ppo task)
    n_demos: int = 25                 # demonstrations rolled out from the best checkpoint
    deterministic_demos: bool = True  # mean actions (True) or sampled actions for the demos
    state_dtype: str = "float64"      # the demos' qpos/qvel: float64 (exact resets) or float32 (half the bytes; a
                                      # reset lands within ~1e-6 of the state), for demo files within 6 MB
    demo_storage: str = "arrays"      # "arrays": the file holds observations and states; "replay": only the actions,
                                      # rewards and flags, and a load rebuilds observations and (float64) states by
                                      # replaying the actions from the episodes' seeded resets, checked bit for bit
                                      # against the stored rewards and last observations (Humanoid: 376-dim
                                      # observations would make 25 demos ~38 MB)
    target_return: float | None = None  # what we aim for; recorded, never faked
    sac: dict = field(default_factory=dict)  # SAC overrides for expert training
    ppo: dict = field(default_factory=dict)  # PPO hyperparameters (ppo experts only)
    warm_start: str | None = None     # ppo: start from this task's PPO checkpoint (same observation layout)
    walker: str | None = None         # maze_walker: the task whose expert walks where the planner points
    temperature: float | None = None  # exact only: a Boltzmann-rational demonstrator, the soft-optimal policy
                                      # pi(a|s) = exp((Q - V)/temperature) of the true reward (None: greedy optimum)

    def __post_init__(self):
        if self.algo not in EXPERT_ALGOS:
            raise UserError(f"expert.algo must be one of {', '.join(EXPERT_ALGOS)}, got {self.algo!r}")
        if (self.algo == "maze_walker") != (self.walker is not None):
            raise UserError("expert.walker (the walking task) is needed by, and only by, expert.algo maze_walker")
        if self.temperature is not None and (self.algo != "exact" or self.temperature <= 0):
            raise UserError(f"expert.temperature (a Boltzmann demonstrator) needs expert.algo exact and a value > 0, "
                            f"got {self.temperature!r} with algo {self.algo!r}")
        positive("expert", steps=self.steps, eval_every=self.eval_every,
                 eval_episodes=self.eval_episodes, n_demos=self.n_demos)
        if self.state_dtype not in ("float64", "float32"):
            raise UserError(f"expert.state_dtype must be float64 or float32, got {self.state_dtype!r}")
        if self.demo_storage not in DEMO_STORAGES:
            raise UserError(f"expert.demo_storage must be one of {', '.join(DEMO_STORAGES)}, got {self.demo_storage!r}")
        if self.demo_storage == "replay" and (self.algo in TABULAR_EXPERTS or self.state_dtype != "float64"):
            raise UserError(f"expert.demo_storage replay rebuilds a policy's episodes in a simulator, with exact "
                            f"(float64) states: it takes expert.algo sac, ppo or maze_walker and no state_dtype, "
                            f"got algo {self.algo!r}, state_dtype {self.state_dtype!r}")
        if not isinstance(self.confirm_episodes, int) or self.confirm_episodes < 0:
            raise UserError(f"expert.confirm_episodes must be an integer >= 0 (0: no confirmation), "
                            f"got {self.confirm_episodes!r}")


@dataclass(frozen=True)
class TaskSpec:
    name: str
    summary: str = ""
    gym_id: str | None = None         # defaults to the task name
    env_kwargs: dict = field(default_factory=dict)
    horizon: int = 1000               # max episode length (the env's time limit)
    total_steps: int = 1_000_000      # env-step budget of online methods
    eval_every: int = 5000            # env steps between evaluations
    eval_episodes: int = 10           # deterministic evaluation episodes
    n_expert_trajs: int = 10          # expert trajectories handed to an algorithm
    demo_selection: dict = field(default_factory=dict)  # which recorded demos may be handed (data.select_episodes):
                                      # full_length (no fall), min_return (no stall); {}: all, in file order
    sac: dict = field(default_factory=dict)  # SAC settings shared by all algorithms on the task
    expert: ExpertSpec = field(default_factory=ExpertSpec)
    obs_labels: tuple[str, ...] = ()  # names of the first observation dimensions (trajectory figures)
    paper_expert_return: float | None = None  # PIRO Table 1's expert, beside ours wherever ours is shown
    actions: str = "box"              # the env's action space: "box" (continuous) or "discrete" (checked against the
                                      # env by tests/test_tasks.py); methods declare which they take (supports_discrete)

    def __post_init__(self):
        positive(f"task {self.name}", horizon=self.horizon, total_steps=self.total_steps,
                 eval_every=self.eval_every, eval_episodes=self.eval_episodes,
                 n_expert_trajs=self.n_expert_trajs)
        if self.actions not in ACTION_SPACES:
            raise UserError(f"task {self.name}: actions must be one of {', '.join(ACTION_SPACES)}, got {self.actions!r}")
        unknown = sorted(set(self.demo_selection) - set(SELECTION_KEYS))
        if unknown:
            raise UserError(f"task {self.name}: demo_selection has unknown key(s) {', '.join(unknown)}; "
                            f"accepted: {', '.join(SELECTION_KEYS)}")

    @property
    def env_id(self) -> str:
        return self.gym_id or self.name

    @property
    def expert_dir(self) -> Path:
        return EXPERTS_DIR / self.name

    @property
    def discrete(self) -> bool:
        """Whether the env's actions are a Discrete space (a categorical policy's task)."""
        return self.actions == "discrete"

    @property
    def tabular(self) -> bool:
        """An exactly known tabular MDP (the grid world, the zone arena): where tabular methods run."""
        return self.expert.algo in TABULAR_EXPERTS


@cache
def _raw_tasks() -> dict[str, Any]:
    return load_yaml(TASKS_FILE)


def task_names() -> list[str]:
    return list(_raw_tasks())


def get_task(name: str, overrides: dict | None = None) -> TaskSpec:
    raw = _raw_tasks()
    if name not in raw:
        raise UserError(f"unknown task {name!r}{did_you_mean(name, list(raw))}; accepted: {', '.join(raw)}")
    values = {**raw[name], **(overrides or {})}
    return build_dataclass(TaskSpec, {"name": name, **values}, where=f"task[{name}]")


def make_env(task: TaskSpec, render_mode: str | None = None):
    """The task's gymnasium env with its horizon as the time limit; dict observations flattened. Nothing else."""
    if task.env_id.startswith("irlbench/"):
        import irlbench.envs.arena  # noqa: F401  (registers irlbench/ZoneArena-v0)
        import irlbench.envs.gridworld  # noqa: F401  (registers irlbench/GridWorld-v0)
        import irlbench.envs.maze_walker  # noqa: F401  (registers irlbench/AntHeading-v0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # gymnasium's "v4 is out of date" notice: v4 is what the paper uses
        if task.env_id not in gym.registry:  # AntMaze, Adroit: Gymnasium Robotics registers them on request
            import gymnasium_robotics

            gym.register_envs(gymnasium_robotics)
        env = gym.make(task.env_id, max_episode_steps=task.horizon, render_mode=render_mode, **task.env_kwargs)
    if isinstance(env.observation_space, gym.spaces.Dict):
        # the one documented flattening: gymnasium.spaces.flatten, keys in the Dict space's (sorted) order;
        # AntMaze: achieved_goal (2), desired_goal (2), observation (27) -> 31 dims
        env = gym.wrappers.FlattenObservation(env)
    return env


def is_mujoco(env) -> bool:
    """True when the env exposes a MuJoCo simulator state (qpos, qvel)."""
    base = env.unwrapped
    return hasattr(base, "data") and hasattr(base.data, "qpos") and hasattr(base.data, "qvel")


def _time_limit(env):
    """The TimeLimit wrapper itself (an attribute-forwarding wrapper above it must not stand in for it)."""
    w = env
    while w is not None:
        if isinstance(w, TimeLimit):
            return w
        w = getattr(w, "env", None)
    return None


def env_state(env) -> dict:
    """A resumable snapshot of an env mid-episode: simulator state, RNGs, time-limit counter.

    Plain tensors and JSON strings only (checkpoints load with weights_only=True). Covers MuJoCo
    envs (qpos, qvel, warm start), classic-control envs with a `state` attribute and the grid world.
    """
    base = env.unwrapped
    out: dict[str, Any] = {"np_random": json.dumps(base.np_random.bit_generator.state),
           "action_rng": json.dumps(env.action_space.np_random.bit_generator.state)}
    limit = _time_limit(env)
    if limit is not None:
        out["elapsed"] = int(limit._elapsed_steps or 0)
    if is_mujoco(env):
        out.update(qpos=torch.as_tensor(base.data.qpos.copy()), qvel=torch.as_tensor(base.data.qvel.copy()),
                   qacc_warmstart=torch.as_tensor(base.data.qacc_warmstart.copy()), time=float(base.data.time))
    elif hasattr(base, "state"):
        out["state"] = torch.as_tensor(np.asarray(base.state, dtype=np.float64))
    return out


def restore_env_state(env, state: dict) -> None:
    """Inverse of env_state; the env must have been reset once (gymnasium's order checks)."""
    base = env.unwrapped
    base.np_random.bit_generator.state = json.loads(state["np_random"])
    env.action_space.np_random.bit_generator.state = json.loads(state["action_rng"])
    limit = _time_limit(env)
    if limit is not None and "elapsed" in state:
        limit._elapsed_steps = int(state["elapsed"])
    if "qpos" in state:
        base.set_state(state["qpos"].numpy(), state["qvel"].numpy())
        base.data.qacc_warmstart[:] = state["qacc_warmstart"].numpy()
        base.data.time = float(state["time"])
    elif "state" in state:
        value = state["state"].numpy()
        base.state = int(value) if value.ndim == 0 else value.astype(np.float64)


def sim_state(env):
    """(qpos, qvel) of the simulator, or None. MuJoCo: data.qpos/qvel. Classic-control envs with a
    float `state` vector (Pendulum: [theta, theta_dot]) store the whole vector as qpos, qvel empty."""
    base = env.unwrapped
    if is_mujoco(env):
        return base.data.qpos.copy(), base.data.qvel.copy()
    state = getattr(base, "state", None)
    if state is not None and np.ndim(state) == 1:
        return np.asarray(state, dtype=np.float64).copy(), np.zeros(0)
    return None


def set_sim_state(env, qpos, qvel):
    """Put the simulator into a recorded state; returns the observation there."""
    base = env.unwrapped
    if is_mujoco(env):
        base.set_state(qpos, qvel)
    else:
        base.state = np.concatenate([qpos, qvel]).astype(np.float64)
    return base._get_obs()
