"""The contract between an algorithm and the shared trainer loop.

An algorithm is a class with a `name`, a frozen `Config` dataclass (its YAML fields, each with
a one-line comment) and the few methods below. The trainer owns budgets, evaluation,
checkpoints, result rows and progress; the algorithm owns only its losses and updates.

Checkpoints are declarative: a class names in `checkpointed` the attributes that make up its training
state (networks, optimisers, generators, counters, the SAC agent, ...; subclasses add names, the base
classes' stay), and `state_dict` / `load_state_dict` save and restore them by their kind.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np
import torch
from tqdm.auto import tqdm

from irlbench.common.config import positive
from irlbench.common.errors import UserError
from irlbench.data.demos import ExpertDemos
from irlbench.envs import TaskSpec, make_env
from irlbench.sac.agent import SACConfig
from irlbench.sac.discrete import n_discrete_actions


@dataclass(frozen=True)
class RunConfig:
    """Budgets and evaluation; defaults come from the task spec, an algorithm's `run:` block may change them."""

    total_steps: int               # budget: env steps (online methods) or gradient updates (offline methods)
    eval_every: int                # evaluation interval, in the same unit
    eval_episodes: int             # evaluation episodes on the true reward
    n_expert_trajs: int            # expert trajectories given to the algorithm (the first N in the file)
    deterministic_eval: bool = True  # mean actions in evaluation (the reported number)
    checkpoint_every: int | None = None  # checkpoint interval (None: at every evaluation)
    demos: str | None = None       # demo source: path to .npz or `minari:<id>` (None: the task's committed demos)
    keep_best: bool = False        # also keep the state at the best evaluation (best.pt), e.g. for a transfer
    divergence_bound: float | None = None   # a metric above this in magnitude ... (None: 1e10)
    divergence_patience: int | None = None  # ... for this many iterations in a row = diverged (None: 3)
    tensorboard: bool = False      # also write eval/train scalars as TensorBoard events (<run>/tensorboard/)
    demo_actions: str | None = None  # which demo actions a run is handed: executed (None), mean or sampled
                                     # (the expert's at the same states; needs demos that store them)
    chunk: int = 1000              # online SAC methods: env steps per trainer callback (how often progress,
                                   # metrics and the budget are checked; not what is learned)

    def __post_init__(self):

        positive("run", total_steps=self.total_steps, eval_every=self.eval_every,
                 eval_episodes=self.eval_episodes, n_expert_trajs=self.n_expert_trajs, chunk=self.chunk,
                 checkpoint_every=self.checkpoint_every, divergence_bound=self.divergence_bound,
                 divergence_patience=self.divergence_patience)


@dataclass
class Context:
    """What the trainer hands an algorithm: task, demos, envs, shared SAC settings, seed."""

    task: TaskSpec
    demos: ExpertDemos | None      # None only for methods that need none (needs_demos False)
    sac: SACConfig
    run: RunConfig
    seed: int
    env: Any                       # training env (online methods)
    eval_env: Any
    # how a method with `reward_from` gets a finished run's frozen reward: (folder, obs_dim, act_dim, best) ->
    # the reward (irlbench.run.build.load_learned_reward, handed by the builder; None: none can be loaded)
    load_reward: Callable[[str, int, int, bool], Any] | None = None
    obs_dim: int = field(init=False)
    act_dim: int = field(init=False)              # a Discrete space: 1 (the action's index, as buffers store it)
    n_actions: int | None = field(init=False)     # a Discrete space's size; None for a box
    action_low: np.ndarray = field(init=False)
    action_high: np.ndarray = field(init=False)

    def __post_init__(self):
        space = self.eval_env.action_space
        self.obs_dim = self.eval_env.observation_space.shape[0]
        self.n_actions = n_discrete_actions(space)
        if self.n_actions is None:
            self.act_dim, self.action_low, self.action_high = space.shape[0], space.low, space.high
        else:
            self.act_dim = 1
            self.action_low, self.action_high = np.zeros(1, np.float32), np.full(1, self.n_actions - 1, np.float32)

    @property
    def expert_demos(self) -> ExpertDemos:
        """The demos of a method that needs them (the trainer hands demos to every method with needs_demos)."""
        if self.demos is None:
            raise UserError(f"no demos for task {self.task.name}: this method needs them (`irlbench expert --env "
                            f"{self.task.name}` or --set run.demos=...)")
        return self.demos

    def new_env(self):
        """A fresh env of the task, made as the trainer makes the training env (e.g. for sample collection)."""
        return make_env(self.task)

    def expert_tensors(self) -> dict[str, torch.Tensor]:
        """The demos' transitions as float32 tensors."""
        return {k: torch.as_tensor(v, dtype=torch.float32) for k, v in self.expert_demos.transitions().items()}


