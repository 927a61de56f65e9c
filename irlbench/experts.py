"""The expert pipeline: train an expert on the true reward, roll out demos, cache them.

`ensure_expert(task)` is what `irlbench expert` runs:
1. train (resumable): irlbench's SAC backend or stable-baselines3 PPO, as the task spec says,
   evaluating periodically on the true reward and keeping the best checkpoint (right for an
   expert; never done for the methods being benchmarked);
2. export the best policy as plain weights (`policy.pt`, loaded with weights_only=True) plus
   its architecture (`policy.json`), so DAgger can query it and anyone can reload it;
3. roll out N demonstrations with MuJoCo states (qpos, qvel) and save them with metadata.
A second call with the same settings returns the cached demos at once.
"""

from __future__ import annotations

import copy
import dataclasses
import json
import os
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import torch
from tqdm.auto import tqdm

from irlbench.config import build_dataclass, deep_merge, to_plain
from irlbench.data import DEMOS_FILE, ExpertDemos, load_npz
from irlbench.envs import TaskSpec, is_mujoco, make_env, sim_state
from irlbench.errors import UserError, one_line
from irlbench.evaluate import EVAL_SEED_BASE, evaluate, lockstep_envs, random_policy_return
from irlbench.networks import GaussianPolicy
from irlbench.policy_file import (POLICY_FILE, load_policy, maze_walker_policy, policy_act_fn, policy_step_fn,
                                  raw_mean_space, save_policy)
from irlbench.runs import REPO_ROOT, atomic_write, cache_dir, locked, package_versions, write_json
from irlbench.sac import SAC, EnvStepper, SACConfig

TRAINING_FILE = "training.json"


EXPERT_WORK_ENV = "IRLBENCH_EXPERT_WORK"


def with_expert_recipe(task: TaskSpec, algo: str | None = None, steps: int | None = None,
                       sac: dict | None = None, confirm_episodes: int | None = None) -> TaskSpec:
    """The task with its expert trained by `algo` for `steps` env steps, with `sac` over its expert.sac settings
    and its best confirmed on `confirm_episodes`, where given (`irlbench expert --algo --steps --sac
    --confirm-episodes`), validated as the task spec's expert block is."""
    import dataclasses

    from irlbench.envs import ExpertSpec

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


def expert_sac_config(task: TaskSpec) -> SACConfig:
    """The SAC settings of the task's expert training: the task's sac block, then its expert.sac."""
    return build_dataclass(SACConfig, deep_merge(task.sac, task.expert.sac), where=f"task[{task.name}].expert.sac")


def work_dir_for(task: TaskSpec, seed: int = 0, root: Path | None = None) -> Path:
    """Where expert training keeps its checkpoint and history, one per task, algo and seed: under `root`, else
    $IRLBENCH_EXPERT_WORK, else results/experts (git-ignored). A folder outside the work tree survives a clean
    checkout; a training resumes from whatever checkpoint is there."""
    root = Path(root or os.environ.get(EXPERT_WORK_ENV) or REPO_ROOT / "results" / "experts")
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
    eta = f", ETA {(bar.total - steps) / rate / 3600:.1f} h" if rate > 0 and steps < bar.total else ""
    shown = ", ".join(f"{k} {v}" for k, v in fields.items())
    print(f"{name}: {steps:,}/{bar.total:,} steps, {shown}, {rate:.0f} steps/s{eta}", file=sys.stderr, flush=True)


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
    agent = SAC(env.observation_space.shape[0], env.action_space.shape[0], env.action_space.low,
                env.action_space.high, cfg, seed=seed)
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


