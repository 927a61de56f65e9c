"""Measurements of this machine, written where the sweep's cost estimate reads them.

`irlbench bench --speed`: env steps/s of the SAC backend on each task at the task's shared SAC
settings (one update per env step, one torch thread), into results/bench/measured_speed.yaml, or with
`--update-estimates` into tables/measured_speed.yaml (tracked: the sweep's cost estimate reads it).
"""

from __future__ import annotations

import inspect
import os
import resource
import tempfile
import time
from collections.abc import Callable
from contextlib import ExitStack
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import torch
import yaml
from torch.utils._python_dispatch import TorchDispatchMode
from torch.utils._pytree import tree_map
from torch.utils.flop_counter import flop_registry

from irlbench.common.config import build_dataclass, load_yaml, to_plain
from irlbench.common.files import git_commit, package_versions, workspace, write_text
from irlbench.core.registry import ALGORITHMS, load_algorithm_class
from irlbench.core.resolve import resolve_config
from irlbench.data.evaluate import evaluate, lockstep_envs
from irlbench.envs import get_task, make_env, task_names
from irlbench.run.build import build_algorithm
from irlbench.run.folder import RunFolder, append_row
from irlbench.sac.agent import SAC, EnvStepper, SACConfig
from irlbench.sac.runtime import configure_process, cpu_model, denormals_flushed
from irlbench.suite.cost import measured_speed, speed_path
from irlbench.suite.specs import SPEED_FILE, SuiteSpec, load_suite
from irlbench.suite.sweep import run_suite, summarise


def sac_steps_per_second(task_name: str, steps: int = 1000, seed: int = 0) -> float:
    """SAC env steps per second on one task at its settings (after learning_starts)."""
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
    """SAC's env steps/s per task on this machine, stamped with commit and versions."""
    configure_process(threads=1)
    speeds = {}
    for name in tasks or task_names():
        speeds[name] = round(sac_steps_per_second(name, steps), 1)
        print(f"{name:<22} {speeds[name]:>7.1f} env steps/s (SAC, 1 update/step, 1 thread)", flush=True)
    return {"env_steps_per_s": speeds, "machine": cpu_model(),
            "commit": git_commit(), "versions": package_versions()}