@dataclass
class IterationInfo:
    steps: int                     # progress in the budget's unit
    env_steps: int = 0
    updates: int = 0
    metrics: dict[str, float] = field(default_factory=dict)


def pretraining_steps(n: int, desc: str, progress: bool) -> Iterable[int]:
    """range(n) for a prepare() loop, behind a progress bar (left off the screen when done) when `progress`."""
    return tqdm(range(n), desc=desc, unit="upd", unit_scale=True, leave=False, mininterval=1.0, disable=not progress)


def with_termination_rewards(algo: Any, rewards: torch.Tensor, obs: torch.Tensor, act: torch.Tensor,
                             ended: torch.Tensor) -> tuple[torch.Tensor, float | None]:
    """Rows' learned rewards r(s, a, s') (`rewards`, one per row of obs and act) with each row that ends its episode
    (the bool mask `ended`) read as the method's training reads it: Algorithm.termination_reward's reward of that
    move, where it has one. Also what each step after a termination pays (None: 0, a done mask). The readers of a
    learned reward along episodes (`irlbench inspect`) and in replay batches (a transferred reward) share it."""
    if not bool(ended.any()):
        return rewards, None
    with torch.no_grad():
        worth = algo.termination_reward(obs[ended], act[ended])
    if worth is None:
        return rewards, None
    into, stay = worth
    return rewards.masked_scatter(ended, into.detach().reshape(-1).to(rewards.dtype)), (float(stay) if stay else None)


def checkpoint_value(value: Any) -> Any:
    """What a checkpoint stores for one attribute: a state dict, a generator's state, a plain value."""
    if hasattr(value, "state_dict_full"):          # the SAC agent: weights, optimisers, buffer, RNG
        return value.state_dict_full()
    if hasattr(value, "state_dict"):               # modules, optimisers, env steppers, buffers
        return value.state_dict()
    if isinstance(value, torch.Generator):
        return value.get_state()
    if isinstance(value, np.random.Generator):
        return json.dumps(value.bit_generator.state)
    if isinstance(value, np.ndarray):
        return torch.as_tensor(value)
    if isinstance(value, list):
        return list(value)
    if isinstance(value, dict) and all(isinstance(k, str) and isinstance(v, (bool, int, float, str))
                                       for k, v in value.items()):
        return dict(value)  # plain metrics, e.g. the last discriminator update's (logged until the next one)
    if value is None or isinstance(value, (bool, int, float, str, torch.Tensor)):
        return value
    raise TypeError(f"cannot checkpoint a {type(value).__name__}: name only state dicts, generators and plain values")


def restore_value(current: Any, saved: Any) -> Any:
    """Restore one attribute from what checkpoint_value stored; returns the attribute's new value."""
    if hasattr(current, "load_state_dict_full"):
        current.load_state_dict_full(saved)
    elif hasattr(current, "load_state_dict"):
        current.load_state_dict(saved)
    elif isinstance(current, torch.Generator):
        current.set_state(saved)
    elif isinstance(current, np.random.Generator):
        current.bit_generator.state = json.loads(saved)
    elif isinstance(current, np.ndarray):
        return saved.numpy().copy()
    elif isinstance(current, list):
        return list(saved)
    elif isinstance(current, dict):
        return dict(saved)
    elif isinstance(current, (bool, int, float)):
        return type(current)(saved)
    else:
        return saved
    return current


