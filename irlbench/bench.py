"""Measurements of this machine, written where the sweep's cost estimate reads them.

`irlbench bench --speed`: env steps/s of the SAC backend on each task at the task's shared SAC
settings (one update per env step, one torch thread), into results/bench/measured_speed.yaml, or with
`--update-estimates` into tables/measured_speed.yaml (tracked: the sweep's cost estimate reads it).
"""

from __future__ import annotations

import platform
import time
from dataclasses import replace
from typing import Callable

import torch
import yaml

from irlbench.config import build_dataclass
from irlbench.envs import get_task, make_env, task_names
from irlbench.runs import git_commit, package_versions, write_text
from irlbench.runtime import configure_process, denormals_flushed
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
    configure_process(threads=1)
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
# Shared machines drift: each contender runs in short chunks, taking turns, so that a slow spell of the
# host falls on all of them alike and the ratios stay fair.
def _sb3_agent(task_name: str, batch_size: int, lr: float, fixed_alpha: float | None, steps: int,
               warmup: int, seed: int = 0):
    from stable_baselines3 import SAC as SB3SAC

    env = make_env(get_task(task_name))
    model = SB3SAC("MlpPolicy", env, batch_size=batch_size, learning_rate=lr, buffer_size=warmup + steps + 10,
                   learning_starts=warmup, train_freq=1, gradient_steps=1, seed=seed, device="cpu", verbose=0,
                   ent_coef=fixed_alpha if fixed_alpha is not None else "auto",
                   policy_kwargs=dict(net_arch=[256, 256]))
    model.learn(warmup)  # random actions, no updates
    return lambda n: model.learn(n, reset_num_timesteps=False)


def _our_agent(task_name: str, batch_size: int, lr: float, fixed_alpha: float | None, steps: int,
               warmup: int, seed: int = 0, **sac) -> tuple[SAC, EnvStepper]:
    cfg = SACConfig(batch_size=batch_size, lr=lr, alpha=fixed_alpha or 1.0, learn_alpha=fixed_alpha is None,
                    learning_starts=warmup, buffer_size=warmup + steps + 10, **sac)
    env = make_env(get_task(task_name))
    agent = SAC(env.observation_space.shape[0], env.action_space.shape[0], env.action_space.low,
                env.action_space.high, cfg, seed=seed)
    stepper = EnvStepper(env, agent, seed)
    stepper.step(warmup)
    return agent, stepper


def take_turns(contenders: dict[str, Callable[[], None]], rounds: int) -> dict[str, float]:
    """Seconds each contender's call took in all, the contenders taking turns `rounds` times."""
    total = dict.fromkeys(contenders, 0.0)
    for _ in range(rounds):
        for name, run in contenders.items():
            start = time.perf_counter()
            run()
            total[name] += time.perf_counter() - start
    return total


