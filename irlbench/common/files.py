"""Files that survive a crash: atomic writes (temp name, fsync, rename), locks, a full disk said as such,
and the provenance of a result (git commit, package versions)."""

from __future__ import annotations

import errno
import fcntl
import json
import os
import platform
import shutil
import subprocess
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

from irlbench.common.errors import UserError

REPO_ROOT = Path(__file__).resolve().parents[2]
# a checkout (an editable install) keeps its outputs (results/experts, results/bench) beside its code; an installed
# wheel's REPO_ROOT is site-packages, so it writes under the working directory instead, never into the install
IN_CHECKOUT = (REPO_ROOT / "pyproject.toml").is_file() and (REPO_ROOT / "irlbench" / "cli.py").is_file()


def workspace() -> Path:
    """Where irlbench's own outputs go: the checkout it runs from, else the working directory."""
    return REPO_ROOT if IN_CHECKOUT else Path.cwd()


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
    out = {"python": platform.python_version()}
    for name in ("irlbench", "torch", "numpy", "gymnasium", "mujoco", "stable-baselines3", "minari"):
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            pass
    return out
