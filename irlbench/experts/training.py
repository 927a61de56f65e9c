"""What both expert trainers share: the task's recipe, the resumable work folder, the progress bar, and
reading a training's own checkpoint."""

from __future__ import annotations

import dataclasses
import os
import sys
import time
from pathlib import Path

import numpy as np
import torch
from tqdm.auto import tqdm

from irlbench.common.config import build_dataclass, deep_merge, to_plain
from irlbench.common.errors import UserError
from irlbench.common.files import package_versions, workspace
from irlbench.common.timing import human_duration
from irlbench.data.demos import ExpertDemos
from irlbench.data.evaluate import random_policy_return
from irlbench.data.files import load_npz
from irlbench.data.policy_file import raw_mean_space
from irlbench.envs import ExpertSpec, TaskSpec, is_mujoco, make_env
from irlbench.sac.agent import SACConfig

TRAINING_FILE = "training.json"


EXPERT_WORK_ENV = "IRLBENCH_EXPERT_WORK"


def with_expert_recipe(task: TaskSpec, algo: str | None = None, steps: int | None = None,
                       sac: dict | None = None, confirm_episodes: int | None = None) -> TaskSpec:
    """The task with its expert trained by `algo` for `steps` env steps, with `sac` over its expert.sac settings
    and its best confirmed on `confirm_episodes`, where given (`irlbench expert --algo --steps --sac
    --confirm-episodes`), validated as the task spec's expert block is."""
    changes: dict = {k: v for k, v in {"algo": algo, "steps": steps, "confirm_episodes": confirm_episodes}.items()
                     if v is not None}
    if sac:
        changes["sac"] = deep_merge(task.expert.sac, sac)
    if not changes:
        return task
    task = dataclasses.replace(task, expert=build_dataclass(ExpertSpec, {**to_plain(task.expert), **changes}, "expert"))
    if sac:
        expert_sac_config(task)  # a bad setting fails here, by name, before any training
    return task


def work_dir_for(task: TaskSpec, seed: int = 0, root: Path | None = None) -> Path:
    """Where expert training keeps its checkpoint and history, one per task, algo and seed: under `root`, else
    $IRLBENCH_EXPERT_WORK, else results/experts (git-ignored). A folder outside the work tree survives a clean
    checkout; a training resumes from whatever checkpoint is there."""
    root = Path(root or os.environ.get(EXPERT_WORK_ENV) or workspace() / "results" / "experts")
    return root / task.name / f"{task.expert.algo}-seed{seed}"


def _progress(task: TaskSpec, total: int, initial: int, enabled: bool):
    bar = tqdm(total=total, initial=initial, desc=f"expert {task.name}", unit="step", unit_scale=True,
               dynamic_ncols=True, disable=not enabled, mininterval=1.0)
    bar.started = (time.perf_counter(), initial, f"expert {task.name}")  # for --no-progress's log lines (a
    return bar                                                              # disabled bar keeps no desc)


def _report(bar, steps: int, **fields: str) -> None:
    """After an evaluation: the bar's postfix, or with the bar off (--no-progress, a background log) one line
    with the rate and ETA of this process."""
    bar.set_postfix(**fields)
    if not bar.disable:
        return
    t0, s0, name = bar.started
    rate = (steps - s0) / max(time.perf_counter() - t0, 1e-9)
    eta = f", ETA {human_duration((bar.total - steps) / rate / 3600)}" if rate > 0 and steps < bar.total else ""
    shown = ", ".join(f"{k} {v}" for k, v in fields.items())
    print(f"{name}: {steps:,}/{bar.total:,} steps, {shown}, {rate:.0f} steps/s{eta}", file=sys.stderr, flush=True)


def load_training_state(path: Path, keys: tuple[str, ...]) -> dict:
    """An expert training's checkpoint, loaded with weights_only (a pickle payload is refused by torch, never run)
    and holding `keys`; anything else is one line naming the file (torch's own refusal runs to 24 lines)."""
    try:
        state = torch.load(path, weights_only=True)
    except Exception as exc:  # UnpicklingError for a payload, RuntimeError for a torn zip, ...
        first = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
        raise UserError(f"{path}: unreadable expert-training checkpoint ({type(exc).__name__}: {first[:100]}); "
                        "irlbench loads weights only; remove it to train from scratch") from None
    missing = [k for k in keys if not isinstance(state, dict) or k not in state]
    if missing:
        raise UserError(f"{path}: not an irlbench expert-training checkpoint (missing {', '.join(missing)}); remove "
                        "it to train from scratch")
    return state


def expert_sac_config(task: TaskSpec) -> SACConfig:
    """The SAC settings of the task's expert training: the task's sac block, then its expert.sac."""
    return build_dataclass(SACConfig, deep_merge(task.sac, task.expert.sac), where=f"task[{task.name}].expert.sac")


def _finish_demos(demos: ExpertDemos, task: TaskSpec, seed: int, n_demos: int, deterministic: bool,
                  training: dict, policy=None) -> None:
    env = make_env(task)
    rand = random_policy_return(env, n_episodes=10, seed=seed)
    returns = demos.episode_returns()
    if "warm_started" in training:  # a training summary written before warm starts were a list
        training = {**training, "warm_starts": [training["warm_started"]]}
    if demos.qpos is not None and task.expert.demo_storage == "arrays":  # float32 halves the states' bytes; a reset
        # to them is then within ~1e-6 (replay storage rebuilds them exactly)
        demos.qpos, demos.qvel = (np.asarray(a, task.expert.state_dtype) for a in (demos.qpos, demos.qvel))
    demos.meta = {
        "task": task.name, "env_id": task.env_id, "horizon": task.horizon, "seed": seed, "n_episodes": n_demos,
        "deterministic": deterministic, "expert_return_mean": float(returns.mean()),
        "expert_return_std": float(returns.std()), "random_return_mean": rand.return_mean,
        "random_return_std": rand.return_std, "versions": package_versions(),
        "expert_training": {k: training[k] for k in ("algo", "steps", "seed", "best_return", "wall_s", "target_return",
                                                      "sac", "warm_starts", "selection", "precision_changes")
                              if k in training},
        "has_mujoco_state": demos.qpos is not None and is_mujoco(env), "has_sim_state": demos.qpos is not None,
        **({"state_dtype": str(demos.qpos.dtype)} if demos.qpos is not None else {}),
        "source": "irlbench expert",
        # `actions` are the executed ones (mean actions when deterministic, else sampled); the policy's mean,
        # a sample and its raw mean at the same states are stored beside them (run.demo_actions picks one)
        "executed_actions": "mean" if deterministic else "sampled",
        "storage": task.expert.demo_storage,  # "replay": the file holds no observations or states (data.py)
    }
    if demos.raw_means is not None and policy is not None:
        demos.meta["raw_means"] = raw_mean_space(policy)
    demos.validate("new demos")


def _save_demos(demos: ExpertDemos, path: Path) -> None:
    """Write a rollout's demos; replay-stored ones are read back at once, so a file this machine cannot rebuild
    to the very episodes rolled out is never left behind."""
    demos.save(path)
    if demos.meta.get("storage") != "replay":
        return
    try:
        back = load_npz(path)
        rebuilt = all(np.array_equal(np.asarray(a), np.asarray(b)) for a, b in (
            (back.observations, demos.observations), (back.qpos, demos.qpos), (back.qvel, demos.qvel)))
    except UserError:
        rebuilt = False
    if not rebuilt:
        path.unlink()
        raise UserError(f"{path}: the replay-stored demos do not rebuild to the rolled-out episodes on this machine "
                        "(is the environment deterministic?); set the task's expert.demo_storage to arrays")
