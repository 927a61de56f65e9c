"""Building a run's algorithm from its resolved config: the one public way (the trainer, the benches, reward
transfer and the tests all build through it).

`build_algorithm(cfg)` loads the task's demos (checked against the task, actions chosen, the task's
demo_selection applied, cut to n_expert_trajs), makes the envs, seeds the process and constructs the class the
registry names. It writes nothing: a run folder is the trainer's.

`load_run(folder)` rebuilds a finished run from its folder (config.yaml + checkpoint.pt), and
`load_learned_reward(folder, ...)` freezes its learned reward for another training (`--set reward_from=...`,
`irlbench transfer`): the default way a build gets a `reward_from` reward.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch

from irlbench.common.errors import UserError, one_line
from irlbench.common.seeding import seed_process
from irlbench.core import registry
from irlbench.core.algorithm import Algorithm, Context, RunConfig, with_termination_rewards
from irlbench.core.resolve import ResolvedConfig, resolve_config
from irlbench.data.demos import DEMOS_FILE, ExpertDemos, normaliser_return, select_episodes
from irlbench.data.evaluate import EvalResult, evaluate, lockstep_envs
from irlbench.data.files import load_demos
from irlbench.envs import make_env
from irlbench.experts.pipeline import ensure_expert
from irlbench.run.folder import RunFolder
from irlbench.run.scalars import require_tensorboard
from irlbench.sac.discrete import action_dim, n_discrete_actions


@dataclass
class Built:
    """A constructed algorithm with what its evaluation needs beside it."""

    algorithm: Algorithm
    eval_env: Any
    eval_envs: list | None         # one env per evaluation episode, stepped in lock-step (batch-acting methods)
    random_return: float | None    # the normalisation's 0 and 1 (None: the task has no demos)
    expert_return: float | None
    run: RunConfig

    def evaluation(self) -> EvalResult:
        """The run's evaluation episodes of the algorithm's current policy (lock-step where it acts on batches)."""
        return evaluate(self.algorithm.act, self.eval_env, self.run.eval_episodes,
                        deterministic=self.run.deterministic_eval, envs=self.eval_envs)


def run_demos(cfg: ResolvedConfig, source: str, env) -> ExpertDemos:
    """The demos a run of `cfg` is handed from `source`: checked against the task, the actions its settings ask
    for (none for learning from observation), the task's demo_selection applied, cut to n_expert_trajs."""
    demos = load_demos(source)
    demos.check_task(cfg.task.name, env.observation_space.shape[0], action_dim(env.action_space), source,
                     env_id=cfg.task.env_id, env_kwargs=dict(cfg.task.env_kwargs),
                     n_actions=n_discrete_actions(env.action_space))
    if getattr(cfg.algorithm, "lfo", False):
        demos = demos.without_actions()  # learning from observation: the method never sees an action
    elif demos.actions is None:
        raise UserError(f"{source}: the demos hold no actions; only learning-from-observation runs can use "
                        f"them (--set lfo=true with {', '.join(registry.lfo_names())})")
    else:
        demos = demos.with_actions(cfg.run.demo_actions or "executed", source)
    return select_episodes(demos, cfg.task.demo_selection, source)


def build_algorithm(cfg: ResolvedConfig, load_reward: Callable | None = None, prepare: bool = True) -> Built:
    """The algorithm of a resolved config, constructed and seeded, nothing written.
    `load_reward(folder, obs_dim, act_dim, best)`: how a method with `reward_from` gets a finished run's frozen
    reward (default: load_learned_reward below). `prepare=False` leaves out the method's one-off training on
    the demos (Algorithm.prepare): the caller loads a checkpoint into it next, or runs it later itself."""
    if cfg.run.tensorboard:
        require_tensorboard()
    source = cfg.run.demos or str(cfg.task.expert_dir / DEMOS_FILE)
    if cfg.task.expert.algo == "tracks" and not cfg.run.demos and not Path(source).exists():
        # the arena's demos are the installed package's real tracks, cut into zone episodes: built here, not
        # committed (they derive from that package's data and its licence)
        ensure_expert(cfg.task, progress=False)
    cls = registry.load_algorithm_class(cfg.algo)
    eval_env = make_env(cfg.task)
    demos, random_return, expert_return = None, None, None
    if cls.needs_demos or Path(source).exists():  # a method that needs none runs without (no normalised score)
        demos = run_demos(cfg, source, eval_env)
        random_return = demos.meta.get("random_return_mean")
        expert_return = normaliser_return(demos.meta)
        demos = demos.subset(cfg.run.n_expert_trajs)
    env = None if cls.offline else make_env(cfg.task)
    ctx = Context(task=cfg.task, demos=demos, sac=cfg.sac, run=cfg.run, seed=cfg.seed, env=env, eval_env=eval_env,
                  load_reward=load_reward or load_learned_reward)
    seed_process(cfg.seed)  # network initialisation; every sampler has its own stream (irlbench.common.seeding)
    algorithm = cls(cfg.algorithm, ctx)
    if prepare:
        algorithm.prepare()
    eval_envs = lockstep_envs(eval_env, lambda: make_env(cfg.task), cfg.run.eval_episodes, cls.batch_act)
    return Built(algorithm, eval_env, eval_envs, random_return, expert_return, cfg.run)


