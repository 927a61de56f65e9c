"""A suite = a matrix of (algo, task, seed) runs, read from tables/<suite>.yaml, at a scale.

Runs already complete are skipped and interrupted ones resume (each run folder resumes
itself), so a sweep can be stopped and restarted at will. Backends: `local`, a process pool on
this machine (one torch thread per run), and `ray`, the same runs as Ray tasks on a local
instance or an existing cluster (`RAY_ADDRESS`). A Ray task needs no shared storage: the driver sends it
the run folder's files it holds (so an interrupted run resumes from its checkpoint), the task runs in a
scratch folder of its node and returns every file of the folder, and the driver writes them into its
results folder (`_run_shipped`). A task whose node dies is retried by Ray from what the driver sent: that
run restarts from its last collected checkpoint (or from scratch), and the same seed gives the same rows.
"""

from __future__ import annotations

import os
import tempfile
from concurrent.futures import ProcessPoolExecutor, as_completed
from multiprocessing import get_context
from pathlib import Path

from tqdm.auto import tqdm

from irlbench.common.errors import UserError, one_line
from irlbench.common.files import RunInUseError, atomic_write
from irlbench.core.algorithm import Algorithm
from irlbench.core.registry import get_algorithm_entry, load_algorithm_class
from irlbench.run.folder import RunFolder
from irlbench.run.trainer import DivergenceError, run_experiment
from irlbench.sac.runtime import configure_process
from irlbench.suite import reaper
from irlbench.suite.specs import RunSpec, SuiteSpec, expand, select_runs

# Outcomes of one run in a sweep: "ok", "skipped (running elsewhere)", "diverged: ..." or "failed: ...".
SKIPPED = "skipped (running elsewhere)"


def _run_one(spec: RunSpec, suite: str, results_root: str, wait: bool = False) -> tuple[RunSpec, str]:
    """One run of a sweep; never raises (a failure is the outcome, and the run folder's status says why)."""
    os.environ["OMP_NUM_THREADS"] = "1"

    configure_process(threads=1)

    try:
        if wait:  # wait for the process running it elsewhere to let go; then it resumes or returns finished
            with RunFolder.of(Path(results_root), suite, spec.algo, spec.task, spec.seed).lock(wait=True):
                pass
        run_experiment(spec.algo, spec.task, spec.seed, spec.overrides, spec.steps, suite, Path(results_root), progress=False)
        return spec, "ok"
    except RunInUseError:
        return spec, SKIPPED
    except DivergenceError as exc:
        return spec, f"diverged: {one_line(exc)}"
    except Exception as exc:  # one crash never stops the sweep
        _record_early_failure(RunFolder.of(Path(results_root), suite, spec.algo, spec.task, spec.seed), one_line(exc))
        return spec, f"failed: {one_line(exc)}"


def folder_files(rf: RunFolder) -> dict[str, bytes]:
    """Every plain file of a run folder (checkpoints and logs; not the lock, temp files or tensorboard/): what a
    Ray task on another node needs to resume the run where the driver's copy stands."""
    if not rf.path.is_dir():
        return {}
    return {p.name: p.read_bytes() for p in sorted(rf.path.iterdir())
            if p.is_file() and not p.name.startswith(".")}


def store_folder_files(rf: RunFolder, files: dict[str, bytes]) -> None:
    """Write a Ray task's returned run-folder files into the driver's results folder, each atomically."""
    rf.path.mkdir(parents=True, exist_ok=True)
    for name, data in files.items():
        if "/" in name or name.startswith("."):
            raise UserError(f"a Ray task returned the file name {name!r}, which is no run-folder file")
        atomic_write(rf.path / name, lambda f, data=data: f.write(data), binary=True)


def _run_shipped(spec: RunSpec, suite: str, files: dict[str, bytes]) -> tuple[RunSpec, str, dict[str, bytes]]:
    """One run as a Ray task on any node, without shared storage: in a scratch results folder of that node,
    seeded with the driver's files of the run folder; returns the outcome and the folder's files."""
    with tempfile.TemporaryDirectory(prefix="irlbench-ray-") as scratch:
        rf = RunFolder.of(Path(scratch), suite, spec.algo, spec.task, spec.seed)
        store_folder_files(rf, files)
        _, outcome = _run_one(spec, suite, scratch)
        return spec, outcome, folder_files(rf)


def _record_early_failure(rf: RunFolder, reason: str) -> None:
    """A run that failed before its folder held a config (bad demos, a bad setting) leaves its reason in
    its status, so tables and reports name the error; a later sweep starts it afresh."""
    if rf.has_run():
        return  # the trainer recorded the failure itself
    try:
        rf.set_status("failed", reason=reason)
    except OSError:
        pass  # an unwritable results folder: the sweep's own output names the failure


def summarise(results: list[tuple[RunSpec, str]]) -> dict[str, int]:
    """Counts of the outcomes: ok / diverged / failed / skipped."""
    kinds = {"ok": 0, "diverged": 0, "failed": 0, "skipped": 0}
    for _, outcome in results:
        kinds["ok" if outcome == "ok" else outcome.split(":")[0].split(" ")[0]] += 1
    return kinds


# -- re-optimisation: a fresh SAC on each learned reward, frozen (issue 24) ------------------------------
REOPT_SUFFIX = "-reopt"  # results/<suite>-reopt/<method>/sac/<task>/seed<k>


def learns_reward(algo: str) -> bool:
    """Whether a method's runs leave a reward to re-optimise: it defines `reward` (learned or implied: IQ-Learn's
    Q - gamma V', CSIL's coherent reward, MM's cost, a discriminator's) from demos (SAC on the true reward has
    nothing learned to re-optimise), and is not tabular (the grid table re-optimises tabular rewards exactly)."""
    cls = load_algorithm_class(algo)
    return cls.needs_demos and not get_algorithm_entry(algo).tabular and cls.reward is not Algorithm.reward