def _ppo_policy_export(model, vec_normalize, task_env) -> GaussianPolicy:
    """SB3 ActorCriticPolicy (+ VecNormalize obs stats) -> irlbench GaussianPolicy (unsquashed)."""
    p = model.policy
    linears = [m for m in p.mlp_extractor.policy_net if isinstance(m, torch.nn.Linear)]
    act_name = {torch.nn.ReLU: "relu", torch.nn.Tanh: "tanh"}[p.activation_fn]
    policy = GaussianPolicy(task_env.observation_space.shape[0], task_env.action_space.shape[0],
                            tuple(l.out_features for l in linears), act_name, squash=False, state_dependent_std=False,
                            action_low=task_env.action_space.low, action_high=task_env.action_space.high)
    trunk_linears = [m for m in policy.trunk if isinstance(m, torch.nn.Linear)]
    with torch.no_grad():
        for dst, src in zip(trunk_linears, linears):
            dst.weight.copy_(src.weight)
            dst.bias.copy_(src.bias)
        policy.mean_head.weight.copy_(p.action_net.weight)
        policy.mean_head.bias.copy_(p.action_net.bias)
        policy.log_std.copy_(p.log_std)
        if vec_normalize is not None:
            rms = vec_normalize.obs_rms
            policy.obs_mean.copy_(torch.as_tensor(rms.mean, dtype=torch.float32))
            policy.obs_std.copy_(torch.as_tensor(np.sqrt(rms.var + vec_normalize.epsilon), dtype=torch.float32))
            policy.obs_clip.fill_(float(vec_normalize.clip_obs))
    return policy.eval()


PPO_STATE_FILE, LEGACY_PPO_FILES = "ppo_state.pt", ("ppo_checkpoint.zip", "ppo_vecnormalize.pkl")


def _vecnormalize_state(venv) -> dict:
    """VecNormalize's running statistics as tensors (its own save is a pickle, which can run code when loaded)."""
    t = lambda x: torch.as_tensor(np.asarray(x, dtype=np.float64))
    return {"obs_mean": t(venv.obs_rms.mean), "obs_var": t(venv.obs_rms.var), "obs_count": float(venv.obs_rms.count),
            "ret_mean": t(venv.ret_rms.mean), "ret_var": t(venv.ret_rms.var), "ret_count": float(venv.ret_rms.count),
            "returns": t(venv.returns)}


def _load_vecnormalize_state(venv, state: dict) -> None:
    venv.obs_rms.mean, venv.obs_rms.var = state["obs_mean"].numpy(), state["obs_var"].numpy()
    venv.obs_rms.count = state["obs_count"]
    venv.ret_rms.mean, venv.ret_rms.var = state["ret_mean"].numpy(), state["ret_var"].numpy()
    venv.ret_rms.count = state["ret_count"]
    venv.returns = state["returns"].numpy()


def _ppo_state(model, venv) -> dict:
    """Everything a PPO training resumes from, as plain tensors and numbers (loaded with weights_only=True)."""
    return {"policy": model.policy.state_dict(), "optimizer": model.policy.optimizer.state_dict(),
            "num_timesteps": int(model.num_timesteps), "n_updates": int(model._n_updates),
            "vecnormalize": _vecnormalize_state(venv) if hasattr(venv, "obs_rms") else None}


def _read_ppo_state(folder: Path) -> dict:
    """A PPO state irlbench wrote; SB3 zips and VecNormalize pickles of earlier versions are refused by name."""
    path = folder / PPO_STATE_FILE
    legacy = [folder / name for name in LEGACY_PPO_FILES if (folder / name).exists()]
    if not path.exists() and legacy:
        raise UserError(f"{legacy[0]}: an SB3 zip / pickle checkpoint, which can run code when loaded, so irlbench "
                        f"does not load it; remove {', '.join(p.name for p in legacy)} to train from scratch")
    try:
        state = torch.load(path, weights_only=True)
        if not isinstance(state, dict) or not {"policy", "optimizer", "num_timesteps"} <= state.keys():
            raise ValueError("not an irlbench PPO state")
        return state
    except Exception as exc:
        raise UserError(f"{path}: unreadable PPO state ({one_line(exc)[:120]}); remove it to train from scratch") from None