@dataclass
class LoadedRun:
    algo_name: str
    task_name: str
    seed: int
    algorithm: Algorithm               # the trained Algorithm, state restored from checkpoint.pt
    obs_dim: int
    act_dim: int
    built: Built | None = None         # the algorithm with its evaluation envs and normaliser, as the trainer built it


def load_run(folder: str | Path, best: bool = False) -> LoadedRun:
    """Rebuild a run's algorithm from its folder (config.yaml + checkpoint.pt), trained state restored;
    `best`: the state at its best evaluation instead (best.pt, kept by runs with run.keep_best)."""
    rf = RunFolder(folder)
    folder, ckpt = rf.path, rf.checkpoint_path(best)
    if not rf.has_run():
        raise UserError(f"{folder}: not a run folder (no {rf.CONFIG}); expected e.g. results/runs/piro/<task>/seed0")
    if best and not ckpt.exists():
        raise UserError(f"{folder}: no {rf.BEST}: only runs with --set run.keep_best=true keep their best "
                        "evaluation's state; use the final one (leave out --checkpoint best) or rerun with it")
    if not ckpt.exists():
        raise UserError(f"{folder}: the run has no {rf.CHECKPOINT} yet (run it first: `irlbench run ...`)")
    stored = rf.config()
    try:
        cfg = resolve_config(stored["algo"], stored["task"], stored["seed"],
                             {**stored["algorithm"], "sac": stored["sac"], "run": stored["run"]})
    except UserError as exc:  # a folder of an older version: its settings no longer resolve
        raise UserError(f"{folder}: its {rf.CONFIG} does not resolve with this irlbench ({exc}); it was written by "
                        "another version: rerun the source run with this one") from None
    built = build_algorithm(cfg, prepare=False)
    algo = built.algorithm
    try:  # weights_only: a checkpoint holding pickled objects is refused, never unpickled
        state = torch.load(ckpt, weights_only=True)
        algo.load_state_dict(state["algorithm"])
    except Exception as exc:
        raise UserError(f"{ckpt}: unreadable or foreign checkpoint ({one_line(exc)[:120]}); rerun the source run "
                        "to rewrite it") from None
    return LoadedRun(stored["algo"], stored["task"], stored["seed"], algo, algo.ctx.obs_dim, algo.ctx.act_dim, built)


@dataclass
class LearnedReward:
    source: LoadedRun
    reward: Callable[[torch.Tensor, torch.Tensor, torch.Tensor], torch.Tensor]

    def batch_reward(self, batch: dict[str, torch.Tensor]) -> torch.Tensor:
        """The frozen reward of a replay batch, a row that ends its episode read as the source's training reads it
        (Algorithm.termination_reward: IQ-Learn's Q without a next value, DAC's move into s_abs). The steps after
        are worth 0, as the done mask of the SAC trained on it has them; a source's learned absorbing-state reward
        (DAC's) is not carried over."""
        r = self.reward(batch["obs"], batch["act"], batch["next_obs"])
        ended = batch["terminated"].reshape(-1) > 0.5
        return with_termination_rewards(self.source.algorithm, r, batch["obs"], batch["act"], ended)[0]


def load_learned_reward(folder: str | Path, obs_dim: int, act_dim: int, best: bool = False) -> LearnedReward:
    """The frozen reward of a finished reward-learning run (its final state, or with `best` its best
    evaluation's), checked against the target task's spaces."""
    run = load_run(folder, best)
    if type(run.algorithm).reward is Algorithm.reward:
        raise UserError(f"{folder}: {run.algo_name} learns no reward; transfer needs a run of a reward-learning "
                        "method (e.g. piro, ml_irl, airl, gail)")
    if (run.obs_dim, run.act_dim) != (obs_dim, act_dim):
        raise UserError(f"{folder}: its reward was learned on {run.task_name} (obs {run.obs_dim}, act {run.act_dim}); "
                        f"the target task has obs {obs_dim}, act {act_dim}")
    algo = run.algorithm

    def reward(obs: torch.Tensor, act: torch.Tensor, next_obs: torch.Tensor) -> torch.Tensor:
        with torch.no_grad():
            return algo.reward(obs, act, next_obs).reshape(-1)

    return LearnedReward(run, reward)
