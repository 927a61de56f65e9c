"""`irlbench report`: one self-contained HTML page per suite, read as a file and rendered in a real browser.

The suite's runs are written as run folders (the trainer's files) so the page is built from known numbers
without training: a complete grid, a failed run, a run that never started, a grid-world reward map.
"""

import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from irlbench.cli import main
from irlbench.common.files import write_json
from irlbench.run.folder import EVAL_FIELDS, append_row, run_dir

SUITE = """description: "report test suite"
algos: [bc, gail, maxent_irl]
tasks: [Pendulum-v1, GridWorld-v0]
seeds: [0, 1]
highlight: gail
paper: paper.csv
paper_columns: {bc: BC, gail: GAIL}
"""
PAPER = "task,Expert,BC,GAIL,Gain\nPendulum-v1,-150.1,-1000.2,-200.3,-\n"
EXPERT = {"Pendulum-v1": -130.0, "GridWorld-v0": -17.0}
RANDOM = {"Pendulum-v1": -1200.0, "GridWorld-v0": -250.0}


def fake_run(root: Path, suite: str, algo: str, task: str, seed: int, final: float, status: str = "complete",
             reason: str | None = None) -> Path:
    """A run folder as the trainer leaves it: three evaluations ending at `final` (normalised)."""
    folder = run_dir(root, suite, algo, task, seed)
    folder.mkdir(parents=True)
    offline = algo == "bc" or algo == "maxent_irl"
    for i, frac in enumerate((0.0, 0.5, 1.0)):
        score = frac * final
        ret = RANDOM[task] + score * (EXPERT[task] - RANDOM[task])
        append_row(folder / "evals.csv", EVAL_FIELDS, {
            "algo": algo, "task": task, "seed": seed, "iteration": i, "env_steps": 0 if offline else 1000 * i,
            "updates": 500 * i, "wall_s": 10.0 * i + seed, "return_mean": ret, "return_std": 1.0, "length_mean": 200,
            "normalised": score, "n_episodes": 3, "deterministic": True})
    (folder / "config.yaml").write_text(f"algo: {algo}\ntask: {task}\nseed: {seed}\nalgorithm: {{}}\nsac: {{}}\nrun: {{}}\n")
    write_json(folder / "meta.json", {"command": f"irlbench run --algo {algo} --env {task} --seed {seed}",
                                      "commit": "0123456789abcdef", "versions": {"torch": "2.13.0"}})
    write_json(folder / "status.json", {"status": status, **({"reason": reason} if reason else {})})
    return folder


@pytest.fixture
def suite_results(tmp_path):
    suite_file = tmp_path / "rep.yaml"
    suite_file.write_text(SUITE)
    (tmp_path / "paper.csv").write_text(PAPER)  # a user's suite finds its paper CSV beside it
    root = tmp_path / "results"
    for task in ("Pendulum-v1", "GridWorld-v0"):
        for seed in (0, 1):
            fake_run(root, "rep", "gail", task, seed, 0.9 + 0.02 * seed)
            if not (task == "Pendulum-v1" and seed == 1):  # bc Pendulum seed 1 never ran: missing
                fake_run(root, "rep", "bc", task, seed, 0.5)
    fake_run(root, "rep", "maxent_irl", "GridWorld-v0", 0, 0.97)
    fake_run(root, "rep", "maxent_irl", "GridWorld-v0", 1, 0.2, status="failed", reason="ValueError: boom in the solver")
    np.save(run_dir(root, "rep", "maxent_irl", "GridWorld-v0", 0) / "recovered_reward.npy", np.linspace(-1, 0, 49))
    return suite_file, root


def build(suite_results, tmp_path) -> tuple[Path, str]:
    from irlbench.report.html import build_report
    from irlbench.suite.specs import load_suite

    suite_file, root = suite_results
    out = build_report(load_suite(str(suite_file)), root, tmp_path / "out" / "rep.html", reps=100)
    return out, out.read_text()


