"""`irlbench report`: one self-contained HTML page per suite.

The page holds what a reader of a results section looks at: the paper-style table (the paper's numbers beside
ours, the Gain row), reward curves per task with 95% confidence bands over seeds against env steps and against
wall time, rliable's aggregate figures (IQM / median / mean / optimality gap, performance profiles, the
probability that the highlighted method improves on each other one), how steady each method's late evaluations
are (whether a final is a level or one draw from swings), the recovered-reward maps of grid-world
runs, and every run's details (command, commit, versions, config, runtime, status, the error of a failed run).
Images are embedded as data URIs and the CSS is inline, so the file opens with no network access and can be
mailed or archived alone. A run the suite expects but that has no result is listed as missing, never as 0.
"""

from __future__ import annotations

import base64
import html
from datetime import datetime, timezone
from pathlib import Path

import numpy as np
import pandas as pd

from irlbench.common.errors import UserError
from irlbench.common.files import write_text
from irlbench.envs import get_task, make_env
from irlbench.report.figures import figure_png
from irlbench.report.plots import (
    aggregate_figures,
    band_curves_figure,
    grid_rewards_figure,
    method_panels_figure,
    wants_method_panels,
)
from irlbench.report.tables import (
    COUNTING_RULE,
    MIN_CI_VALUES,
    MISSING,
    SWING_RULE,
    ci_text,
    evaluation_swings,
    expert_returns,
    final_rows,
    load_results,
    median_seconds_per_step,
    score_matrix,
    suite_table,
)
from irlbench.run.folder import RunFolder
from irlbench.suite.specs import expand

CSS = """
body { font-family: system-ui, -apple-system, 'Segoe UI', sans-serif; margin: 2em auto; max-width: 1200px;
       padding: 0 1em; color: #222; }
h1 { font-size: 1.6em; } h2 { font-size: 1.25em; margin-top: 2em; border-bottom: 1px solid #ddd; }
table { border-collapse: collapse; margin: 0.8em 0; font-size: 0.88em; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.55em; text-align: right; vertical-align: top; }
th:first-child, td:first-child { text-align: left; }
thead th { background: #f3f3f3; }
tr.paper td { color: #666; font-style: italic; background: #fafafa; }
td.missing { color: #b00; }
td.failed { color: #b00; text-align: left; }
.caption { color: #444; font-size: 0.9em; max-width: 70em; }
img { max-width: 100%; border: 1px solid #eee; margin: 0.4em 0; }
details pre { font-size: 0.8em; background: #f7f7f7; padding: 0.5em; overflow-x: auto; text-align: left; }
.meta { color: #555; font-size: 0.85em; }
"""


def build_report(suite, results_root: Path, out: Path, reps: int = 2000) -> Path:
    """Write the suite's report page to `out` (atomically) and return its path. `reps`: bootstrap replicates
    of rliable's intervals."""
    results_root = Path(results_root)
    if Path(out).is_dir():
        raise UserError(f"--out {out} is a folder; name the HTML file to write, e.g. {Path(out) / (suite.name + '.html')}")
    df = load_results(results_root, suite.name)
    if df.empty:
        raise UserError(f"no results under {results_root / suite.name}; run `irlbench sweep --suite {suite.name}` first")
    sections = [_header(suite, results_root, df), _table_section(suite, df), _curves_section(suite, df),
                _swings_section(suite, df), _aggregate_section(suite, df, reps), _grid_section(suite, df, results_root), _runs_section(suite, df, results_root)]
    page = ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>irlbench report: {html.escape(suite.name)}</title><style>{CSS}</style></head><body>\n"
            + "\n".join(s for s in sections if s) + "\n</body></html>\n")
    write_text(Path(out), page)
    return Path(out)


# -- sections --------------------------------------------------------------------------------------------------
def _header(suite, results_root: Path, df: pd.DataFrame) -> str:
    commits = sorted({m.get("commit", "unknown") for m in _metas(suite, results_root, df).values()})
    stamp = datetime.now(timezone.utc).isoformat(timespec="seconds")
    return (f"<h1>irlbench report: {html.escape(suite.name)}</h1>"
            f"<p class=\"caption\">{html.escape(suite.description or '')}</p>"
            f"<p class=\"meta\">results: {html.escape(str(results_root / suite.name))} · generated {stamp} · "
            f"run commits: {html.escape(', '.join(commits) or 'unknown')} · seeds: "
            f"{', '.join(map(str, suite.seeds))}</p>")


