"""The sweep's cost estimate (irlbench/suite/cost.py): the budget runs resolve to, what a results folder has
done, and where its speeds were measured."""


def test_the_cost_estimate_counts_the_budget_a_run_resolves_to():
    """bc's YAML budget (10000 updates) and a suite's run.total_steps, not the task's default budget."""
    from irlbench.suite import cost, specs

    offline = cost.estimate([specs.RunSpec("bc", "Pendulum-v1", 0, None, {})])
    assert offline["offline_runs"] == 1
    assert "1 offline, whose gradient updates the hours leave out" in cost.describe_cost(offline, 1)
    est = cost.estimate([specs.RunSpec("gail", "Pendulum-v1", 0, None, {"run": {"total_steps": 1234}})])
    assert est["env_steps"] == 1234


def test_the_cost_estimate_leaves_out_what_the_results_folder_has_done(tmp_path):
    """A resumed sweep's estimate: complete runs cost nothing, a partial one its rest (from its status
    counters, else its last evaluation row), a damaged one counts in full."""
    import json

    from irlbench.run.folder import run_dir
    from irlbench.suite import cost, specs

    runs = [specs.RunSpec("gail", "Pendulum-v1", seed, 1000, {}) for seed in range(4)]

    def folder(seed: int):
        path = run_dir(tmp_path, "s", "gail", "Pendulum-v1", seed)
        path.mkdir(parents=True)
        return path

    (folder(0) / "status.json").write_text(json.dumps({"status": "complete", "progress": 1000}))
    (folder(1) / "status.json").write_text(json.dumps({"status": "interrupted", "progress": 400}))
    killed = folder(2)  # SIGKILLed while running: no counters, its evaluations say how far it got
    (killed / "status.json").write_text(json.dumps({"status": "running"}))
    (killed / "evals.csv").write_text("algo,task,seed,iteration,env_steps\ngail,Pendulum-v1,2,1,0\ngail,Pendulum-v1,2,3,250\n")
    fresh = cost.estimate(runs)
    assert fresh["env_steps"] == 4000 and fresh["complete_runs"] == 0
    assert [cost.run_progress(r, "s", tmp_path) for r in runs] == [("complete", 0), ("partial", 400),
                                                                    ("partial", 250), ("new", 0)]
    left = cost.estimate(runs, tmp_path, "s")
    assert left["env_steps"] == 600 + 750 + 1000
    assert left["hours"] < fresh["hours"]
    assert "4 runs (1 complete, 2 to resume), 2,350 env steps left" in cost.describe_cost(left, 1)
    (folder(3) / "status.json").write_text("{not json")
    assert cost.run_progress(runs[3], "s", tmp_path) == ("new", 0)


def test_the_cost_estimate_says_when_its_speeds_were_measured_on_another_machine(tmp_path, monkeypatch):
    import irlbench.sac.runtime as runtime
    from irlbench.suite import cost, specs

    assert runtime.cpu_model("processor\t: 0\nmodel name\t: AMD EPYC 9B14\nflags : avx2\n") == "AMD EPYC 9B14"
    (tmp_path / specs.SPEED_FILE).write_text("env_steps_per_s: {Pendulum-v1: 1000.0}\nmachine: Intel Xeon 8481C\n")
    monkeypatch.setattr(specs, "TABLES_DIR", tmp_path)
    runs = [specs.RunSpec("gail", "Pendulum-v1", 0, 3600, {})]
    monkeypatch.setattr(cost, "cpu_model", lambda: "Intel Xeon 8481C")
    same = cost.describe_cost(cost.estimate(runs), 1)
    assert "~1 min of one core at this machine's measured speed" in same and "not this machine" not in same
    monkeypatch.setattr(cost, "cpu_model", lambda: "AMD EPYC 9B14")
    other = cost.describe_cost(cost.estimate(runs), 1)
    assert "at the speeds measured on Intel Xeon 8481C (not this machine, AMD EPYC 9B14; `irlbench bench" in other



