"""Reward transfer: a learned reward, frozen, trains a fresh SAC policy in a task with altered dynamics
(PIRO's case: reward learned in LunarLander, policy trained with stochastic wind), evaluated on that task's
true reward beside SAC trained on the true reward and the task's own expert.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from irlbench.common.config import deep_merge
from irlbench.common.errors import UserError
from irlbench.common.files import atomic_write
from irlbench.data.files import task_normaliser
from irlbench.envs import get_task, make_env
from irlbench.run.build import load_run
from irlbench.run.folder import RunFolder
from irlbench.run.trainer import run_experiment

if TYPE_CHECKING:
    pass


def rollout_xy(algo, env, episodes: int, seed: int, dims: tuple[int, int] = (0, 1)) -> list[np.ndarray]:
    """Deterministic episodes of a trained policy: the two observation dimensions `dims` at each step."""
    paths = []
    for i in range(episodes):
        obs, _ = env.reset(seed=seed + i)
        xs = [obs[list(dims)]]
        done = False
        while not done:
            obs, _, terminated, truncated, _ = env.step(algo.act(obs, deterministic=True))
            xs.append(obs[list(dims)])
            done = terminated or truncated
        paths.append(np.asarray(xs))
    return paths


def plot_trajectories(groups: dict[str, list[np.ndarray]], labels: tuple[str, str], title: str, out: Path) -> Path:
    """Each policy's trajectories in the first two observation coordinates, one colour per policy."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.5, 4.5))
    for (name, paths), color in zip(groups.items(), plt.rcParams["axes.prop_cycle"].by_key()["color"]):
        for k, p in enumerate(paths):
            ax.plot(p[:, 0], p[:, 1], color=color, alpha=0.8, lw=1.2, label=name if k == 0 else None)
            ax.plot(p[-1, 0], p[-1, 1], "o", color=color, ms=4)
    ax.set_xlabel(labels[0])
    ax.set_ylabel(labels[1])
    ax.set_title(title, fontsize=10)
    ax.legend(fontsize=8)
    fig.tight_layout()
    atomic_write(out, lambda f: fig.savefig(f, format="png", dpi=120), binary=True)
    plt.close(fig)
    return out


def run_transfer(source: Path, env: str, seed: int, overrides: dict, steps: int | None, suite: str | None,
                 results: Path, checkpoint: str = "final", baseline: bool = False, episodes: int = 5,
                 progress: bool = True, argv: list[str] | None = None) -> dict:
    """`irlbench transfer`: SAC on the frozen learned reward of the run in `source`, in task `env` (and with
    `baseline` SAC on env's true reward), their final returns beside the expert's, a figure of their
    trajectories; writes transfer.json and trajectories.png into the transfer run's folder, prints a summary."""
    if not RunFolder(source).has_run():
        raise UserError(f"--from {source}: not a run folder (no {RunFolder.CONFIG}); expected e.g. "
                        "results/runs/piro/<task>/seed0")
    stored = RunFolder(source).config()
    if "reward_from" in overrides or "reward_from_best" in overrides:
        raise UserError("--set reward_from / reward_from_best are what --from / --checkpoint give; leave them out")
    suite = suite or f"transfer/{stored['algo']}-{stored['task']}-seed{stored['seed']}"
    runs = {"transfer (learned reward)": run_experiment(
        "sac", env, seed, deep_merge(overrides, {"reward_from": str(source), "reward_from_best": checkpoint == "best"}),
        steps, suite, results, progress=progress, argv=argv)}
    if baseline:
        runs["SAC on the true reward"] = run_experiment("sac", env, seed, overrides, steps, f"{suite}/true-reward",
                                                        results, progress=progress)
    task = get_task(env)
    summary: dict = {"source": str(source), "source_algo": stored["algo"], "source_task": stored["task"],
                     "source_checkpoint": checkpoint, "target_task": env, "seed": seed, "policies": {}}
    print(f"\nReward of {stored['algo']} learned on {stored['task']} ({checkpoint}), policy trained on {env} "
          f"(final deterministic evaluation, true reward of {env}):")
    for name, (folder, rows) in runs.items():
        last = rows[-1]
        summary["policies"][name] = {"folder": str(folder), "return_mean": float(last["return_mean"]),
                                     "return_std": float(last["return_std"]), "env_steps": int(last["env_steps"])}
        print(f"  {name:<28} {float(last['return_mean']):9.1f} ± {float(last['return_std']):.1f}  ({folder})")
    expert = task_normaliser(task)
    if expert is not None and expert == expert:  # NaN: demos without a recorded expert return
        summary["policies"]["expert of the target task"] = {"return_mean": expert}
        print(f"  {'expert of the target task':<28} {expert:9.1f}  (envs/experts/{env})")
    groups = {name: rollout_xy(load_run(folder).algorithm, make_env(task), episodes, seed=1000)
              for name, (folder, _) in runs.items()}
    labels = (task.obs_labels[0], task.obs_labels[1]) if len(task.obs_labels) >= 2 else ("obs[0]", "obs[1]")
    out = RunFolder(runs["transfer (learned reward)"][0])
    figure = plot_trajectories(groups, labels, f"{stored['algo']} reward from {stored['task']}\n-> policy in {env}",
                               out.trajectories_path)
    summary["figure"] = str(figure)
    print(f"trajectories: {figure}\nsummary: {out.write_transfer(summary)}")
    return summary
