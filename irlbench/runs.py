"""Run folders: atomic writes, appended result rows, locks, and run metadata.

A crash or kill leaves every finished row readable and no half-written file: whole files
are written to a temporary name, fsynced and renamed; result rows are appended one line at
a time and fsynced.
"""

from __future__ import annotations

import csv
import fcntl
import io
import json
import os
import platform
import subprocess
import sys
import tempfile
from contextlib import contextmanager
from datetime import datetime, timezone
from pathlib import Path
from collections.abc import Callable, Iterator

import numpy as np

from irlbench.errors import UserError, one_line

# The one results schema: a row per evaluation, for every algorithm.
EVAL_FIELDS = ["algo", "task", "seed", "iteration", "env_steps", "updates", "wall_s",
               "return_mean", "return_std", "length_mean", "normalised", "n_episodes", "deterministic"]

REPO_ROOT = Path(__file__).resolve().parent.parent


def cache_dir(*parts: str) -> Path:
    """irlbench's rebuildable files (native SAC builds, replayed demos): $IRLBENCH_CACHE or ~/.cache/irlbench."""
    return Path(os.environ.get("IRLBENCH_CACHE", Path.home() / ".cache" / "irlbench")).joinpath(*parts)


def atomic_write(path: Path, write: Callable, binary: bool = False) -> None:
    """Write via a temp file in the same folder, fsync, then rename over `path`."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except OSError as exc:
        raise UserError(f"cannot write to {path.parent}: {exc.strerror}") from None
    try:
        with os.fdopen(fd, "wb" if binary else "w") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; results are meant to be shared
        os.replace(tmp, path)
    except BaseException as exc:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        if isinstance(exc, Exception) and disk_full(exc, path.parent):
            previous = f"the previous {path.name} is intact" if path.exists() else f"no {path.name} was written"
            raise UserError(f"no space left on the disk of {path.parent} while writing {path.name}; {previous}; "
                            "free space and run the same command to resume") from None
        raise


# Under this many free bytes a failed write is taken for a full disk: torch's zip writer reports ENOSPC as a
# RuntimeError about file positions ("unexpected pos ..."), which never says the disk is full.
FULL_DISK_MARGIN = 16 * 2 ** 20


def disk_full(exc: Exception, folder: Path) -> bool:
    """Whether a failed write failed for want of space: ENOSPC/EDQUOT, or any error while the folder's file system
    has (almost) no free space left."""
    import errno
    import shutil

    if isinstance(exc, OSError) and exc.errno in (errno.ENOSPC, errno.EDQUOT):
        return True
    try:
        return shutil.disk_usage(folder).free < FULL_DISK_MARGIN
    except OSError:
        return False


def write_text(path: Path, text: str) -> None:
    """Write a text file atomically (no half-written file after a crash)."""
    atomic_write(path, lambda f: f.write(text))


def write_json(path: Path, obj) -> None:
    """Write a JSON file atomically."""
    write_text(path, json.dumps(obj, indent=2, sort_keys=True, default=str) + "\n")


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
    import yaml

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


def cut_jsonl(path: Path, last_iteration: int) -> None:
    """Keep the lines of a metrics/recovery log up to `last_iteration` (a resume recomputes the rest); a torn or
    foreign line is dropped too."""
    if not path.exists():
        return
    kept = []
    for line in path.read_text().splitlines():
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


class RunInUseError(UserError):
    """Another process holds the run folder's lock: the run is going on elsewhere."""


@contextmanager
def locked(folder: Path, wait: bool = False, what: str = "run folder") -> Iterator[None]:
    """An exclusive lock on a run folder (or, named by `what`, another folder one process trains in): a second
    process on the same folder fails at once (or, with `wait`, blocks until the first lets go)."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fh = open(folder / ".lock", "w")
    except OSError as exc:
        raise UserError(f"cannot write the {what} {folder}: {exc.strerror or exc}") from None
    try:
        fcntl.flock(fh, fcntl.LOCK_EX if wait else fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        fh.close()
        raise RunInUseError(f"{what} {folder} is in use by another process") from None
    try:
        yield
    finally:
        fcntl.flock(fh, fcntl.LOCK_UN)
        fh.close()


def git_commit(ignore: tuple[str, ...] = ()) -> str:
    """HEAD, with -dirty when tracked files differ from it (paths under `ignore` aside)."""
    try:
        out = subprocess.run(["git", "-C", str(REPO_ROOT), "rev-parse", "--verify", "-q", "HEAD"],
                             capture_output=True, text=True, timeout=5)
        commit = out.stdout.strip() if out.returncode == 0 else "unknown"
        dirty = subprocess.run(["git", "-C", str(REPO_ROOT), "status", "--porcelain", "--untracked-files=no", "--", ".",
                                *(f":(exclude){p}" for p in ignore)],
                               capture_output=True, text=True, timeout=5).stdout.strip()
        return commit + ("-dirty" if dirty and commit != "unknown" else "")
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def package_versions() -> dict[str, str]:
    """Versions of the packages that decide a result (stored with every run and pin)."""
    from importlib.metadata import PackageNotFoundError, version

    out = {"python": platform.python_version()}
    for name in ("irlbench", "torch", "numpy", "gymnasium", "mujoco", "stable-baselines3", "minari"):
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            pass
    return out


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
