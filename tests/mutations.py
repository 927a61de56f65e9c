"""Mutation check: break one loss term per family and show that the default test run fails.

    python tests/mutations.py [--only FAMILY ...] [--workers 2]      (or `make mutations`)

Each mutation is applied to a scratch git worktree of HEAD (the working tree is never touched), then
the default tests (`pytest -m "not slow"`, stopping at the first failure) run against it; the failing test
must pass again with the mutation undone, or the row reads INVALID. A mutation that no test catches is a hole
in the regression set; the script exits 1 unless every mutation is caught. The result
table is printed and written to results/pinned/mutations.md.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


@dataclass(frozen=True)
class Mutation:
    family: str
    path: str      # file in the repository
    old: str       # exact text, must occur once
    new: str
    what: str      # what the mutation breaks, in words


MUTATIONS = [
    Mutation("BC/DAgger", "algorithms/bc.py", "loss = nll - ent_weight * entropy + l2_weight * l2",
             "loss = -nll - ent_weight * entropy + l2_weight * l2", "BC: sign of the log-likelihood flipped"),
    Mutation("adversarial", "algorithms/adversarial/core.py", "return F.binary_cross_entropy_with_logits(logits, labels)",
             "return F.binary_cross_entropy_with_logits(logits, 1 - labels)",
             "discriminator: expert and agent labels swapped"),
    Mutation("IQ-Learn/P2IL", "algorithms/iq_learn.py", "total = -r_hat[e].mean()", "total = torch.zeros(())",
             "IQ-Learn: the expert term -E_E[Q - gamma V'] dropped"),
    Mutation("sample-based IRL", "algorithms/irl/f_irl.py", "logits = self.logits(states)",
             "logits = -self.logits(states)", "f-IRL: sign of the discriminator's log density ratio flipped"),
    Mutation("rank-game", "algorithms/irl/rank_game.py", "loss = ((pred - y) ** 2).mean()",
             "loss = ((pred + y) ** 2).mean()", "rank-game: regression towards the negated ranking targets"),
    Mutation("moment matching", "algorithms/moment/core.py", "return f_expert.mean() - f_agent.mean()",
             "return f_agent.mean() - f_expert.mean()", "MM/FILTER/HyPE: the moment loss's sign flipped"),
    Mutation("CSIL", "algorithms/csil.py", "return alpha * ratio", "return -alpha * ratio",
             "CSIL: the coherent reward's sign flipped"),
    Mutation("tabular", "algorithms/tabular/maxent_irl.py", "self.theta = self.theta + self.cfg.lr * grad",
             "self.theta = self.theta - self.cfg.lr * grad", "MaxEnt IRL: gradient descent on the likelihood"),
]


def apply(mutation: Mutation, root: Path) -> None:
    path = root / mutation.path
    text = path.read_text()
    count = text.count(mutation.old)
    if count != 1:
        raise SystemExit(f"{mutation.family}: the text to mutate occurs {count} times in {mutation.path} "
                         f"(expected once): update tests/mutations.py")
    path.write_text(text.replace(mutation.old, mutation.new))


def scratch_tree(tmp: Path) -> Path:
    """A worktree of HEAD whose package imports resolve to it (algorithms/ and envs/ linked in as the install maps them)."""
    tree = tmp / "tree"
    subprocess.run(["git", "-C", str(REPO), "worktree", "add", "--detach", "-q", str(tree), "HEAD"], check=True)
    for pkg in ("algorithms", "envs"):
        link = tree / "irlbench" / pkg
        if not link.exists():
            link.symlink_to(Path("..") / pkg)
    return tree


def pytest(tree: Path, args: list[str]) -> subprocess.CompletedProcess:
    # the verdict does not depend on the order; with the pins last, a mutation a unit test catches stops in minutes
    env = {**os.environ, "PYTHONPATH": str(tree), "OMP_NUM_THREADS": "1", "MPLBACKEND": "Agg", "IRLBENCH_PINS_LAST": "1"}
    return subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", *args], cwd=tree, env=env,
                          capture_output=True, text=True)


def first_failure(tree: Path, workers: int) -> str | None:
    """The default tests on the tree, stopping at the first failure: its test id, or None if all pass."""
    # the harness's own test checks that the mutated text is present: it would "catch" every mutation
    out = pytest(tree, ["-m", "not slow", "-x", *(["-n", str(workers)] if workers > 1 else []),
                        "--ignore=tests/test_mutation_harness.py", "tests"])
    failed = re.findall(r"^(?:FAILED|ERROR) (\S+)", out.stdout, re.M)
    if out.returncode == 0:
        return None
    return failed[0] if failed else f"pytest exit {out.returncode}: {out.stdout.strip().splitlines()[-1]}"


def check(mutation: Mutation, workers: int) -> tuple[str, str, float]:
    """Apply the mutation in a scratch tree and run the default tests. 'caught' only if the first failing test
    passes again once the mutation is undone (so a test that fails anyway does not count)."""
    start = time.time()
    tmp = Path(tempfile.mkdtemp(prefix="irlbench-mutation-"))
    try:
        tree = scratch_tree(tmp)
        original = (tree / mutation.path).read_text()
        apply(mutation, tree)
        failing = first_failure(tree, workers)
        if failing is None:
            return "NOT CAUGHT", "-", time.time() - start
        (tree / mutation.path).write_text(original)
        if pytest(tree, [failing.split(" - ")[0]]).returncode != 0:
            return "INVALID", f"{failing} fails without the mutation too", time.time() - start
        return "caught", failing, time.time() - start
    finally:
        subprocess.run(["git", "-C", str(REPO), "worktree", "remove", "--force", str(tmp / "tree")],
                       capture_output=True)
        shutil.rmtree(tmp, ignore_errors=True)


TABLE = REPO / "results" / "pinned" / "mutations.md"


def write_table(rows: list, commit: str, workers: int) -> None:
    lines = [f"Mutations of HEAD {commit} (tests/mutations.py, default tests, -x, {workers} workers)", "",
             "| family | mutation | verdict | first failing test | seconds |", "|---|---|---|---|---|"]
    lines += [f"| {m.family} | {m.what} (`{m.path}`) | {v} | `{f}` | {s:.0f} |" for m, v, f, s in rows]
    TABLE.parent.mkdir(parents=True, exist_ok=True)
    tmp = TABLE.with_suffix(".tmp")
    tmp.write_text("\n".join(lines) + "\n")
    tmp.replace(TABLE)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", nargs="+", metavar="FAMILY", help="families to run (default: all)")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    chosen = [m for m in MUTATIONS if not args.only or m.family in args.only]
    # a stop (Ctrl-C, kill) still removes the scratch worktree: SIGTERM becomes an exception that runs `finally`
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))
    subprocess.run(["git", "-C", str(REPO), "worktree", "prune"], capture_output=True)
    commit = subprocess.run(["git", "-C", str(REPO), "rev-parse", "HEAD"], capture_output=True, text=True).stdout.strip()
    rows = []
    for mutation in chosen:
        verdict, first, seconds = check(mutation, args.workers)
        rows.append((mutation, verdict, first, seconds))
        print(f"{mutation.family:<18} {verdict:<11} {seconds:6.0f} s  {first}", flush=True)
        write_table(rows, commit, args.workers)  # after each mutation: a stopped run keeps what it measured
    print(f"written {TABLE}")
    return 0 if all(v == "caught" for _, v, _, _ in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