def test_the_page_holds_the_table_curves_rliable_figures_grid_maps_and_every_run(suite_results, tmp_path):
    out, page = build(suite_results, tmp_path)
    table = page[page.index('<table id="results">'):page.index("</table>", page.index('<table id="results">'))]
    # bc on Pendulum: one counted seed (0.5 normalised); maxent_irl on Pendulum is n/a (tabular); the failed
    # maxent_irl grid seed is named in its cell and counted at the random level
    assert "n/a" in table and "1 failed, counted at 0 normalised" in table
    paper_row = re.search(r'<tr class="paper"><td>Pendulum-v1 \(paper\)</td>(.*?)</tr>', table).group(1)
    assert "-200.3 (paper)" in paper_row and "-1000.2 (paper)" in paper_row and "missing" not in paper_row
    gain = re.search(r"<tr><td>Pendulum-v1</td>(.*?)</tr>", table).group(1).split("<td>")[-1]
    assert gain.startswith("+")  # gail minus bc, the Gain column
    assert 'id="iqm"' in page
    swings = page[page.index('<table id="swings-table">'):page.index("</table>", page.index('<table id="swings-table">'))]
    assert "How steady the finals are" in page and "Pendulum-v1" in swings  # late evaluations of finished runs
    for css_id in ("curves-Pendulum-v1", "curves-GridWorld-v0", "rliable-aggregate", "rliable-profiles",
                   "rliable-improvement", "grid-GridWorld-v0"):
        assert f'id="{css_id}"' in page, css_id
    runs = page[page.index('<table id="run-details">'):]
    assert runs.count("<tr>") == 1 + 10  # header + the 10 planned runs (no tabular run on Pendulum)
    assert "failed: ValueError: boom in the solver" in runs
    missing_row = re.search(r"<tr><td>bc</td><td>Pendulum-v1</td><td>1</td>(.*?)</tr>", runs).group(1)
    assert missing_row.count(">missing<") == 7 and "0.0" not in missing_row  # missing, never a zero
    # the pace column: 10 s per 1,000 env steps in every interval -> 50 s per 5k; offline bc has none
    gail_row = re.search(r"<tr><td>gail</td><td>Pendulum-v1</td><td>1</td>(.*?)</tr>", runs, re.S).group(1)
    assert "<td>21</td><td>50</td>" in gail_row  # whole wall time, then the median pace
    bc_row = re.search(r"<tr><td>bc</td><td>Pendulum-v1</td><td>0</td>(.*?)</tr>", runs, re.S).group(1)
    assert "<td>—</td>" in bc_row
    assert "irlbench run --algo gail --env GridWorld-v0 --seed 1" in runs and "0123456789ab" in runs


def test_the_page_is_self_contained(suite_results, tmp_path):
    out, page = build(suite_results, tmp_path)
    shutil.rmtree(tmp_path / "results")  # it needs nothing it was built from
    sources = re.findall(r"""(?:src|href)\s*=\s*["']([^"']+)""", page)
    assert sources and all(s.startswith("data:image/png;base64,") for s in sources)
    assert "<link" not in page and "<script" not in page and "@import" not in page and "url(" not in page


def test_report_command_writes_and_names_the_page(suite_results, tmp_path, capsys):
    suite_file, root = suite_results
    out = tmp_path / "page.html"
    assert main(["report", "--suite", str(suite_file), "--results", str(root), "--out", str(out),
                 "--bootstrap-reps", "100"]) == 0
    assert out.exists() and str(out.resolve()) in capsys.readouterr().out


