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
import platform
import re
import statistics
import tempfile
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field, replace
from multiprocessing import get_context
from pathlib import Path
from typing import TYPE_CHECKING, Any

from tqdm.auto import tqdm

import irlbench.tables
from irlbench.common.config import MAX_SEEDS, build_dataclass, deep_merge, load_yaml, same_config
from irlbench.common.errors import UserError, did_you_mean, one_line
from irlbench.common.files import RunInUseError, atomic_write
from irlbench.common.timing import human_duration
from irlbench.core.algorithm import Algorithm
from irlbench.core.registry import algorithm_names, get_algorithm_entry, load_algorithm_class
from irlbench.core.resolve import resolve_config
from irlbench.data.demos import DEMOS_FILE
from irlbench.data.files import demo_meta
from irlbench.envs import get_task
from irlbench.run.folder import RunFolder
from irlbench.run.trainer import DivergenceError, comparable, run_experiment
from irlbench.sac.runtime import configure_process, cpu_model
from irlbench.suite import reaper

if TYPE_CHECKING:
    import pandas as pd

# the suites and the papers' numbers: package data (tables/ of a checkout, irlbench/tables/ of a wheel)
TABLES_DIR = Path(irlbench.tables.__file__).parent
SPEED_FILE = "measured_speed.yaml"


@dataclass(frozen=True)
class ScaleSpec:
    algos: tuple[str, ...] | None = None  # replaces the suite's algorithms (a variant of some of them)
    tasks: tuple[str, ...] | None = None  # replaces the suite's tasks
    seeds: tuple[int, ...] | None = None
    steps: dict = field(default_factory=dict)  # algo (or "default") -> budget in the algorithm's unit
    overrides: dict = field(default_factory=dict)  # algo (or "default") -> settings, over the suite's
    note: str = ""  # appended to the suite's description (the table caption) at this scale


@dataclass(frozen=True)
class SuiteSpec:
    name: str
    algos: tuple[str, ...] | str          # a list, or "all" (every registered non-tabular algorithm)
    tasks: tuple[str, ...]
    seeds: tuple[int, ...] = (0, 1, 2)
    steps: dict = field(default_factory=dict)      # algo (or "default") -> budget override
    overrides: dict = field(default_factory=dict)  # algo (or "default": every algo) -> {key: value}, as --set
    description: str = ""
    groups: dict = field(default_factory=dict)     # figure name -> tasks
    paper: str | None = None                       # CSV of the paper's numbers (tables/)
    paper_columns: dict = field(default_factory=dict)  # algo -> paper column
    highlight: str | None = None                   # the Gain column's algorithm
    gain_excludes: tuple[str, ...] = ()            # columns the Gain does not compare with (the highlight's variants)
    scales: dict = field(default_factory=dict)     # scale name -> ScaleSpec fields
    tensorboard: bool = False                      # every run also writes TensorBoard scalars (run.tensorboard)

    def algo_names(self) -> list[str]:
        """The suite's algorithms, in table order."""
        return algorithm_names(include_tabular=False) if self.algos == "all" else list(self.algos)

    def at_scale(self, scale: str | None) -> SuiteSpec:
        """The suite at one of its scales (its budgets, seeds, tasks and algorithms)."""
        if scale is None:
            return self
        if scale not in self.scales:
            raise UserError(f"suite {self.name} has no scale {scale!r}; accepted: {', '.join(self.scales) or 'none'}")
        sc = build_dataclass(ScaleSpec, self.scales[scale] or {}, where=f"suite[{self.name}].scales.{scale}")
        overrides = {a: deep_merge(self.overrides.get(a, {}), sc.overrides.get(a, {}))
                     for a in {*self.overrides, *sc.overrides}}
        description = f"{self.description}. {sc.note}" if sc.note else self.description
        return replace(self, algos=sc.algos or self.algos, tasks=sc.tasks or self.tasks, seeds=sc.seeds or self.seeds,
                       steps={**self.steps, **sc.steps}, overrides=overrides, description=description)

    def overrides_for(self, algo: str) -> dict:
        """The settings a run of `algo` gets: the suite's `default` overrides, then the algorithm's own."""
        switches = {"run": {"tensorboard": True}} if self.tensorboard else {}
        return deep_merge(switches, self.overrides.get("default", {}), self.overrides.get(algo, {}))