def update_ms(agents: dict[str, SAC], updates: int = 200, rounds: int = 5,
              others: dict[str, Callable[[], None]] | None = None) -> dict[str, float]:
    """Milliseconds per SAC update of each agent on its own buffer, and per call of each of `others` (the
    matmul floor), all taking turns so that the host's drift falls on each alike."""
    for agent in agents.values():
        for _ in range(10):
            agent.train_step()  # the first calls pay one-off costs (allocator, caches)
    calls = {name: agent.train_step for name, agent in agents.items()} | (others or {})
    for call in (others or {}).values():
        call()
    per_round = max(1, updates // rounds)
    times = take_turns({name: (lambda c=c: [c() for _ in range(per_round)]) for name, c in calls.items()}, rounds)
    return {name: t / (per_round * rounds) * 1e3 for name, t in times.items()}


def floor_gemms(obs_dim: int, act_dim: int, batch: int, hidden: int = 256) -> Callable[[], None]:
    """The fp32 matrix products of one SAC update alone (forward and backward GEMMs of the actor, both
    critics and the target critics), as one call: each shape run once with torch.mm on fixed operands."""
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
    operands = [(torch.randn(m, k), torch.randn(k, n), torch.empty(m, n)) for group in gemms for m, k, n in group]

    def run() -> None:
        for a, b, out in operands:
            torch.mm(a, b, out=out)
    return run


def matmul_floor_ms(obs_dim: int, act_dim: int, batch: int, hidden: int = 256, reps: int = 50) -> float:
    """Milliseconds of one call of `floor_gemms` (its operands warm in cache)."""
    run = floor_gemms(obs_dim, act_dim, batch, hidden)
    run()
    start = time.perf_counter()
    for _ in range(reps):
        run()
    return (time.perf_counter() - start) / reps * 1e3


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


def side_by_side(task_name: str = "Hopper-v4", steps: int = 500, warmup: int = 500, rounds: int = 5) -> list[dict]:
    """SB3's SAC and irlbench's (fp32, and bf16 matrix products) at the same settings, taking turns;
    then the update alone: irlbench's hand-derived update in fp32 and bf16 and the fp32 matmul floor,
    taking turns, and the update's autograd form."""
    configure_process(threads=1)  # SB3 runs in this process too: same threads, same allocator
    task = get_task(task_name)
    env = make_env(task)
    obs_dim, act_dim = env.observation_space.shape[0], env.action_space.shape[0]
    rows = []
    chunk = max(1, steps // rounds)
    for label, batch, lr, alpha in [("SB3 defaults", 256, 3e-4, None), ("reference IRL", 100, 1e-3, 0.2)]:
        args = (task_name, batch, lr, alpha, steps, warmup)
        sb3, sb3_flushed = _sb3_agent(*args), _sb3_agent(*args)
        fp32, fp32_stepper = _our_agent(*args)
        bf16, bf16_stepper = _our_agent(*args, precision="bf16")

        def sb3_ftz():  # SB3 given the flush-to-zero irlbench's update runs under (beside the goal's plain SB3)
            with denormals_flushed():
                sb3_flushed(chunk)
        secs = take_turns({"sb3": lambda: sb3(chunk), "fp32": lambda: fp32_stepper.step(chunk),
                           "bf16": lambda: bf16_stepper.step(chunk), "sb3_ftz": sb3_ftz}, rounds)
        sps = {k: chunk * rounds / v for k, v in secs.items()}
        autograd = SAC(obs_dim, act_dim, env.action_space.low, env.action_space.high,
                       replace(fp32.cfg, manual_gradients=False), seed=0)
        autograd.load_state_dict_full(fp32.state_dict_full())
        # the autograd form in turns of its own: its allocations would slow its neighbours' turns
        ms = update_ms({"fp32": fp32, "bf16": bf16}, others={"floor": floor_gemms(obs_dim, act_dim, batch)})
        ms |= update_ms({"autograd": autograd}, updates=100, rounds=2)
        floor = ms["floor"]
        rows.append({"task": task_name, "setting": label, "batch": batch, "sb3_steps_s": round(sps["sb3"], 1),
                     "irlbench_steps_s": round(sps["fp32"], 1), "ratio": round(sps["fp32"] / sps["sb3"], 2),
                     "bf16_steps_s": round(sps["bf16"], 1), "bf16_ratio": round(sps["bf16"] / sps["sb3"], 2),
                     "sb3_ftz_steps_s": round(sps["sb3_ftz"], 1), "ratio_vs_sb3_ftz": round(sps["fp32"] / sps["sb3_ftz"], 2),
                     "update_ms": round(ms["fp32"], 2), "autograd_update_ms": round(ms["autograd"], 2),
                     "bf16_update_ms": round(ms["bf16"], 2), "matmul_floor_ms": round(floor, 2),
                     "update_over_floor": round(ms["fp32"] / floor, 2),
                     "bf16_over_floor": round(ms["bf16"] / floor, 2)})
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
