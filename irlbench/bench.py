"""Measurements of this machine, written where the sweep's cost estimate reads them.

`irlbench bench --speed`: env steps/s of the SAC backend on each task at the task's shared SAC
settings (one update per env step, one torch thread), into tables/measured_speed.yaml.
"""

from __future__ import annotations

import platform
import time

import torch
import yaml

from irlbench.config import build_dataclass
from irlbench.envs import get_task, make_env, task_names
from irlbench.runs import git_commit, package_versions, write_text
from irlbench.sac import SAC, EnvStepper, SACConfig


def sac_steps_per_second(task_name: str, steps: int = 1000, seed: int = 0) -> float:
    task = get_task(task_name)
    cfg = build_dataclass(SACConfig, task.sac, where="sac")
    env = make_env(task)
    agent = SAC(env.observation_space.shape[0], env.action_space.shape[0], env.action_space.low,
                env.action_space.high, cfg, seed=seed)
    stepper = EnvStepper(env, agent, seed)
    stepper.step(max(cfg.learning_starts, cfg.batch_size))  # warm-up: random actions, buffer filled
    start = time.perf_counter()
    stepper.step(steps)
    return steps / (time.perf_counter() - start)


def measure_speed(tasks: list[str] | None = None, steps: int = 1000) -> dict:
    torch.set_num_threads(1)
    speeds = {}
    for name in tasks or task_names():
        speeds[name] = round(sac_steps_per_second(name, steps), 1)
        print(f"{name:<22} {speeds[name]:>7.1f} env steps/s (SAC, 1 update/step, 1 thread)", flush=True)
    return {"env_steps_per_s": speeds, "machine": platform.processor() or platform.machine(),
            "commit": git_commit(), "versions": package_versions()}


def write_speed(path, data: dict) -> None:
    write_text(path, "# written by `irlbench bench --speed`: SAC env steps/s per task on this machine\n"
               + yaml.safe_dump(data, sort_keys=False))


# -- `irlbench bench`: irlbench's SAC beside stable-baselines3's, the matmul floor, memory ----------
def _sb3_steps_per_second(task_name: str, batch_size: int, lr: float, fixed_alpha: float | None,
                          steps: int, warmup: int, seed: int = 0) -> float:
    from stable_baselines3 import SAC as SB3SAC
    from stable_baselines3.common.callbacks import BaseCallback

    env = make_env(get_task(task_name))
    model = SB3SAC("MlpPolicy", env, batch_size=batch_size, learning_rate=lr, buffer_size=warmup + steps + 10,
                   learning_starts=warmup, train_freq=1, gradient_steps=1, seed=seed, device="cpu", verbose=0,
                   ent_coef=fixed_alpha if fixed_alpha is not None else "auto",
                   policy_kwargs=dict(net_arch=[256, 256]))
    marks = {}

    class Clock(BaseCallback):
        def _on_step(self) -> bool:
            if self.num_timesteps == warmup:
                marks["start"] = time.perf_counter()
            return True

    model.learn(warmup + steps, callback=Clock())
    return steps / (time.perf_counter() - marks["start"])


def update_ms(agent: SAC, updates: int = 200, bf16: bool = False) -> float:
    """Milliseconds per SAC update on the agent's buffer; `bf16`: the same update under CPU autocast
    (bfloat16 matrix products), measured only: training stays fp32 until a test shows learning unchanged."""
    with torch.autocast("cpu", dtype=torch.bfloat16, enabled=bf16):
        agent.train_step()  # first call pays one-off costs (autocast weight casts, allocator)
        start = time.perf_counter()
        for _ in range(updates):
            agent.train_step()
    return (time.perf_counter() - start) / updates * 1e3


def _ours_steps_per_second(task_name: str, batch_size: int, lr: float, fixed_alpha: float | None,
                           steps: int, warmup: int, seed: int = 0) -> tuple[float, float, float]:
    """(env steps/s, ms per update, ms per update under bf16 autocast) of irlbench's SAC at the same settings."""
    task = get_task(task_name)
    cfg = SACConfig(batch_size=batch_size, lr=lr, alpha=fixed_alpha or 1.0, learn_alpha=fixed_alpha is None,
                    learning_starts=warmup, buffer_size=warmup + steps + 10)
    env = make_env(task)
    agent = SAC(env.observation_space.shape[0], env.action_space.shape[0], env.action_space.low,
                env.action_space.high, cfg, seed=seed)
    stepper = EnvStepper(env, agent, seed)
    stepper.step(warmup)
    start = time.perf_counter()
    stepper.step(steps)
    sps = steps / (time.perf_counter() - start)
    return sps, update_ms(agent), update_ms(agent, bf16=True)


