"""No file under results/ or envs/ can run code when irlbench loads it: a payload that would create a
marker file when unpickled is planted in each kind of file irlbench reads, and each load must refuse
it (a one-line UserError) with the marker never created."""

import base64
import io
import json
import pickle
import zipfile

import numpy as np
import pytest
import torch

from irlbench.common.errors import UserError


class Payload:
    """Unpickling this calls open(marker, 'w'): the marker's existence proves code ran."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return (open, (self.marker, "w"))


@pytest.fixture
def marker(tmp_path):
    path = tmp_path / "PAYLOAD_RAN"
    yield path
    assert not path.exists(), "a planted payload ran"


def refused(call, fragment=""):
    with pytest.raises(UserError) as info:
        call()
    assert "\n" not in str(info.value) and fragment in str(info.value), str(info.value)


def test_demo_file_with_a_pickled_object_array(tmp_path, marker):
    from irlbench.data.files import load_npz
    from tests.conftest import make_demos

    demos = make_demos()
    path = tmp_path / "demos.npz"
    arrays = {k: getattr(demos, k) for k in ("observations", "actions", "rewards", "terminations", "truncations",
                                             "episode_lengths")}
    arrays["actions"] = np.array([Payload(marker)] * len(demos.actions), dtype=object)
    np.savez(path, **arrays, allow_pickle=True)
    refused(lambda: load_npz(path), "pickled objects")


def test_demo_file_that_is_a_raw_pickle(tmp_path, marker):
    from irlbench.data.files import load_npz

    path = tmp_path / "demos.npz"
    path.write_bytes(pickle.dumps({"observations": Payload(marker)}))
    refused(lambda: load_npz(path), "holds a pickle")


def test_expert_policy_weights(tmp_path, marker):
    from irlbench.data.policy_file import load_policy

    (tmp_path / "policy.json").write_text(json.dumps({"obs_dim": 3, "act_dim": 1, "hidden_sizes": [8]}))
    torch.save({"trunk.0.weight": Payload(marker)}, tmp_path / "policy.pt")
    refused(lambda: load_policy(tmp_path), "cannot load expert weights")


def test_run_checkpoint_on_resume(tmp_path, marker):
    from irlbench.run.trainer import run_experiment

    over = {"updates_per_iteration": 5, "run": {"eval_every": 5, "eval_episodes": 1}}
    folder, _ = run_experiment("bc", "Pendulum-v1", 0, over, 10, "s", tmp_path / "r", progress=False)
    (folder / "status.json").write_text('{"status": "running"}')
    torch.save({"algorithm": Payload(marker), "counters": {}, "torch_rng": None}, folder / "checkpoint.pt")
    refused(lambda: run_experiment("bc", "Pendulum-v1", 0, over, 10, "s", tmp_path / "r", progress=False),
            "unreadable checkpoint")


def test_checkpoint_read_by_transfer(tmp_path, marker):
    from irlbench.run.build import load_run
    from irlbench.run.trainer import run_experiment

    over = {"updates_per_iteration": 5, "run": {"eval_every": 5, "eval_episodes": 1}}
    folder, _ = run_experiment("bc", "Pendulum-v1", 0, over, 10, "s", tmp_path / "r", progress=False)
    torch.save({"algorithm": Payload(marker)}, folder / "checkpoint.pt")
    refused(lambda: load_run(folder), "unreadable or foreign checkpoint")
    torch.save({"algorithm": Payload(marker)}, folder / "best.pt")
    refused(lambda: load_run(folder, best=True), "unreadable or foreign checkpoint")


def _sb3_zip_with_payload(path, marker):
    """An SB3 PPO zip whose data JSON carries a cloudpickled lr_schedule, the way SB3 stores callables."""
    blob = base64.b64encode(pickle.dumps(Payload(marker))).decode()
    data = {"lr_schedule": {":type:": "<class 'function'>", ":serialized:": blob}}
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("data", json.dumps(data))
        z.writestr("_stable_baselines3_version", "2.9.2")


def test_planted_sb3_checkpoint_in_the_expert_work_folder(tmp_path, marker, monkeypatch):
    import dataclasses

    import irlbench.experts.pipeline as experts
    from irlbench.envs import ExpertSpec, get_task

    work = tmp_path / "work"
    work.mkdir()
    _sb3_zip_with_payload(work / "ppo_checkpoint.zip", marker)
    (work / "ppo_vecnormalize.pkl").write_bytes(pickle.dumps(Payload(marker)))
    task = dataclasses.replace(get_task("Pendulum-v1"), expert=ExpertSpec(algo="ppo", steps=64, eval_every=64,
                                                                          ppo={"n_steps": 64, "batch_size": 32}))
    refused(lambda: experts.train_expert(task, 0, False, work), "can run code when loaded")


def test_pickle_in_the_ppo_state_file(tmp_path, marker):
    import dataclasses

    import irlbench.experts.pipeline as experts
    from irlbench.envs import ExpertSpec, get_task

    work = tmp_path / "work"
    work.mkdir()
    torch.save({"policy": Payload(marker)}, work / "ppo_state.pt")
    task = dataclasses.replace(get_task("Pendulum-v1"), expert=ExpertSpec(algo="ppo", steps=64, eval_every=64,
                                                                          ppo={"n_steps": 64, "batch_size": 32}))
    refused(lambda: experts.train_expert(task, 0, False, work), "unreadable PPO state")


def test_recovered_reward_map(tmp_path, marker, capsys):
    from irlbench.cli import main

    folder = tmp_path / "results" / "grid" / "piro" / "GridWorld-v0" / "seed0"
    folder.mkdir(parents=True)
    np.save(folder / "recovered_reward.npy", np.array([Payload(marker)], dtype=object), allow_pickle=True)
    assert main(["plot", "grid", "--suite", "grid", "--results", str(tmp_path / "results"),
                 "--out", str(tmp_path / "fig")]) == 2
    err = capsys.readouterr().err
    assert "recovered_reward.npy: not a plain array of numbers" in err and err.count("\n") == 1


@pytest.mark.parametrize("kind", ["run config", "suite", "task-style YAML"])
def test_yaml_files_are_safe_loaded(tmp_path, marker, kind):
    from irlbench.common.config import load_yaml
    from irlbench.run.folder import read_run_config

    text = f"algo: !!python/object/apply:builtins.open ['{marker}', 'w']\n"
    path = tmp_path / "file.yaml"
    path.write_text(text)
    if kind == "run config":
        refused(lambda: read_run_config(path), "damaged run config")
    else:
        refused(lambda: load_yaml(path), "YAML syntax error")


def test_the_ppo_state_round_trips_without_pickle(tmp_path):
    """The pickle-free PPO state restores weights, optimizer and VecNormalize statistics exactly."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    from irlbench.envs import get_task, make_env
    from irlbench.experts.ppo_expert import _load_vecnormalize_state, _ppo_state

    def build():
        venv = VecNormalize(DummyVecEnv([lambda: make_env(get_task("Pendulum-v1"))]))
        return PPO("MlpPolicy", venv, n_steps=64, batch_size=32, n_epochs=1, seed=0, device="cpu"), venv

    model, venv = build()
    model.learn(128)
    buf = io.BytesIO()
    torch.save(_ppo_state(model, venv), buf)
    buf.seek(0)
    state = torch.load(buf, weights_only=True)
    fresh, fresh_venv = build()
    fresh.policy.load_state_dict(state["policy"])
    fresh.policy.optimizer.load_state_dict(state["optimizer"])
    _load_vecnormalize_state(fresh_venv, state["vecnormalize"])
    for a, b in zip(model.policy.state_dict().values(), fresh.policy.state_dict().values()):
        assert torch.equal(a, b)
    assert np.array_equal(fresh_venv.obs_rms.mean, venv.obs_rms.mean) and fresh_venv.obs_rms.count == venv.obs_rms.count
    assert state["num_timesteps"] == model.num_timesteps == 128