def write_speed(path, data: dict) -> None:
    """Write a measured-speed file (tables/measured_speed.yaml's format)."""
    write_text(path, "# written by `irlbench bench --speed` (env_steps_per_s: SAC per task) and `irlbench bench --methods\n"
               "# --update-estimates` (method_env_steps_per_s: budget steps/s of each method, evaluation included)\n"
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


def take_turns(contenders: dict[str, Callable[[], Any]], rounds: int) -> dict[str, float]:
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
    def repeated(call: Callable[[], Any]) -> Callable[[], None]:
        def run() -> None:
            for _ in range(per_round):
                call()
        return run

    times = take_turns({name: repeated(c) for name, c in calls.items()}, rounds)
    return {name: t / (per_round * rounds) * 1e3 for name, t in times.items()}


def floor_gemms(obs_dim: int, act_dim: int, batch: int, hidden: int = 256) -> Callable[[], None]:
    """The fp32 matrix products of one SAC update alone (forward and backward GEMMs of the actor, both
    critics and the target critics), as one call: each shape run once with torch.mm on fixed operands."""
    actor = [(obs_dim, hidden), (hidden, hidden), (hidden, 2 * act_dim)]
    critic = [(obs_dim + act_dim, hidden), (hidden, hidden), (hidden, 1)]
    gemms: list[list[tuple[int, int, int]]] = []  # per layer pass, its copies of one (m, k, n) product

    def fwd(layers, copies=1):
        gemms.extend([(batch, i, o)] * copies for i, o in layers)

    def bwd(layers, copies=1, weights=True, first_input=False):
        for idx, (i, o) in enumerate(layers):
            if weights:
                gemms.append([(i, batch, o)] * copies)
            if idx > 0 or first_input:
                gemms.append([(batch, o, i)] * copies)

    fwd(actor)                                     # critic target: actor(s'), target critics
    fwd(critic, 2)
    fwd(critic, 2)                                 # critic loss
    bwd(critic, 2)
    fwd(actor)                                     # actor loss forward
    fwd(critic, 2)
    bwd(critic, 2, weights=False, first_input=True)  # through the critics to the actor
    bwd(actor)
    operands = [(torch.randn(m, k), torch.randn(k, n), torch.empty(m, n)) for group in gemms for m, k, n in group]

    def run() -> None:
        for a, b, out in operands:
            torch.mm(a, b, out=out)
    return run


def peak_memory_mib(task_name: str = "Hopper-v4", buffer_size: int = 1_000_000) -> float:
    """Resident memory after building a SAC run with a buffer of `buffer_size` (allocated up front)."""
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
                sb3_flushed(chunk)  # noqa: B023 (called within this iteration)
        secs = take_turns({"sb3": lambda: sb3(chunk), "fp32": lambda: fp32_stepper.step(chunk),  # noqa: B023
                           "bf16": lambda: bf16_stepper.step(chunk), "sb3_ftz": sb3_ftz}, rounds)  # noqa: B023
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
    torch.set_num_threads(1)
    cfg = resolve_config(algo_name, task_name, seed)
    built = build_algorithm(cfg)
    algo = built.algorithm
    irl: Any = algo  # a sample-based IRL method (irl.py): outer iterations of policy_steps
    for _ in range(iterations):
        phases: dict[str, float] = {}
        done = irl.outer_iterations + 1
        while irl.outer_iterations < done:
            info = irl.train_iteration(irl.cfg.policy_steps)
            for k, v in info.metrics.items():
                if k.startswith("time_"):
                    phases[k] = phases.get(k, 0.0) + v
    start = time.perf_counter()
    built.evaluation()
    phases["time_evaluation_s"] = time.perf_counter() - start
    row = {"algo": algo_name, "task": task_name, "policy_steps": irl.cfg.policy_steps,
           **{k[len("time_"):-len("_s")] + "_s": round(v, 2) for k, v in phases.items()}}
    row["iteration_s"] = round(sum(v for k, v in phases.items()), 2)
    row["evaluation_share"] = round(phases["time_evaluation_s"] / row["iteration_s"], 3)
    print(row, flush=True)
    return row


# -- every SAC-based method beside plain SAC (`irlbench bench --methods`) --------------------------------------
class ExclusiveSplit:
    """Wall time per phase where nested phases are exclusive: time inside an env step taken during a method's
    iteration counts to "env", not to the method's own work."""

    def __init__(self):
        self.seconds: dict[str, float] = {}
        self.stack: list[str] = []
        self.mark = 0.0

    def enter(self, name: str) -> None:
        """Start timing `name`; the phase it interrupts stops meanwhile."""
        now = time.perf_counter()
        if self.stack:
            self.seconds[self.stack[-1]] = self.seconds.get(self.stack[-1], 0.0) + now - self.mark
        self.stack.append(name)
        self.mark = now

    def exit(self) -> None:
        """Stop timing the innermost phase and resume the one it interrupted."""
        now = time.perf_counter()
        name = self.stack.pop()
        self.seconds[name] = self.seconds.get(name, 0.0) + now - self.mark
        self.mark = now

    def wrap(self, name: str, fn: Callable) -> Callable:
        """`fn` with its calls timed as phase `name` (exclusive of phases nested inside)."""
        def timed(*args, **kwargs):
            if not self.stack:  # outside a measured iteration (set-up, warm-up): not counted
                return fn(*args, **kwargs)
            self.enter(name)
            try:
                return fn(*args, **kwargs)
            finally:
                self.exit()
        return timed


def _instrument(split: ExclusiveSplit, env_classes: set[Any]):
    """Patch, for the measurement, the shared pieces every method runs through: SAC's update (its reward_fn,
    the learned reward, timed apart), SAC's act, and the simulator's step."""
    from unittest import mock

    real_update, real_act = SAC.update, SAC.act

    def update(agent, batch, reward_fn=None):
        reward_fn = split.wrap("reward", reward_fn) if reward_fn is not None else None
        return split.wrap("sac_update", real_update)(agent, batch, reward_fn)

    stack = ExitStack()
    stack.enter_context(mock.patch.object(SAC, "update", update))
    stack.enter_context(mock.patch.object(SAC, "act", lambda agent, *a, **k: split.wrap("act", real_act)(agent, *a, **k)))
    for cls in env_classes:
        real_step = cls.step
        stack.enter_context(mock.patch.object(cls, "step", lambda env, action, _s=real_step: split.wrap("env", _s)(env, action)))
    return stack


def _built(algo_name: str, task_name: str, overrides: dict, folder, seed: int = 0):
    """(config, built algorithm, the build) at the run's settings, nothing trained."""
    cfg = resolve_config(algo_name, task_name, seed, overrides)
    built = build_algorithm(cfg)
    return cfg, built.algorithm, built


def _advance(algo, steps: int, split: ExclusiveSplit | None = None) -> int:
    """Run `steps` of the algorithm's budget unit through train_iteration; the iterations' time goes to
    split's "own" phase (minus what the patched pieces took)."""
    done = 0
    while done < steps:
        if split is not None:
            split.enter("own")
        try:
            info = algo.train_iteration(steps - done)
        finally:
            if split is not None:
                split.exit()
        done += info.steps
    return done


def _eval_ms_per_step(cfg, built) -> float:
    """Upper bound of evaluation cost per budget step at the run's schedule: ms per evaluation env step (one
    evaluation as the trainer runs it, timed) times full-length episodes (a trained policy's episodes run to the
    horizon; early-ending episodes leave fewer to share a lock-step batch, so the bound holds)."""
    start = time.perf_counter()
    result = built.evaluation()
    per_env_step = (time.perf_counter() - start) / max(1, int(result.lengths.sum()))
    return 1000 * per_env_step * cfg.task.horizon * cfg.run.eval_episodes / cfg.run.eval_every


def method_bench(algo_name: str, task_name: str = "Hopper-v4", suite: str = "table1", window: int | None = None,
                 rounds: int = 1, seed: int = 0) -> dict:
    """One SAC-based method at its suite settings beside plain SAC at the same SAC settings, in turns within
    this process: ms per budget step of each (after both have passed learning_starts), the ratio, and the
    method's split (env, act, sac_update, learned reward inside SAC's update, its own work, evaluation)."""
    configure_process(threads=1)
    overrides = load_suite(suite).overrides_for(algo_name)
    with tempfile.TemporaryDirectory() as tmp:
        cfg, algo, built = _built(algo_name, task_name, overrides, Path(tmp) / "method", seed)
        sac_cfg, sac, _ = _built("sac", task_name, {"sac": to_plain(cfg.sac)}, Path(tmp) / "sac", seed)
        if algo.offline:
            raise ValueError(f"{algo_name} is offline: no env steps to compare with SAC")
        window = window or int(getattr(cfg.algorithm, "policy_steps", 0) or 0) or 2000
        warm = max(cfg.sac.learning_starts, sac_cfg.sac.learning_starts) + 100
        _advance(algo, warm)
        _advance(sac, warm)
        env_classes = {type(algo.ctx.eval_env.unwrapped)}
        split, sac_split = ExclusiveSplit(), ExclusiveSplit()
        seconds = {"method": 0.0, "sac": 0.0}
        with _instrument(split, env_classes):
            for _ in range(rounds):
                for name, agent, sp in (("sac", sac, sac_split), ("method", algo, split)):
                    start = time.perf_counter()
                    _advance(agent, window, sp)
                    seconds[name] += time.perf_counter() - start
        steps = window * rounds
        eval_ms = _eval_ms_per_step(cfg, built)
    method_ms, sac_ms = 1000 * seconds["method"] / steps, 1000 * seconds["sac"] / steps
    row = {"algo": algo_name, "task": task_name, "suite": suite, "window": window, "rounds": rounds,
           "sac_batch_size": cfg.sac.batch_size, "sac_ms_per_step": round(sac_ms, 3), "method_ms_per_step": round(method_ms, 3),
           "ratio": round(method_ms / sac_ms, 3)}
    for phase in ("env", "act", "sac_update", "reward", "own"):
        row[f"{phase}_ms"] = round(1000 * split.seconds.get(phase, 0.0) / steps, 3)
    row["eval_ms_per_step_max"] = round(eval_ms, 3)
    row["eval_share_max"] = round(eval_ms / (method_ms + eval_ms), 4)
    # plain SAC evaluates on the same schedule with the same actor network: the same evaluation cost
    row["ratio_with_eval"] = round((method_ms + eval_ms) / (sac_ms + eval_ms), 3)
    return row


def evaluation_side_by_side(task_name: str = "Hopper-v4", episodes: int | None = None, rounds: int = 3,
                            seed: int = 0) -> dict:
    """The evaluator one episode at a time beside its lock-step form (irlbench/data/evaluate.py), in turns, on the same
    policy and episodes: a SAC actor at the task's shared settings. Full-length episodes, as a trained policy's
    run to the horizon: where the task's env takes `terminate_when_unhealthy` (MuJoCo locomotion) the bench's env
    is built with it off, so the untrained actor's episodes are not cut short. Returns ms per evaluation env
    step of each, their ratio, and the largest difference of an episode's return between the two."""
    configure_process(threads=1)
    task = get_task(task_name)
    episodes = episodes or task.eval_episodes
    base = make_env(task)
    if "terminate_when_unhealthy" in inspect.signature(type(base.unwrapped).__init__).parameters:
        task = replace(task, env_kwargs={**task.env_kwargs, "terminate_when_unhealthy": False})
    env = make_env(task)
    cfg = build_dataclass(SACConfig, task.sac, where="sac")
    agent = SAC(env.observation_space.shape[0], env.action_space.shape[0], env.action_space.low,
                env.action_space.high, cfg, seed=seed)
    envs = lockstep_envs(env, lambda: make_env(task), episodes, batch_act=True)
    contenders = {"one_at_a_time": lambda: evaluate(agent.act, env, episodes),
                  "lockstep": lambda: evaluate(agent.act, env, episodes, envs=envs)}
    results = {name: run() for name, run in contenders.items()}  # also a warm-up
    seconds = take_turns(contenders, rounds)
    steps = int(results["lockstep"].lengths.sum())
    assert steps == int(results["one_at_a_time"].lengths.sum())
    row: dict[str, Any] = {"task": task_name, "episodes": episodes, "env_steps": steps}
    for name in contenders:
        row[f"{name}_ms_per_env_step"] = round(1000 * seconds[name] / (rounds * steps), 4)
    row["ratio"] = round(row["one_at_a_time_ms_per_env_step"] / row["lockstep_ms_per_env_step"], 3)
    row["max_return_difference"] = float(np.abs(results["lockstep"].returns - results["one_at_a_time"].returns).max())
    return row


def write_evaluation_bench(tasks: list[str] | None, rounds: int = 3) -> Path:
    """`irlbench bench --evaluation`: evaluation_side_by_side per task (default Hopper-v4) ->
    results/bench/evaluation.csv, stamped with commit and machine; prints each row."""
    import pandas as pd

    rows = []
    for name in tasks or ["Hopper-v4"]:
        row = evaluation_side_by_side(name, rounds=rounds)
        print(f"{name:<22} one at a time {row['one_at_a_time_ms_per_env_step']:.3f} ms/env step, lock-step "
              f"{row['lockstep_ms_per_env_step']:.3f}: {row['ratio']:.2f}x ({row['episodes']} episodes, "
              f"{row['env_steps']} steps; returns differ by <= {row['max_return_difference']:.2g})", flush=True)
        rows.append(row)
    out = workspace() / "results" / "bench" / "evaluation.csv"
    frame = pd.DataFrame(rows).assign(commit=git_commit(), machine=cpu_model())
    write_text(out, frame.to_csv(index=False))
    return out


def sweep_throughput(algo: str = "gail", task_name: str = "Pendulum-v1", runs: int = 4, steps: int = 30000,
                     workers: int = 2) -> dict:
    """`irlbench bench --sweep`: one suite of `runs` seeds swept with one worker, then with `workers`, into fresh
    folders; the ratio of the walls, each run's own wall time (status.json) under both, and what the pool adds
    (spawning workers, imports, the last round's wait): wall - sum(in-run walls) / workers."""
    suite = SuiteSpec(name="bench-sweep", algos=(algo,), tasks=(task_name,), seeds=tuple(range(runs)),
                      steps={"default": steps},
                      overrides={"default": {"run": {"eval_every": max(1, steps // 2), "eval_episodes": 3}}})
    row: dict[str, Any] = {"algo": algo, "task": task_name, "runs": runs, "steps": steps, "workers": workers}
    for n in (1, workers):
        with tempfile.TemporaryDirectory() as tmp:
            start = time.perf_counter()
            outcomes = run_suite(suite, Path(tmp), workers=n)
            wall = time.perf_counter() - start
            if summarise(outcomes)["ok"] != runs:
                raise RuntimeError(f"bench --sweep: not every run finished with {n} worker(s): {outcomes}")
            in_run = [float((RunFolder.of(Path(tmp), suite.name, algo, task_name, seed).status() or {})["wall_s"])
                      for seed in suite.seeds]
        tag = "1_worker" if n == 1 else f"{n}_workers"
        row[f"wall_s_{tag}"] = wall
        row[f"run_wall_s_mean_{tag}"] = float(np.mean(in_run))
        row[f"pool_overhead_s_{tag}"] = wall - sum(in_run) / n
    row["throughput_ratio"] = row["wall_s_1_worker"] / row[f"wall_s_{workers}_workers"]
    row["per_run_slowdown"] = row[f"run_wall_s_mean_{workers}_workers"] / row["run_wall_s_mean_1_worker"]
    return row


def write_sweep_bench(runs: int, steps: int, workers: int = 2) -> Path:
    """sweep_throughput's row appended to results/bench/sweep.csv, stamped with commit and machine; printed."""
    import pandas as pd

    row = {**sweep_throughput(runs=runs, steps=steps, workers=workers), "commit": git_commit(),
           "machine": cpu_model()}
    tag = f"{workers}_workers"
    print(f"{row['runs']} {row['algo']} runs on {row['task']}, {row['steps']} steps each: 1 worker "
          f"{row['wall_s_1_worker']:.1f} s, {workers} workers {row[f'wall_s_{tag}']:.1f} s: "
          f"{row['throughput_ratio']:.2f}x throughput (each run {row['per_run_slowdown']:.3f}x slower beside another; "
          f"the pool adds {row[f'pool_overhead_s_{tag}']:.1f} s)", flush=True)
    out = workspace() / "results" / "bench" / "sweep.csv"
    old = pd.read_csv(out) if out.exists() else pd.DataFrame()
    write_text(out, pd.concat([old, pd.DataFrame([row])], ignore_index=True).to_csv(index=False))
    return out


def update_flops(agent) -> int:
    """Matrix-product FLOPs of one agent.update() (forward and backward), by torch's FLOP formulas, counted at
    dispatch: the arithmetic floor that a faster form of the same maths cannot go under. The C++ kernels' own
    products are invisible at dispatch; count with IRLBENCH_NATIVE=0."""
    def shapes(tree):
        return tree_map(lambda x: x.shape if isinstance(x, torch.Tensor) else x, tree)

    class Counter(TorchDispatchMode):
        total = 0

        def __torch_dispatch__(self, func, types, args=(), kwargs=None):
            out = func(*args, **(kwargs or {}))
            formula = flop_registry.get(func._overloadpacket)
            if formula is not None:
                self.total += formula(*shapes(args), **shapes(kwargs or {}), out_val=shapes(out))
            return out

    with Counter() as counter:
        agent.update()
    return counter.total


def method_flops(algo_name: str, task_name: str = "Hopper-v4", overrides: dict | None = None) -> dict:
    """`irlbench bench --flops`: update_flops of the method at its table1 settings beside plain SAC's at the
    method's own SAC settings (as bench --methods compares them), after both have passed learning_starts."""
    over = {**load_suite("table1").overrides_for(algo_name), **(overrides or {})}
    native = os.environ.get("IRLBENCH_NATIVE")
    os.environ["IRLBENCH_NATIVE"] = "0"  # every product through torch's dispatcher, where it is counted
    try:
        with tempfile.TemporaryDirectory() as tmp:
            cfg, algo, _ = _built(algo_name, task_name, over, Path(tmp) / "method")
            sac_cfg, sac, _ = _built("sac", task_name, {"sac": to_plain(cfg.sac)}, Path(tmp) / "sac")
            flops = {}
            for name, agent, agent_cfg in (("method", algo, cfg), ("sac", sac, sac_cfg)):
                _advance(agent, agent_cfg.sac.learning_starts + 100)
                agent.update()  # first-call allocations aside
                flops[name] = update_flops(agent)
    finally:
        if native is None:
            os.environ.pop("IRLBENCH_NATIVE", None)
        else:
            os.environ["IRLBENCH_NATIVE"] = native
    return {"algo": algo_name, "task": task_name, "sac_batch_size": cfg.sac.batch_size, "n_critics": cfg.sac.n_critics,
            "method_mflop_per_update": flops["method"] / 1e6, "sac_mflop_per_update": flops["sac"] / 1e6,
            "flop_ratio": flops["method"] / flops["sac"]}


def write_flops_bench(methods: list[str] | None, task_name: str = "Hopper-v4") -> Path:
    """method_flops of each method (default: every per-env-step SAC-based one) -> results/bench/flops.csv."""
    import pandas as pd

    rows = []
    for name in methods or ["gail", "airl", "dac", "iq_learn", "p2il", "csil"]:
        row = method_flops(name, task_name)
        print(f"{name:<10} {row['method_mflop_per_update']:8.1f} MFLOP per update, SAC at its settings "
              f"{row['sac_mflop_per_update']:.1f}: {row['flop_ratio']:.2f}x", flush=True)
        rows.append(row)
    out = workspace() / "results" / "bench" / "flops.csv"
    write_text(out, pd.DataFrame(rows).assign(commit=git_commit()).to_csv(index=False))
    return out


def sac_based_methods() -> list[str]:
    """Every online, non-tabular registered method that learns from demos (so not SAC on the true reward, the
    reference they are timed against)."""
    return [n for n in sorted(ALGORITHMS) if not ALGORITHMS[n].tabular
            and load_algorithm_class(n).needs_demos and not load_algorithm_class(n).offline]


def methods_bench(methods: list[str] | None = None, task_name: str = "Hopper-v4", window: int | None = None,
                  rounds: int = 1, out=None) -> list[dict]:
    """`irlbench bench --methods`: method_bench for each method; rows appended to results/bench/methods.csv as
    they finish (a kill keeps the finished rows)."""
    out = Path(out) if out else workspace() / "results" / "bench" / "methods.csv"
    out.parent.mkdir(parents=True, exist_ok=True)
    rows = []
    meta = {"commit": git_commit(), "machine": cpu_model()}
    for name in methods or sac_based_methods():
        row = {**method_bench(name, task_name, window=window, rounds=rounds), **meta}
        append_row(out, list(row), row)
        print(f"{name:<14} {row['method_ms_per_step']:8.2f} ms/step vs SAC {row['sac_ms_per_step']:6.2f}: "
              f"{row['ratio']:.2f}x  (env {row['env_ms']:.2f}, act {row['act_ms']:.2f}, sac update "
              f"{row['sac_update_ms']:.2f}, learned reward {row['reward_ms']:.2f}, own {row['own_ms']:.2f}; "
              f"evaluation <= {100 * row['eval_share_max']:.1f}%)", flush=True)
        rows.append(row)
    return rows


def write_method_speeds(rows: list[dict]) -> Path:
    """Budget steps/s of each measured (method, task), evaluation at its schedule included, into
    tables/measured_speed.yaml beside SAC's per-task speeds (other entries kept)."""
    path = speed_path()
    data = load_yaml(path) if path.exists() else {}
    speeds = dict(data.get("method_env_steps_per_s") or {})
    for row in rows:
        per_step_ms = row["method_ms_per_step"] + row["eval_ms_per_step_max"]
        speeds.setdefault(row["algo"], {})[row["task"]] = round(1000.0 / per_step_ms, 1)
    data["method_env_steps_per_s"] = speeds
    data["method_speeds_machine"] = cpu_model()
    # the code the rows measured (taken before the bench wrote its own rows, which dirty the tree)
    data["method_speeds_commit"] = ",".join(sorted({str(r["commit"]) for r in rows if "commit" in r})) or git_commit()
    write_speed(path, data)
    return path


def write_side_by_side(steps: int, phases: bool = True) -> list[tuple[str, Any, Path]]:
    """`irlbench bench`: SAC beside SB3 (results/bench/sac_bench.csv) and, with `phases`, one outer iteration of
    PIRO and ML-IRL split into phases (irl_iteration_phases.csv), each stamped with machine, commit and versions;
    returns (title, table, path) per file written."""
    import pandas as pd

    table = pd.DataFrame(side_by_side(steps=steps))
    table["peak_rss_mib_1M_buffer"] = round(peak_memory_mib(), 1)
    stamp = {"machine": cpu_model(), "commit": git_commit(),
             "versions": str(package_versions())}
    out = workspace() / "results" / "bench" / "sac_bench.csv"
    written = [("SAC beside SB3:", table.assign(**stamp), out)]
    if phases:
        split = pd.DataFrame([irl_iteration_phases(a) for a in ("piro", "ml_irl")]).assign(**stamp)
        written.append(("One outer iteration at the reference settings (Hopper-v4, seconds):", split,
                        workspace() / "results" / "bench" / "irl_iteration_phases.csv"))
    for _, frame, path in written:
        write_text(path, frame.to_csv(index=False))
    return written


def update_speed_file(tasks: list[str] | None, steps: int, into_tables: bool) -> Path:
    """`irlbench bench --speed`: SAC's env steps/s per task, into results/bench/, or with `into_tables` into the
    tracked tables/measured_speed.yaml the sweep's cost estimate reads (tasks not re-measured and the methods'
    speeds, `bench --methods`, kept)."""
    data = measure_speed(tasks, steps)
    if into_tables:
        data["env_steps_per_s"] = {**measured_speed(), **data["env_steps_per_s"]}
        out = speed_path()
        if out.exists():
            kept = load_yaml(out)
            data.update({k: kept[k] for k in ("method_env_steps_per_s", "method_speeds_commit", "method_speeds_machine")
                         if k in kept})
    else:
        out = workspace() / "results" / "bench" / SPEED_FILE
    write_speed(out, data)
    return out
