"""A suite's definition: tables/<suite>.yaml read at a scale (SuiteSpec), checked, and expanded into its matrix of
(algo, task, seed) runs (RunSpec), with `--only` selection and the paper's numbers a suite names. Nothing here
runs or reads results: irlbench.suite.cost says what a suite has left, irlbench.suite.sweep runs it."""

from __future__ import annotations

import os
import re
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import irlbench.tables
from irlbench.common.config import MAX_SEEDS, build_dataclass, deep_merge, load_yaml
from irlbench.common.errors import UserError, did_you_mean, one_line
from irlbench.core.registry import algorithm_names, get_algorithm_entry
from irlbench.core.resolve import resolve_config
from irlbench.data.files import demo_meta
from irlbench.envs import get_task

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
