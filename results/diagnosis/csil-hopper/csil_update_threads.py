"""CSIL's update time (table1 cpu settings, Hopper-v4) on 1 and 2 torch threads, taking turns on one fresh agent
whose buffer holds 20k random rows (a trained agent's update may time a little differently). Run with nothing
else on the cores:
    OMP_NUM_THREADS=2 python results/diagnosis/csil-hopper/csil_update_threads.py
Why: a CSIL run of the published sweep (one thread per run, two runs side by side) takes ~3.5 h, more than one
session on a fresh machine; `tools/published_runs.sh alone` runs one on two threads."""

from __future__ import annotations

import time

import numpy as np
import torch

from irlbench.core.resolve import resolve_config
from irlbench.run.build import build_algorithm
from irlbench.suite.specs import expand, load_suite

ROUNDS, WARMUP, TIMED = 4, 5, 40


def main() -> None:
    run = next(r for r in expand(load_suite("table1", "cpu")) if r.algo == "csil")
    cfg = resolve_config(run.algo, run.task, run.seed, run.overrides, run.steps)
    algo = build_algorithm(cfg, prepare=False).algorithm  # pretraining changes the weights, not the update's cost
    rng = np.random.default_rng(0)
    obs_dim, act_dim = algo.ctx.obs_dim, algo.ctx.act_dim
    for _ in range(20_000):
        algo.sac.buffer.add(rng.normal(size=obs_dim).astype(np.float32), rng.uniform(-1, 1, act_dim).astype(np.float32),
                            0.0, rng.normal(size=obs_dim).astype(np.float32), False)
    ms: dict[int, list[float]] = {1: [], 2: []}
    for _ in range(ROUNDS):
        for threads in ms:
            torch.set_num_threads(threads)
            for _ in range(WARMUP):
                algo.update()
            start = time.perf_counter()
            for _ in range(TIMED):
                algo.update()
            ms[threads].append((time.perf_counter() - start) / TIMED * 1000)
    for threads, times in ms.items():
        print(f"threads {threads}: {np.median(times):.1f} ms per update (rounds {', '.join(f'{t:.1f}' for t in times)})")
    print(f"ratio 1-thread / 2-thread: {np.median(ms[1]) / np.median(ms[2]):.2f}")


if __name__ == "__main__":
    main()
