"""Pinned small-scale scores: every registered algorithm on a cheap task, small budget, fixed seed.

`irlbench pin --update` runs the set and writes results/pinned/scores.json with the commit and
package versions; tests/test_pinned.py re-runs it and fails when a score moves outside the
stated tolerance. On the same machine and software the rerun is bit-identical; the tolerance
(on the expert-normalised score) only absorbs floating-point differences between CPUs, which
RL amplifies. A moved score means behaviour changed: find out why before re-pinning.
"""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

from irlbench.registry import ALGORITHMS
from irlbench.runs import REPO_ROOT, git_commit, package_versions, write_json

PINS_FILE = REPO_ROOT / "results" / "pinned" / "scores.json"
TOLERANCE = 0.05  # absolute, on the normalised score
SEED = 0
FAST_SAC = {"hidden_sizes": [32, 32], "batch_size": 32, "learning_starts": 200}


def pinned_runs() -> list[dict]:
    """The pinned set, derived from the registry so a new algorithm is pinned automatically."""
    runs = []
    for name, entry in sorted(ALGORITHMS.items()):
        if entry.tabular:
            runs.append({"algo": name, "task": "GridWorld-v0", "steps": 60, "overrides": {"run": {"eval_every": 60}}})
        elif name == "bc":
            runs.append({"algo": name, "task": "Pendulum-v1", "steps": 500,
                         "overrides": {"updates_per_iteration": 250, "run": {"eval_every": 500, "eval_episodes": 3}}})
        elif name == "dagger":
            runs.append({"algo": name, "task": "Pendulum-v1", "steps": 500,
                         "overrides": {"round_steps": 250, "bc_updates": 100, "run": {"eval_every": 500, "eval_episodes": 3}}})
        else:
            task = "InvertedPendulum-v4" if entry.needs_sim_state else "Pendulum-v1"
            over = {"sac": FAST_SAC, "run": {"eval_every": 1000, "eval_episodes": 3}}
            if name in ("ml_irl", "piro", "piro_released", "f_irl", "rank_pal", "rank_ral", "mm", "filter", "hype"):
                over.update(policy_steps=500, agent_trajs=1)
            if name == "f_irl":
                over["disc_steps"] = 20
            if name in ("mm", "filter", "hype"):
                over["f_batch_size"] = 256
            if name == "csil":
                over.update(bc_steps=200, critic_pretrain_steps=50)
            runs.append({"algo": name, "task": task, "steps": 1000, "overrides": over})
    return runs


def run_pinned(spec: dict, results_root: Path) -> dict:
    from irlbench.trainer import run_experiment

    _, rows = run_experiment(spec["algo"], spec["task"], SEED, spec["overrides"], spec["steps"], "pinned",
                             results_root, progress=False)
    last = rows[-1]
    return {**spec, "seed": SEED, "return_mean": float(last["return_mean"]), "normalised": float(last["normalised"])}


def update(progress: bool = True, only: list[str] | None = None) -> dict:
    """Re-run the pinned set (or only the named algorithms, keeping the other pins) and rewrite the file.
    Every score records the commit that produced it; the file's `commit` is that of the last full re-pin."""
    specs = pinned_runs()
    if only:
        unknown = sorted(set(only) - {s["algo"] for s in specs})
        if unknown:
            from irlbench.errors import UserError
            raise UserError(f"pin --only: unknown algorithm(s) {', '.join(unknown)}; pinned: "
                            f"{', '.join(s['algo'] for s in specs)}")
        specs = [s for s in specs if s["algo"] in only]
    commit = git_commit()
    with tempfile.TemporaryDirectory() as tmp:
        fresh = {}
        for spec in specs:
            fresh[spec["algo"]] = {**run_pinned(spec, Path(tmp)), "commit": commit}
            if progress:
                print(f"{spec['algo']:<16} {spec['task']:<14} normalised {fresh[spec['algo']]['normalised']:.4f}", flush=True)
    if only:
        data = load()
        kept = {s["algo"]: s for s in data["scores"]}
        kept.update(fresh)  # re-pinned ones replaced, new algorithms added
        data["scores"] = [kept[name] for name in sorted(kept)]
    else:
        data = {"commit": commit, "versions": package_versions(), "tolerance_normalised": TOLERANCE,
                "seed": SEED, "scores": list(fresh.values())}
    write_json(PINS_FILE, data)
    return data


def load() -> dict:
    return json.loads(PINS_FILE.read_text())
