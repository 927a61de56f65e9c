"""Pinned scores at learning budgets: every registered algorithm on a cheap task, two seeds, each its own pin.

A pin is worth something only where its method has learned: a method whose loss lost a term still
matches a pin taken before it learned anything. So every pin sits at a budget where its method
reaches at least FLOOR (expert-normalised) on a cheap task on every pinned seed, and the test checks
both the floor and the pinned value. `irlbench pin --update` is the only writer of
results/pinned/scores.json: it runs the set and records, per pin, the commit, seed and package
versions. The budgets below were measured (curves in the comments, eval every 1000 steps, seeds 0/1,
3 episodes) at the commit that set them; a new algorithm needs its own entry (tests check the set
covers the registry).

Tolerance. On the same machine and software a rerun is bit-identical; the tolerance absorbs
floating-point differences between CPUs and libraries, which RL amplifies. Two measurements set it:
the seed-to-seed spread of the pinned values (largest 0.038 piro, 0.032 ml_irl; the others <= 0.011)
and the rounding spread, `irlbench pin --spread` (each SAC-training pin re-run with SAC's autograd update
instead of its C++ kernel: the same maths, other rounding; results/pinned/spread.json, largest 0.0042 over
the default tier at d1ef956). 0.05 sits above both, so a rounding change that only re-rolls a settled run
passes while an unlearned score fails. The rounding re-run also tests the budget: at a budget where a method
has only just reached the expert, or where it oscillates, other rounding lands elsewhere (f_irl at 11000 went
0.94 -> 0.61, rank_pal at 3000 0.90 -> 0.14), so budgets sit where every run has settled and a test checks
that each default-tier pin holds in spread.json (and every entry there, slow ones included). Slow tier:
measured for every slow pin (csil's update is autograd on both paths, so its re-run is the same run); dac's
and airl's absorbing-state agents run the C++ update with the absorbing masks, which the switch turns to
autograd.
"""

from __future__ import annotations

import json
import tempfile
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from pathlib import Path

import torch

from irlbench.common.errors import UserError
from irlbench.common.files import REPO_ROOT, git_commit, package_versions, write_json
from irlbench.core.registry import ALGORITHMS
from irlbench.run.trainer import run_experiment

PINS_FILE = REPO_ROOT / "results" / "pinned" / "scores.json"
SEEDS = (0, 1)
FLOOR = 0.8         # every pin's method has learned: normalised >= FLOOR at the pinned budget, every seed
TOLERANCE = 0.05    # absolute, on the normalised score; see the module docstring
NOT_CODE = ("results/pinned", "results/bench")  # files a pin's commit may differ in: the pins, bench measurements

EVAL_EPISODES = 3
EVAL_EVERY = {"GridWorld-v0": 20}  # the pin is the last evaluation; the ones before it are kept as its curve
PEND, IP, GRID = "Pendulum-v1", "InvertedPendulum-v4", "GridWorld-v0"

