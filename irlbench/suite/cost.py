"""What a suite has left and how long it takes: where each run's folder stands, what changed under a finished
run (its expert, its config), the measured speeds (tables/measured_speed.yaml) and the estimate that
`sweep --dry-run` prints."""

from __future__ import annotations

import platform
import statistics
from pathlib import Path

from irlbench.common.config import load_yaml, same_config
from irlbench.common.errors import UserError
from irlbench.common.timing import human_duration
from irlbench.core.registry import load_algorithm_class
from irlbench.core.resolve import resolve_config
from irlbench.data.demos import DEMOS_FILE
from irlbench.data.files import demo_meta
from irlbench.envs import get_task
from irlbench.run.folder import RunFolder
from irlbench.run.trainer import comparable
from irlbench.sac.runtime import cpu_model
from irlbench.suite import specs
from irlbench.suite.specs import SPEED_FILE, RunSpec


def speed_path() -> Path:
    """The tracked measured speeds (tables/measured_speed.yaml) the cost estimate reads."""
    return specs.TABLES_DIR / SPEED_FILE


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
