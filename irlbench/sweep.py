"""A suite = a matrix of (algo, task, seed) runs, read from tables/<suite>.yaml.

Runs already complete are skipped and interrupted ones resume (each run folder resumes
itself), so a sweep can be stopped and restarted at will. Local backend: a process pool,
one torch thread per run.
"""

from __future__ import annotations

import os
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from multiprocessing import get_context
from pathlib import Path

from irlbench.config import build_dataclass, load_yaml
from irlbench.errors import UserError
from irlbench.runs import REPO_ROOT

TABLES_DIR = REPO_ROOT / "tables"


@dataclass(frozen=True)
class SuiteSpec:
    name: str
    algos: tuple[str, ...]
    tasks: tuple[str, ...]
    seeds: tuple[int, ...] = (0, 1, 2)
    steps: dict = field(default_factory=dict)   # algo -> budget override (its own unit)
    overrides: dict = field(default_factory=dict)  # algo -> {key: value} as --set would give
    description: str = ""


@dataclass(frozen=True)
class RunSpec:
    algo: str
    task: str
    seed: int
    steps: int | None
    overrides: dict


def load_suite(name: str) -> SuiteSpec:
    path = TABLES_DIR / f"{name}.yaml"
    if not path.exists():
        known = sorted(p.stem for p in TABLES_DIR.glob("*.yaml"))
        raise UserError(f"unknown suite {name!r}; accepted: {', '.join(known)}")
    return build_dataclass(SuiteSpec, {"name": name, **load_yaml(path)}, where=f"suite[{name}]")


def expand(suite: SuiteSpec) -> list[RunSpec]:
    from irlbench.envs import get_task
    from irlbench.registry import get_algorithm_entry

    for algo in suite.algos:
        get_algorithm_entry(algo)
    for task in suite.tasks:
        get_task(task)
    return [RunSpec(a, t, s, suite.steps.get(a), suite.overrides.get(a, {}))
            for t in suite.tasks for a in suite.algos for s in suite.seeds]


def _run_one(spec: RunSpec, suite: str, results_root: str) -> tuple[RunSpec, str]:
    os.environ["OMP_NUM_THREADS"] = "1"
    import torch

    torch.set_num_threads(1)
    from irlbench.trainer import run_experiment

    try:
        run_experiment(spec.algo, spec.task, spec.seed, spec.overrides, spec.steps, suite, Path(results_root), progress=False)
        return spec, "ok"
    except UserError as exc:
        return spec, f"error: {exc}"


def run_suite(suite: SuiteSpec, results_root: Path, workers: int = 1) -> list[tuple[RunSpec, str]]:
    from tqdm.auto import tqdm

    runs = expand(suite)
    results = []
    bar = tqdm(total=len(runs), desc=f"suite {suite.name}", unit="run")
    if workers <= 1:
        for spec in runs:
            results.append(_run_one(spec, suite.name, str(results_root)))
            bar.update(1)
    else:
        with ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn")) as pool:
            futures = [pool.submit(_run_one, spec, suite.name, str(results_root)) for spec in runs]
            for fut in as_completed(futures):
                results.append(fut.result())
                bar.update(1)
    bar.close()
    return results