# algo: (task, env steps or tabular iterations, overrides over algorithms/<algo>.yaml and the task's settings).
# Measured normalised curve (seed 0 / seed 1) in the comment; the budget is where both seeds are >= FLOOR.
BUDGETS: dict[str, tuple[str, int, dict]] = {
    # tabular (exact solvers; the seed only moves the evaluation's start states)
    "maxent_irl": (GRID, 180, {}),        # 0.74 to 160, 0.98 from 180
    "ml_irl_tabular": (GRID, 180, {}),    # as MaxEnt: 0.98 from 180
    "trro": (GRID, 40, {}),               # 0.98 from 40
    "apprenticeship": (GRID, 80, {}),     # projection method: 0.76 0.29 0.44 0.98 at 20..80, oscillates after
    # behavioural cloning and DAgger (budget: BC gradient updates; DAgger env steps)
    "bc": (PEND, 2000, {}),
    "dagger": (PEND, 2000, {}),
    # SAC on the true reward, adversarial, Q-based
    "sac": (PEND, 6000, {}),              # seeds 0-4 swung up by 6000 (tests/test_sac_learns.py); 0.93 at 4000
    # the reference's reward net and lr (issue 49): s0 0.17 0.94 0.94 0.94 at 7000..10000, s1 0.94 0.94 0.91 0.90
    # 0.90 at 6000..10000 (0.83 at 11000-12000); under autograd rounding s0 0.94 from 8000, s1 0.94 0.91 0.91 0.83 at
    # 7000..10000, so 10000 was outside the tolerance (s1 0.901 vs 0.831) and 9000 is not. Before it (256x256 tanh,
    # lr 3e-4): 0.94 / 0.94 at 4000
    "gail": (PEND, 9000, {}),
    # s0 0.85 0.93 at 3000/4000, s1 0.80 0.94; re-pinned at c8ff8ed (hand-derived absorbing update): s0 0.67 0.90
    "dac": (PEND, 4000, {}),
    # Pendulum-v1 with the 1:1 schedule (one discriminator step per SAC step on the last 1000 agent rows; the
    # YAML's 16 steps every 1000 do not learn Pendulum, issue 20). Not InvertedPendulum-v4 at 20000, where it was
    # pinned until the rounding spread showed it unsettled: s1 1.00 with the C++ update, 0.46 under autograd
    # rounding (0.12-1.00 swings from 11000 on in both). 1:1 on Pendulum, 10 episodes: >= 0.9 from 26000 on,
    # seeds 0-2, at 8042cd8 (issue 20's note). airl.yaml's Pendulum-v1 block has since made this schedule the
    # task's default; the overrides stay, so the pin's recorded spec is unchanged.
    "airl": (PEND, 30000, {"disc_every": 1, "disc_steps": 1, "agent_window": 1000}),
    "iq_learn": (PEND, 6000, {}),         # s0 0.94 from 4000; s1 0.17 0.90 0.94 at 4000..6000
    "p2il": (PEND, 10000, {}),
    # BC pre-training (10000 steps, ~5 min) reaches 0.94 alone; online updates from 1000 env steps on. Since its
    # policy is built inside SAC (issue 19: other initialisation order, SAC's fused Adam), seed 0 dips after the
    # first online updates: s0 0.94 0.94 0.10 0.13 0.94 0.94 0.94 0.94 at 0..7000, s1 0.94 0.94 0.94 0.94 0.90
    # 0.93 0.90 0.90 (before: 3000, s0 0.94 0.94 0.64 0.94): the budget moved to 6000, where both have settled
    "csil": (PEND, 6000, {"sac": {"learning_starts": 1000}}),
    # sample-based IRL, rank game, moment matching
    # s0 0.93 from 9000, s1 0.94 from 11000; under autograd rounding s0 0.93 0.86 0.56 0.56 0.94 at 10000..14000
    # and 0.94 to 18000, s1 0.94 from 12000 (11000 was fragile: 0.61 there)
    "f_irl": (PEND, 16000, {}),
    "ml_irl": (PEND, 21000, {}),          # s0 0.93 from 18000 (issue 4's notes)
    "piro": (PEND, 12000, {}),            # s0 0.90 at 9000, s1 0.61 at 9000
    # patience 1, as table1 runs it (the reference CLI's --irl_epochs default): s0 0.86 0.90 0.94 0.94 0.91 0.90 0.94
    # at 2000..8000, s1 0.94 0.90 0.93 0.94 0.94 from 4000; autograd rounding 0.94 from 5000 (s0) and 6000 (s1).
    # With the YAML's patience 10 it oscillates (s0 0.90 -0.39 0.94 0.29 0.76 0.05 at 3000..8000): no budget holds
    "rank_pal": (PEND, 8000, {"patience": 1}),
    # s0 0.92 0.94 0.94 0.70 at 6000..9000, 0.94 from 10000; s1 0.50 0.70 0.70 0.56, 0.94 from 10000 to 15000
    "rank_ral": (PEND, 15000, {}),
    "mm": (PEND, 11000, {}),              # s0 0.93 from 9000; s1 0.90 from 8000
    "hype": (PEND, 9000, {}),             # s0 0.82 0.93 at 8000/9000; s1 0.94 from 7000
    "filter": (PEND, 12000, {}),          # 0.947 at 12000 (issue 9's notes; Pendulum state resets)
}

