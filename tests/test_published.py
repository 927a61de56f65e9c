"""The published cpu-scale Table 1 as users read it: the committed tables/table1-cpu.md is what `irlbench table`
makes from the committed runs, and every number of the README's Table-1 section is those runs'. A run committed
without regenerating the table, or a README number copied by hand and mistyped, fails here."""

from __future__ import annotations

import re
from pathlib import Path

import pandas as pd
import pytest

from irlbench.report.tables import load_results, write_suite_table
from irlbench.suite.specs import load_suite

ROOT = Path(__file__).resolve().parents[1]
SUITE, SCALE, TASK = "table1", "cpu", "Hopper-v4"


@pytest.fixture(scope="module")
def published() -> pd.DataFrame:
    return load_results(ROOT / "results", f"{SUITE}-{SCALE}")


def run_finals(algo: str, task: str = TASK, scale: str = SCALE) -> list[float]:
    """Each complete run's last evaluation (normalised), by seed, read from its evals.csv."""
    finals = []
    for seed_dir in sorted((ROOT / "results" / f"{SUITE}-{scale}" / algo / task).glob("seed*"),
                           key=lambda p: int(p.name[4:])):
        status = (seed_dir / "status.json").read_text()
        if '"complete"' in status:
            finals.append(float(pd.read_csv(seed_dir / "evals.csv")["normalised"].iloc[-1]))
    return finals


@pytest.mark.parametrize("scale", [SCALE, "cpu-ceiling"])
def test_the_committed_table_is_the_one_the_committed_runs_make(scale, tmp_path):
    runs = load_results(ROOT / "results", f"{SUITE}-{scale}")
    made = write_suite_table(load_suite(SUITE, scale), runs, tmp_path / "table")
    committed = (ROOT / "tables" / f"{SUITE}-{scale}.md").read_text()
    assert made == committed, (f"tables/{SUITE}-{scale}.md is stale: run `irlbench table {SUITE} --scale {scale}` "
                               "after committing runs")


def markdown_rows(text: str, after: str) -> dict[str, dict[str, str]]:
    """The first Markdown table after `after` in `text`: first cell -> {column: cell}."""
    lines = [line for line in text[text.index(after):].splitlines() if line.startswith("|")]
    header = [c.strip() for c in lines[0].strip("|").split("|")]
    table = {}
    for line in lines[2:]:
        cells = [c.strip() for c in line.strip("|").split("|")]
        if len(cells) != len(header):
            break  # the next table
        table[cells[0]] = dict(zip(header, cells))
    return table


def test_every_number_of_the_readme_table_is_the_committed_runs(published):
    readme = (ROOT / "README.md").read_text()
    readme = readme[readme.index("## Table 1"):]
    readme = readme[:readme.index("\n## ", 1)]  # the section alone: a later table is not this one
    # method -> [finals, mean, IQM [CI], measured]: the README's Table-1 table, its first column `algo` (notes)
    rows = {re.match(r"`(\w+)`", name).group(1): list(cells.values())[1:]
            for name, cells in markdown_rows(readme, "| method |").items()}
    committed = (ROOT / "tables" / f"{SUITE}-{SCALE}.md").read_text()
    means = markdown_rows(committed, "Expert-normalised final score")[TASK]
    iqms = markdown_rows(committed, "IQM of expert-normalised")
    five_seeded = [algo for algo in sorted(set(published["algo"])) if len(run_finals(algo)) == 5]
    assert five_seeded and set(five_seeded) <= set(rows), (
        f"README's Table 1 lacks {sorted(set(five_seeded) - set(rows))}, whose 5 seeds are committed")
    for algo, cells in rows.items():
        finals = run_finals(algo)
        assert cells[0] == " / ".join(f"{f:.3f}" for f in finals), f"{algo}: README finals {cells[0]}, runs {finals}"
        assert means[algo].startswith(f"{cells[1]} ("), f"{algo}: README mean {cells[1]}, table {means[algo]}"
        assert abs(float(cells[1]) - sum(finals) / len(finals)) < 5e-4, f"{algo}: README mean {cells[1]}, runs {finals}"
        assert cells[2] == f"{iqms[algo]['IQM']} {iqms[algo]['95% CI']}", (
            f"{algo}: README IQM {cells[2]}, table {iqms[algo]}")
    # the true-reward ceiling first, then the methods best mean first, so a reader finds the ranking at a glance
    ranked = [algo for algo in rows if algo != "sac"]
    assert list(rows)[0] == "sac" and ranked == sorted(ranked, key=lambda a: -float(rows[a][1])), (
        f"README's Table 1 should list sac, then the methods by mean: {[(a, rows[a][1]) for a in rows]}")


def test_the_readme_and_docs_name_the_finals_of_each_method_still_in_progress(published):
    partial = [algo for algo in sorted(set(published["algo"])) if 0 < len(run_finals(algo)) < 5]
    for page in ("README.md", "docs/results.md"):
        text = " ".join((ROOT / page).read_text().split())
        for algo in partial:
            finals = run_finals(algo)
            stated = f"`{algo}` {len(finals)} of 5 seeds so far: " + " / ".join(f"{f:.3f}" for f in finals)
            assert stated in text, f"{page} should say `{stated}`"


def test_the_results_page_states_each_five_seeded_method_s_finals(published):
    text = " ".join((ROOT / "docs" / "results.md").read_text().split())
    where: dict[str, tuple[int, float]] = {}  # algo -> (where its finals are stated, their mean)
    for algo in sorted(set(published["algo"])):
        finals = run_finals(algo)
        if len(finals) < 5:
            continue
        match = re.search(rf"`{algo}`(?:, [^,]*| \([^)]*\))?, all 5 seeds(?: \([^)]*\))?:(?: final)? "
                          r"([\d.]+(?: / [\d.]+){4})", text)
        assert match, f"docs/results.md states no `{algo}`, all 5 seeds: ..."
        assert match.group(1) == " / ".join(f"{f:.3f}" for f in finals), f"{algo}: docs {match.group(1)}, runs {finals}"
        where[algo] = (match.start(), sum(finals) / len(finals))
    # as the README's table: sac first, then best mean first
    listed = [algo for algo, _ in sorted(where.items(), key=lambda kv: kv[1][0])]
    ranked = [algo for algo in listed if algo != "sac"]
    assert listed[0] == "sac" and ranked == sorted(ranked, key=lambda a: -where[a][1]), (
        f"docs/results.md should list sac, then the methods by mean: {listed}")


@pytest.mark.parametrize("task", ["Walker2d-v4", "HalfCheetah-v4"])
def test_the_readme_states_the_ceiling_that_made_the_scale_one_task(task):
    finals = run_finals("sac", task, "cpu-ceiling")
    stated = f"{task} " + " / ".join(f"{f:.3f}" for f in finals)
    assert finals and stated in " ".join((ROOT / "README.md").read_text().split()), f"README should say `{stated}`"
