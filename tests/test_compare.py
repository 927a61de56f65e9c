"""`irlbench compare` (issue 50): a user's own method (examples/clipped_gail, a plugin) run at a suite's settings,
set beside the suite's published runs with the probability of improvement over each; runs made under other
rules (task, budget, demo count, expert) are refused in one line."""

import json
import shutil

import pytest
import yaml

from tests.test_plugins import irlbench, plugin_env

SUITE = ("algos: [bc, gail]\ntasks: [Pendulum-v1]\nseeds: [0, 1]\nsteps: {default: 300, bc: 100}\n"
         "overrides: {default: {run: {n_expert_trajs: 2, eval_every: 150, eval_episodes: 1}},\n"
         "            gail: {disc_every: 50, sac: {learning_starts: 100}}, bc: {updates_per_iteration: 50, "
         "run: {eval_every: 50}}}\n")
MINE = ["--steps", "300", "--set", "disc_every=50", "--set", "sac.learning_starts=100", "--set", "run.n_expert_trajs=2",
        "--set", "run.eval_every=150", "--set", "run.eval_episodes=1", "--no-progress"]


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    root = tmp_path_factory.mktemp("compare")
    suite = root / "tiny.yaml"
    suite.write_text(SUITE)
    done = irlbench("sweep", "--suite", str(suite), "--workers", "2", "--results", str(root / "published"))
    assert done.returncode == 0, done.stderr
    for seed in (0, 1):
        done = irlbench("run", "--algo", "clipped_gail", "--env", "Pendulum-v1", "--seed", str(seed), "--suite", "mine",
                        "--results", str(root / "mine"), *MINE, env=plugin_env())
        assert done.returncode == 0, done.stderr
    return root, suite


def test_a_plugin_method_is_set_beside_the_published_runs(made):
    root, suite = made
    done = irlbench("compare", str(root / "mine" / "mine"), "--suite", str(suite), "--results", str(root / "published"),
                    "--bootstrap-reps", "100")
    assert done.returncode == 0, done.stderr
    lines = {line.split("|")[1].strip(): line for line in done.stdout.splitlines() if line.startswith("| ")}
    assert list(lines)[1:] == ["clipped_gail (yours)", "bc", "gail"]  # header, yours, the published in suite order
    for method in ("gail", "bc"):
        cells = [c.strip() for c in lines[method].split("|")[1:-1]]
        assert cells[1] == "2" and cells[-1][0].isdigit(), cells  # 2 runs; P(clipped_gail > it) is a number
    assert (root / "mine" / "mine" / "compare-tiny.md").read_text().startswith("Your runs")


def _variant(made, tmp_path, edit_config=None, edit_meta=None):
    root, _ = made
    mine = tmp_path / "mine"
    shutil.copytree(root / "mine" / "mine", mine)
    folder = mine / "clipped_gail" / "Pendulum-v1" / "seed0"
    if edit_config:
        config = yaml.safe_load((folder / "config.yaml").read_text())
        edit_config(config)
        (folder / "config.yaml").write_text(yaml.safe_dump(config))
        if config["task"] != "Pendulum-v1":
            (mine / "clipped_gail" / config["task"]).mkdir()
            folder = shutil.move(folder, mine / "clipped_gail" / config["task"] / "seed0")
    if edit_meta:
        meta = json.loads((folder / "meta.json").read_text())
        edit_meta(meta)
        (folder / "meta.json").write_text(json.dumps(meta))
    return mine


@pytest.mark.parametrize("name, edit_config, edit_meta, message", [
    ("task", lambda c: c.update(task="InvertedPendulum-v4"), None, r"is on InvertedPendulum-v4; the published tiny runs are on Pendulum-v1"),
    ("budget", lambda c: c["run"].update(total_steps=600), None, r"ran 600 env steps; the published tiny runs 300"),
    ("demos", lambda c: c["run"].update(n_expert_trajs=5), None, r"was handed 5 demos; the published tiny runs 2"),
    ("expert", None, lambda m: m["demos"].update(expert_return_mean=-400.0), r"is on an expert of return -400.0"),
])
def test_runs_made_under_other_rules_are_refused_in_one_line(made, tmp_path, name, edit_config, edit_meta, message):
    from irlbench.common.errors import UserError
    from irlbench.report.compare import compare
    from irlbench.suite.specs import load_suite

    root, suite = made
    mine = _variant(made, tmp_path, edit_config, edit_meta)
    with pytest.raises(UserError, match=message) as info:
        compare(mine, load_suite(str(suite)), root / "published", reps=50)
    assert "\n" not in str(info.value)
