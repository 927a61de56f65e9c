"""The one config resolver: what a run's settings are, for `run`, `sweep`, the cost estimate and the pins.

Code defaults are the one source of every method setting (each algorithm's `Config` dataclass); the YAML
beside it (algorithms/<algo>.yaml) holds only deviations: a `default:` block with the shared SAC/run
settings the method changes, and blocks named after tasks. A run's config is, in order,
    the algorithm's Config defaults
    < algorithms/<algo>.yaml `default:` < its block for the task       (a registry variant: < its preset)
    < the user's overrides (`--set`, a suite's `overrides:`)
and its SAC and run settings the task's (envs/tasks.yaml) under the same layers. `--steps` and
`run.total_steps` are one setting: given both, they must agree.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from irlbench.common.config import build_dataclass, deep_merge, load_yaml, to_plain
from irlbench.common.errors import UserError
from irlbench.core import registry
from irlbench.core.algorithm import RunConfig
from irlbench.envs import TaskSpec, get_task, make_env, task_names
from irlbench.sac.agent import SACConfig
from irlbench.sac.buffers import check_buffer_fits
from irlbench.sac.discrete import action_dim


@dataclass(frozen=True)
class ResolvedConfig:
    algo: str
    task: TaskSpec
    seed: int
    algorithm: object              # the algorithm's Config dataclass
    sac: SACConfig
    run: RunConfig

    def to_dict(self) -> dict:
        """The config as plain data (what config.yaml stores)."""
        return {"algo": self.algo, "task": self.task.name, "seed": self.seed,
                "algorithm": to_plain(self.algorithm), "sac": to_plain(self.sac), "run": to_plain(self.run),
                "task_spec": to_plain(self.task)}


def algorithm_yaml(name: str, path: Path | None = None) -> dict:
    """The YAML beside the algorithm's module (algorithms/[<family>/]<name>.yaml), or a user's file in its format
    (`path`, from `irlbench run --config`) in its place; a registry variant (`yaml_of`) reads its parent's, its
    preset over the default block."""
    entry = registry.get_algorithm_entry(name)
    source = entry.yaml_of or name
    if path is None and entry.yaml_path is not None:  # a method registered from outside the package
        path = Path(entry.yaml_path)
    if path is None:
        module = registry.get_algorithm_entry(source).target.split(":")[0]
        packaged = resources.files(module.rsplit(".", 1)[0]) / f"{source}.yaml"
        data = load_yaml(Path(str(packaged))) if packaged.is_file() else {}
        label = f"{source}.yaml"
    else:
        data, label = load_yaml(Path(path)), str(path)
    unknown = [k for k in data if k != "default" and k not in task_names()]
    if unknown:
        raise UserError(f"{label}: block {unknown[0]!r} is neither 'default' nor a task; tasks: {', '.join(task_names())}")
    data = {block: {} if value is None else value for block, value in data.items()}
    for block, value in data.items():
        if not isinstance(value, dict):
            raise UserError(f"{label}: block {block!r} must be a mapping of {name}'s settings, got {value!r}")
    if entry.preset:
        data = {**data, "default": deep_merge(data.get("default", {}), entry.preset)}
    return data


def resolve_config(algo: str, task_name: str, seed: int, overrides: dict | None = None,
                   steps: int | None = None, algo_yaml: Path | None = None) -> ResolvedConfig:
    """algorithms/<algo>.yaml (or `algo_yaml` in its place) default + task block + overrides; the task spec
    supplies run and sac defaults."""
    check_seed(seed)
    cls = registry.load_algorithm_class(algo)
    task = get_task(task_name)
    entry = registry.get_algorithm_entry(algo)
    if entry.tabular and not task.tabular:
        tabular_tasks = [n for n in task_names() if get_task(n).tabular]
        raise UserError(f"{algo} is a tabular method: it runs only on tasks with an exact tabular MDP "
                        f"({', '.join(tabular_tasks)}), not on {task.name}")
    if task.discrete and not entry.discrete and not entry.tabular:
        takers = [n for n in registry.algorithm_names() if registry.ALGORITHMS[n].discrete]
        raise UserError(f"{algo} does not run on a Discrete action space like {task.name}'s: {cls.discrete_refusal}; "
                        f"methods that do: {', '.join(takers)}")
    layers = algorithm_yaml(algo, algo_yaml)
    merged = deep_merge(layers.get("default", {}), layers.get(task.name, {}), overrides or {})
    sac_values = deep_merge(task.sac, _block(merged, "sac"))
    run_values = deep_merge({"total_steps": task.total_steps, "eval_every": task.eval_every,
                             "eval_episodes": task.eval_episodes, "n_expert_trajs": task.n_expert_trajs},
                            _block(merged, "run"))
    if steps is not None:
        given = run_values.get("total_steps") if "total_steps" in ((overrides or {}).get("run") or {}) else steps
        if given != steps:
            raise UserError(f"--steps {steps} and run.total_steps={given} disagree; give one of them")
        run_values["total_steps"] = steps
    if merged.get("lfo") and not entry.lfo:
        # one check for all: methods without the option and those that inherit it (AIRL, the moment-matching
        # family) but whose losses read the expert's actions
        raise UserError(f"{algo} cannot learn from observation (its loss reads expert actions); methods that can: "
                        f"{', '.join(registry.lfo_names())}")
    algorithm = build_dataclass(cls.Config, merged, where=algo)
    sac = build_dataclass(SACConfig, sac_values, where="sac")
    if not cls.offline and not entry.tabular:  # the replay buffer must fit: said here, so --dry-run says it too
        check_buffer_fits(*task_dims(task.name), sac.buffer_size)
        if isinstance(getattr(algorithm, "agent_trajs", None), int):  # one reward step's T-step agent episodes
            check_buffer_fits(*task_dims(task.name), algorithm.agent_trajs * task.horizon,
                              f"{algo}.agent_trajs={algorithm.agent_trajs:,} (episodes of {task.horizon} steps, "
                              f"{algorithm.agent_trajs * task.horizon:,} transitions)")
    return ResolvedConfig(algo=algo, task=task, seed=seed, algorithm=algorithm, sac=sac,
                          run=build_dataclass(RunConfig, run_values, where="run"))


@functools.cache
def task_dims(task_name: str) -> tuple[int, int]:
    """(observation dim, stored action width) of a task's env, made once per process."""
    env = make_env(get_task(task_name))
    try:
        return int(env.observation_space.shape[0]), action_dim(env.action_space)
    finally:
        env.close()


MAX_SEED = 2**32 - 1  # numpy's and gymnasium's seeds are 32-bit


def check_seed(seed: Any) -> None:
    """Seeds are integers in [0, 2**32 - 1]: what numpy, torch and gymnasium all accept."""
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed <= MAX_SEED:
        raise UserError(f"--seed must be an integer in [0, {MAX_SEED}], got {seed!r}")


def _block(merged: dict, name: str) -> dict:
    """Pop the `sac:` or `run:` block; a scalar there (`--set sac=3`) is a one-line error."""
    value = merged.pop(name, None)
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise UserError(f"{name} must be a mapping of {name} settings (e.g. --set {name}.KEY=VALUE), got {value!r}")
    return value