@dataclass(frozen=True)
class RunSpec:
    algo: str
    task: str
    seed: int
    steps: int | None
    overrides: dict
    suite: str | None = None    # the results suite it writes into, when not the sweep's (a re-optimisation's)


SUITE_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")


def packaged_suite(name: str) -> Path:
    """Where the packaged suite `name` lives (it may not exist)."""
    return TABLES_DIR / f"{name}.yaml"


def suite_paper(suite: SuiteSpec) -> pd.DataFrame | None:
    """The paper's numbers a suite cites (its `paper:` CSV), or None."""
    return load_paper(TABLES_DIR / suite.paper) if suite.paper else None


def suite_names() -> list[str]:
    """The committed suites (tables/*.yaml)."""
    return sorted(p.stem for p in TABLES_DIR.glob("*.yaml") if p.name != SPEED_FILE)


def check_suite_name(name: str, nested: bool = False) -> None:
    """Suite names become folders under the results root: plain names only (`nested`: a/b for transfers),
    never absolute or with '..', so no suite writes outside the results root."""
    parts = name.split("/") if nested else [name]
    if not name or not all(SUITE_NAME.fullmatch(p) and p not in (".", "..") for p in parts):
        raise UserError(f"suite name {name!r} must be letters, digits, '_', '-' or '.'"
                        f"{' (parts joined by /)' if nested else ''}, not a path")


def is_suite_path(name: str) -> bool:
    """A suite given as a file (`--suite path/to/mine.yaml`) rather than a name of tables/."""
    return name.endswith((".yaml", ".yml")) or "/" in name or os.sep in name


def suite_file(name: str) -> Path:
    """The YAML of a suite: tables/<name>.yaml, or a user's file given by its path (the suite is then named after
    the file's stem, which names its results folder)."""
    if is_suite_path(name):
        path = Path(name).expanduser()
        if not path.is_file():
            raise UserError(f"suite file {path} does not exist; give a suite YAML's path or one of: {', '.join(suite_names())}")
        check_suite_name(path.stem)
        return path
    check_suite_name(name)
    path = TABLES_DIR / f"{name}.yaml"
    if not path.exists():
        raise UserError(f"unknown suite {name!r}{did_you_mean(name, suite_names())}; accepted: {', '.join(suite_names())} "
                        "(or a path to your own suite YAML)")
    return path


def load_suite(name: str, scale: str | None = None, n_seeds: int | None = None) -> SuiteSpec:
    """A suite by name or path, at a scale, validated (a one-line error names what is wrong)."""
    path = suite_file(name)
    name = path.stem
    data = load_yaml(path)
    if isinstance(data.get("paper"), str) and path.parent != TABLES_DIR:
        data["paper"] = str(path.parent.resolve() / data["paper"])  # a user's suite names its paper CSV beside it
    suite = build_dataclass(SuiteSpec, {"name": name, **data}, where=f"suite[{name}]")
    validate_suite(suite)
    suite = suite.at_scale(scale)
    if scale not in (None, "full"):
        suite = replace(suite, name=f"{name}-{scale}")  # results/<suite>-<scale>/: scales never mix
    if n_seeds is not None:
        if not 0 < n_seeds <= MAX_SEEDS:
            raise UserError(f"--seeds must be a positive integer up to {MAX_SEEDS:,}, got {n_seeds}")
        suite = replace(suite, seeds=tuple(range(n_seeds)))
    return suite


def _check_per_algo(mapping: Any, where: str, algos: list[str], what: str, valid, expected: str) -> None:
    """A suite's algo (or 'default') -> value mapping: known keys, each value `valid`."""
    if not isinstance(mapping, dict):
        raise UserError(f"{where} must map an algorithm (or 'default') to {what}, got {mapping!r}")
    for key, value in mapping.items():
        if key != "default" and key not in algos:
            raise UserError(f"{where}: {key!r} is not an algorithm of the suite{did_you_mean(str(key), algos)}; "
                            f"accepted: default, {', '.join(algos)}")
        if not valid(value):
            raise UserError(f"{where}.{key} must be {expected}, got {value!r}")


