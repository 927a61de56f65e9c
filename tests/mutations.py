"""Mutation check: break one loss term per family and show that the default test run fails.

    python tests/mutations.py [--only FAMILY ...] [--workers 2]      (or `make mutations`)

Each mutation is applied to a scratch git worktree of HEAD (the working tree is never touched), then
the default tests (`pytest -m "not slow"`, stopping at the first failure) run against it. A mutation
that no test catches is a hole in the regression set; the script exits 1 if there is one. The result
table is printed and written to results/pinned/mutations.md.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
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
    Mutation("adversarial", "irlbench/adversarial.py", "return F.binary_cross_entropy_with_logits(logits, labels)",
             "return F.binary_cross_entropy_with_logits(logits, 1 - labels)",
             "discriminator: expert and agent labels swapped"),
    Mutation("IQ-Learn/P2IL", "algorithms/iq_learn.py", "total = -r_hat[e].mean()", "total = torch.zeros(())",
             "IQ-Learn: the expert term -E_E[Q - gamma V'] dropped"),
    Mutation("sample-based IRL", "algorithms/f_irl.py", "logits = self.logits(states)",
             "logits = -self.logits(states)", "f-IRL: sign of the discriminator's log density ratio flipped"),
    Mutation("rank-game", "algorithms/rank_game.py", "loss = ((pred - y) ** 2).mean()",
             "loss = ((pred + y) ** 2).mean()", "rank-game: regression towards the negated ranking targets"),
    Mutation("moment matching", "irlbench/moment.py", "return f_expert.mean() - f_agent.mean()",
             "return f_agent.mean() - f_expert.mean()", "MM/FILTER/HyPE: the moment loss's sign flipped"),
    Mutation("CSIL", "algorithms/csil.py", "return alpha * ratio", "return -alpha * ratio",
             "CSIL: the coherent reward's sign flipped"),
    Mutation("tabular", "algorithms/maxent_irl.py", "self.theta = self.theta + self.cfg.lr * grad",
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


def run_tests(tree: Path, workers: int) -> tuple[bool, str, float]:
    env = {**os.environ, "PYTHONPATH": str(tree), "OMP_NUM_THREADS": "1", "MPLBACKEND": "Agg"}
    cmd = [sys.executable, "-m", "pytest", "-q", "-m", "not slow", "-x", "-p", "no:cacheprovider", "tests"]
    if workers > 1:
        cmd[4:4] = ["-n", str(workers)]
    start = time.time()
    out = subprocess.run(cmd, cwd=tree, env=env, capture_output=True, text=True)
    failed = re.findall(r"^FAILED (\S+)", out.stdout, re.M) + re.findall(r"^ERROR (\S+)", out.stdout, re.M)
    return out.returncode != 0, (failed[0] if failed else out.stdout.strip().splitlines()[-1]), time.time() - start


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", nargs="+", metavar="FAMILY", help="families to run (default: all)")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    chosen = [m for m in MUTATIONS if not args.only or m.family in args.only]
    rows = []
    for mutation in chosen:
        tmp = Path(tempfile.mkdtemp(prefix="irlbench-mutation-"))
        try:
            tree = scratch_tree(tmp)
            apply(mutation, tree)
            caught, first, seconds = run_tests(tree, args.workers)
        finally:
            subprocess.run(["git", "-C", str(REPO), "worktree", "remove", "--force", str(tmp / "tree")],
                           capture_output=True)
            shutil.rmtree(tmp, ignore_errors=True)
        rows.append((mutation, caught, first, seconds))
        print(f"{mutation.family:<18} {'caught' if caught else 'NOT CAUGHT':<11} {seconds:6.0f} s  {first}", flush=True)
    lines = ["| family | mutation | caught | first failing test | seconds |", "|---|---|---|---|---|"]
    lines += [f"| {m.family} | {m.what} (`{m.path}`) | {'yes' if c else '**no**'} | `{f}` | {s:.0f} |"
              for m, c, f, s in rows]
    out = REPO / "results" / "pinned" / "mutations.md"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text("\n".join(lines) + "\n")
    print(f"written {out}")
    return 0 if all(c for _, c, _, _ in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