def matmul_floor_ms(obs_dim: int, act_dim: int, batch: int, hidden: int = 256, reps: int = 50) -> float:
    """Time of the fp32 matrix products of one SAC update alone (forward and backward GEMMs of the
    actor, both critics and the target critics), each shape timed with torch.mm."""
    actor = [(obs_dim, hidden), (hidden, hidden), (hidden, 2 * act_dim)]
    critic = [(obs_dim + act_dim, hidden), (hidden, hidden), (hidden, 1)]
    gemms = []  # (m, k, n) products

    def fwd(layers, copies=1):
        gemms.extend([(batch, i, o)] * copies for i, o in layers)

    def bwd(layers, copies=1, weights=True, first_input=False):
        for idx, (i, o) in enumerate(layers):
            if weights:
                gemms.append([(i, batch, o)] * copies)
            if idx > 0 or first_input:
                gemms.append([(batch, o, i)] * copies)

    fwd(actor); fwd(critic, 2)                     # critic target: actor(s'), target critics
    fwd(critic, 2); bwd(critic, 2)                 # critic loss
    fwd(actor); fwd(critic, 2)                     # actor loss forward
    bwd(critic, 2, weights=False, first_input=True); bwd(actor)  # through the critics to the actor
    total = 0.0
    for group in gemms:
        for m, k, n in group:
            a, b = torch.randn(m, k), torch.randn(k, n)
            torch.mm(a, b)
            start = time.perf_counter()
            for _ in range(reps):
                torch.mm(a, b)
            total += (time.perf_counter() - start) / reps
    return total * 1e3


def peak_memory_mib(task_name: str = "Hopper-v4", buffer_size: int = 1_000_000) -> float:
    """Resident memory after building a SAC run with a buffer of `buffer_size` (allocated up front)."""
    import resource

    task = get_task(task_name)
    env = make_env(task)
    agent = SAC(env.observation_space.shape[0], env.action_space.shape[0], env.action_space.low,
                env.action_space.high, build_dataclass(SACConfig, {**task.sac, "buffer_size": buffer_size}), seed=0)
    for name in ("obs", "act", "next_obs", "env_reward", "terminated"):
        getattr(agent.buffer, name).fill_(0.0)  # touch every page, as a full buffer would
    EnvStepper(env, agent, 0).step(200)
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def side_by_side(task_name: str = "Hopper-v4", steps: int = 500, warmup: int = 500) -> list[dict]:
    torch.set_num_threads(1)
    task = get_task(task_name)
    env = make_env(task)
    obs_dim, act_dim = env.observation_space.shape[0], env.action_space.shape[0]
    rows = []
    for label, batch, lr, alpha in [("SB3 defaults", 256, 3e-4, None), ("reference IRL", 100, 1e-3, 0.2)]:
        sb3 = _sb3_steps_per_second(task_name, batch, lr, alpha, steps, warmup)
        ours, fp32_ms, bf16_ms = _ours_steps_per_second(task_name, batch, lr, alpha, steps, warmup)
        floor = matmul_floor_ms(obs_dim, act_dim, batch)
        rows.append({"task": task_name, "setting": label, "batch": batch, "sb3_steps_s": round(sb3, 1),
                     "irlbench_steps_s": round(ours, 1), "ratio": round(ours / sb3, 2),
                     "update_ms": round(fp32_ms, 2), "matmul_floor_ms": round(floor, 2),
                     "update_over_floor": round(fp32_ms / floor, 2),
                     "bf16_update_ms": round(bf16_ms, 2), "bf16_over_floor": round(bf16_ms / floor, 2)})
        print(rows[-1], flush=True)
    return rows


def irl_iteration_phases(algo_name: str, task_name: str = "Hopper-v4", iterations: int = 2, seed: int = 0) -> dict:
    """Seconds of one outer iteration of a sample-based IRL method at its reference settings (the YAML's),
    split into SAC updates, policy env steps, agent rollouts, the reward step and one evaluation (the task's
    deterministic episodes). The last of `iterations` is reported: the first also holds the random warm-up."""
    import tempfile
    from pathlib import Path

    from irlbench.evaluate import evaluate
    from irlbench.trainer import Trainer, resolve_config

    torch.set_num_threads(1)
    cfg = resolve_config(algo_name, task_name, seed)
    with tempfile.TemporaryDirectory() as tmp:
        algo = Trainer(cfg, Path(tmp) / "run", progress=False)._build()
        for _ in range(iterations):
            phases: dict[str, float] = {}
            done = algo.outer_iterations + 1
            while algo.outer_iterations < done:
                info = algo.train_iteration(cfg.algorithm.policy_steps)
                for k, v in info.metrics.items():
                    if k.startswith("time_"):
                        phases[k] = phases.get(k, 0.0) + v
        start = time.perf_counter()
        evaluate(algo.act, algo.ctx.eval_env, cfg.run.eval_episodes)
        phases["time_evaluation_s"] = time.perf_counter() - start
    row = {"algo": algo_name, "task": task_name, "policy_steps": cfg.algorithm.policy_steps,
           **{k[len("time_"):-len("_s")] + "_s": round(v, 2) for k, v in phases.items()}}
    row["iteration_s"] = round(sum(v for k, v in phases.items()), 2)
    row["evaluation_share"] = round(phases["time_evaluation_s"] / row["iteration_s"], 3)
    print(row, flush=True)
    return row