def _check_steps(steps: Any, where: str, algos: list[str]) -> None:
    _check_per_algo(steps, where, algos, "a budget",
                    lambda v: isinstance(v, int) and not isinstance(v, bool) and v > 0, "a positive integer budget")


def _check_overrides(overrides: Any, where: str, algos: list[str]) -> None:
    _check_per_algo(overrides, where, algos, "its settings", lambda v: isinstance(v, dict), "a mapping of settings")


def validate_suite(suite: SuiteSpec) -> None:
    """Everything a suite file says is checked when it is loaded (and so by --dry-run): algorithms, tasks,
    budgets and overrides of the suite and of every scale, used or not."""
    where = f"suite[{suite.name}]"
    for label, seeds in [("seeds", suite.seeds), *((f"scales.{n}.seeds", (sc or {}).get("seeds") or ())
                                                    for n, sc in suite.scales.items() if isinstance(sc, dict))]:
        if len(seeds) > MAX_SEEDS:
            raise UserError(f"{where}.{label} lists {len(seeds):,} seeds, above the limit {MAX_SEEDS:,} (a run folder "
                            "each, per algorithm and task)")
    if isinstance(suite.algos, str) and suite.algos != "all":
        raise UserError(f"{where}.algos must be a list of algorithms or 'all', got {suite.algos!r}")
    algos = suite.algo_names()
    for algo in algos:
        get_algorithm_entry(algo)
    for task in suite.tasks:
        get_task(task)
    _check_steps(suite.steps, f"{where}.steps", algos)
    _check_overrides(suite.overrides, f"{where}.overrides", algos)
    if suite.paper is not None:
        load_paper(TABLES_DIR / suite.paper)  # a missing or malformed paper CSV fails at load, by name
    scales = [build_dataclass(ScaleSpec, spec or {}, where=f"{where}.scales.{name}") for name, spec in suite.scales.items()]
    for sc in scales:
        for algo in sc.algos or ():
            get_algorithm_entry(algo)
    algos = list(dict.fromkeys([*algos, *(a for sc in scales for a in sc.algos or ())]))
    for name, sc in zip(suite.scales, scales):
        _check_steps(sc.steps, f"{where}.scales.{name}.steps", algos)
        _check_overrides(sc.overrides, f"{where}.scales.{name}.overrides", algos)
        for task in sc.tasks or ():
            get_task(task)
    tasks = list(dict.fromkeys([*suite.tasks, *(t for sc in scales for t in sc.tasks or ())]))
    for view, label in [(suite, where), *((suite.at_scale(n), f"{where}.scales.{n}") for n in suite.scales)]:
        for algo in view.algo_names():
            values = view.overrides_for(algo)
            compatible = [t for t in tasks if _tabular_fits(algo, t)]
            try:  # resolved exactly as the runs will resolve it: unknown keys and bad values fail now
                if values and compatible:
                    resolve_config(algo, compatible[0], 0, values)
            except UserError as exc:
                raise UserError(f"{label}.overrides.{algo}: {exc}") from None


def _tabular_fits(algo: str, task: str) -> bool:

    return get_algorithm_entry(algo).tabular == get_task(task).tabular


def expand(suite: SuiteSpec) -> list[RunSpec]:
    """The suite's runs: algorithms x tasks x seeds, with their budgets and overrides."""
    algos = suite.algo_names()
    for algo in algos:
        get_algorithm_entry(algo)
    for task in suite.tasks:
        get_task(task)
    return [RunSpec(a, t, s, suite.steps.get(a, suite.steps.get("default")), suite.overrides_for(a))
            for t in suite.tasks for a in algos for s in suite.seeds if _compatible(a, t)]


