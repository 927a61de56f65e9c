"""The shared trainer loop: iterate the algorithm, evaluate on schedule, checkpoint, write rows.

    resolve config (irlbench.core.resolve) -> build envs, demos, algorithm -> [resume from checkpoint] ->
    loop: algorithm.train_iteration -> (evaluate -> append row) -> (checkpoint) -> done

Every algorithm runs through `Trainer`, so every run folder has the same files; irlbench.run.folder.RunFolder
names them and does every write (the trainer says what and when).
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import numpy as np
import torch
from tqdm.auto import tqdm

from irlbench.common.config import same_config
from irlbench.common.errors import UserError, one_line
from irlbench.core.algorithm import Algorithm
from irlbench.core.resolve import ResolvedConfig, resolve_config
from irlbench.data.demos import normaliser_return
from irlbench.data.evaluate import EvalResult, normalised_score
from irlbench.envs.tabular import demonstrator_policy
from irlbench.run.build import build_algorithm
from irlbench.run.folder import RunFolder, run_metadata
from irlbench.run.recovery import grid_recovery_report, learned_state_reward, visitation_report
from irlbench.run.scalars import ScalarLog
from irlbench.sac.native import enabled as native_kernels_enabled  # the SAC update's C++ path: other rounding

DEFAULT_RESULTS = Path("results")
DIVERGENCE_BOUND, DIVERGENCE_PATIENCE = 1e10, 3
# a checkpoint's counters and their types (checked on resume: a damaged one is a one-line error)
COUNTERS: dict[str, type | tuple[type, ...]] = {"progress": int, "env_steps": int, "updates": int, "iteration": int,
                                                "rows": int, "wall_s": (int, float)}  # run.divergence_bound / _patience when left at None


class DivergenceError(UserError):
    """A loss or reward became NaN/inf; the run stops and keeps its last good checkpoint."""


def _finite(metrics: dict[str, float]) -> None:
    bad = [k for k, v in metrics.items() if isinstance(v, float) and not math.isfinite(v)]
    if bad:
        raise DivergenceError(f"training diverged: {', '.join(bad)} became NaN or inf")


# settings that change what is logged or how often the trainer is called back, not what is learned
LOGGING_ONLY = {"run": ("tensorboard", "chunk")}
# how the task's expert is trained: the demos a run reads are checked on their own (check_task), so a change
# of the expert's recipe (a new expert) does not make stored runs incomparable by itself
NOT_COMPARED = {"task_spec": ("expert",)}
# settings added after runs were stored, with the value that is what the code did before them: a stored config
# without the key and today's at that value are the same settings (same_config already passes added keys that
# are off: None, False, empty)
ADDED_WITH_DEFAULT = {"task_spec": {"actions": "box"}}  # issue 52: every task was a box task before


def comparable(config: dict) -> dict:
    """A run config without its logging-only settings (switching TensorBoard on resumes a run, not refuses it) and
    without later-added settings at the value that reproduces the code before them."""
    out = dict(config)
    for block, keys in {**LOGGING_ONLY, **NOT_COMPARED}.items():
        if isinstance(out.get(block), dict):
            out[block] = {k: v for k, v in out[block].items() if k not in keys}
    for block, defaults in ADDED_WITH_DEFAULT.items():
        if isinstance(out.get(block), dict):
            out[block] = {k: v for k, v in out[block].items() if not (k in defaults and v == defaults[k])}
    return out


class Trainer:
    def __init__(self, cfg: ResolvedConfig, folder: Path, progress: bool = True, argv: list[str] | None = None):
        self.cfg, self.progress, self.argv = cfg, progress, argv
        self.run_folder = RunFolder(folder)
        self.folder = self.run_folder.path
        self.scalars: ScalarLog | None = None

    # -- setup ---------------------------------------------------------------------------
    def _build(self) -> Algorithm:
        # unprepared: a resume loads its checkpoint instead, a new run prepares once its folder is written
        self.built = build_algorithm(self.cfg, prepare=False)
        self.eval_env, self.random_return, self.expert_return = (self.built.eval_env, self.built.random_return,
                                                                 self.built.expert_return)
        return self.built.algorithm

    @staticmethod
    def _demo_metadata(algo: Algorithm) -> dict:
        """Which demo episodes the run was handed, how they were chosen and which actions they hold."""
        demos = algo.ctx.demos
        if demos is None:
            return {}
        m = demos.meta
        training = m.get("expert_training") or {}
        return {"demos": {"episodes": m.get("selected_episodes", list(range(demos.n_episodes)))[:demos.n_episodes],
                          "selection": m.get("selection"), "actions": m.get("executed_actions_replaced_by")
                          or m.get("executed_actions", "executed"), "return_mean": float(demos.episode_returns().mean()),
                          # the normaliser of every score the run writes, and which expert it is: a table built later,
                          # after the task's expert was replaced, still names the expert these scores refer to
                          "expert_return_mean": m.get("expert_return_mean"),
                          "random_return_mean": m.get("random_return_mean"),
                          "normalised_by": normaliser_return(m),  # the selection pool's mean (data.normaliser_return)
                          "expert": {k: training[k] for k in ("algo", "seed", "steps") if k in training}}}

    def _check_same_demos(self, algo: Algorithm) -> None:
        """A run goes on only with the demos it started with: the task's expert may have been replaced since (its
        scores would then be normalised by two experts, half of its training on each). Folders written before
        runs recorded their demos are not checked."""
        started = (self.run_folder.meta() or {}).get("demos")
        now = self._demo_metadata(algo).get("demos")
        if not isinstance(started, dict) or now is None:
            return
        keys = ("expert_return_mean", "expert", "episodes", "actions")
        if any(json.dumps(started.get(k)) != json.dumps(now.get(k)) for k in keys if k in started):
            def said(d: dict) -> str:
                expert = " ".join(str(v) for v in (d.get("expert") or {}).values())
                return f"expert return {d.get('expert_return_mean')}{f' ({expert})' if expert else ''}"
            raise UserError(f"{self.folder} was started on other demos ({said(started)}) than {self.cfg.task.name} "
                            f"has now ({said(now)}); remove the folder to run it again on today's demos")

    def _check_folder(self) -> str:
        """'fresh', 'resume' or 'complete'; a folder holding another config is refused."""
        rf = self.run_folder
        if not rf.has_run():
            return "fresh"
        if not same_config(comparable(rf.config()), comparable(self.cfg.to_dict())):
            raise UserError(f"{self.folder} holds a run with a different config; use another --suite or remove it")
        if (rf.status() or {}).get("status") == "complete":
            return "complete"
        return "resume" if rf.has_checkpoint() else "fresh"

    # -- loop ----------------------------------------------------------------------------
    def run(self) -> list[dict]:
        # Bad input (demos, config) fails here, before the run folder is created.
        """Run (or resume, or return a finished) run to its budget; returns its evaluation rows."""
        rf = self.run_folder
        algo = None if rf.has_run() else self._build()
        with rf.lock():
            rf.remove_stale_temp_files()
            mode = self._check_folder()
            if mode == "complete":
                rows = rf.eval_rows()
                if not rows:
                    raise UserError(f"{rf.evals_path}: the run is marked complete but has no evaluation "
                                    "rows (a damaged folder); remove the run folder to run it again")
                return rows
            counters = {"progress": 0, "env_steps": 0, "updates": 0, "iteration": 0, "wall_s": 0.0, "rows": 0}
            try:
                algo = algo or self._build()
                if mode == "resume":
                    self._check_same_demos(algo)
                    counters = self._load_checkpoint(algo)
                else:
                    rf.start(self.cfg.to_dict(), {**run_metadata(self.argv), **self._demo_metadata(algo),
                                                  "native_kernels": native_kernels_enabled()})
                rf.set_status("running")
                if mode != "resume":
                    algo.prepare(progress=self.progress)
                self.scalars = ScalarLog(rf.tensorboard_dir, int(counters["progress"]) + 1 if mode == "resume" else None) \
                    if self.cfg.run.tensorboard else None
                try:
                    self._loop(algo, counters)
                finally:
                    if self.scalars is not None:
                        self.scalars.close()
            except DivergenceError as exc:
                rf.set_status("diverged", reason=str(exc), **counters)
                raise
            except KeyboardInterrupt:
                rf.set_status("interrupted", **counters)
                raise
            except Exception as exc:  # any failure is recorded with its reason; the caller decides what follows
                if rf.has_run():
                    rf.set_status("failed", reason=one_line(exc), **counters)
                raise
            rf.set_status("complete", **counters)
            return rf.eval_rows()

    def _loop(self, algo: Algorithm, c: dict) -> None:
        run = self.cfg.run
        every_ckpt = run.checkpoint_every or run.eval_every
        start = time.perf_counter() - c["wall_s"]
        bar = tqdm(total=run.total_steps, initial=c["progress"], disable=not self.progress, dynamic_ncols=True,
                   desc=f"{self.cfg.algo} {self.cfg.task.name} s{self.cfg.seed}", mininterval=1.0,
                   unit="upd" if algo.offline else "step", unit_scale=True)
        self.best_return = max((float(r["return_mean"]) for r in self.run_folder.eval_rows()),
                               default=-np.inf) if c["rows"] else -np.inf
        self._over_bound = 0
        if c["progress"] == 0 and c["rows"] == 0:
            self._evaluate(algo, c, time.perf_counter() - start, bar)
        while c["progress"] < run.total_steps:
            next_eval = (c["progress"] // run.eval_every + 1) * run.eval_every
            next_ckpt = (c["progress"] // every_ckpt + 1) * every_ckpt
            limit = min(next_eval, next_ckpt, run.total_steps) - c["progress"]
            info = algo.train_iteration(limit)
            if info.steps <= 0 or info.steps > limit:
                raise RuntimeError(f"{self.cfg.algo}.train_iteration advanced {info.steps} steps, allowed 1..{limit}")
            _finite(info.metrics)
            self._check_bound(info.metrics)
            c["progress"] += info.steps
            c["env_steps"] += info.env_steps
            c["updates"] += info.updates
            c["iteration"] += 1
            bar.update(info.steps)
            self._append_metrics({"iteration": c["iteration"], "progress": c["progress"], **info.metrics})
            if self.scalars is not None:
                self.scalars.training(info.metrics, c["progress"])
            if c["progress"] % run.eval_every == 0 or c["progress"] >= run.total_steps:
                self._evaluate(algo, c, time.perf_counter() - start, bar)
            if c["progress"] % every_ckpt == 0 or c["progress"] >= run.total_steps:
                c["wall_s"] = time.perf_counter() - start
                self._save_checkpoint(algo, c)
        bar.close()

    def _check_bound(self, metrics: dict[str, float]) -> None:
        """Finite divergence: a metric above run.divergence_bound in magnitude for run.divergence_patience
        iterations in a row (a critic loss of 1e32 is finite and meaningless)."""
        run = self.cfg.run
        bound = run.divergence_bound if run.divergence_bound is not None else DIVERGENCE_BOUND
        patience = run.divergence_patience if run.divergence_patience is not None else DIVERGENCE_PATIENCE
        over = {k: v for k, v in metrics.items() if isinstance(v, (int, float)) and abs(v) > bound}
        self._over_bound = self._over_bound + 1 if over else 0
        if self._over_bound >= patience:
            name, value = max(over.items(), key=lambda kv: abs(kv[1]))
            raise DivergenceError(f"training diverged: {name} = {value:.3g}, above the bound {bound:g} "
                                  f"(run.divergence_bound) for {patience} iterations in a row")

    def evaluation(self, algo: Algorithm) -> EvalResult:
        """The run's evaluation episodes of the algorithm's current policy (lock-step where it acts on batches)."""
        assert algo is self.built.algorithm
        return self.built.evaluation()

    def _evaluate(self, algo: Algorithm, c: dict, wall_s: float, bar) -> None:
        run = self.cfg.run
        result = self.evaluation(algo)
        row = {"algo": self.cfg.algo, "task": self.cfg.task.name, "seed": self.cfg.seed, "iteration": c["iteration"],
               "env_steps": c["env_steps"], "updates": c["updates"], "wall_s": round(wall_s, 3),
               "return_mean": result.return_mean, "return_std": result.return_std,
               "length_mean": float(result.lengths.mean()),
               "normalised": normalised_score(result.return_mean, self.random_return, self.expert_return),
               "n_episodes": run.eval_episodes, "deterministic": run.deterministic_eval}
        self.run_folder.append_eval(row)
        c["rows"] += 1
        if self.scalars is not None:
            self.scalars.evaluation(row, c["progress"])
        if run.keep_best and result.return_mean > self.best_return:
            self.best_return = result.return_mean
            self._save_checkpoint(algo, c, best=True)
        if hasattr(self.eval_env.unwrapped, "mdp"):
            self._recovery(algo, c)
        bar.set_postfix(ret=f"{result.return_mean:.1f}", norm=f"{row['normalised']:.2f}")

    def _recovery(self, algo: Algorithm, c: dict) -> None:
        """Tasks with an exactly known reward: how well the learned reward matches it; the zone arena of real
        trajectories (no true reward): how well the policy's zone visitation matches the animals'."""
        grid, temperature = self.eval_env.unwrapped, self.cfg.task.expert.temperature
        where = {"iteration": c["iteration"], "progress": c["progress"], "env_steps": c["env_steps"]}
        if hasattr(grid, "real_visitation"):
            self.run_folder.append_log(RunFolder.VISITATION, {**where, **visitation_report(algo, grid, self.cfg.seed)})
            return
        report = grid_recovery_report(algo, grid, self.cfg.task.horizon, temperature)
        if report is None:
            return
        self.run_folder.append_log(RunFolder.RECOVERY, {**where, **report})
        reward = learned_state_reward(algo, grid, demonstrator_policy(grid.mdp, temperature))
        if reward is None:
            return
        self.run_folder.save_reward_map(reward)

    def _append_metrics(self, row: dict) -> None:
        self.run_folder.append_log(RunFolder.METRICS, row)

    # -- checkpoints ---------------------------------------------------------------------
    def _save_checkpoint(self, algo: Algorithm, c: dict, best: bool = False) -> None:
        state = {"algorithm": algo.state_dict(), "counters": dict(c), "torch_rng": torch.get_rng_state()}
        self.run_folder.save_checkpoint(state, best)

    def _load_checkpoint(self, algo: Algorithm) -> dict:
        state = self.run_folder.load_checkpoint()
        path = self.run_folder.checkpoint_path()
        saved = state.get("counters") if isinstance(state, dict) else None
        counters: dict = saved if isinstance(saved, dict) else {}
        bad = [k for k in COUNTERS if not isinstance(counters.get(k), COUNTERS[k])
               or isinstance(counters[k], bool) or counters[k] < 0]
        if bad:  # checked before any state is restored: a damaged checkpoint leaves the algorithm as built
            raise UserError(f"{path}: damaged counters ({', '.join(f'{k}={counters.get(k)!r}' for k in bad)}; "
                            "expected non-negative numbers); remove it to restart the run")
        try:
            algo.load_state_dict(state["algorithm"])
            torch.set_rng_state(state["torch_rng"])
            counters = dict(counters)
        except (KeyError, TypeError, ValueError, RuntimeError) as exc:
            raise UserError(f"{path}: a checkpoint of another run or version "
                            f"({one_line(exc)}); remove it to restart the run") from None
        # rows appended after the checkpoint are recomputed by the resumed run
        self.run_folder.cut_back(counters["rows"], counters["iteration"])
        return counters


def run_experiment(algo: str, task: str, seed: int = 0, overrides: dict | None = None, steps: int | None = None,
                   suite: str = "runs", results_root: Path = DEFAULT_RESULTS, progress: bool = True,
                   argv: list[str] | None = None, algo_yaml: Path | None = None) -> tuple[Path, list[dict]]:
    """Resolve a config and run it in results/<suite>/<algo>/<task>/seed<seed>."""
    cfg = resolve_config(algo, task, seed, overrides, steps, algo_yaml)
    folder = RunFolder.of(results_root, suite, algo, cfg.task.name, seed).path
    return folder, Trainer(cfg, folder, progress, argv).run()
