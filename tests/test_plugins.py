"""Methods from outside the package (examples/clipped_gail): registered by IRLBENCH_PLUGINS, by an installed
package's entry point, or by a Python call, then run by `irlbench run` and in a suite beside built-in ones."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from irlbench.common.errors import UserError
from irlbench.core import registry

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "clipped_gail"
FAST = ["--set", "run.eval_every=150", "--set", "run.eval_episodes=1", "--set", "sac.learning_starts=100",
        "--set", "disc_every=50", "--no-progress"]


def irlbench(*args, env=None, cwd=None):
    return subprocess.run([sys.executable, "-m", "irlbench.cli", *args], capture_output=True, text=True,
                          timeout=600, env={**os.environ, **(env or {})}, cwd=cwd)


def plugin_env(extra_path: str = "") -> dict:
    return {"PYTHONPATH": os.pathsep.join(filter(None, [str(EXAMPLE), extra_path, os.environ.get("PYTHONPATH", "")])),
            "IRLBENCH_PLUGINS": "clipped_gail"}


def test_the_example_runs_with_irlbench_run_and_its_yaml(tmp_path):
    done = irlbench("run", "--algo", "clipped_gail", "--env", "Pendulum-v1", "--steps", "300",
                    "--results", str(tmp_path), *FAST, env=plugin_env())
    assert done.returncode == 0, done.stderr
    folder = tmp_path / "runs" / "clipped_gail" / "Pendulum-v1" / "seed0"
    config = yaml.safe_load((folder / "config.yaml").read_text())
    assert config["algorithm"]["reward_clip"] == 3.0  # the example YAML's Pendulum block
    assert json.loads((folder / "status.json").read_text())["status"] == "complete"


def test_the_example_runs_in_a_suite_beside_built_in_methods_in_worker_processes(tmp_path):
    suite = tmp_path / "mine.yaml"
    suite.write_text("algos: [gail, clipped_gail]\ntasks: [Pendulum-v1]\nseeds: [0]\nsteps: {default: 300}\n"
                     "overrides: {default: {disc_every: 50, sac: {learning_starts: 100}, "
                     "run: {eval_every: 150, eval_episodes: 1}}}\n")
    done = irlbench("sweep", "--suite", str(suite), "--workers", "2", "--results", str(tmp_path / "r"), env=plugin_env())
    assert done.returncode == 0, done.stderr
    assert "2 runs complete" in done.stdout
    assert (tmp_path / "r" / "mine" / "clipped_gail" / "Pendulum-v1" / "seed0" / "evals.csv").exists()


def test_an_installed_packages_entry_point_registers_it(tmp_path):
    site = tmp_path / "site"
    info = site / "clipped_gail_plugin-0.1.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: clipped-gail-plugin\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text("[irlbench.algorithms]\nclipped_gail = clipped_gail:register_all\n")
    env = {"PYTHONPATH": os.pathsep.join([str(site), str(EXAMPLE), os.environ.get("PYTHONPATH", "")]),
           "IRLBENCH_PLUGINS": ""}
    done = irlbench("list", env=env)
    assert done.returncode == 0, done.stderr
    assert "clipped_gail" in done.stdout and "an external example" in done.stdout


def test_register_from_python_and_its_errors(monkeypatch, tmp_path):
    from irlbench.algorithms.adversarial.gail import GAIL
    from irlbench.core.resolve import resolve_config

    monkeypatch.setattr(registry, "ALGORITHMS", dict(registry.ALGORITHMS))
    spec = tmp_path / "mine.yaml"
    spec.write_text("default: {disc_steps: 3}\n")
    registry.register("my_gail", GAIL, "GAIL under another name", yaml_path=spec)
    assert resolve_config("my_gail", "Pendulum-v1", 0).algorithm.disc_steps == 3
    with pytest.raises(UserError, match="'gail' is already registered"):
        registry.register("gail", GAIL, "again")
    with pytest.raises(UserError, match="must be lower-case letters"):
        registry.register("My GAIL", GAIL, "bad name")
    with pytest.raises(UserError, match="does not exist"):
        registry.register("other_gail", GAIL, "no yaml", yaml_path=tmp_path / "absent.yaml")


def test_a_plugin_that_does_not_import_is_a_one_line_error():
    done = irlbench("list", env={"IRLBENCH_PLUGINS": "no_such_plugin_module"})
    assert done.returncode == 2
    assert done.stderr.strip().count("\n") == 0 and "cannot import 'no_such_plugin_module'" in done.stderr