def select_runs(runs: list[RunSpec], only: list[str]) -> list[RunSpec]:
    """The runs named by `--only` patterns ALGO, ALGO:TASK or ALGO:TASK:SEED (`*` for any part), in the
    patterns' order (a queue), each run once; no patterns: all of them. A pattern naming nothing in the suite
    is refused with what the suite has."""
    if not only:
        return runs
    chosen: list[RunSpec] = []
    for pattern in only:
        parts = pattern.split(":")
        if len(parts) > 3 or not all(parts):
            raise UserError(f"--only {pattern!r}: expected ALGO, ALGO:TASK or ALGO:TASK:SEED")
        algo, task, seed = (parts + ["*", "*"])[:3]
        matches = [r for r in runs if algo in ("*", r.algo) and task in ("*", r.task) and seed in ("*", str(r.seed))]
        if not matches:
            raise UserError(f"--only {pattern!r} names no run of this suite; its algorithms: "
                            f"{', '.join(sorted({r.algo for r in runs}))}; tasks: {', '.join(sorted({r.task for r in runs}))}; "
                            f"seeds: {', '.join(str(k) for k in sorted({r.seed for r in runs}))}")
        chosen += [r for r in matches if r not in chosen]
    return chosen


def _compatible(algo: str, task: str) -> bool:
    """Tabular methods run on exact MDPs only, FILTER-like methods need simulator states in the demos: other
    pairs are skipped."""
    if get_algorithm_entry(algo).tabular and not get_task(task).tabular:
        return False  # tabular solvers run only on tasks with an exact MDP
    if not get_algorithm_entry(algo).needs_sim_state:
        return True
    meta = demo_meta(get_task(task))
    if meta is None:
        return True  # demos of MuJoCo tasks made by `irlbench expert` carry qpos/qvel
    return bool(meta.get("has_sim_state", meta.get("has_mujoco_state")))


# -- cost -----------------------------------------------------------------------------------
def speed_path() -> Path:
    """The tracked measured speeds (tables/measured_speed.yaml) the cost estimate reads."""
    return TABLES_DIR / SPEED_FILE


def measured_speed() -> dict[str, float]:
    """SAC env steps/s per task on this machine (tables/measured_speed.yaml, `irlbench bench --speed`)."""
    path = speed_path()
    return (load_yaml(path).get("env_steps_per_s", {}) or {}) if path.exists() else {}


def speed_machines() -> set[str]:
    """The machines tables/measured_speed.yaml's speeds were measured on (its `machine` stamps)."""
    path = speed_path()
    data = load_yaml(path) if path.exists() else {}
    return {str(data[k]) for k in ("machine", "method_speeds_machine") if data.get(k)}


def measured_method_speed() -> dict[str, dict[str, float]]:
    """Method -> task -> budget steps/s with evaluation (`irlbench bench --methods --update-estimates`)."""
    path = speed_path()
    return (load_yaml(path).get("method_env_steps_per_s", {}) or {}) if path.exists() else {}


def _rate(value) -> float | None:
    return float(value) if isinstance(value, (int, float)) and not isinstance(value, bool) and value > 0 else None


def run_rate(algo: str, task: str, sac: dict, methods: dict) -> tuple[float | None, str]:
    """Budget steps/s of one run and where it comes from: the method measured on the task; else its slowdown
    against SAC measured on another task, applied to SAC's speed on this one; else SAC's speed on the task."""
    sac_here = _rate(sac.get(task))
    own = methods.get(algo) or {}
    if _rate(own.get(task)):
        return _rate(own.get(task)), "method"
    for other, value in own.items():
        rate, sac_there = _rate(value), _rate(sac.get(other))
        if rate and sac_there and sac_here:
            return sac_here * rate / sac_there, "method elsewhere"
    return sac_here, "sac"


def run_progress(spec: RunSpec, suite: str, results_root: Path) -> tuple[str, int]:
    """Where a run's folder stands: ("complete", 0), ("partial", env steps or updates it resumes near: its
    last status counters, else its last evaluation row) or ("new", 0). A damaged folder counts as new: the
    run itself then names what is wrong."""
    rf = RunFolder.of(Path(results_root), spec.suite or suite, spec.algo, spec.task, spec.seed)
    try:
        status = rf.status()
    except UserError:
        return "new", 0
    if status is None:
        return "new", 0
    if status["status"] == "complete":
        return "complete", 0
    done = status.get("progress")
    if not isinstance(done, int):
        done = _last_evaluated_step(rf.evals_path)
    return "partial", max(0, done)