def _table_section(suite, df: pd.DataFrame) -> str:

    table, caption, aggregate = suite_table(suite, df)
    planned = {(r.task, r.algo) for r in expand(suite)}
    out = ["<h2 id=\"table\">Results table</h2>", f"<p class=\"caption\">{html.escape(caption)} "
           "Here a cell with no counted run reads <em>missing</em>, a pair the suite does not run (a tabular "
           "method on a continuous task) n/a; in a paper row, — is a number the paper does not give.</p>",
           _results_table_html(table, planned)]
    if len(aggregate):
        rows = "".join(f"<tr><td>{html.escape(r.algo)}</td><td>{r.iqm:.3f}</td>"
                       f"<td>{ci_text(r.ci_low, r.ci_high, r.n)}</td><td>{r.n}</td></tr>" for r in aggregate.itertuples())
        cuts = "; ".join(f"{r.algo}: {r.cut}" for r in aggregate.itertuples() if r.cut)
        note = (f"IQM of expert-normalised final scores over tasks x every counted run ({COUNTING_RULE}), 95% "
                f"stratified bootstrap CI (rliable; none from fewer than {MIN_CI_VALUES} values); methods missing a "
                "task are left out" + (f"; runs beyond a method's fewest on a task left out ({cuts})" if cuts else "") + ".")
        out.append(f"<p class=\"caption\">{html.escape(note)}</p>"
                   "<table id=\"iqm\"><thead><tr><th>algo</th><th>IQM</th><th>95% CI</th><th>runs</th></tr></thead>"
                   f"<tbody>{rows}</tbody></table>")
    return "\n".join(out)


def _results_table_html(table: pd.DataFrame, planned: set[tuple[str, str]]) -> str:
    """The table as HTML: a result cell with no counted run reads "missing" (never 0); the paper's rows and the
    runtime row keep "—" (no number in the paper; an offline method has no env-step runtime)."""
    head = "".join(f"<th>{html.escape(str(c))}</th>" for c in [table.index.name or "", *table.columns])
    body = []
    for idx, row in table.iterrows():
        paper = str(idx).endswith("(paper)")
        result_row = not paper and any(task == str(idx) for task, _ in planned)
        cells = [f"<td>{html.escape(str(idx))}</td>"]
        for column, value in zip(table.columns, row.values):
            text = str(value)
            if text == MISSING and result_row and column not in ("Expert", "Gain") and (str(idx), column) not in planned:
                cells.append("<td>n/a</td>")
            elif text == MISSING and result_row and column != "Expert":
                cells.append("<td class=\"missing\">missing</td>")
            else:
                cells.append(f"<td>{html.escape(text)}</td>")
        body.append(("<tr class=\"paper\">" if paper else "<tr>") + "".join(cells) + "</tr>")
    return f"<table id=\"results\"><thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table>"


def _curves_section(suite, df: pd.DataFrame) -> str:

    tasks = [t for t in suite.tasks if t in set(df["task"])] + sorted(set(df["task"]) - set(suite.tasks))
    experts = expert_returns(tasks, df)
    out = ["<h2 id=\"curves\">Reward curves</h2>",
           "<p class=\"caption\">Deterministic evaluation on the true reward; line = mean over seeds, band = 95% "
           "confidence interval of the mean (Student t over seeds; no band from one seed). Against wall time each "
           "seed shows its latest evaluation, up to the end of its shortest seed. Wall time counts any stretch a run's "
           "process was stopped or shared a loaded machine; the runs table's s / 5k steps column does not.</p>"]
    for task in tasks:
        out.append(_img(band_curves_figure(df, task, experts.get(task)),
                        f"reward curves on {task} against env steps and wall time", css_id=f"curves-{task}"))
        if wants_method_panels(df, task):
            out.append(_img(method_panels_figure(df, task, experts.get(task)),
                            f"reward curves on {task}, one panel per method", css_id=f"curves-{task}-by-method"))
    return "\n".join(out)


