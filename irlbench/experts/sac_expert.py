"""Experts trained with irlbench's SAC backend: resumable, a best checkpoint kept only once confirming
episodes hold it, warm starts."""

from __future__ import annotations

import copy
import json
import sys
import time
from pathlib import Path

import numpy as np
import torch

from irlbench.common.config import to_plain
from irlbench.common.errors import UserError, one_line
from irlbench.common.files import atomic_write
from irlbench.data.evaluate import EVAL_SEED_BASE, evaluate, lockstep_envs
from irlbench.data.policy_file import POLICY_FILE, save_policy
from irlbench.envs import TaskSpec, make_env
from irlbench.experts.training import _progress, _report, expert_sac_config, load_training_state, work_dir_for
from irlbench.sac.agent import SAC, EnvStepper, SACConfig, agent_for_env

WARM_START_FILE = "sac_warm_start.pt"  # an unfinished SAC expert's weights, no replay buffer (~3 MB; committable)


# A warm start larger than this leaves out the actor's and critics' Adam moments (half its size: Humanoid-v4's
# 376-dim inputs make the whole one 8.1 MB, 4.1 MB without them), so that every task's stays committable.
WARM_START_BUDGET_BYTES = 6_000_000


DROPPABLE_OPTIMISERS = ("actor_opt", "critic_opt")


def _sac_resume_state(agent: SAC, stepper: EnvStepper, history: list, best: float, wall: float, cfg: SACConfig,
                      warm_starts: list, confirm: int, precision_changes: list) -> dict:
    return {"agent": agent.state_dict_full(), "stepper": stepper.state_dict(), "torch_rng": torch.get_rng_state(),
            "history": json.dumps(history), "best_return": best, "wall_s": wall, "sac_config": json.dumps(to_plain(cfg)),
            "warm_starts": json.dumps(warm_starts), "confirm_episodes": confirm,
            "precision_changes": json.dumps(precision_changes)}


def _stored_warm_starts(state: dict) -> list:
    """Every warm start a training went through, oldest first. Checkpoints and warm starts written before the
    list held one `warm_started` record (or none), and warm-start files none of the training's earlier ones."""
    if "warm_starts" in state:
        return json.loads(state["warm_starts"])
    single = json.loads(state.get("warm_started", "null"))
    return [single] if single else []


def _warm_start_state(full: dict, best_folder: Path) -> dict:
    """The checkpoint without the replay buffer and env state, plus the best policy so far: what a fresh
    machine resumes from."""
    agent = {k: v for k, v in full["agent"].items() if k != "buffer"}
    best = torch.load(best_folder / POLICY_FILE, weights_only=True) if (best_folder / POLICY_FILE).exists() else {}
    state = {"agent": agent, "total_steps": full["stepper"]["total_steps"], "best_actor": best,
             **{k: full[k] for k in ("history", "best_return", "wall_s", "sac_config", "seed", "confirm_episodes",
                                     "precision_changes", "warm_starts") if k in full}}
    if _tensor_bytes(state) > WARM_START_BUDGET_BYTES:
        state["agent"] = {k: v for k, v in agent.items() if k not in DROPPABLE_OPTIMISERS}
        state["optimisers_left_out"] = list(DROPPABLE_OPTIMISERS)
    return state


def _tensor_bytes(obj: object) -> int:
    """Bytes of the tensors in a nested state dict (what its file's size is, give or take a few kB)."""
    if isinstance(obj, torch.Tensor):
        return obj.numel() * obj.element_size()
    if isinstance(obj, dict):
        return sum(_tensor_bytes(v) for v in obj.values())
    if isinstance(obj, list | tuple):
        return sum(_tensor_bytes(v) for v in obj)
    return 0


def warm_start_seed(path: Path) -> int:
    """The training seed a warm start continues (files written before seeds were recorded: seed 0, the only
    seed exported then)."""
    return int(torch.load(path, weights_only=True).get("seed", 0))


def export_warm_start(task: TaskSpec, seed: int = 0, work_root: Path | None = None) -> Path:
    """An unfinished SAC expert training's warm start, written into the task's expert folder (to commit, so a
    fresh machine goes on from it); `irlbench expert --export-warm-start`."""
    work = work_dir_for(task, seed, work_root)
    if not (work / "checkpoint.pt").exists():
        raise UserError(f"no SAC expert checkpoint in {work} to export (train with `irlbench expert --env {task.name} "
                        "--algo sac` first)")
    full = torch.load(work / "checkpoint.pt", weights_only=True)
    if "sac_config" not in full:  # checkpoints of earlier versions: the settings are the task's
        full["sac_config"] = json.dumps(to_plain(expert_sac_config(task)))
    small = {**_warm_start_state(full, work / "best"), "seed": seed}
    path = task.expert_dir / WARM_START_FILE
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(path, lambda f: torch.save(small, f), binary=True)
    return path