def _train_ppo(task: TaskSpec, seed: int, work: Path, progress: bool) -> dict:
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    spec = task.expert
    hp = dict(spec.ppo)
    normalize_obs = bool(hp.pop("normalize_obs", False))
    activation = {"relu": torch.nn.ReLU, "tanh": torch.nn.Tanh}[hp.pop("activation", "tanh")]
    net_arch = list(hp.pop("net_arch", [64, 64]))
    log_std_init = float(hp.pop("log_std_init", 0.0))
    venv: Any = DummyVecEnv([lambda: make_env(task)])  # VecNormalize-wrapped below with normalize_obs
    venv.seed(seed)
    ckpt, meta_path = work / PPO_STATE_FILE, work / "ppo_progress.json"
    own = ckpt.exists() or any((work / name).exists() for name in LEGACY_PPO_FILES)
    start_from = work if own else _warm_start_dir(task, seed)
    if normalize_obs:
        venv = VecNormalize(venv, norm_obs=True, norm_reward=True, gamma=hp.get("gamma", 0.99))
    model = PPO("MlpPolicy", venv, seed=seed, device="cpu", verbose=0,
                policy_kwargs=dict(activation_fn=activation, net_arch=dict(pi=net_arch, vf=net_arch),
                                   log_std_init=log_std_init, ortho_init=False), **hp)
    saved: dict[str, Any] = {"history": [], "best_return": -np.inf, "wall_s": 0.0}
    if start_from is not None:
        # Our own state (an earlier, interrupted call, or the warm-start task's): plain tensors, never a pickle
        state = _read_ppo_state(start_from)
        try:
            model.policy.load_state_dict(state["policy"])
            model.policy.optimizer.load_state_dict(state["optimizer"])
            if normalize_obs and state.get("vecnormalize") is not None:
                _load_vecnormalize_state(venv, state["vecnormalize"])
        except (RuntimeError, KeyError, ValueError) as exc:
            raise UserError(f"{start_from / PPO_STATE_FILE}: does not fit this task's PPO ({one_line(exc)[:120]})") from None
        if start_from == work:
            model.num_timesteps, model._n_updates = state["num_timesteps"], state.get("n_updates", 0)
            saved = json.loads(meta_path.read_text())
        else:
            saved = {**saved, "warm_start": spec.warm_start}
    eval_env = make_env(task)
    start = time.perf_counter() - saved["wall_s"]
    bar = _progress(task, spec.steps, model.num_timesteps, progress)

    class Periodic(BaseCallback):
        def _on_step(self) -> bool:
            bar.update(1)
            if self.num_timesteps % spec.eval_every == 0 or self.num_timesteps >= spec.steps:
                policy = _ppo_policy_export(model, venv if normalize_obs else None, eval_env)
                result = evaluate(policy_act_fn(policy), eval_env, spec.eval_episodes)
                saved["history"].append({"env_steps": self.num_timesteps, "return_mean": result.return_mean,
                                         "return_std": result.return_std, "wall_s": time.perf_counter() - start})
                if result.return_mean > saved["best_return"]:
                    saved["best_return"] = result.return_mean
                    save_policy(policy, work / "best")
                _report(bar, self.num_timesteps, eval=f"{result.return_mean:.0f}", best=f"{saved['best_return']:.0f}")
                saved["wall_s"] = time.perf_counter() - start
                state = _ppo_state(model, venv)
                atomic_write(ckpt, lambda f: torch.save(state, f), binary=True)
                write_json(meta_path, saved)
            return self.num_timesteps < spec.steps

    remaining = spec.steps - model.num_timesteps
    if remaining > 0:
        model.learn(total_timesteps=remaining, callback=Periodic(), reset_num_timesteps=False, progress_bar=False)
    bar.close()
    return {"history": saved["history"], "best_return": saved["best_return"], "wall_s": time.perf_counter() - start}


def _warm_start_dir(task: TaskSpec, seed: int) -> Path | None:
    """The PPO work folder of the task this expert's training starts from (expert.warm_start), if any."""
    from irlbench.envs import get_task

    if task.expert.warm_start is None:
        return None
    source = get_task(task.expert.warm_start)
    # the source's PPO training, whatever expert the source task keeps now (Ant-v4's is SAC-trained)
    folder = work_dir_for(dataclasses.replace(source, expert=dataclasses.replace(source.expert, algo="ppo")), seed)
    if not ((folder / PPO_STATE_FILE).exists() or any((folder / name).exists() for name in LEGACY_PPO_FILES)):
        recipe = "" if source.expert.algo == "ppo" else " --algo ppo"
        raise UserError(f"{task.name}'s expert starts from {source.name}'s PPO checkpoint, which is not in {folder}; "
                        f"train it first: `irlbench expert --env {source.name}{recipe} --out <scratch folder>` (with "
                        "the default --out its committed demos come from the cache and nothing trains)")
    return folder