class Algorithm:
    name: ClassVar[str]
    Config: ClassVar[type]
    offline: ClassVar[bool] = False  # True: budget in gradient updates and no env interaction
    needs_demos: ClassVar[bool] = True  # False: runs without demos (then no normalised score)
    batch_act: ClassVar[bool] = False  # True: act() takes a (n, obs_dim) batch too (lock-step evaluation)
    # what a method can do, declared once here on its class; the registry reads them (`irlbench list`, the checks of
    # a config and of a suite), so a plugin declares them the same way
    supports_lfo: ClassVar[bool] = False  # can learn from observation (`--set lfo=true`: demos without actions)
    tabular: ClassVar[bool] = False  # runs only on tasks with an exact tabular MDP (the grid world)
    needs_sim_state: ClassVar[bool] = False  # needs MuJoCo states (qpos, qvel) in the demos
    supports_discrete: ClassVar[bool] = False  # runs on a Discrete action space (else refused there in one line,
    discrete_refusal: ClassVar[str] = "its discrete form is not built yet"  # giving this reason)
    checkpointed: ClassVar[tuple[str, ...]] = ()  # attributes saved in checkpoints (added to the bases' names)

    def __init__(self, cfg, ctx: Context):
        self.cfg, self.ctx = cfg, ctx

    def prepare(self, progress: bool = False) -> None:
        """One-off training from the demos before the first step (CSIL's BC and critic pretraining); none by
        default. The builder calls it for a new algorithm; a run restored from its checkpoint (a resume, a
        finished run read back) skips it, since the checkpoint holds its outcome, and the trainer calls it only
        after the run folder is written, so a long pretraining shows as a running run. `progress`: show a
        progress bar for it (the trainer passes its own setting)."""

    def train_iteration(self, max_steps: int) -> IterationInfo:
        """Advance by at most max_steps budget units; return what was done."""
        raise NotImplementedError

    def act(self, obs: np.ndarray, deterministic: bool) -> np.ndarray:
        """The policy's action for one observation (the evaluator calls it with deterministic=True)."""
        raise NotImplementedError

    def reward(self, obs: torch.Tensor, act: torch.Tensor, next_obs: torch.Tensor) -> torch.Tensor:
        """The learned reward, for reward-recovery and transfer evaluation."""
        raise NotImplementedError(f"{self.name} learns no reward")

    def termination_reward(self, obs: torch.Tensor, act: torch.Tensor) -> tuple[torch.Tensor, float] | None:
        """The reward of a move (obs, act) that ends the episode, where the method's reward has its own for it, and
        what each step after is worth: DAC's absorbing states r(s, a, s_abs) per row and the reward at s_abs;
        IQ-Learn's Q(s, a) (its target has no next value there) and 0. It replaces r(s, a, s') for that move.
        None: r(s, a, s') holds for it too, and the end is worth 0 after it, as a done mask treats it (the
        default)."""
        return None

    @classmethod
    def checkpointed_attributes(cls) -> list[str]:
        """Every class's `checkpointed` names along the hierarchy, bases first."""
        names: list[str] = []
        for klass in reversed(cls.__mro__):
            names += [n for n in vars(klass).get("checkpointed", ()) if n not in names]
        return names

    def state_dict(self) -> dict:
        """The training state: each checkpointed attribute by its kind (see checkpoint_value)."""
        return {name: checkpoint_value(getattr(self, name)) for name in self.checkpointed_attributes()}

    def load_state_dict(self, state: dict) -> None:
        """Restore what state_dict saved; a checkpoint without one of the names is refused in one line."""
        missing = [n for n in self.checkpointed_attributes() if n not in state]
        if missing:
            raise UserError(f"this {self.name} checkpoint lacks {', '.join(missing)}: it was written by another "
                            f"irlbench version; resume it with that version, or remove the run folder to start over")
        for name in self.checkpointed_attributes():
            setattr(self, name, restore_value(getattr(self, name), state[name]))
