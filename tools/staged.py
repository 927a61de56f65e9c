"""Run a whole-package checker (import-linter's contracts, mypy) over the package as it installs.

irlbench installs algorithms/ and envs/ as irlbench.algorithms and irlbench.envs (pyproject's package-dir), which
neither import-linter's module finder nor mypy can follow from the irlbench/ folder: mypy would see
`irlbench.algorithms.*` as missing, type every algorithm's base class as Any, and check nothing across the
wings. So the package's Python files are copied into one temporary tree laid out as installed and the checker
runs there; a report's paths name the copied modules, whose line numbers are the source's.

    python tools/staged.py lint-imports    # the wings' contracts (.importlinter)
    python tools/staged.py mypy            # types (settings: pyproject's [tool.mypy])
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FOLDERS = {"irlbench": "irlbench", "algorithms": "irlbench/algorithms", "envs": "irlbench/envs"}
CHECKERS = ("lint-imports", "mypy")


def staged_package(into: Path) -> Path:
    """The package's .py files under `into`, as they install."""
    for source, target in FOLDERS.items():
        for path in (ROOT / source).rglob("*.py"):
            rel = path.relative_to(ROOT / source)
            if source == "irlbench" and rel.parts[0] in ("algorithms", "envs"):
                continue  # a worktree's links to the real folders
            out = into / target / rel
            out.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(path, out)
    return into


def check(staged: Path, capture: bool = False) -> subprocess.CompletedProcess:
    """lint-imports over a staged tree (the contracts of .importlinter)."""
    return _run(["lint-imports", str(ROOT / ".importlinter"), "--no-cache"], staged, capture)


def typecheck(staged: Path, capture: bool = False) -> subprocess.CompletedProcess:
    """mypy over a staged tree with the project's settings; its cache stays in the checkout (gitignored)."""
    return _run(["mypy", "--config-file", str(ROOT / "pyproject.toml"), "--cache-dir", str(ROOT / ".mypy_cache"),
                 "irlbench"], staged, capture)


def _run(argv: list[str], staged: Path, capture: bool) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(staged)}
    tool = Path(sys.executable).with_name(argv[0])
    return subprocess.run([str(tool), *argv[1:]], env=env, cwd=staged, capture_output=capture, text=True)


def main(argv: list[str]) -> int:
    """Stage the package and run the named checker; its exit status is this script's."""
    if len(argv) != 1 or argv[0] not in CHECKERS:
        print(f"usage: python tools/staged.py {{{'|'.join(CHECKERS)}}}", file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory() as tmp:
        staged = staged_package(Path(tmp))
        return (check if argv[0] == "lint-imports" else typecheck)(staged).returncode


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