def train_expert(task: TaskSpec, seed: int = 0, progress: bool = True, work: Path | None = None) -> GaussianPolicy:
    """Train (or resume training) the task's expert; returns the best policy found."""
    work = work or work_dir_for(task, seed)
    torch.set_num_threads(1)
    done_path = work / TRAINING_FILE
    # two trainings writing one checkpoint would each overwrite the other's: the second is refused at once
    with locked(work, what="expert training folder"):
        if done_path.exists() and _extends(json.loads(done_path.read_text()), task):
            done_path.unlink()  # a longer budget than the finished training's: go on from its checkpoint
        if not done_path.exists():
            trainer = _train_sac if task.expert.algo == "sac" else _train_ppo
            summary = trainer(task, seed, work, progress)
            write_json(done_path, {"algo": task.expert.algo, "steps": task.expert.steps, "seed": seed,
                                   "target_return": task.expert.target_return, **summary})
        return load_policy(work / "best")


def _extends(done: dict, task: TaskSpec) -> bool:
    """Whether this request asks a finished SAC training in the same folder for more steps (it resumes from the
    checkpoint beside it; a PPO training's budget also sets its schedules, so it is never extended)."""
    return done.get("algo") == task.expert.algo == "sac" and int(done.get("steps", 0)) < task.expert.steps


# -- demonstrations --------------------------------------------------------------------------
def rollout_demos(act, task: TaskSpec, n: int, seed: int, deterministic: bool) -> ExpertDemos:
    """n episodes of act(obs, deterministic), with MuJoCo states where the env has them. `act` returns the
    executed action, or (action, record) with the policy's mean, sampled and raw-mean actions at that state
    (policy_step_fn), which the demos then hold too."""
    env = make_env(task)
    env.reset(seed=0)  # some envs (Pendulum) have no state before their first reset
    has_state = sim_state(env) is not None
    obs_l, act_l, rew_l, term_l, trunc_l, lengths, qpos_l, qvel_l = [], [], [], [], [], [], [], []
    records: dict[str, list] = {}
    for i in range(n):
        obs, _ = env.reset(seed=seed * 100_000 + i)
        states, qp, qv = [obs], [], []
        if has_state:
            q, v = sim_state(env)
            qp.append(q)
            qv.append(v)
        done, steps = False, 0
        while not done:
            a = act(obs, deterministic)
            if isinstance(a, tuple):
                a, record = a
                for key, value in record.items():
                    records.setdefault(key, []).append(value)
            obs, r, terminated, truncated, _ = env.step(a)
            states.append(obs)
            act_l.append(a)
            rew_l.append(r)
            term_l.append(terminated)
            trunc_l.append(truncated)
            if has_state:
                q, v = sim_state(env)
                qp.append(q)
                qv.append(v)
            steps += 1
            done = terminated or truncated
        obs_l.extend(states)
        qpos_l.extend(qp)
        qvel_l.extend(qv)
        lengths.append(steps)
    return ExpertDemos(np.asarray(obs_l, np.float32), np.asarray(act_l, np.float32), np.asarray(rew_l, np.float32),
                       np.asarray(term_l, bool), np.asarray(trunc_l, bool), np.asarray(lengths, np.int64),
                       np.asarray(qpos_l) if has_state else None, np.asarray(qvel_l) if has_state else None,
                       mean_actions=_record(records, "mean_actions"), sampled_actions=_record(records, "sampled_actions"),
                       raw_means=_record(records, "raw_means"))


