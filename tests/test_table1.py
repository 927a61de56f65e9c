"""The Table 1 generator on synthetic rows, sweep resume, the Ray backend, and cost estimates."""

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from irlbench.report.tables import MISSING, build_table, iqm_aggregate, to_latex
from irlbench.suite.specs import load_paper


def rows(algo, task, finals, env_steps=10000, wall=100.0):
    out = []
    for seed, value in enumerate(finals):
        for it, (ret, steps) in enumerate([(value / 2, env_steps // 2), (value, env_steps)]):
            out.append({"algo": algo, "task": task, "seed": seed, "iteration": it, "env_steps": steps, "updates": steps,
                        "wall_s": wall * (it + 1) / 2, "return_mean": ret, "return_std": 0.0, "length_mean": 100.0,
                        "normalised": ret / 1000, "n_episodes": 5, "deterministic": True})
    return out


@pytest.fixture
def synthetic():
    data = rows("piro", "Hopper-v4", [3000, 3400]) + rows("gail", "Hopper-v4", [3500, 3300]) \
        + rows("bc", "Hopper-v4", [1000, 1200], env_steps=0) + rows("piro", "Ant-v4", [5000, 6000]) \
        + rows("gail", "Ant-v4", [900, 1100], wall=200.0)
    return pd.DataFrame(data)


def test_means_stds_missing_cells_and_gain(synthetic):
    table = build_table(synthetic, ["bc", "gail", "piro"], ["Hopper-v4", "Ant-v4"], {"Hopper-v4": 3600.0}, "piro")
    assert table.loc["Hopper-v4", "piro"] == "3200.0 ± 200.0"      # final rows only: mean, population std
    assert table.loc["Hopper-v4", "gail"] == "3400.0 ± 100.0"
    assert table.loc["Hopper-v4", "Gain"] == "-200.0"              # PIRO minus the best other (GAIL)
    assert table.loc["Ant-v4", "bc"] == MISSING                    # a missing cell is shown as such
    assert table.loc["Ant-v4", "Gain"] == "+4500.0"
    assert table.loc["Ant-v4", "Expert"] == MISSING and table.loc["Hopper-v4", "Expert"] == "3600.0"
    # runtime row: wall seconds per 5000 env steps, range over runs; offline BC has none
    assert table.loc["runtime per iteration (s)", "gail"] == "50-100"
    assert table.loc["runtime per iteration (s)", "bc"] == MISSING


def test_a_stopped_stretch_of_a_run_does_not_move_its_runtime():
    # 4 intervals of 5000 env steps at 50 s each, one of them with the process stopped for an hour: the run's
    # total wall_s says 770 s per 5000 steps, its median interval the 50 s it runs at
    wall = np.cumsum([50.0, 50.0, 3650.0, 50.0])
    data = [{"algo": "gail", "task": "Hopper-v4", "seed": 0, "iteration": i + 1, "env_steps": 5000 * (i + 1),
             "updates": 5000 * (i + 1), "wall_s": w, "return_mean": 100.0, "return_std": 0.0, "length_mean": 10.0,
             "normalised": 0.1, "n_episodes": 5, "deterministic": True} for i, w in enumerate(wall)]
    data += [dict(data[0], seed=1, iteration=1, env_steps=10000, wall_s=300.0)]  # one interval: 150 s / 5000
    table = build_table(pd.DataFrame(data), ["gail"], ["Hopper-v4"], {})
    assert table.loc["runtime per iteration (s)", "gail"] == "50-150"
    # a run that is not counted (still running) adds nothing to the range
    df = pd.DataFrame(data).assign(status="complete")
    df.loc[df["seed"] == 1, "status"] = "running"
    assert build_table(df, ["gail"], ["Hopper-v4"], {}).loc["runtime per iteration (s)", "gail"] == "50-50"


def _set_status(df, algo: str, seed: int, status: str) -> None:
    df.loc[(df["algo"] == algo) & (df["task"] == "Ant-v4") & (df["seed"] == seed), "status"] = status


def test_diverged_and_failed_runs_are_named_and_counted_at_the_random_level(synthetic):
    # dropping them would flatter an unstable method: they count at 0 normalised, i.e. at the random return
    df = synthetic.assign(status="complete", random_return=100.0)
    _set_status(df, "gail", 1, "diverged")
    table = build_table(df, ["gail", "piro"], ["Ant-v4"], {}, "piro")
    # seeds 0 and 1 end at 900 and 1100: seed 1 diverged, so it counts at the random return 100
    assert table.loc["Ant-v4", "gail"] == "500.0 ± 400.0 (1 diverged, counted at 0 normalised)"
    _set_status(df, "gail", 0, "failed")
    table = build_table(df, ["gail", "piro"], ["Ant-v4"], {}, "piro")
    assert table.loc["Ant-v4", "gail"] == "100.0 ± 0.0 (1 diverged, 1 failed, counted at 0 normalised)"
    agg = iqm_aggregate(df, ["gail", "piro"], ["Ant-v4"], reps=50).set_index("algo")
    assert agg.loc["gail", "iqm"] == 0.0 and agg.loc["gail", "n"] == 2  # both runs, at 0


def test_a_running_or_interrupted_run_is_no_final_score(synthetic):
    # a table made mid-sweep: the running run's last evaluation is from part of its budget
    df = synthetic.assign(status="complete")
    _set_status(df, "piro", 1, "running")
    table = build_table(df, ["gail", "piro"], ["Ant-v4"], {}, "piro")
    assert table.loc["Ant-v4", "piro"] == "5000.0 ± 0.0 (1 running, not counted)"
    _set_status(df, "piro", 0, "interrupted")
    table = build_table(df, ["gail", "piro"], ["Ant-v4"], {}, "piro")
    assert table.loc["Ant-v4", "piro"] == "— (1 interrupted, 1 running, not counted)"
    assert table.loc["Ant-v4", "Gain"] == MISSING


def test_a_gain_is_over_the_methods_that_see_only_the_demos(synthetic):
    from irlbench.report.tables import suite_table
    from irlbench.suite.specs import load_suite

    suite = load_suite("table1", "cpu")
    df = synthetic.assign(status="complete")
    df = df[df["task"] == "Hopper-v4"]
    plain = build_table(df, ["gail", "piro"], ["Hopper-v4"], {}, "piro", gain_excludes=suite.gain_excludes)
    oracles = [df[df["algo"] == "gail"].assign(algo=a, return_mean=lambda d: d["return_mean"] + 5000) for a in ("sac", "dagger")]
    table = build_table(pd.concat([df, *oracles]), ["gail", "piro", "sac", "dagger"], ["Hopper-v4"], {}, "piro",
                        gain_excludes=suite.gain_excludes)
    assert table.loc["Hopper-v4", "sac"].startswith("8400.0")  # the best column ...
    assert table.loc["Hopper-v4", "Gain"] == plain.loc["Hopper-v4", "Gain"] == "-200.0"  # ... is not PIRO's rival
    _, caption, _ = suite_table(suite, pd.concat([df, *oracles]))
    assert "Gain = piro minus the best of airl, bc, csil, dac, f_irl, filter, gail, hype" in caption
    assert "; not piro_released, sac, dagger." in caption


def test_a_run_on_another_expert_than_the_committed_one_is_marked_and_not_counted(tmp_path, synthetic):
    import json

    from irlbench.data.files import demo_meta
    from irlbench.envs import get_task
    from irlbench.report.tables import OTHER_EXPERT, expert_returns, load_results
    from irlbench.run.folder import run_dir

    committed = demo_meta(get_task("Pendulum-v1"))["expert_return_mean"]
    for seed, expert in enumerate([committed, committed - 50.0]):
        folder = run_dir(tmp_path, "s", "bc", "Pendulum-v1", seed)
        folder.mkdir(parents=True)
        row = rows("bc", "Pendulum-v1", [-150.0])[1] | {"seed": seed}
        (folder / "evals.csv").write_text(",".join(row) + "\n" + ",".join(str(v) for v in row.values()) + "\n")
        (folder / "status.json").write_text(json.dumps({"status": "complete"}))
        (folder / "meta.json").write_text(json.dumps({"demos": {"expert_return_mean": expert, "normalised_by": expert,
                                                                "random_return_mean": -1200.0}}))
        (folder / "config.yaml").write_text("algo: bc\ntask: Pendulum-v1\nseed: 0\nalgorithm: {}\nsac: {}\nrun: {}\n")
    df = load_results(tmp_path, "s")
    assert list(df.groupby("seed")["status"].first()) == ["complete", OTHER_EXPERT]
    table = build_table(df, ["bc"], ["Pendulum-v1"], expert_returns(["Pendulum-v1"], df))
    assert table.loc["Pendulum-v1", "bc"] == f"-150.0 ± 0.0 (1 {OTHER_EXPERT}, not counted)"
    assert table.loc["Pendulum-v1", "Expert"] == f"{committed:.1f}"  # one expert names the row


def test_a_ci_from_fewer_than_three_values_says_so():
    from irlbench.report.tables import ci_text

    assert ci_text(0.5, 0.5, 2) == "no CI (2 values)" and ci_text(0.5, 0.5, 1) == "no CI (1 value)"
    assert ci_text(0.25, 0.75, 3) == "[0.250, 0.750]"


def test_the_aggregate_counts_every_run_and_says_which_it_cut(synthetic):
    from irlbench.report.tables import score_matrix

    df = pd.concat([synthetic, pd.DataFrame(rows("gail", "Hopper-v4", [3500, 3300, 3100]))])  # 3 Hopper, 2 Ant
    cut: dict = {}
    scores, _ = score_matrix(df, ["gail"], ["Hopper-v4"], cut)
    assert scores["gail"].shape == (3, 1) and not cut  # one task: all three runs
    scores, _ = score_matrix(df, ["gail"], ["Hopper-v4", "Ant-v4"], cut)
    assert scores["gail"].shape == (2, 2) and cut == {"gail": "1 on Hopper-v4"}


def test_a_task_whose_runs_were_on_several_experts_names_them_all(synthetic):
    from irlbench.report.tables import mixed_expert_cells

    df = synthetic.assign(expert_return=3416.5)
    assert mixed_expert_cells(df, ["Hopper-v4", "Ant-v4"]) == {}
    df.loc[(df["algo"] == "gail") & (df["task"] == "Hopper-v4") & (df["seed"] == 1), "expert_return"] = 3459.43
    cells = mixed_expert_cells(df, ["Hopper-v4", "Ant-v4"])
    assert cells == {"Hopper-v4": "3416.5 / 3459.4 (runs on 2 experts)"}
    table = build_table(df, ["gail", "piro"], ["Hopper-v4", "Ant-v4"], {"Hopper-v4": 3459.4, "Ant-v4": 5900.0},
                        "piro", expert_cells=cells)
    assert table.loc["Hopper-v4", "Expert"] == cells["Hopper-v4"] and table.loc["Ant-v4", "Expert"] == "5900.0"


def test_a_cell_with_fewer_seeds_than_the_suite_asks_says_how_many_it_has(synthetic):
    df = synthetic[~((synthetic["algo"] == "gail") & (synthetic["task"] == "Ant-v4") & (synthetic["seed"] == 1))]
    table = build_table(df, ["gail", "piro"], ["Ant-v4"], {}, "piro", n_seeds=2)
    assert table.loc["Ant-v4", "gail"] == "900.0 ± 0.0 (1 of 2 seeds)"  # one run: its std is no spread
    assert table.loc["Ant-v4", "piro"] == "5500.0 ± 500.0"


def test_paper_rows_interleaved(synthetic, tmp_path):
    from irlbench.suite.specs import TABLES_DIR

    paper = load_paper(TABLES_DIR / "paper_table1.csv")
    table = build_table(synthetic, ["gail", "piro"], ["Hopper-v4"], {}, "piro", paper, {"gail": "GAIL", "piro": "PIRO"})
    assert table.loc["Hopper-v4 (paper)", "piro"] == "3362.0 (paper)"
    assert table.loc["Hopper-v4 (paper)", "gail"] == "3535.7 (paper)"
    assert table.loc["Hopper-v4 (paper)", "Gain"] == "-173.7 (paper)"
    tex = to_latex(table, "caption")
    assert r"\toprule" in tex and r"$\pm$" in tex


def test_iqm_aggregate_with_bootstrap_ci(synthetic):
    agg = iqm_aggregate(synthetic, ["gail", "piro", "bc"], ["Hopper-v4", "Ant-v4"], reps=200).set_index("algo")
    assert set(agg.index) == {"gail", "piro"}  # bc misses Ant: not aggregated
    piro_scores = np.array([3.0, 3.4, 5.0, 6.0])
    trimmed = np.sort(piro_scores)[1:3].mean()
    assert agg.loc["piro", "iqm"] == pytest.approx(trimmed)
    assert agg.loc["piro", "ci_low"] <= agg.loc["piro", "iqm"] <= agg.loc["piro", "ci_high"]


def test_a_methods_ci_does_not_move_when_another_method_joins_the_table(synthetic):
    """Each method's bootstrap has its own generator (irlbench.report.bootstrap): before, one generator drew for
    every method in turn, and GAIL's upper bound moved from 0.938 to 0.905 as other methods' runs were added."""
    alone = iqm_aggregate(synthetic, ["piro"], ["Hopper-v4", "Ant-v4"], reps=200).set_index("algo")
    beside = iqm_aggregate(synthetic, ["gail", "piro"], ["Hopper-v4", "Ant-v4"], reps=200).set_index("algo")
    assert alone.loc["piro", ["ci_low", "ci_high"]].tolist() == beside.loc["piro", ["ci_low", "ci_high"]].tolist()
    from rliable import metrics

    from irlbench.report.bootstrap import interval_estimates

    scores = {"a": np.random.default_rng(0).normal(size=(20, 2)), "b": np.random.default_rng(1).normal(size=(20, 2))}
    iqm = lambda x: np.array([metrics.aggregate_iqm(x)])  # noqa: E731
    one = interval_estimates({"a": scores["a"]}, iqm, reps=300, seed=0)[1]["a"]
    assert np.array_equal(one, interval_estimates(scores, iqm, reps=300, seed=0)[1]["a"])
    assert not np.array_equal(one, interval_estimates({"a": scores["a"]}, iqm, reps=300, seed=1)[1]["a"])
    from irlbench.report.bootstrap import performance_profiles

    taus = np.linspace(-1, 1, 5)
    profile = performance_profiles({"a": scores["a"]}, taus, reps=300)[1]["a"]
    assert np.array_equal(profile, performance_profiles(scores, taus, reps=300)[1]["a"])  # the figures' CIs too


def test_the_normalised_table_gives_each_cells_mean_and_seed_range(synthetic):
    from irlbench.report.tables import normalised_table

    table = normalised_table(synthetic, ["gail", "piro", "bc", "dac"], ["Hopper-v4", "Ant-v4"])
    assert list(table.columns) == ["gail", "piro", "bc"]  # dac has no run: left out
    assert table.loc["Hopper-v4", "gail"] == "3.400 (3.300..3.500, 2 seeds)"  # finals 3500/3300 over 1000
    assert table.loc["Ant-v4", "bc"] == "—"


def test_a_partial_suite_says_why_it_has_no_iqm(tmp_path):
    from types import SimpleNamespace

    from irlbench.report.tables import write_suite_table

    df = pd.DataFrame(rows("gail", "Hopper-v4", [3500]))  # one task of two
    suite = SimpleNamespace(algo_names=lambda: ["gail"], tasks=["Hopper-v4", "Walker2d-v4"], seeds=[0], paper=None,
                            highlight=None, paper_columns={}, gain_excludes=[], description="t", name="t")
    md = write_suite_table(suite, df, tmp_path / "t")
    assert "| Hopper-v4 | 3.500 (3.500..3.500, 1 seed) |" in md
    assert "No IQM yet: no method has a final score on every task" in md and "demos define none" not in md


def test_suite_scales_and_every_algorithm_appears():
    from irlbench.core.registry import algorithm_names
    from irlbench.suite.cost import estimate
    from irlbench.suite.specs import expand, load_suite

    smoke = load_suite("table1", "smoke")
    assert smoke.name == "table1-smoke" and set(smoke.tasks) == {"Pendulum-v1", "InvertedPendulum-v4"}
    assert smoke.algo_names() == algorithm_names(include_tabular=False)
    runs = expand(smoke)
    assert len(runs) == len(smoke.algo_names()) * 2 * 2  # both cheap tasks' demos carry simulator states
    assert {r.steps for r in runs if r.algo == "bc"} == {1000}
    cost = estimate(runs)
    assert cost["env_steps"] == 2000 * (len(runs) - cost["offline_runs"])
    assert len(expand(load_suite("table1", "full", n_seeds=5))) == len(smoke.algo_names()) * 5 * 5


def test_a_scale_may_run_a_variant_of_some_of_the_suites_algorithms():
    from irlbench.suite.specs import expand, load_suite

    fidelity = load_suite("fidelity")
    assert fidelity.algo_names() == ["airl", "dac", "f_irl", "rank_pal"]
    terminating = load_suite("fidelity", "terminating")
    runs = expand(terminating)
    assert terminating.name == "fidelity-terminating" and {r.algo for r in runs} == {"f_irl", "rank_pal"}
    assert all(r.overrides["fixed_horizon"] is False for r in runs)
    assert "fixed_horizon" not in fidelity.overrides_for("f_irl")  # the default (fixed horizon on)


def tiny_suite(tmp_path, monkeypatch, name="two"):
    import irlbench.suite.specs as specs

    (tmp_path / f"{name}.yaml").write_text(
        "algos: [bc, gail]\ntasks: [Pendulum-v1]\nseeds: [0]\nsteps: {bc: 100, gail: 200}\n"
        "overrides: {bc: {updates_per_iteration: 50, run: {eval_every: 50, eval_episodes: 1}},\n"
        "            gail: {sac: {learning_starts: 50, batch_size: 16, hidden_sizes: [16, 16]},\n"
        "                   run: {chunk: 100, eval_every: 100, eval_episodes: 1}}}\n")
    monkeypatch.setattr(specs, "TABLES_DIR", tmp_path)
    return specs.load_suite(name)


def test_interrupted_sweep_resumes_and_skips_finished(tmp_path, monkeypatch):
    import irlbench.suite.sweep as sweep
    from irlbench.algorithms.adversarial.gail import GAIL
    from irlbench.run.folder import read_rows

    suite = tiny_suite(tmp_path, monkeypatch)
    ref_root, root = tmp_path / "ref", tmp_path / "res"
    sweep.run_suite(suite, ref_root)
    original, calls = GAIL.train_iteration, {"n": 0}

    def crashing(self, max_steps):
        calls["n"] += 1
        if calls["n"] == 2:
            raise KeyboardInterrupt  # the sweep is stopped mid-way through the GAIL run
        return original(self, max_steps)

    monkeypatch.setattr(GAIL, "train_iteration", crashing)
    with pytest.raises(KeyboardInterrupt):
        sweep.run_suite(suite, root)
    bc_csv = root / "two" / "bc" / "Pendulum-v1" / "seed0" / "evals.csv"
    mtime = bc_csv.stat().st_mtime_ns
    monkeypatch.setattr(GAIL, "train_iteration", original)
    sweep.run_suite(suite, root)
    assert bc_csv.stat().st_mtime_ns == mtime  # finished run skipped
    for algo in ("bc", "gail"):
        got = read_rows(root / "two" / algo / "Pendulum-v1" / "seed0" / "evals.csv")
        want = read_rows(ref_root / "two" / algo / "Pendulum-v1" / "seed0" / "evals.csv")
        assert [{k: v for k, v in r.items() if k != "wall_s"} for r in got] == \
               [{k: v for k, v in r.items() if k != "wall_s"} for r in want]


def test_ray_backend_with_a_local_instance(tmp_path, monkeypatch):
    import irlbench.suite.sweep as sweep
    from irlbench.run.folder import read_rows

    suite = tiny_suite(tmp_path, monkeypatch)
    monkeypatch.delenv("RAY_ADDRESS", raising=False)
    monkeypatch.setenv("PYTHONPATH", str(__import__("pathlib").Path(__file__).resolve().parent.parent))
    outcome = sweep.run_suite(suite, tmp_path / "res", workers=2, backend="ray")
    assert sorted(status for _, status in outcome) == ["ok", "ok"]
    assert len(read_rows(tmp_path / "res" / "two" / "gail" / "Pendulum-v1" / "seed0" / "evals.csv")) == 3


def test_table1_runs_the_baselines_as_the_paper_did():
    """The table1 suite hands 1 demo and the PIRO authors' baseline settings; other suites keep defaults."""
    from irlbench.core.resolve import resolve_config
    from irlbench.suite.specs import expand, load_suite

    runs = {(r.algo, r.task): r for r in expand(load_suite("table1")) if r.seed == 0}
    cfg = lambda algo, task="Hopper-v4": resolve_config(algo, task, 0, runs[(algo, task)].overrides)
    assert all(cfg(a).run.n_expert_trajs == 1 for a in ("bc", "gail", "piro", "iq_learn", "hype"))
    assert cfg("iq_learn").sac.actor_lr == 3e-5
    for algo in ("mm", "filter", "hype"):
        c = cfg(algo).algorithm
        assert (c.f_lr, c.policy_steps, c.agent_trajs, c.f_batch_size) == (3e-4, 1000, 1, 100)
    # HyPE's expert share as PIRO's harness set it for every task, not garage's per-task schedules
    for task in ("Hopper-v4", "Walker2d-v4", "Ant-v4"):
        assert cfg("hype", task).algorithm.hybrid_schedule == ((0.2, 0.2, 900_000), (0.2, 0.1, 3_000_000)), task
    # BC as PIRO's BC trainer ran: imitation's default policy, no L2 (its config's [64, 64] relu were never read)
    bc = cfg("bc").algorithm
    assert (bc.hidden_sizes, bc.activation, bc.init_log_std, bc.orthogonal_init) == ((32, 32), "tanh", 0.0, True)
    assert (bc.lr, bc.batch_size, bc.ent_weight, bc.l2_weight) == (1e-4, 100, 1e-3, 0.0)
    # the reference's 50000 epochs over 1 demo of 1000 transitions at batch 100: 500k updates, full and cpu scales
    cpu = {r.task: r for r in expand(load_suite("table1", "cpu")) if r.algo == "bc" and r.seed == 0}
    for task, run in [*((t, runs[("bc", t)]) for t in ("Hopper-v4", "Ant-v4", "Humanoid-v4")), *cpu.items()]:
        resolved = resolve_config("bc", task, 0, run.overrides, run.steps).run
        assert (resolved.total_steps, resolved.eval_every) == (500_000, 10_000), task
    # the cpu scale's 200k steps keep the 1M-step run's 200 reward steps of the 1-step-per-iteration methods
    cpu_runs = {r.algo: r for r in expand(load_suite("table1", "cpu")) if r.task == "Hopper-v4" and r.seed == 0}
    for algo, full_steps in (("ml_irl", 1), ("piro_released", 1), ("piro", 5)):
        assert cfg(algo).algorithm.reward_steps == full_steps
        resolved = resolve_config(algo, "Hopper-v4", 0, cpu_runs[algo].overrides, cpu_runs[algo].steps)
        iterations = resolved.run.total_steps // resolved.algorithm.policy_steps
        assert iterations * resolved.algorithm.reward_steps == 200, algo
    assert cfg("rank_pal").algorithm.patience == 1 and cfg("rank_ral").algorithm.max_reward_updates is None
    released = cfg("piro_released").algorithm
    assert (released.variant, released.reward_steps, released.reward_first_linear, released.agent_pair_offbyone,
            released.collect_ignore_done) == ("as_released", 1, True, True, True)
    assert cfg("piro").algorithm.variant == "as_intended"
    # a variant reads its parent's per-task blocks
    assert resolve_config("piro_released", "Ant-v4", 0).algorithm.reward_hidden_sizes == (128, 128)
    robotics = {(r.algo, r.task): r for r in expand(load_suite("table1", "robotics")) if r.seed == 0}
    assert resolve_config("gail", "AntMaze_MediumDense-v4", 0,
                          robotics[("gail", "AntMaze_MediumDense-v4")].overrides).run.n_expert_trajs == 10
    demo = {r.algo: r for r in expand(load_suite("demo"))}
    assert all("n_expert_trajs" not in (r.overrides.get("run") or {}) for r in demo.values())


def test_paper_columns_and_a_gain_over_baselines_only(synthetic):
    from irlbench.suite.specs import TABLES_DIR, load_paper, load_suite

    suite = load_suite("table1")
    for algo in ("mm", "filter", "hype", "csil", "p2il", "piro_released"):
        assert algo in suite.paper_columns
    paper = load_paper(TABLES_DIR / suite.paper)
    df = synthetic.assign(status="complete")
    released = df[df["algo"] == "piro"].assign(algo="piro_released", return_mean=lambda d: d["return_mean"] + 10_000)
    table = build_table(pd.concat([df, released]), ["gail", "piro", "piro_released"], ["Ant-v4"], {}, "piro",
                        paper, suite.paper_columns, suite.gain_excludes)
    assert table.loc["Ant-v4 (paper)", "piro_released"] == "5967.2 (paper)"
    plain = build_table(df, ["gail", "piro"], ["Ant-v4"], {}, "piro")
    assert table.loc["Ant-v4", "Gain"] == plain.loc["Ant-v4", "Gain"]  # the released form is not a rival


def test_reoptimisation_trains_a_fresh_sac_on_each_learned_reward_and_the_table_shows_both(tmp_path, monkeypatch):
    """Issue 24: `sweep --reoptimise` runs SAC on the frozen final reward of each finished reward-learning run
    (GAIL here; BC learns none), same task, seed and budget; the table's cells read imitation / re-optimised."""
    import irlbench.suite.sweep as sweep
    from irlbench.report.tables import load_results, reoptimisation_table, reoptimised_results, write_suite_table
    from irlbench.run.folder import read_run_config

    suite = tiny_suite(tmp_path, monkeypatch)
    root = tmp_path / "res"
    runs, unfinished = sweep.reoptimisation_runs(suite, root)
    assert runs == [] and unfinished == ["gail Pendulum-v1 seed 0"]  # nothing finished yet: nothing to re-optimise
    sweep.run_suite(suite, root)
    runs, unfinished = sweep.reoptimisation_runs(suite, root)
    assert [(r.algo, r.steps, r.suite) for r in runs] == [("sac", 200, "two-reopt/gail")] and not unfinished
    results, _ = sweep.run_reoptimisation(suite, root)
    assert [outcome for _, outcome in results] == ["ok"]
    folder = root / "two-reopt" / "gail" / "sac" / "Pendulum-v1" / "seed0"
    stored = read_run_config(folder / "config.yaml")
    assert stored["algorithm"]["reward_from"] == str((root / "two" / "gail" / "Pendulum-v1" / "seed0").resolve())
    assert stored["run"]["total_steps"] == 200 and stored["run"]["eval_every"] == 100
    reopt = reoptimised_results(root, "two")
    assert set(reopt["algo"]) == {"gail"}
    table, caption = reoptimisation_table(load_results(root, "two"), reopt, ["bc", "gail"], ["Pendulum-v1"], reps=50)
    gail_own, gail_again = table.loc["Pendulum-v1", "gail"].split(" / ")
    assert float(gail_own) == pytest.approx(float(load_results(root, "two").query("algo == 'gail'")["normalised"].iloc[-1]), abs=0.01)
    assert float(gail_again) == pytest.approx(float(reopt["normalised"].iloc[-1]), abs=0.01)
    assert table.loc["Pendulum-v1", "bc"].endswith("/ —")  # BC learns no reward
    md = write_suite_table(suite, load_results(root, "two"), tmp_path / "out" / "two", reopt)
    assert "Imitation / re-optimised" in md and (tmp_path / "out" / "two_reopt.md").exists()
    assert sweep.run_reoptimisation(suite, root)[0][0][1] == "ok"  # a second call finds it finished (resumable)


def _run_folder(root, algo, task, seed, expert, random_return, returns, record=True):
    """A run's evals.csv (and meta.json) as the trainer writes them, normalised by (expert, random)."""
    import json

    folder = root / "suite" / algo / task / f"seed{seed}"
    folder.mkdir(parents=True)
    from irlbench.run.folder import EVAL_FIELDS

    lines = [",".join(EVAL_FIELDS)] + [f"{algo},{task},{seed},{i},{i * 1000},{i},1.0,{r},0.0,1000,"
                                       f"{(r - random_return) / (expert - random_return)},10,True"
                                       for i, r in enumerate(returns)]
    (folder / "evals.csv").write_text("\n".join(lines) + "\n")
    (folder / "status.json").write_text(json.dumps({"status": "complete"}))
    demos = {"expert_return_mean": expert, "random_return_mean": random_return} if record else {}
    (folder / "meta.json").write_text(json.dumps({"demos": demos}))


def test_the_expert_column_names_the_expert_the_runs_were_normalised_by(tmp_path, capsys):
    from irlbench.report.tables import expert_returns, load_results

    committed = expert_returns(["Hopper-v4"])["Hopper-v4"]
    earlier, later = round(committed - 137.3, 1), round(committed + 201.7, 1)  # experts other than today's
    # recorded in meta.json, or (runs from before it was recorded) solved exactly from two evaluations
    _run_folder(tmp_path, "dac", "Hopper-v4", 0, earlier, 23.3, [20.0, 1500.0, 3000.0])
    _run_folder(tmp_path, "dac", "Hopper-v4", 1, earlier, 23.3, [30.0, 2500.0], record=False)
    df = load_results(tmp_path, "suite")
    assert df.groupby("seed")["expert_return"].first().to_numpy() == pytest.approx([earlier, earlier])
    assert expert_returns(["Hopper-v4"], df)["Hopper-v4"] == pytest.approx(earlier)
    assert f"normalised by an expert of return {earlier}, not the committed" in capsys.readouterr().err
    # runs normalised by different experts: the committed one is shown, and the mix is named
    _run_folder(tmp_path, "gail", "Hopper-v4", 0, later, 11.1, [15.0, 3000.0])
    assert expert_returns(["Hopper-v4"], load_results(tmp_path, "suite"))["Hopper-v4"] == committed
    assert f"normalised by different experts ({earlier}, {later})" in capsys.readouterr().err


def test_a_run_that_never_moved_has_no_solvable_expert(tmp_path):
    from irlbench.report.tables import load_results

    _run_folder(tmp_path, "bc", "Hopper-v4", 0, 3279.23, 23.3, [40.0, 40.0], record=False)
    assert np.isnan(load_results(tmp_path, "suite")["expert_return"]).all()


@settings(max_examples=60, deadline=None)
@given(random_return=st.floats(-500, 500), gap=st.floats(10, 20_000),
       returns=st.lists(st.floats(-1000, 20_000), min_size=2, max_size=8))
def test_the_normaliser_solved_from_two_evaluations_is_the_one_used(tmp_path_factory, random_return, gap, returns):
    from irlbench.report.tables import _recorded_expert_return
    from irlbench.run.folder import RunFolder

    expert = random_return + gap
    rows = pd.DataFrame({"return_mean": returns, "normalised": [(r - random_return) / gap for r in returns]})
    solved = _recorded_expert_return(RunFolder(tmp_path_factory.mktemp("no_meta")), rows)
    if np.ptp(rows["normalised"]) < 0.05:
        assert np.isnan(solved)
    else:
        assert solved == pytest.approx(expert, rel=1e-6, abs=1e-6)


def test_a_nan_final_return_marks_the_run_diverged_and_shows_no_earlier_number(synthetic):
    from irlbench.report.tables import final_rows

    df = synthetic.assign(status="complete", random_return=100.0)
    last = (df["algo"] == "gail") & (df["task"] == "Ant-v4") & (df["seed"] == 1) & (df["iteration"] == 1)
    df.loc[last, ["return_mean", "normalised"]] = float("nan")
    row = final_rows(df).query("algo == 'gail' and task == 'Ant-v4' and seed == 1").iloc[0]
    assert row["iteration"] == 1 and np.isnan(row["return_mean"])  # the final row itself, not seed 1's 550 before it
    assert row["status"] == "diverged"
    for status in ("running", "on another expert", "failed"):  # a NaN does not turn these into diverged runs
        df.loc[(df["algo"] == "gail") & (df["task"] == "Ant-v4") & (df["seed"] == 1), "status"] = status
        assert final_rows(df).query("algo == 'gail' and task == 'Ant-v4' and seed == 1")["status"].iloc[0] == status
    df.loc[(df["algo"] == "gail") & (df["task"] == "Ant-v4") & (df["seed"] == 1), "status"] = "complete"
    table = build_table(df, ["gail", "piro"], ["Ant-v4"], {}, "piro")
    assert table.loc["Ant-v4", "gail"] == "500.0 ± 400.0 (1 diverged, counted at 0 normalised)"


def test_the_swing_table_measures_late_evaluations_of_finished_runs_only():
    from irlbench.report.tables import evaluation_swings

    def run(algo, seed, scores, status="complete", offline=False):
        steps = [10_000 * (i + 1) for i in range(len(scores))]
        return [{"algo": algo, "task": "Hopper-v4", "seed": seed, "env_steps": 0 if offline else s, "updates": s,
                 "normalised": x, "status": status} for s, x in zip(steps, scores)]

    # second half of the budget: steps >= 20k of 40k, i.e. the last three evaluations
    df = pd.DataFrame(run("gail", 0, [0.0, 0.9, 0.3, 0.9]) + run("gail", 1, [0.5, 0.5, 0.5, 0.5])
                      + run("gail", 2, [0.0, 0.0, 1.0, 0.0], status="running")  # unfinished: left out
                      + run("bc", 0, [0.1, 0.2, 0.2, 0.4], offline=True)          # offline: by updates
                      + run("dac", 0, [0.5]))                                    # one evaluation: no swing
    table = evaluation_swings(df, ["gail", "bc", "dac", "piro"], ["Hopper-v4"])
    assert list(table.columns) == ["gail", "bc"]
    # seed 0 late 0.9, 0.3, 0.9: mean |change| 0.6; seed 1: 0.0 -> mean 0.3, late range 0.3..0.9
    assert table.loc["Hopper-v4", "gail"] == "0.30 (0.00..0.60; late 0.30..0.90, 2 seeds)"
    assert table.loc["Hopper-v4", "bc"] == "0.10 (0.10..0.10; late 0.20..0.40, 1 seed)"


def test_the_env_steps_row_counts_every_simulator_step_of_the_counted_runs(synthetic):
    from irlbench.report.tables import ENV_STEPS_ROW

    extra = pd.DataFrame(rows("ml_irl", "Hopper-v4", [2000, 2100], env_steps=26000))  # reward-step episodes besides
    table = build_table(pd.concat([synthetic, extra]), ["piro", "gail", "bc", "ml_irl", "dac"], ["Hopper-v4", "Ant-v4"],
                        {"Hopper-v4": 3500.0, "Ant-v4": 6000.0})
    row = table.loc[ENV_STEPS_ROW]
    assert row["piro"] == "10" and row["ml_irl"] == "26"  # thousands; one number where every run took the same
    assert row["bc"] == MISSING and row["dac"] == MISSING  # offline: no env steps; no run: none