def _swings_section(suite, df: pd.DataFrame) -> str:
    """How steady each method's late evaluations are: whether its final is a level or one draw from swings."""
    swings = evaluation_swings(df, suite.algo_names(), list(suite.tasks))
    if swings.empty or not len(swings.columns):
        return ""
    head = "".join(f"<th>{html.escape(str(c))}</th>" for c in ["task", *swings.columns])
    body = "".join("<tr>" + f"<td>{html.escape(str(task))}</td>" + "".join(_cell(str(v)) for v in row.values) + "</tr>"
                   for task, row in swings.iterrows())
    return ("<h2 id=\"swings\">How steady the finals are</h2>"
            f"<p class=\"caption\">Per cell: {html.escape(SWING_RULE)}.</p>"
            f"<table id=\"swings-table\"><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>")


def _aggregate_section(suite, df: pd.DataFrame, reps: int) -> str:

    algos = [a for a in suite.algo_names() if a in set(df["algo"])]
    tasks = [t for t in suite.tasks if t in set(df["task"])]
    cut: dict[str, str] = {}
    scores, skipped = score_matrix(df, algos, tasks, cut)
    out = ["<h2 id=\"aggregate\">Aggregate metrics (rliable)</h2>"]
    if not scores:
        return out[0] + "<p class=\"caption\">No method has a normalised final score on every task: nothing to aggregate.</p>"
    highlight = suite.highlight if suite.highlight in scores else next(iter(scores))
    note = (f"Over {len(tasks)} task(s) x every counted run of each method ({COUNTING_RULE}), expert-normalised "
            f"final scores; 95% stratified bootstrap confidence intervals"
            + (f" (runs beyond a method's fewest on a task left out: {'; '.join(f'{a}: {c}' for a, c in cut.items())})"
               if cut else "") + f". Probability of improvement: of {highlight} over each other method "
            f"({'the suite highlight' if highlight == suite.highlight else 'the first method; the suite names no highlight'}).")
    if skipped:
        note += f" Left out (no score on every task): {', '.join(skipped)}."
    out.append(f"<p class=\"caption\">{html.escape(note)}</p>")
    titles = {"aggregate": "IQM, median, mean and optimality gap", "profiles": "performance profiles",
              "improvement": f"probability of improvement of {highlight}"}
    for name, fig in aggregate_figures(scores, highlight, reps=reps).items():
        out.append(_img(fig, titles[name], css_id=f"rliable-{name}"))
    return "\n".join(out)


def _grid_section(suite, df: pd.DataFrame, results_root: Path) -> str:

    out: list[str] = []
    for task_name in sorted(set(df["task"])):
        task = get_task(task_name)
        if task.expert.algo != "exact":
            continue
        seed = min(int(s) for s in df[df["task"] == task_name]["seed"])
        with_maps = [rf for rf in RunFolder.find(results_root / suite.name)
                     if rf.task == task_name and rf.seed == seed and rf.reward_map_path.exists()]
        if not with_maps:
            continue
        rewards = {rf.algo: rf.reward_map() for rf in with_maps}
        if not out:
            out.append("<h2 id=\"grid\">Recovered rewards</h2>")
        out.append(f"<p class=\"caption\">{html.escape(task_name)}, seed {seed}: the true state reward and each "
                   "method's recovered one, with the greedy paths of the policy optimal for it.</p>")
        out.append(_img(grid_rewards_figure(rewards, make_env(task).unwrapped), f"recovered rewards on {task_name}",
                        css_id=f"grid-{task_name}"))
    return "\n".join(out)