def replay_demos(demos: ExpertDemos, last_observations: np.ndarray, source: str, cache_key: str | None = None) -> None:
    """Rebuild the observations and (float64) states of replay-stored demos in place: the rollout again (the same
    seeded resets) with the stored executed actions played back. MuJoCo is deterministic, so the replay must give
    every stored reward, flag and episode's last observation bit for bit; anything else (another engine build, an
    edited file) is refused, not repaired. A verified replay is kept in the cache under `cache_key` (the file's
    hash), so later loads of the same file skip it."""
    from irlbench.envs import get_task

    cached = _cached_replay(cache_key, demos, last_observations)
    if cached is not None:
        demos.observations, demos.qpos, demos.qvel = cached
        return
    m = demos.meta
    if demos.actions is None or m.get("task") is None or m.get("seed") is None:
        raise UserError(f"{source}: replay storage needs the executed actions and the rollout's task and seed")
    task = get_task(m["task"])
    if m.get("env_id") not in (None, task.env_id):
        raise UserError(f"{source}: recorded on {m['env_id']}, but task {task.name} now runs {task.env_id}: "
                        "the replay would be another environment's")
    _check_replay_actions(demos, task, source)
    played = iter(demos.actions)
    total = len(demos.actions)

    def play(obs, deterministic):
        action = next(played, None)
        if action is None:
            raise UserError(f"{source}: the replay ran past the {total} stored actions: {_diverged(m)}")
        return action

    start = time.perf_counter()
    again = rollout_demos(play, task, demos.n_episodes, int(m["seed"]), bool(m.get("deterministic", True)))
    ends = np.cumsum(again.episode_lengths + 1) - 1
    same = (np.array_equal(again.episode_lengths, demos.episode_lengths) and np.array_equal(again.rewards, demos.rewards)
            and np.array_equal(again.terminations, demos.terminations)
            and np.array_equal(again.truncations, demos.truncations)
            and np.array_equal(again.observations[ends], last_observations))
    if not same:
        raise UserError(f"{source}: replaying the stored actions does not reproduce the stored episodes: {_diverged(m)}")
    demos.observations, demos.qpos, demos.qvel = again.observations, again.qpos, again.qvel
    print(f"{source}: rebuilt {demos.n_episodes} episodes ({demos.n_transitions} steps) of {task.name} by replay in "
          f"{time.perf_counter() - start:.1f} s", file=sys.stderr)
    if cache_key is not None:
        arrays: dict[str, np.ndarray] = {k: v for k, v in (("observations", again.observations), ("qpos", again.qpos),
                                                           ("qvel", again.qvel)) if v is not None}
        try:
            atomic_write(_replay_cache_path(cache_key), lambda f: np.savez(f, **arrays), binary=True)  # type: ignore[arg-type]
        except UserError as exc:  # the cache only saves time: a load without it replays again
            print(f"{source}: replay not cached ({exc})", file=sys.stderr)


def _check_replay_actions(demos: ExpertDemos, task: TaskSpec, source: str) -> None:
    """The stored actions fit the task's action space and the episodes' lengths, so that a bad file is named
    here and not by the simulator halfway through the replay."""
    from irlbench.envs import make_env

    env = make_env(task)
    act_dim = env.action_space.shape[0]
    env.close()
    actions, expected = np.asarray(demos.actions), int(np.sum(demos.episode_lengths))
    if actions.ndim != 2 or actions.shape[1] != act_dim or len(actions) != expected:
        raise UserError(f"{source}: replay storage holds actions of shape {actions.shape}, but {task.name}'s episodes "
                        f"({demos.n_episodes}, {expected} steps) need ({expected}, {act_dim})")


def _replay_cache_path(cache_key: str) -> Path:
    import mujoco

    return cache_dir("replayed-demos", f"{cache_key}-mujoco{mujoco.__version__}.npz")


def _cached_replay(cache_key: str | None, demos: ExpertDemos, last_observations: np.ndarray):
    """(observations, qpos, qvel) of an earlier verified replay of this file, or None (none kept, or unreadable or
    not this file's: then the replay runs again and replaces it)."""
    if cache_key is None or not _replay_cache_path(cache_key).exists():
        return None
    try:
        with np.load(_replay_cache_path(cache_key), allow_pickle=False) as z:
            obs = z["observations"]
            qpos, qvel = (z[k] if k in z.files else None for k in ("qpos", "qvel"))
    except Exception:
        return None
    rows = demos.n_transitions + demos.n_episodes
    ends = np.cumsum(demos.episode_lengths + 1) - 1
    if not (all(a is None or a.shape[0] == rows for a in (obs, qpos, qvel)) and obs.shape[0] == rows
            and np.array_equal(obs[ends], last_observations)):
        return None
    return obs, qpos, qvel


def _diverged(meta: dict) -> str:
    """Why a replay may differ, for its error."""
    import mujoco

    recorded = meta.get("versions", {}).get("mujoco")
    return (f"recorded with mujoco {recorded}, running {mujoco.__version__}; re-roll the demos on this machine with "
            f"`irlbench expert --env {meta.get('task')} --rollout-only --force`")


def _record(records: dict[str, list], key: str) -> np.ndarray | None:
    """One action record of a rollout as an array (None where the policy gave none)."""
    return np.asarray(records[key], np.float32) if key in records else None