def reoptimisation_runs(suite: SuiteSpec, results_root: Path) -> tuple[list[RunSpec], list[str]]:
    """SAC runs on the frozen final reward of each finished run of a reward-learning method of the suite, in
    the same task and seed, with the same budget (the source run's run.total_steps: env steps of SAC, which
    for the sample-based IRL family is what its budget counts too) and evaluation schedule, the task's SAC
    settings. Returns them and the source runs not finished yet (not re-optimised)."""
    runs, unfinished = [], []
    for spec in expand(suite):
        if not learns_reward(spec.algo):
            continue
        rf = RunFolder.of(Path(results_root), suite.name, spec.algo, spec.task, spec.seed)
        if (rf.status() or {}).get("status") != "complete":
            unfinished.append(f"{spec.algo} {spec.task} seed {spec.seed}")
            continue
        folder, stored = rf.path, rf.config()["run"]
        schedule = {k: stored[k] for k in ("eval_every", "eval_episodes") if k in stored}
        runs.append(RunSpec("sac", spec.task, spec.seed, int(stored["total_steps"]),
                            {"reward_from": str(folder.resolve()), "run": schedule},
                            suite=f"{suite.name}{REOPT_SUFFIX}/{spec.algo}"))
    return runs, unfinished


def run_reoptimisation(suite: SuiteSpec, results_root: Path, workers: int = 1,
                       backend: str = "local") -> tuple[list[tuple[RunSpec, str]], list[str]]:
    """`irlbench sweep --reoptimise`: the re-optimisation runs of the suite's finished runs (resumable and
    skipped when finished, as any run), with their outcomes, and the source runs not finished yet."""
    runs, unfinished = reoptimisation_runs(suite, results_root)
    return _run_all(runs, suite, results_root, workers, backend), unfinished


def run_suite(suite: SuiteSpec, results_root: Path, workers: int = 1, backend: str = "local",
              wait: bool = False, only: list[str] | None = None) -> list[tuple[RunSpec, str]]:
    """Every run of the suite (or those `only` names, select_runs), with its outcome; with `wait`, runs held
    by another process are waited for at the end (and then resume or return finished) instead of being skipped."""
    results = _run_all(select_runs(expand(suite), only or []), suite, results_root, workers, backend)
    if wait:
        held = [spec for spec, outcome in results if outcome == SKIPPED]
        root = str(Path(results_root).resolve())
        results = [r for r in results if r[1] != SKIPPED] + [_run_one(spec, spec.suite or suite.name, root, wait=True)
                                                             for spec in held]
    return results


def _run_all(runs: list[RunSpec], suite: SuiteSpec, results_root: Path, workers: int,
             backend: str) -> list[tuple[RunSpec, str]]:

    results = []
    bar = tqdm(total=len(runs), desc=f"suite {suite.name}", unit="run")
    root = str(Path(results_root).resolve())
    if backend == "ray":
        results = _run_ray(runs, suite.name, root, workers, bar)
    elif backend != "local":
        raise UserError(f"unknown backend {backend!r}; accepted: local, ray")
    elif workers <= 1:
        for spec in runs:
            results.append(_run_one(spec, spec.suite or suite.name, root))
            bar.update(1)
    else:
        with ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn")) as pool:
            futures = {pool.submit(_run_one, spec, spec.suite or suite.name, root): spec for spec in runs}
            for fut in as_completed(futures):
                try:
                    results.append(fut.result())
                except Exception as exc:  # the worker process itself died (killed, out of memory)
                    results.append((futures[fut], f"failed: worker process died ({one_line(exc)})"))
                bar.update(1)
    bar.close()
    return results


def _run_ray(runs: list[RunSpec], suite: str, root: str, workers: int, bar) -> list[tuple[RunSpec, str]]:
    try:
        import ray
    except ImportError:
        raise UserError("the ray backend needs Ray: pip install 'irlbench[ray]'") from None

    address = os.environ.get("RAY_ADDRESS")
    started = not ray.is_initialized()
    # a local instance started here dies with this process, even a SIGKILLed one (irlbench/suite/reaper.py)
    watchdog = reaper.start() if started and not address else None
    if started:
        # without RAY_ADDRESS a new local instance, even where a `ray start` left /tmp/ray/ray_current_cluster
        # behind (ray.init() would try to join that cluster and refuse num_cpus)
        kwargs = {"address": address} if address else {"address": "local", "num_cpus": max(1, workers),
                                                        "include_dashboard": False}
        ray.init(ignore_reinit_error=True, log_to_driver=False, **kwargs)
    try:
        task = ray.remote(num_cpus=1)(_run_shipped)
        pending = {}
        for spec in runs:
            folder = RunFolder.of(Path(root), spec.suite or suite, spec.algo, spec.task, spec.seed)
            pending[task.remote(spec, spec.suite or suite, folder_files(folder))] = (spec, folder)
        results = []
        while pending:
            done, _ = ray.wait(list(pending), num_returns=1)
            spec, folder = pending.pop(done[0])
            try:
                _, outcome, files = ray.get(done[0])
                store_folder_files(folder, files)
            except Exception as exc:  # the task's retries ran out (its nodes died), or it could not be collected
                outcome = f"failed: Ray task lost ({one_line(exc)})"
            results.append((spec, outcome))
            bar.update(1)
        return results
    finally:
        if started:
            ray.shutdown()
        if watchdog is not None:
            watchdog.kill()
            watchdog.wait()
