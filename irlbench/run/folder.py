"""Run folders: appended result rows, the status and metadata files, and their readers.

A crash or kill leaves every finished row readable and no half-written file: whole files
are written to a temporary name, fsynced and renamed; result rows are appended one line at
a time and fsynced.
"""

from __future__ import annotations

import csv
import io
import json
import os
import platform
import shutil
import sys
from datetime import datetime, timezone
from pathlib import Path

import numpy as np
import torch
import yaml

from irlbench.common.errors import UserError, one_line
from irlbench.common.files import atomic_write, git_commit, locked, package_versions, write_json, write_text

# The one results schema: a row per evaluation, for every algorithm.
CHECKPOINT_FILE, BEST_FILE = "checkpoint.pt", "best.pt"  # the latest state; the best evaluation's (run.keep_best)
EVAL_FIELDS = ["algo", "task", "seed", "iteration", "env_steps", "updates", "wall_s",
               "return_mean", "return_std", "length_mean", "normalised", "n_episodes", "deterministic"]


def append_row(path: Path, fields: list[str], row: dict) -> None:
    """Append one CSV row (header on first write) as a single write + fsync: no torn lines."""
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=fields, extrasaction="raise", lineterminator="\n")
    new = not path.exists() or path.stat().st_size == 0
    if new:
        writer.writeheader()
    writer.writerow(row)
    with open(path, "a") as f:
        f.write(buf.getvalue())
        f.flush()
        os.fsync(f.fileno())


def read_rows(path: Path) -> list[dict]:
    """Rows of a CSV written by append_row; a torn last line (no newline) is dropped."""
    if not path.exists():
        return []
    text = path.read_text()
    if text and not text.endswith("\n"):
        text = text[: text.rfind("\n") + 1]
    return list(csv.DictReader(io.StringIO(text)))


def read_eval_rows(path: Path) -> list[dict]:
    """evals.csv rows, checked: the header is runs.EVAL_FIELDS and every number parses; a damaged file is a
    one-line UserError naming it."""
    try:
        rows = read_rows(path)
        header = next(csv.reader(io.StringIO(path.read_text())), None) if path.exists() else None
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise UserError(f"{path}: unreadable result rows ({exc}); remove the run folder to run it again") from None
    if header is not None and header != EVAL_FIELDS:
        raise UserError(f"{path}: not an irlbench evals.csv (header {','.join(header)[:60]!r}); "
                        "remove the run folder to run it again")
    if not rows:
        return rows
    for i, row in enumerate(rows):
        try:
            for key in ("seed", "iteration", "env_steps", "updates", "n_episodes"):
                int(row[key])
            for key in ("wall_s", "return_mean", "return_std", "length_mean", "normalised"):
                float(row[key])
        except (TypeError, ValueError):
            raise UserError(f"{path}: row {i + 1} is damaged ({key}={row.get(key)!r}); remove the run folder "
                            "to run it again") from None
    return rows


def read_status(folder: Path) -> dict | None:
    """status.json of a run folder (None when absent); a damaged one is a one-line UserError naming it."""
    path = Path(folder) / "status.json"
    if not path.exists():
        return None
    try:
        status = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise UserError(f"{path}: damaged status file ({one_line(exc)}); remove it and rerun the run's command "
                        "to resume it from its checkpoint") from None
    if not isinstance(status, dict) or not isinstance(status.get("status"), str):
        raise UserError(f"{path}: not a run status (expected an object with a 'status' string); remove it and "
                        "rerun the run's command to resume it from its checkpoint")
    return status


def read_meta(folder: Path) -> dict | None:
    """meta.json of a run folder, or None when it is missing or damaged: it describes the run (command, commit,
    demos), and the run's results stand without it."""
    try:
        meta = json.loads((Path(folder) / "meta.json").read_text())
    except (OSError, UnicodeDecodeError, ValueError, RecursionError):
        return None
    if not isinstance(meta, dict):
        return None
    # a field of the wrong type (a user's edit, a crash) is dropped, as a missing file is: readers need not check
    return {k: v for k, v in meta.items() if k not in META_TYPES or isinstance(v, META_TYPES[k])}