def ensure_expert(task: TaskSpec, seed: int = 0, n_demos: int | None = None, deterministic: bool | None = None,
                  out: Path | None = None, progress: bool = True, rollout_only: bool = False,
                  work_root: Path | None = None, force: bool = False, match_recipe: bool = False) -> ExpertDemos:
    """Cached demos if they match the request, else train/resume the expert and roll out.
    `rollout_only`: no training and no cache: roll the demos out again from the kept expert policy.
    `match_recipe`: cached demos count only if their expert was trained by the task's expert algo for its
    steps (`irlbench expert --algo/--steps` asked for a recipe; a run takes whatever expert is kept)."""
    out = Path(out) if out else task.expert_dir
    n_demos = n_demos or task.expert.n_demos
    deterministic = task.expert.deterministic_demos if deterministic is None else deterministic
    demos_path = out / DEMOS_FILE
    if rollout_only:
        _refuse_overwrite(task, out, force)
        if task.expert.algo == "exact":
            return _exact_expert(task, seed, n_demos, deterministic, out)
        if task.expert.algo == "tracks":
            return _tracks_expert(task, seed, n_demos, out)
        policy = load_policy(out)
        demos = rollout_demos(policy_step_fn(policy, seed), task, n_demos, seed, deterministic)
        _finish_demos(demos, task, seed, n_demos, deterministic, json.loads((out / TRAINING_FILE).read_text()), policy)
        _save_demos(demos, demos_path)
        return demos
    if demos_path.exists():
        demos = load_npz(demos_path)
        m = demos.meta
        trained = m.get("expert_training", {})
        same_recipe = not match_recipe or ((trained.get("algo"), trained.get("steps")) == (task.expert.algo, task.expert.steps)
                                           and _same_sac_recipe(trained, task))
        if m.get("task") == task.name and m.get("n_episodes") == n_demos and m.get("deterministic") == deterministic \
                and m.get("seed") == seed and same_recipe:
            return demos
        _refuse_overwrite(task, out, force)
    if task.expert.algo == "exact":
        return _exact_expert(task, seed, n_demos, deterministic, out)
    if task.expert.algo == "tracks":
        return _tracks_expert(task, seed, n_demos, out)
    if task.expert.algo == "maze_walker":
        policy, training = _maze_walker_expert(task, seed, progress)
    else:
        work = work_dir_for(task, seed, work_root)
        policy = train_expert(task, seed, progress, work)
        training = json.loads((work / TRAINING_FILE).read_text())
    demos = rollout_demos(policy_step_fn(policy, seed), task, n_demos, seed, deterministic)
    _finish_demos(demos, task, seed, n_demos, deterministic, training, policy)
    save_policy(policy, out)
    write_json(out / TRAINING_FILE, training)
    _save_demos(demos, demos_path)
    if out.resolve() == task.expert_dir.resolve():
        (out / WARM_START_FILE).unlink(missing_ok=True)  # the finished expert replaces its warm start
    return demos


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


def _same_sac_recipe(trained: dict, task: TaskSpec) -> bool:
    """Whether a SAC expert's recorded settings and best-selection rule are the task's (other experts, and records
    without settings, pass)."""
    if task.expert.algo != "sac" or "sac" not in trained:
        return True
    confirm = trained.get("selection", {}).get("confirm_episodes", 0)  # experts before the rule: no confirmation
    return (trained["sac"] == json.loads(json.dumps(to_plain(expert_sac_config(task))))
            and confirm == task.expert.confirm_episodes)


def _refuse_overwrite(task: TaskSpec, out: Path, force: bool) -> None:
    """The task's committed expert (envs/experts/<task>) is replaced only when asked (--force)."""
    if force or not (out / DEMOS_FILE).exists() or out.resolve() != task.expert_dir.resolve():
        return
    meta = load_npz(out / DEMOS_FILE).meta
    raise UserError(f"{out} holds {task.name}'s committed expert ({meta.get('n_episodes')} demos, seed {meta.get('seed')}, "
                    f"{meta.get('expert_training', {}).get('algo')}); this request would replace it: pass --force to "
                    "do so, or --out <folder> to write elsewhere")