# Settings of how the update is computed, not of what it computes: a training may go on under another one
# (bf16 is emulated, ~6x slower than fp32 per SAC update, on a CPU without bf16 instructions); it is recorded.
COMPUTE_SETTINGS = ("precision",)


def _check_same_settings(path: Path, state: dict, cfg: SACConfig) -> dict | None:
    """A checkpoint goes on only under the SAC settings it was trained with (checkpoints of earlier versions
    name none: they are the task's; a setting added since counts as the one it had, its default). A change of a
    compute setting alone is allowed and returned ({"precision": new, "was": old}) for the history."""
    if "sac_config" not in state:
        return None
    stored, current = json.loads(state["sac_config"]), json.loads(json.dumps(to_plain(cfg)))
    defaults = json.loads(json.dumps(to_plain(SACConfig())))
    changed = sorted(k for k in {*stored, *current} if stored.get(k, defaults.get(k)) != current.get(k))
    compute = [k for k in changed if k in COMPUTE_SETTINGS]
    changed = [k for k in changed if k not in COMPUTE_SETTINGS]
    if changed:
        raise UserError(f"{path}: trained with other SAC settings ({', '.join(f'{k}={stored.get(k)!r}' for k in changed)}) "
                        f"than this request's ({', '.join(f'{k}={current.get(k)!r}' for k in changed)}); use another "
                        "--work folder (or --seed) for the new settings, or remove it to train from scratch")
    if not compute:
        return None
    print(f"{path}: goes on with {', '.join(f'{k}={current.get(k)!r}' for k in compute)} (trained so far with "
          f"{', '.join(f'{k}={stored.get(k, defaults.get(k))!r}' for k in compute)}); recorded in its history",
          file=sys.stderr)
    return {**{k: current.get(k) for k in compute}, "was": {k: stored.get(k, defaults.get(k)) for k in compute}}


def _load_warm_start(path: Path, agent: SAC, stepper: EnvStepper, cfg: SACConfig,
                     work: Path) -> tuple[list, float, float, list, int | None, list]:
    """Weights, optimisers and temperature from a committed warm start; the replay buffer starts empty and
    is refilled by the loaded policy for learning_starts steps (no updates) before training goes on."""
    state = torch.load(path, weights_only=True)
    changes = _precision_changes(state, _check_same_settings(path, state, cfg), int(state["total_steps"]))
    fresh = agent.state_dict_full()  # the buffer (empty) and, where the file leaves them out, new optimisers
    left_out = [k for k in DROPPABLE_OPTIMISERS if k not in state["agent"]]
    agent.load_state_dict_full({**state["agent"], "buffer": fresh["buffer"], **{k: fresh[k] for k in left_out}})
    stepper.total_steps = int(state["total_steps"])
    if state["best_actor"]:
        best = copy.deepcopy(agent.actor)
        best.load_state_dict(state["best_actor"])
        save_policy(best, work / "best")
    warm = {"from_steps": stepper.total_steps, "file": str(path.name),
            "note": "resumed without the replay buffer (refilled by the loaded policy for learning_starts steps)"
                    + (f" and with new Adam moments for {', '.join(left_out)} (the file left them out: size)"
                       if left_out else "")}
    stepper.step(cfg.learning_starts, update=lambda: {})
    return (json.loads(state["history"]), float(state["best_return"]), float(state["wall_s"]),
            _stored_warm_starts(state) + [warm],
            state.get("confirm_episodes"), changes)


def _precision_changes(state: dict, change: dict | None, at_steps: int) -> list:
    """The stored list of compute-setting changes, plus this resume's (at the env step it resumes from)."""
    changes = json.loads(state.get("precision_changes", "[]"))
    return changes + ([{"env_steps": at_steps, **change}] if change else [])


CONFIRM_SEED_BASE = EVAL_SEED_BASE + 10_000  # confirmation episodes start from states no screening episode uses


def _resumed_confirm(path: Path, stored: int | None, requested: int) -> int:
    """A training keeps the best-selection rule it started with, so its best is chosen one way throughout
    (trainings from before the rule existed had no confirmation)."""
    kept = int(stored or 0)
    if kept != requested:
        print(f"{path}: goes on with confirm_episodes={kept}, the rule it was started with (the task spec now asks "
              f"{requested}; use another --work folder to train under the new rule)", file=sys.stderr)
    return kept