# Issue 52: one pin per family on a Discrete task, beside each method's pin above (a family's discrete form is its
# own code path: the categorical likelihood, the discrete SAC, the one-hot discriminator or reward, the soft-Q
# agent). Same rules: a budget where both seeds are >= FLOOR and settled. Curves: `irlbench sweep` of every
# discrete family at the task's settings (eval every 2000, 10 episodes), seeds 0 / 1, at 5619632.
CART, GRID = "CartPole-v1", "GridWorld-v0"
DISCRETE_BUDGETS: dict[str, tuple[str, int, dict]] = {
    "bc": (CART, 2000, {}),          # 1.00 / 1.00 from the first evaluation (2000 updates) to 20000
    "sqil": (CART, 6000, {}),        # s0 0.35 1.00 1.00 1.00 at 2000..8000, s1 0.46 1.00 1.00 1.00 (0.90 dips from 14000)
    "gail": (CART, 16000, {}),       # s0 1.00 from 12000; s1 0.90 0.91 0.95 0.98 0.94 at 12000..20000
    "dac": (CART, 16000, {}),        # s0 0.99 0.99 0.97 1.00 1.00 at 12000..20000; s1 0.90 0.96 1.00 0.98 0.97
    "iq_learn": (CART, 8000, {}),    # s0 1.00 at 6000..16000 (0.83 at 20000); s1 1.00 from 4000 (the soft-Q agent)
    # On the grid, the reward-learning families (on the terminating CartPole a learned reward's level decides
    # whether ending at once pays: issue 52's note). Curves: the grid suite's runs at 5619632 (20 episodes), at
    # env steps that count the reward steps' rollouts too (the budget counts policy steps: ~2/3 of them).
    "piro": (GRID, 20000, {}),       # s0 0.71 0.77 0.77 0.98 0.98 at 11k..23k; s1 0.41 0.47 0.60 0.84 0.84
    "rank_ral": (GRID, 10000, {}),   # s0 0.98 from 6k; s1 0.98 from 5k (every evaluation after)
    "mm": (GRID, 14000, {}),         # at 5 x T policy steps: s0 0.65 at 9k, 0.98 from 12k (seed 1: the pin run's)
}

# Registered methods without a pin, and why. Their code must be covered by another method's pin.
UNPINNED = {
    # PIRO as released = piro with a preset (penalty 0, 1 reward step): its losses are piro's, pinned above.
    "piro_released": "reaches >= 0.8 on seeds 0 and 1 at no common budget on a cheap task. Pendulum-v1: seed 0 "
                     "0.89-0.94 from 9000 to 16000 steps, seed 1 0.93 at 6000-8000 then 0.56-0.66 to 16000; "
                     "InvertedPendulum-v4 at 10000: seed 0 0.00 throughout, seed 1 1.00 from 9000",
}

# Pins too slow for the default test run at today's method speed (issue 25): run by `make test-all`.
# A broken loss still fails `make test`: every family is caught there by a unit test of its update direction or
# by a default-tier pin (`make mutations`, results/pinned/mutations.md). f_irl and iq_learn moved here when their
# budgets grew (f_irl 16000) and `make test` from a fresh clone reached 16 min 55 s (goal <= 15 min).
SLOW = {"airl", "dac", "hype", "filter", "p2il", "ml_irl", "piro", "rank_ral", "csil", "f_irl", "iq_learn"}


def budget(algo: str) -> tuple[str, int, dict] | None:
    """A method's pin budget: the table above for the built-in methods, else its registry entry's `pin`."""
    if algo in BUDGETS:
        return BUDGETS[algo]
    pin = ALGORITHMS[algo].pin
    return None if pin is None else (pin[0], int(pin[1]), dict(pin[2]) if len(pin) > 2 else {})


DISCRETE_SLOW = {"gail", "dac", "piro", "rank_ral", "mm"}  # discrete pins too slow for the default test run (~1-3 min a seed here)


def spec_is_slow(spec: dict) -> bool:
    """Whether a pin runs only in `make test-all` (a discrete pin: DISCRETE_SLOW; else is_slow of its method)."""
    return spec["algo"] in DISCRETE_SLOW if spec.get("discrete") else is_slow(spec["algo"])


def is_slow(algo: str) -> bool:
    """Whether a method's pins run only in `make test-all`: the slow set above, and every pin a registry entry
    brings (a new method does not lengthen the default test run until it is measured to be cheap)."""
    return algo in SLOW or algo not in BUDGETS