def _maze_walker_expert(task: TaskSpec, seed: int, progress: bool):
    """AntMaze: the planner steering the walker task's expert (trained first if it has none kept)."""
    from irlbench.envs import get_task

    walker_task = get_task(task.expert.walker)
    if not (walker_task.expert_dir / POLICY_FILE).exists():
        ensure_expert(walker_task, seed=seed, progress=progress)
    walker = load_policy(walker_task.expert_dir)
    walker_training = json.loads((walker_task.expert_dir / TRAINING_FILE).read_text())
    training = {**{k: walker_training.get(k) for k in ("steps", "seed", "best_return", "wall_s")},
                "algo": "maze_walker", "target_return": task.expert.target_return,
                "method": f"shortest paths on the maze grid steering the {walker_task.name} expert "
                          f"({walker_training.get('algo')}; best_return is its return on {walker_task.name})"}
    return maze_walker_policy(task.name, walker), training


def _exact_expert(task: TaskSpec, seed: int, n_demos: int, deterministic: bool, out: Path) -> ExpertDemos:
    """Tabular tasks: the optimal policy for the true reward (shortest paths), solved exactly, or the task's
    Boltzmann-rational demonstrator (expert.temperature: soft-optimal for the true reward)."""
    from irlbench.envs.gridworld import ACTION_VECTORS
    from irlbench.tabular import demonstrator_policy

    grid = make_env(task).unwrapped
    pi = demonstrator_policy(grid.mdp, task.expert.temperature)
    rng = np.random.default_rng(seed)

    def act(obs, det):
        p = pi[grid.decode(obs)]
        return ACTION_VECTORS[int(p.argmax()) if det else int(rng.choice(len(p), p=p))].copy()

    demos = rollout_demos(act, task, n_demos, seed, deterministic)
    temperature = task.expert.temperature
    method = ("hard value iteration on the true reward" if temperature is None else
              f"Boltzmann-rational: the soft-optimal policy of the true reward at temperature {temperature}")
    training = {"algo": "exact", "steps": 0, "seed": seed, "best_return": None, "wall_s": 0.0,
                "target_return": None, "method": method, "temperature": temperature}
    _finish_demos(demos, task, seed, n_demos, deterministic, training)
    out.mkdir(parents=True, exist_ok=True)
    atomic_write(out / "policy_table.npy", lambda f: np.save(f, pi), binary=True)
    write_json(out / TRAINING_FILE, training)
    demos.save(out / DEMOS_FILE)
    return demos


def _tracks_expert(task: TaskSpec, seed: int, n_demos: int, out: Path) -> ExpertDemos:
    """The zone arena: its real animals' episodes are the demos (zone observations, the move taken, reward 0,
    truncated at the horizon); n_demos must be how many the arena cuts from its tracks."""
    from irlbench.envs.gridworld import ACTION_VECTORS

    arena = make_env(task).unwrapped
    if n_demos != len(arena.episodes):
        raise UserError(f"{task.name}: expert.n_demos is {n_demos} but its tracks make {len(arena.episodes)} episodes of "
                        f"{arena.horizon} steps; set n_demos to {len(arena.episodes)}")
    obs: list[np.ndarray] = []
    acts: list[np.ndarray] = []
    lengths: list[int] = []
    for episode, moves in zip(arena.episodes, arena.demo_moves()):
        obs.extend(arena.encode(int(s)) for s in episode)
        acts.extend(ACTION_VECTORS[moves])
        lengths.append(len(moves))
    steps = int(sum(lengths))
    truncations = np.zeros(steps, bool)
    truncations[np.cumsum(lengths) - 1] = True
    demos = ExpertDemos(np.asarray(obs, np.float32), np.asarray(acts, np.float32), np.zeros(steps, np.float32),
                        np.zeros(steps, bool), truncations, np.asarray(lengths, np.int64))
    training = {"algo": "tracks", "steps": 0, "seed": seed, "best_return": None, "wall_s": 0.0, "target_return": None,
                "method": f"real trajectories ({arena.source}), every {arena.frame_step} frames, {arena.size}x{arena.size} zones"}
    _finish_demos(demos, task, seed, n_demos, False, training)
    demos.meta["source"] = arena.source
    demos.validate("new demos")
    out.mkdir(parents=True, exist_ok=True)
    write_json(out / TRAINING_FILE, training)
    demos.save(out / DEMOS_FILE)
    return demos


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