def recorded_expert_change(spec: RunSpec, suite: str, results_root: Path) -> str | None:
    """For a run folder whose demos (recorded in its meta.json) came from another expert than the task's committed
    one today: "expert return <then>, committed now <today>". None otherwise (no folder, not recorded, or
    demos brought with run.demos). A finished one keeps its scores, normalised by its expert; an unfinished one
    is refused on resume (Trainer._check_same_demos)."""
    if (spec.overrides.get("run") or {}).get("demos"):
        return None
    rf = RunFolder.of(Path(results_root), spec.suite or suite, spec.algo, spec.task, spec.seed)
    try:
        then = ((rf.meta() or {}).get("demos") or {}).get("expert_return_mean")
        today = (demo_meta(get_task(spec.task)) or {}).get("expert_return_mean")
    except UserError:
        return None
    if not isinstance(then, (int, float)) or not isinstance(today, (int, float)) or then == today:
        return None
    return f"expert return {then:.1f}, committed now {today:.1f}"


def recorded_config_change(spec: RunSpec, suite: str, results_root: Path) -> str | None:
    """For a run folder whose stored config.yaml is not what the run resolves to today (a setting, a method
    default or a task spec changed since): the first block that differs ("sac", "algorithm", "task_spec", ...).
    The sweep refuses such a folder, finished or not (the trainer's folder check; its scores were made under
    its own config.yaml). None: no folder, an unreadable one, or the same settings."""
    rf = RunFolder.of(Path(results_root), spec.suite or suite, spec.algo, spec.task, spec.seed)
    try:
        stored = rf.config() if rf.has_run() else None
        if not isinstance(stored, dict):
            return None
        today = resolve_config(spec.algo, spec.task, spec.seed, spec.overrides, spec.steps).to_dict()
    except UserError:
        return None
    stored, today = comparable(stored), comparable(today)
    for block in sorted(set(stored) | set(today)):
        if not same_config(stored.get(block), today.get(block)):
            return block
    return None


def _last_evaluated_step(path: Path) -> int:
    try:
        lines = path.read_text().strip().splitlines()
        header, last = lines[0].split(","), lines[-1].split(",")
        return int(last[header.index("env_steps")]) if len(lines) > 1 else 0
    except (OSError, ValueError, IndexError):
        return 0


def finished_run_rates(runs: list[RunSpec], suite: str, results_root: Path) -> dict[tuple[str, str], float]:
    """Budget steps/s of the complete runs among these that were made on this host, per (method, task): the
    median over them of progress / wall_s (status.json; wall_s counts a resumed run's segments only). They are
    the sweep's own runs on this machine at its worker count, so they time the rest of that method and task
    better than a bench measured alone or elsewhere."""
    per_cell: dict[tuple[str, str], list[float]] = {}
    for r in runs:
        rf = RunFolder.of(Path(results_root), r.suite or suite, r.algo, r.task, r.seed)
        try:
            status, meta = rf.status(), rf.meta()
        except UserError:
            continue
        if not status or status.get("status") != "complete" or not meta or meta.get("host") != platform.node():
            continue
        progress, wall = _rate(status.get("progress")), _rate(status.get("wall_s"))
        if progress and wall:
            per_cell.setdefault((r.algo, r.task), []).append(progress / wall)
    return {cell: statistics.median(rates) for cell, rates in per_cell.items()}


