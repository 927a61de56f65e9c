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