def pinned_runs() -> list[dict]:
    """The pinned set: one spec per (algorithm, seed), in registry order."""
    missing = sorted(a for a in set(ALGORITHMS) - set(UNPINNED) if budget(a) is None)
    if missing:
        raise UserError(f"no pin budget for {', '.join(missing)}: give its registry entry pin=(task, steps) "
                        f"(a budget where the method reaches {FLOOR} normalised on seeds {list(SEEDS)})")
    runs = []
    for algo in sorted(set(ALGORITHMS) - set(UNPINNED)):
        pinned = budget(algo)
        assert pinned is not None  # refused above
        task, steps, extra = pinned
        every = min(steps, EVAL_EVERY.get(task, 1000))
        overrides = {**extra, "run": {"eval_episodes": EVAL_EPISODES, "eval_every": every, **extra.get("run", {})}}
        runs += [{"algo": algo, "seed": seed, "task": task, "steps": steps, "overrides": overrides} for seed in SEEDS]
    for algo, (task, steps, extra) in DISCRETE_BUDGETS.items():
        every = min(steps, 2000)
        overrides = {**extra, "run": {"eval_episodes": EVAL_EPISODES, "eval_every": every, **extra.get("run", {})}}
        runs += [{"algo": algo, "seed": seed, "task": task, "steps": steps, "overrides": overrides, "discrete": True}
                 for seed in SEEDS]
    return runs


def pin_id(spec: dict) -> str:
    """The pin's name: <algo>-s<seed>, a discrete pin's <algo>@<task>-s<seed>."""
    return f"{spec['algo']}@{spec['task']}-s{spec['seed']}" if spec.get("discrete") else f"{spec['algo']}-s{spec['seed']}"


def run_pinned(spec: dict, results_root: Path, autograd: bool = False) -> dict:
    """Run one pin; `autograd` swaps SAC's C++ update for its autograd form (rounding differs, maths not)."""
    overrides = spec["overrides"]
    if autograd:
        overrides = {**overrides, "sac": {**overrides.get("sac", {}), "manual_gradients": False}}
    _, rows = run_experiment(spec["algo"], spec["task"], spec["seed"], overrides, spec["steps"], "pinned",
                             results_root, progress=False)
    last = rows[-1]
    return {**spec, "return_mean": float(last["return_mean"]), "normalised": float(last["normalised"]),
            "curve": [round(float(r["normalised"]), 3) for r in rows]}


def _run_in_worker(args: tuple[dict, bool]) -> dict:

    torch.set_num_threads(1)
    spec, autograd = args
    with tempfile.TemporaryDirectory() as tmp:
        return run_pinned(spec, Path(tmp), autograd)


def run_all(specs: list[dict], workers: int = 1, autograd: bool = False, progress: bool = True) -> list[dict]:
    """Run specs (in `workers` processes); results in the order of specs."""
    jobs = [(spec, autograd) for spec in specs]
    if workers <= 1:
        results = []
        for job in jobs:
            results.append(_run_in_worker(job))
            _report(results[-1], progress)
        return results
    with ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn")) as pool:
        results = []
        for got in pool.map(_run_in_worker, jobs):
            results.append(got)
            _report(got, progress)
        return results


def _report(got: dict, progress: bool) -> None:
    if progress:
        print(f"{pin_id(got):<20} {got['task']:<20} {got['steps']:>6} steps  normalised {got['normalised']:.4f}  "
              f"curve {' '.join(f'{v:.2f}' for v in got['curve'])}", flush=True)


def _select(only: list[str] | None) -> list[dict]:
    """The pins of the named methods (every pin of <algo>, or only its discrete one as <algo>@<task>)."""
    specs = pinned_runs()
    if not only:
        return specs
    names = lambda s: {s["algo"], *([f"{s['algo']}@{s['task']}"] if s.get("discrete") else [])}
    known = set().union(*(names(s) for s in specs))
    unknown = sorted(set(only) - known)
    if unknown:
        raise UserError(f"pin --only: unknown algorithm(s) {', '.join(unknown)}; pinned: {', '.join(sorted(known))}")
    return [s for s in specs if names(s) & set(only)]