def estimate(runs: list[RunSpec], results_root: Path | None = None, suite: str | None = None) -> dict:
    """Env steps of the online runs and hours at this machine's measured speed of each method (SAC's speed
    for methods not measured: `irlbench bench --methods --update-estimates` measures them). With a results
    root, what its folders have already done is left out: complete runs cost nothing, partial ones their rest,
    and a method and task with complete runs made here is timed by their speed (finished_run_rates)."""
    speed, methods = measured_speed(), measured_method_speed()
    observed = finished_run_rates(runs, suite or "", results_root) if results_root is not None else {}
    at_run_speed: set[str] = set()
    env_steps, hours, unknown, offline, at_sac_speed = 0, 0.0, set(), 0, set()
    complete, partial = 0, 0
    for r in runs:
        state, done = run_progress(r, suite or "", results_root) if results_root is not None else ("new", 0)
        complete += state == "complete"
        partial += state == "partial"
        if state == "complete":
            continue
        if load_algorithm_class(r.algo).offline:
            offline += 1
            continue
        total = resolve_config(r.algo, r.task, r.seed, r.overrides, r.steps).run.total_steps  # what the run will do
        steps = max(0, total - done)
        env_steps += steps
        timed_here = (r.algo, r.task) in observed
        rate, source = (observed[(r.algo, r.task)], "finished runs") if timed_here else \
            run_rate(r.algo, r.task, speed, methods)
        if timed_here:
            at_run_speed.add(r.algo)
        if rate is not None:  # a zero or junk speed is unknown
            hours += steps / rate / 3600
            if source == "sac" and load_algorithm_class(r.algo).needs_demos:  # SAC on the true reward is what was timed
                at_sac_speed.add(r.algo)
        else:
            unknown.add(r.task)

    here = cpu_model()
    return {"runs": len(runs), "offline_runs": offline, "env_steps": env_steps, "hours": hours,
            "complete_runs": complete, "partial_runs": partial,
            "speeds_from_other_machine": sorted(m for m in speed_machines() if m != here), "this_machine": here,
            "tasks_without_speed": sorted(unknown), "methods_at_sac_speed": sorted(at_sac_speed),
            "methods_at_finished_run_speed": sorted(at_run_speed)}


def describe_cost(cost: dict, workers: int) -> str:
    """The estimate as the one line `sweep` prints (and `--dry-run` ends with)."""
    done = [f"{cost[key]} {word}" for key, word in (("complete_runs", "complete"), ("partial_runs", "to resume"))
            if cost.get(key)]
    parts, left = ([", ".join(done)] if done else []), (" left" if done else "")
    if cost["offline_runs"]:
        parts.append(f"{cost['offline_runs']} offline{left}, whose gradient updates the hours leave out")
    runs = f"{cost['runs']} run{'s' if cost['runs'] != 1 else ''}" + (f" ({'; '.join(parts)})" if parts else "")
    other = cost.get("speeds_from_other_machine")
    where = (f"the speeds measured on {' and '.join(other)} (not this machine, {cost['this_machine']}; "
             "`irlbench bench --speed --update-estimates` re-measures)" if other else "this machine's measured speed")
    line = (f"{runs}, {cost['env_steps']:,} env steps{left} of the online ones, "
            f"~{human_duration(cost['hours'])} of one core at {where} "
            f"(~{human_duration(cost['hours'] / workers)} with {workers} worker{'s' if workers > 1 else ''})")
    if cost.get("methods_at_finished_run_speed"):
        line += f"; {', '.join(cost['methods_at_finished_run_speed'])} timed by their finished runs here"
    if cost["methods_at_sac_speed"]:
        line += (f"; {', '.join(cost['methods_at_sac_speed'])} counted at SAC's speed (not measured: "
                 "`irlbench bench --methods ... --update-estimates`)")
    if cost["tasks_without_speed"]:
        line += f"; no measured speed for {', '.join(cost['tasks_without_speed'])} (run `irlbench bench --speed --update-estimates`)"
    return line


def missing_demos(runs: list[RunSpec]) -> list[str]:
    """Tasks of these runs without committed demos."""
    return sorted({r.task for r in runs if not (get_task(r.task).expert_dir / DEMOS_FILE).exists()})


# -- running ----------------------------------------------------------------------------------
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


def load_paper(path: Path) -> pd.DataFrame:
    """The paper's numbers (a CSV with a `task` column, one column per method), or a one-line UserError."""
    import pandas as pd

    try:
        paper = pd.read_csv(path, comment="#", dtype=str)
    except (OSError, ValueError, pd.errors.ParserError) as exc:
        raise UserError(f"cannot read the paper's numbers {path}: {one_line(exc)[:120]}") from None
    if "task" not in paper.columns:
        raise UserError(f"{path}: the paper's numbers need a 'task' column, got {', '.join(map(str, paper.columns))}")
    return paper.set_index("task")