def test_report_without_results_is_a_one_line_error(tmp_path, capsys):
    suite_file = tmp_path / "rep.yaml"
    suite_file.write_text(SUITE)
    (tmp_path / "paper.csv").write_text(PAPER)
    assert main(["report", "--suite", str(suite_file), "--results", str(tmp_path / "none")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "no results under" in err


CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


@pytest.mark.skipif(CHROMIUM is None, reason="no Chromium here (Debian's chromium package; .ci/run installs it)")
def test_the_page_renders_in_headless_chromium_and_loads_nothing_external(suite_results, tmp_path):
    sync_api = pytest.importorskip("playwright.sync_api", reason="playwright (a test extra) is not installed")
    out, _ = build(suite_results, tmp_path)
    url = out.resolve().as_uri()
    requests = []
    with sync_api.sync_playwright() as pw:
        # the flags keep Chromium off the network it would otherwise call at start-up (updates, sync)
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=[
            "--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
            "--disable-sync", "--no-first-run"])
        try:
            page = browser.new_page(viewport={"width": 1280, "height": 900})
            page.on("request", lambda r: requests.append(r.url))
            page.goto(url, wait_until="load")
            widths = page.evaluate("[...document.images].map(i => i.complete ? i.naturalWidth : 0)")
            tables = page.evaluate("[...document.querySelectorAll('table')].map(t => t.id)")
            cells = page.evaluate("document.querySelector('#results').innerText")
            shot = tmp_path / "report.png"
            page.screenshot(path=str(shot), full_page=True)
        finally:
            browser.close()
    assert requests == [url]  # the page itself and nothing else: data URIs are not fetched
    assert len(widths) == 6 and all(w > 300 for w in widths)  # every figure decoded
    assert tables == ["results", "iqm", "swings-table", "run-details"]
    assert "Pendulum-v1" in cells and "1 failed, counted at 0 normalised" in cells and "n/a" in cells  # the rendered text
    assert shot.stat().st_size > 50_000
    from PIL import Image

    with Image.open(shot) as img:
        width, height = img.size
        assert width == 1280 and height > 2000  # the whole page, figures included
        pixels = np.asarray(img.convert("L"))
        assert pixels.std() > 20  # not a blank page


def test_curves_average_seeds_only_on_points_every_seed_has():
    import pandas as pd

    from irlbench.report.plots import band_curves, on_common_points

    # seeds evaluated at the same env steps are averaged point by point
    same = pd.DataFrame({"seed": [0, 0, 1, 1], "env_steps": [0, 100, 0, 100], "return_mean": [0.0, 10.0, 2.0, 30.0]})
    assert band_curves(same, "env_steps")["mean"].tolist() == [1.0, 20.0]
    # a sample-based IRL run's env steps include its variable-length reward-step rollouts: the seeds' points
    # differ, so each is read at its most recent evaluation on a common grid up to the shortest seed's end
    apart = pd.DataFrame({"seed": [0, 0, 0, 1, 1], "env_steps": [0, 120, 240, 0, 150],
                          "return_mean": [0.0, 10.0, 20.0, 2.0, 30.0]})
    aligned = on_common_points(apart, "env_steps", points=4)  # grid 0, 50, 100, 150
    assert sorted(aligned["env_steps"].unique().tolist()) == [0.0, 50.0, 100.0, 150.0]
    assert aligned.groupby("env_steps")["seed"].nunique().eq(2).all()  # no point stands for one seed only
    at = {x: g.set_index("seed")["return_mean"].to_dict() for x, g in aligned.groupby("env_steps")}
    assert at[100.0] == {0: 0.0, 1: 2.0} and at[150.0] == {0: 10.0, 1: 30.0}


def test_an_offline_method_is_drawn_at_its_final_return_on_the_env_step_axis(tmp_path):
    """BC never steps the env: on an env-step axis it is a line at its seeds' mean final return (not a curve
    against updates sharing the axis with env steps), the same colour in every panel."""
    import pandas as pd
    from matplotlib.lines import Line2D

    from irlbench.report.plots import band_curves_figure

    rows = [{"algo": "bc", "task": "T", "seed": s, "env_steps": 0, "updates": u, "wall_s": u / 100.0,
             "return_mean": r} for s, finals in ((0, (5.0, 40.0)), (1, (7.0, 60.0))) for u, r in zip((100, 200), finals)]
    rows += [{"algo": "gail", "task": "T", "seed": s, "env_steps": e, "updates": e, "wall_s": e / 10.0,
              "return_mean": e / 10.0} for s in (0, 1) for e in (0, 500, 1000)]
    fig = band_curves_figure(pd.DataFrame(rows), "T")
    steps_axis = fig.axes[0]
    bc = [line for line in steps_axis.get_lines() if line.get_label().startswith("bc")]
    assert len(bc) == 1 and bc[0].get_label() == "bc (offline: final after 200 updates)"
    assert list(bc[0].get_ydata()) == [50.0, 50.0]  # mean of the finals 40 and 60, flat
    gail = next(line for line in steps_axis.get_lines() if line.get_label() == "gail")
    assert max(gail.get_xdata()) == 1000 and isinstance(gail, Line2D)
    wall = [line.get_label() for line in fig.axes[1].get_lines()]
    assert "bc" in wall  # against wall time the offline curve is drawn as it went


def test_suite_curves_leave_out_a_run_still_going(tmp_path, monkeypatch):
    """A seed just started would cut its method's mean curve at the shortest seed's end (its first point)."""
    import pandas as pd

    import irlbench.report.plots as plots

    rows = [{"algo": "gail", "task": "T", "seed": 0, "env_steps": e, "return_mean": e / 10.0, "status": "complete"}
            for e in (0, 500, 1000)]
    rows += [{"algo": "gail", "task": "T", "seed": 1, "env_steps": 0, "return_mean": 1.0, "status": "running"}]
    drawn = {}

    def record(df, out, experts, title):
        drawn["df"] = df
        return []

    monkeypatch.setattr(plots, "plot_curves", record)
    monkeypatch.setattr("irlbench.report.plots.expert_returns", lambda tasks, df: {})
    plots.plot_suite_curves(pd.DataFrame(rows), "s", {}, tmp_path / "curves")
    assert sorted(drawn["df"]["seed"].unique()) == [0] and drawn["df"]["env_steps"].max() == 1000
    assert plots.on_common_points(pd.DataFrame(rows), "env_steps")["env_steps"].max() == 0  # what it would cut to


def test_curves_of_many_methods_on_one_task_get_one_panel_per_method(tmp_path, monkeypatch):
    """From PANELS_FROM methods on a task, `plot curves` also writes <base>_<task>_by_method: one visible panel per
    method, with each seed's line, their mean, and the reference method's mean in the other panels; fewer methods
    get the one figure only."""
    import matplotlib.pyplot as plt
    import pandas as pd

    import irlbench.report.plots as plots

    monkeypatch.setattr("irlbench.report.plots.expert_returns", lambda tasks, df: {"T": 10.0})
    algos = ["sac", *(f"m{i}" for i in range(plots.PANELS_FROM - 1))]
    rows = [{"algo": a, "task": "T", "seed": seed, "env_steps": e, "updates": e, "wall_s": e / 10, "return_mean": e / 100.0 + seed,
             "status": "complete"} for a in algos for seed in (0, 1) for e in (0, 500, 1000)]
    df = pd.DataFrame(rows)
    few = plots.plot_suite_curves(df[df["algo"].isin(algos[:3])], "s", {}, tmp_path / "few")
    assert [p.name for p in few] == ["few.png", "few.pdf"]
    figures = {}
    monkeypatch.setattr(plots, "save_figure", lambda fig, out: figures.setdefault(Path(out).name, fig) and [Path(out)])
    written = plots.plot_suite_curves(df, "s", {}, tmp_path / "many")
    assert [p.name for p in written] == ["many", "many_T_by_method"]
    panels = [ax for ax in figures["many_T_by_method"].axes if ax.get_visible()]
    assert [ax.get_title() for ax in panels] == [f"{a} (2 seeds)" for a in sorted(algos)]
    m0 = panels[sorted(algos).index("m0")]
    assert len(m0.lines) == 1 + 2 + 1 + 1  # the reference's mean, 2 seeds, their mean, the expert line
    assert len(panels[sorted(algos).index("sac")].lines) == 2 + 1 + 1  # no reference in its own panel
    plt.close("all")
    from types import SimpleNamespace

    from irlbench.report import html
    monkeypatch.setattr(html, "expert_returns", lambda tasks, df: {"T": 10.0})
    assert 'id="curves-T-by-method"' in html._curves_section(SimpleNamespace(tasks=["T"]), df)  # the report too
    assert "by-method" not in html._curves_section(SimpleNamespace(tasks=["T"]), df[df["algo"].isin(algos[:3])])


@pytest.mark.parametrize("n", [3, 9, 10, 19, 38])
def test_every_method_gets_its_own_colour_and_none_is_the_references_grey(n):
    from irlbench.report.plots import algo_colours

    colours = list(algo_colours([f"m{i}" for i in range(n)]).values())
    assert len(set(colours)) == n  # Table 1's 19 methods once drew rank-game's two forms in tab20's greys
    assert all(max(c[:3]) - min(c[:3]) > 0.05 for c in colours)