def update(progress: bool = True, only: list[str] | None = None, workers: int = 1) -> dict:
    """Re-run the pinned set (or only the named algorithms, keeping the other pins) and rewrite the file.
    Refuses to write a pin below FLOOR: a budget where the method has not learned is no regression pin."""
    specs = _select(only)
    commit, versions = git_commit(ignore=NOT_CODE), package_versions()
    fresh = {pin_id(g): {**g, "commit": commit, "versions": versions} for g in run_all(specs, workers, progress=progress)}
    low = {k: v for k, v in fresh.items() if v["normalised"] < FLOOR}
    current = {pin_id(s): s for s in pinned_runs()}
    # --only keeps the other pins that still match their spec; a full re-pin keeps none
    previous = load()["scores"] if only and PINS_FILE.exists() else []
    kept = {pin_id(s): s for s in previous if {k: s.get(k) for k in current.get(pin_id(s), {})} == current.get(pin_id(s))}
    kept.update({k: v for k, v in fresh.items() if k not in low})
    order = list(current)
    data = {"versions": versions, "tolerance_normalised": TOLERANCE, "floor_normalised": FLOOR, "seeds": list(SEEDS),
            "scores": [kept[k] for k in order if k in kept]}
    write_json(PINS_FILE, data)
    if low:
        below = "; ".join(f"{k} {v['normalised']:.3f}" for k, v in low.items())
        raise UserError(f"not pinned, below the floor {FLOOR}: {below}; raise the budget in irlbench/suite/pins.py "
                        f"BUDGETS (the other pins were written)")
    return data


SPREAD_FILE = PINS_FILE.with_name("spread.json")
NO_SAC_UPDATE = {"bc", "dagger"}  # with the tabular methods: they never run SAC, so the rounding switch changes nothing


def rounding_sensitive(spec: dict) -> bool:
    """Whether swapping SAC's C++ update for its autograd form can change this pin at all."""
    # the discrete agents run through autograd whatever sac.manual_gradients says: the switch changes nothing there
    return not ALGORITHMS[spec["algo"]].tabular and spec["algo"] not in NO_SAC_UPDATE and not spec.get("discrete")


def spread(workers: int = 1, only: list[str] | None = None, progress: bool = True) -> dict:
    """Rounding spread: each pin that runs SAC re-run with SAC's autograd update (the C++ kernel's maths, other
    rounding), beside its pinned value; entries of other pins are kept while they match the pin. -> spread.json"""
    pinned = {pin_id(s): s for s in load()["scores"]}
    specs = [s for s in _select(only) if rounding_sensitive(s) and pin_id(s) in pinned]
    if not specs:
        raise UserError("pin --spread: nothing to re-run (bc, dagger and the tabular methods never train SAC, so "
                        "the rounding switch cannot change them)")
    entries = {}
    if SPREAD_FILE.exists():
        # an older file without per-pin entries is measured afresh
        entries = {k: v for k, v in load_spread().get("pins", {}).items() if k in pinned and spread_matches(v, pinned[k])}
    for again in run_all(specs, workers, autograd=True, progress=progress):
        pin = pinned[pin_id(again)]
        entries[pin_id(again)] = {"task": again["task"], "steps": again["steps"], "pinned": pin["normalised"],
                                  "pinned_commit": pin["commit"], "rerun": again["normalised"],
                                  "difference": abs(again["normalised"] - pin["normalised"]), "curve": again["curve"]}
    by_algo: dict[str, list[float]] = {}
    for s in pinned.values():
        by_algo.setdefault(s["algo"], []).append(s["normalised"])
    data = {"commit": git_commit(ignore=NOT_CODE), "tolerance_normalised": TOLERANCE,
            "pins": {k: entries[k] for k in pinned if k in entries},
            "seed_to_seed": {a: max(v) - min(v) for a, v in by_algo.items()}}
    write_json(SPREAD_FILE, data)
    return data


def spread_matches(entry: dict, pin: dict) -> bool:
    """A spread entry still describes the pin: same task, budget and pinned value."""
    return (entry.get("task"), entry.get("steps"), entry.get("pinned")) == (pin["task"], pin["steps"], pin["normalised"])


def load_spread() -> dict:
    """The rounding-spread file (results/pinned/spread.json)."""
    return json.loads(SPREAD_FILE.read_text())


def load() -> dict:
    """The pinned scores (results/pinned/scores.json)."""
    return json.loads(PINS_FILE.read_text())