def _train_sac(task: TaskSpec, seed: int, work: Path, progress: bool) -> dict:
    spec = task.expert
    cfg = expert_sac_config(task)
    env, eval_env = make_env(task), make_env(task)
    agent = agent_for_env(env, cfg, seed)  # the discrete SAC on a Discrete task
    stepper = EnvStepper(env, agent, seed)
    ckpt_path, warm_path = work / "checkpoint.pt", task.expert_dir / WARM_START_FILE
    history, best, wall, warm, confirm, changes = [], {"return": -np.inf}, 0.0, [], spec.confirm_episodes, []
    if ckpt_path.exists():
        state = load_training_state(ckpt_path, ("agent", "stepper", "torch_rng", "history", "best_return", "wall_s"))
        try:
            changes = _precision_changes(state, _check_same_settings(ckpt_path, state, cfg),
                                         int(state["stepper"]["total_steps"]))
            agent.load_state_dict_full(state["agent"])
            stepper.load_state_dict(state["stepper"])
            torch.set_rng_state(state["torch_rng"])
            history, best = json.loads(state["history"]), {"return": float(state["best_return"])}
            wall = float(state["wall_s"])
        except UserError:
            raise
        except (KeyError, TypeError, ValueError, RuntimeError) as exc:
            raise UserError(f"{ckpt_path}: damaged expert-training checkpoint ({one_line(exc)[:100]}); remove it to "
                            "train from scratch") from None
        warm = _stored_warm_starts(state)
        confirm = _resumed_confirm(ckpt_path, state.get("confirm_episodes"), confirm)
    elif warm_path.exists() and warm_start_seed(warm_path) == seed:  # another seed's weights are no start for this one
        history, best_return, wall, warm, stored, changes = _load_warm_start(warm_path, agent, stepper, cfg, work)
        best, confirm = {"return": best_return}, _resumed_confirm(warm_path, stored, confirm)
    confirm_envs = lockstep_envs(eval_env, lambda: make_env(task), confirm, batch_act=True) if confirm else None
    start = time.perf_counter() - wall
    bar = _progress(task, spec.steps, stepper.total_steps, progress)
    while stepper.total_steps < spec.steps:
        n = min(spec.eval_every - stepper.total_steps % spec.eval_every, spec.steps - stepper.total_steps)
        stepper.step(n, on_step=bar.update if progress else None)
        result = evaluate(lambda o, d: agent.act(o, d), eval_env, spec.eval_episodes)
        entry = {"env_steps": stepper.total_steps, "return_mean": result.return_mean, "return_std": result.return_std}
        candidate = result.return_mean
        if candidate > best["return"] and confirm:
            check = evaluate(lambda o, d: agent.act(o, d), eval_env, confirm, seed_base=CONFIRM_SEED_BASE,
                             envs=confirm_envs)
            candidate = check.return_mean
            entry.update(confirm_return_mean=check.return_mean, confirm_min_length=int(check.lengths.min()))
        if candidate > best["return"]:
            best = {"return": candidate}
            save_policy(agent.actor, work / "best")
        history.append({**entry, "wall_s": time.perf_counter() - start})
        recent = np.mean(stepper.recent_returns) if stepper.recent_returns else float("nan")
        _report(bar, stepper.total_steps, recent=f"{recent:.0f}", eval=f"{result.return_mean:.0f}",
                **({"confirmed": f"{entry['confirm_return_mean']:.0f}"} if "confirm_return_mean" in entry else {}),
                best=f"{best['return']:.0f}")
        state = _sac_resume_state(agent, stepper, history, best["return"], time.perf_counter() - start, cfg, warm,
                                  confirm, changes)
        atomic_write(ckpt_path, lambda f: torch.save(state, f), binary=True)  # noqa: B023 (written at once)
        small = {**_warm_start_state(state, work / "best"), "seed": seed}
        atomic_write(work / WARM_START_FILE, lambda f: torch.save(small, f), binary=True)  # noqa: B023
    bar.close()
    return {"history": history, "best_return": best["return"], "wall_s": time.perf_counter() - start,
            "sac": to_plain(cfg), "selection": {"eval_episodes": spec.eval_episodes, "confirm_episodes": confirm},
            **({"warm_starts": warm} if warm else {}), **({"precision_changes": changes} if changes else {})}