META_TYPES: dict[str, type | tuple[type, ...]] = {"versions": dict, "demos": dict, "command": str, "commit": str,
                                                  "started": str, "host": str, "argv": list}


def read_run_config(path: Path) -> dict:
    """A run folder's config.yaml (safe YAML, a mapping with the run's keys) or a one-line UserError."""
    try:
        data = yaml.safe_load(Path(path).read_text())
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
        raise UserError(f"{path}: damaged run config ({one_line(exc)[:120]}); remove the run folder to run it "
                        "again") from None
    missing = [k for k in ("algo", "task", "seed", "algorithm", "sac", "run") if not isinstance(data, dict) or k not in data]
    if missing:
        raise UserError(f"{path}: not an irlbench run config (missing {', '.join(missing)}); remove the run folder "
                        "to run it again")
    return data


def read_log_lines(path: Path) -> list[str]:
    """The lines of a JSONL run log; an unreadable one (binary, another encoding, a folder in its place) is a
    one-line UserError naming it."""
    try:
        return path.read_text().splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise UserError(f"{path}: damaged run log ({one_line(exc)[:120]}); remove the run folder to run it "
                        "again") from None


def cut_jsonl(path: Path, last_iteration: int) -> None:
    """Keep the lines of a metrics/recovery log up to `last_iteration` (a resume recomputes the rest); a torn or
    foreign line is dropped too."""
    if not path.exists():
        return
    lines = read_log_lines(path)
    kept = []
    for line in lines:
        try:
            row = json.loads(line)
        except json.JSONDecodeError:
            continue
        if isinstance(row, dict) and isinstance(row.get("iteration"), int) and row["iteration"] <= last_iteration:
            kept.append(line + "\n")
    write_text(path, "".join(kept))


def remove_stale_temp_files(folder: Path) -> None:
    """Temp files of atomic writes that a kill inside the write left behind (called under the folder's lock)."""
    for tmp in Path(folder).glob(".*.tmp"):
        tmp.unlink(missing_ok=True)


def truncate_rows(path: Path, keep: int) -> None:
    """Keep the header and the first `keep` rows (resume drops rows written after a checkpoint)."""
    if not path.exists():
        return
    lines = path.read_text().splitlines(keepends=True)
    write_text(path, "".join(lines[: keep + 1]))


def run_metadata(argv: list[str] | None = None) -> dict:
    """Command, commit, versions. `argv` is the irlbench command line (default: this process's)."""
    argv = list(argv) if argv is not None else [Path(sys.argv[0]).name, *sys.argv[1:]]
    return {"command": " ".join(argv), "argv": argv,
            "commit": git_commit(), "versions": package_versions(), "host": platform.node(),
            "started": datetime.now(timezone.utc).isoformat(timespec="seconds")}


def run_dir(results_root: Path, suite: str, algo: str, task: str, seed: int) -> Path:
    """A run's folder: <results>/<suite>/<algo>/<task>/seed<seed>."""
    return Path(results_root) / suite / algo / task / f"seed{seed}"


def load_reward_map(path: Path) -> np.ndarray:
    """A recovered_reward.npy: plain numbers only (never a pickle), or a one-line error naming the file."""
    try:
        reward = np.load(path, allow_pickle=False)
    except (ValueError, OSError, EOFError) as exc:
        raise UserError(f"{path}: not a plain array of numbers ({one_line(exc)[:100]}); remove it or rerun its run") from None
    if not np.issubdtype(reward.dtype, np.number) or not np.isfinite(reward).all():
        raise UserError(f"{path}: expected finite numbers, got dtype {reward.dtype}; remove it or rerun its run")
    return reward


STATUSES = ("running", "complete", "diverged", "interrupted", "failed")