def test_a_finished_run_made_under_other_settings_is_named_by_the_dry_run(tmp_path, capsys):
    """A results folder whose config.yaml is not what the run resolves to today (here its task spec changed) is
    said per run and counted; one stored before a setting was added, at the value the old code had
    (task_spec.actions 'box'), is the same settings."""
    import yaml

    from irlbench.cli import main
    from irlbench.run.trainer import run_experiment
    from irlbench.suite import cost, specs

    (tmp_path / "mine.yaml").write_text("algos: [bc]\ntasks: [Pendulum-v1]\nseeds: [0, 1]\nsteps: {bc: 20}\n"
                                        "overrides: {bc: {updates_per_iteration: 10, run: {eval_every: 10, "
                                        "eval_episodes: 1}}}\n")
    over = {"updates_per_iteration": 10, "run": {"eval_every": 10, "eval_episodes": 1}}
    for seed in (0, 1):
        run_experiment("bc", "Pendulum-v1", seed, over, 20, "mine", tmp_path / "res", progress=False)
    old, changed = (tmp_path / "res" / "mine" / "bc" / "Pendulum-v1" / f"seed{s}" / "config.yaml" for s in (0, 1))
    config = yaml.safe_load(old.read_text())
    del config["task_spec"]["actions"]  # stored before the setting existed
    old.write_text(yaml.safe_dump(config))
    config["task_spec"]["horizon"], config["seed"] = 100, 1
    changed.write_text(yaml.safe_dump(config))
    spec = lambda seed: specs.RunSpec("bc", "Pendulum-v1", seed, 20, over)
    assert cost.recorded_config_change(spec(0), "mine", tmp_path / "res") is None
    assert cost.recorded_config_change(spec(1), "mine", tmp_path / "res") == "task_spec"
    main(["sweep", "--suite", str(tmp_path / "mine.yaml"), "--results", str(tmp_path / "res"), "--dry-run"])
    out = capsys.readouterr().out
    assert "seed 0  steps 20  complete\n" in out
    assert "seed 1  steps 20  complete under other settings (task_spec differs from today's): refused" in out
    assert "1 run folder made under other settings" in out
    # a plain sweep refuses the changed one by name (its table would mix settings) and keeps the other
    assert main(["sweep", "--suite", str(tmp_path / "mine.yaml"), "--results", str(tmp_path / "res"),
                 "--workers", "1"]) == 2
    err = capsys.readouterr().err
    assert "bc Pendulum-v1 seed 1: failed: " in err and "seed1 holds a run with a different config" in err
    assert "seed 0: failed" not in err


def test_the_cost_estimate_times_a_method_by_its_runs_finished_here(tmp_path):
    """A method and task with complete runs made on this host is timed by their median progress / wall_s; runs made on
    another host, or not complete, do not count."""
    import json
    import platform

    from irlbench.run.folder import run_dir
    from irlbench.suite import cost, specs

    runs = [specs.RunSpec("gail", "Pendulum-v1", seed, 3600, {}) for seed in range(4)]

    def folder(seed: int, status: dict, host: str):
        path = run_dir(tmp_path, "s", "gail", "Pendulum-v1", seed)
        path.mkdir(parents=True)
        (path / "status.json").write_text(json.dumps(status))
        (path / "meta.json").write_text(json.dumps({"host": host}))

    folder(0, {"status": "complete", "progress": 3600, "wall_s": 3600.0}, platform.node())  # 1 step/s here
    folder(1, {"status": "complete", "progress": 3600, "wall_s": 36.0}, "elsewhere")          # not this host
    folder(2, {"status": "running", "progress": 1800, "wall_s": 1.0}, platform.node())        # not complete
    assert cost.finished_run_rates(runs, "s", tmp_path) == {("gail", "Pendulum-v1"): 1.0}
    left = cost.estimate(runs, tmp_path, "s")
    assert left["env_steps"] == 1800 + 3600
    assert abs(left["hours"] - (1800 + 3600) / 3600) < 1e-9
    assert "gail timed by their finished runs here" in cost.describe_cost(left, 1)
    assert "timed by" not in cost.describe_cost(cost.estimate(runs), 1)  # no results folder: the bench's speeds