def _runs_section(suite, df: pd.DataFrame, results_root: Path) -> str:

    final = {(r.algo, r.task, int(r.seed)): r for r in final_rows(df).itertuples()}
    pace = _seconds_per_5k_steps(df)
    expected = [(r.algo, r.task, r.seed) for r in expand(suite)]
    keys = list(dict.fromkeys([*expected, *sorted(final)]))
    metas = _metas(suite, results_root, df, keys)
    head = ("<tr><th>algo</th><th>task</th><th>seed</th><th>status</th><th>final return</th><th>normalised</th>"
            "<th>env steps</th><th>updates</th><th>wall s</th><th>s / 5k steps</th><th>commit</th><th>details</th></tr>")
    rows = []
    for key in keys:
        algo, task, seed = key
        rf = RunFolder.of(results_root, suite.name, algo, task, seed)
        status = (rf.status() or {}) if rf.path.exists() else {}
        state = status.get("status", "missing" if key not in final else "unknown")
        row = final.get(key)
        cells = [algo, task, str(seed)]
        if state in ("failed", "diverged"):
            cells_html = [f"<td>{html.escape(c)}</td>" for c in cells]
            cells_html.append(f"<td class=\"failed\">{html.escape(state)}: {html.escape(str(status.get('reason', '')))}</td>")
        else:
            cells_html = [f"<td>{html.escape(c)}</td>" for c in cells] + [_cell(state, missing=state == "missing")]
        if row is not None:
            values = [f"{row.return_mean:.1f}", f"{row.normalised:.3f}", f"{row.env_steps:,}", f"{row.updates:,}",
                      f"{row.wall_s:.0f}", _pace_text(pace.get(key))]
        else:
            values = ["missing"] * 6
        cells_html += [_cell(v, missing=v == "missing") for v in values]
        meta = metas.get(key, {})
        cells_html.append(f"<td>{html.escape(str(meta.get('commit', '—'))[:12])}</td>")
        cells_html.append(f"<td>{_details(rf, meta)}</td>")
        rows.append(f"<tr>{''.join(cells_html)}</tr>")
    counts = pd.Series([k in final for k in keys]).value_counts()
    return (f"<h2 id=\"runs\">Runs</h2><p class=\"caption\">{len(keys)} runs: {int(counts.get(True, 0))} with results, "
            f"{int(counts.get(False, 0))} missing. Final = the last evaluation of the run. Wall s is the run's whole "
            "wall time, any stretch its process was stopped included; s / 5k steps is its median over evaluation "
            "intervals (as the table's runtime row), which a stopped stretch moves by one interval only; — for an "
            "offline run.</p>"
            f"<table id=\"run-details\"><thead>{head}</thead><tbody>{''.join(rows)}</tbody></table>")


# -- helpers ---------------------------------------------------------------------------------------------------
def _seconds_per_5k_steps(df: pd.DataFrame) -> dict:
    """(algo, task, seed) -> the run's median wall seconds per 5,000 env steps over its evaluation intervals."""
    if df.empty:
        return {}
    per = df.groupby(["algo", "task", "seed"]).apply(median_seconds_per_step, include_groups=False) * 5000
    return {(a, t, int(s)): float(v) for (a, t, s), v in per.items()}


def _pace_text(seconds: float | None) -> str:
    return "—" if seconds is None or not np.isfinite(seconds) else f"{seconds:.0f}"


def _metas(suite, results_root: Path, df: pd.DataFrame, keys=None) -> dict:
    keys = keys if keys is not None else {(r.algo, r.task, int(r.seed)) for r in df.itertuples()}
    out = {}
    for algo, task, seed in keys:
        meta = RunFolder.of(results_root, suite.name, algo, task, seed).meta()
        if meta is not None:  # a missing or damaged meta.json shows as unknown; the run's other files still report
            out[(algo, task, seed)] = meta
    return out


def _details(rf: RunFolder, meta: dict) -> str:
    if not rf.path.exists():
        return "—"
    try:
        config_text = rf.config_path.read_text() if rf.has_run() else f"(no {rf.CONFIG})"
    except (OSError, UnicodeDecodeError):  # a folder or binary file where config.yaml should be
        config_text = f"({rf.CONFIG} unreadable)"
    versions = ", ".join(f"{k} {v}" for k, v in (meta.get("versions") or {}).items())
    return (f"<details><summary>config, command</summary><pre>command: {html.escape(str(meta.get('command', '—')))}\n"
            f"commit: {html.escape(str(meta.get('commit', '—')))}\nversions: {html.escape(versions or '—')}\n"
            f"started: {html.escape(str(meta.get('started', '—')))}\n\n{html.escape(config_text)}</pre></details>")


def _cell(text: str, missing: bool = False) -> str:
    return f"<td class=\"missing\">{html.escape(text)}</td>" if missing else f"<td>{html.escape(text)}</td>"


def _img(fig, alt: str, css_id: str) -> str:

    data = base64.b64encode(figure_png(fig)).decode("ascii")
    return f"<img id=\"{html.escape(css_id)}\" alt=\"{html.escape(alt)}\" src=\"data:image/png;base64,{data}\">"


def default_path(suite) -> Path:
    """Where a suite's report goes by default: tables/<suite>.html."""
    return Path("tables") / f"{suite.name}.html"