class RunFolder:
    """One run's folder, `<results>/<suite>/<algo>/<task>/seed<k>/`: the only code that names its files, writes
    its status, appends its logs and cuts them back on resume. Readers of a finished run use it too.

    config.yaml        the resolved config (algorithm, sac, run) and the task spec
    meta.json          command, commit, package versions, start time, the demos it was handed
    status.json        running | complete | diverged | interrupted | failed, with the reason and the counters
    evals.csv          one row per evaluation (EVAL_FIELDS)
    metrics.jsonl      training metrics per iteration; recovery.jsonl / visitation.jsonl on the grid / arena
    checkpoint.pt      everything needed to resume (read with weights_only=True); best.pt with run.keep_best
    recovered_reward.npy, reward_map.png/.pdf, tensorboard/, transfer.json, trajectories.png: task- and verb-specific
    outputs
    """

    CONFIG, META, STATUS, EVALS = "config.yaml", "meta.json", "status.json", "evals.csv"
    METRICS, RECOVERY, VISITATION = "metrics.jsonl", "recovery.jsonl", "visitation.jsonl"
    CHECKPOINT, BEST = CHECKPOINT_FILE, BEST_FILE
    REWARD_MAP, REWARD_FIGURE, TENSORBOARD = "recovered_reward.npy", "reward_map", "tensorboard"
    TRANSFER, TRAJECTORIES = "transfer.json", "trajectories.png"
    LOGS = (METRICS, RECOVERY, VISITATION)  # JSONL, one line per iteration, cut back to the checkpoint on resume

    def __init__(self, path: str | Path):
        self.path = Path(path)

    def __repr__(self) -> str:
        return f"RunFolder({str(self.path)!r})"

    def __truediv__(self, name: str) -> Path:
        return self.path / name

    @classmethod
    def of(cls, results_root: Path, suite: str, algo: str, task: str, seed: int) -> RunFolder:
        """The folder of one run of a suite."""
        return cls(run_dir(results_root, suite, algo, task, seed))

    @classmethod
    def find(cls, suite_dir: Path) -> list[RunFolder]:
        """Every run folder <algo>/<task>/seed<k> under a suite's results folder, sorted by path."""
        return [cls(p) for p in sorted(Path(suite_dir).glob("*/*/seed*"))
                if p.is_dir() and p.name.removeprefix("seed").isdigit()]

    @property
    def algo(self) -> str:
        """The method's name, from the folder's place <algo>/<task>/seed<k>."""
        return self.path.parts[-3]

    @property
    def task(self) -> str:
        """The task's name, from the folder's place."""
        return self.path.parts[-2]

    @property
    def seed(self) -> int:
        """The seed, from the folder's name."""
        return int(self.path.name.removeprefix("seed"))

    # -- what is there ---------------------------------------------------------------
    def has_run(self) -> bool:
        """A run was started here (its config is written first)."""
        return (self.path / self.CONFIG).exists()

    def has_checkpoint(self, best: bool = False) -> bool:
        """A checkpoint (or with `best` the best evaluation's) was written."""
        return self.checkpoint_path(best).exists()

    def checkpoint_path(self, best: bool = False) -> Path:
        """checkpoint.pt, or best.pt with `best`."""
        return self.path / (self.BEST if best else self.CHECKPOINT)

    @property
    def config_path(self) -> Path:
        """The resolved config (config.yaml)."""
        return self.path / self.CONFIG

    @property
    def evals_path(self) -> Path:
        """The evaluation rows (evals.csv)."""
        return self.path / self.EVALS

    @property
    def reward_map_path(self) -> Path:
        """The recovered state reward of a grid run (recovered_reward.npy)."""
        return self.path / self.REWARD_MAP

    @property
    def reward_figure_stem(self) -> Path:
        """The grid run's reward map beside the truth, without its suffix (written as .png and .pdf)."""
        return self.path / self.REWARD_FIGURE

    @property
    def tensorboard_dir(self) -> Path:
        """TensorBoard's event files (run.tensorboard=true)."""
        return self.path / self.TENSORBOARD

    # -- readers ---------------------------------------------------------------------
    def config(self) -> dict:
        """config.yaml, checked (a one-line UserError when damaged)."""
        return read_run_config(self.config_path)

    def meta(self) -> dict | None:
        """meta.json (None when missing or damaged: the run's results stand without it)."""
        return read_meta(self.path)

    def status(self) -> dict | None:
        """status.json (None when absent; a damaged one is a one-line UserError)."""
        return read_status(self.path)

    def eval_rows(self) -> list[dict]:
        """evals.csv's rows, checked (a damaged file is a one-line UserError)."""
        return read_eval_rows(self.evals_path)

    def log_rows(self, name: str) -> list[dict]:
        """The rows of one JSONL log (a torn or foreign line skipped)."""
        path = self.path / name
        if not path.exists():
            return []
        lines = read_log_lines(path)
        rows = []
        for line in lines:
            try:
                row = json.loads(line)
            except json.JSONDecodeError:
                continue
            if isinstance(row, dict):
                rows.append(row)
        return rows

    def load_checkpoint(self, best: bool = False) -> dict:
        """The checkpoint's tensors and counters (weights_only: a checkpoint cannot run code)."""
        path = self.checkpoint_path(best)
        try:
            return torch.load(path, weights_only=True)
        except Exception as exc:
            raise UserError(f"{path}: unreadable checkpoint ({one_line(exc)}); remove it to restart the run") from None

    def reward_map(self) -> np.ndarray:
        """recovered_reward.npy, plain numbers only."""
        return load_reward_map(self.reward_map_path)

    # -- writers (under the folder's lock) -------------------------------------------
    def lock(self, wait: bool = False):
        """Exclusive use of the folder by this process (a second one is refused, or waits)."""
        return locked(self.path, wait=wait)

    def start(self, config: dict, meta: dict) -> None:
        """A fresh run: the logs of an earlier try removed, the config and metadata written."""
        for name in (self.EVALS, *self.LOGS):
            (self.path / name).unlink(missing_ok=True)
        shutil.rmtree(self.tensorboard_dir, ignore_errors=True)
        write_text(self.config_path, yaml.safe_dump(config, sort_keys=False))
        write_json(self.path / self.META, meta)

    def set_status(self, status: str, **fields) -> None:
        """status.json, written whole (atomic): the run's state and why."""
        if status not in STATUSES:
            raise ValueError(f"unknown run status {status!r}; accepted: {', '.join(STATUSES)}")
        write_json(self.path / self.STATUS, {"status": status, **fields})

    def append_eval(self, row: dict) -> None:
        """One evaluation row, appended and fsynced."""
        append_row(self.evals_path, EVAL_FIELDS, row)

    def append_log(self, name: str, row: dict) -> None:
        """One JSONL line, written and fsynced at once (no torn line survives a crash but the last)."""
        if name not in self.LOGS:
            raise ValueError(f"{name} is not a run log; accepted: {', '.join(self.LOGS)}")
        with open(self.path / name, "a") as f:
            f.write(json.dumps(row) + "\n")
            f.flush()
            os.fsync(f.fileno())

    def save_checkpoint(self, state: dict, best: bool = False) -> None:
        """The state written whole (atomic rename): a kill leaves the previous one."""
        atomic_write(self.checkpoint_path(best), lambda f: torch.save(state, f), binary=True)

    def cut_back(self, rows: int, iteration: int) -> None:
        """On resume: evals.csv to the checkpoint's `rows`, every log to its `iteration` (the rest is recomputed)."""
        held = len(self.eval_rows())  # a damaged file fails here, by name
        if held < rows:  # rows are fsynced before each checkpoint: fewer means the file lost finished results
            raise UserError(f"{self.evals_path}: holds {held} evaluation rows, but the checkpoint was taken after "
                            f"{rows}; the file lost finished results: remove the run folder to run it again")
        truncate_rows(self.evals_path, rows)
        for name in self.LOGS:
            cut_jsonl(self.path / name, iteration)

    def remove_stale_temp_files(self) -> None:
        """Temp files of writes a kill interrupted."""
        remove_stale_temp_files(self.path)

    def save_reward_map(self, reward: np.ndarray) -> None:
        """The recovered state reward, written whole."""
        atomic_write(self.reward_map_path, lambda f: np.save(f, reward), binary=True)

    def write_transfer(self, summary: dict) -> Path:
        """transfer.json of `irlbench transfer`; returns its path."""
        write_json(self.path / self.TRANSFER, summary)
        return self.path / self.TRANSFER

    @property
    def trajectories_path(self) -> Path:
        """The trajectory figure of `irlbench transfer`."""
        return self.path / self.TRAJECTORIES
