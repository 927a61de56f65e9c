"""The expert pipeline on tiny budgets: SAC and PPO training, resume, export, demos with MuJoCo state."""

import dataclasses
import json

import numpy as np
import pytest
import torch

from irlbench.envs import get_task, make_env
from irlbench.experts import _ppo_policy_export, ensure_expert, load_policy, policy_act_fn, train_expert


def tiny(task_name, **expert):
    task = get_task(task_name)
    return dataclasses.replace(task, expert=dataclasses.replace(task.expert, **expert))


def test_sac_expert_training_resumes_where_it_stopped(tmp_path):
    task = tiny("Pendulum-v1", algo="sac", steps=300, eval_every=150, eval_episodes=1,
                sac={"learning_starts": 100, "batch_size": 32, "hidden_sizes": [16, 16]})
    work = tmp_path / "work"
    (work).mkdir()
    train_expert(dataclasses.replace(task, expert=dataclasses.replace(task.expert, steps=150)), 0, False, work)
    (work / "training.json").unlink()  # pretend the process was stopped after its first checkpoint
    state = torch.load(work / "checkpoint.pt", weights_only=True)
    assert state["stepper"]["total_steps"] == 150
    train_expert(task, 0, False, work)
    summary = json.loads((work / "training.json").read_text())
    assert [h["env_steps"] for h in summary["history"]] == [150, 300]
    assert (work / "best" / "policy.pt").exists()


def test_ppo_export_matches_sb3_deterministic_actions(tmp_path):
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    task = get_task("Pendulum-v1")
    venv = VecNormalize(DummyVecEnv([lambda: make_env(task)]), norm_reward=False)
    model = PPO("MlpPolicy", venv, n_steps=64, batch_size=32, n_epochs=1, seed=0, device="cpu",
                policy_kwargs=dict(net_arch=dict(pi=[8, 8], vf=[8, 8])))
    model.learn(128)
    venv.training = False
    policy = _ppo_policy_export(model, venv, make_env(task))
    obs = np.random.default_rng(0).normal(size=(6, 3)).astype(np.float32)
    ours = np.stack([policy_act_fn(policy)(o, True) for o in obs])
    theirs, _ = model.predict(venv.normalize_obs(obs), deterministic=True)
    assert np.allclose(ours, np.clip(theirs, -2, 2), atol=1e-5)


def test_demos_roundtrip_with_mujoco_state_and_cache(tmp_path, monkeypatch):
    import irlbench.experts as experts

    task = tiny("InvertedPendulum-v4", n_demos=2)
    out = tmp_path / "out"
    # reuse the committed expert policy instead of training one
    monkeypatch.setattr(experts, "train_expert", lambda *a, **k: load_policy(get_task("InvertedPendulum-v4").expert_dir))
    monkeypatch.setattr(experts, "work_dir_for", lambda t, seed=0, root=None: get_task("InvertedPendulum-v4").expert_dir)
    demos = ensure_expert(task, seed=5, out=out, progress=False)
    assert demos.n_episodes == 2 and demos.qpos.shape == (demos.observations.shape[0], 2)
    env = make_env(task)
    env.reset(seed=5 * 100_000)
    # the stored simulator state reproduces the stored observation
    env.unwrapped.set_state(demos.qpos[3], demos.qvel[3])
    assert np.allclose(env.unwrapped._get_obs(), demos.observations[3], atol=1e-5)
    monkeypatch.setattr(experts, "train_expert", lambda *a, **k: pytest.fail("cached demos must not retrain"))
    again = ensure_expert(task, seed=5, out=out, progress=False)
    assert np.array_equal(again.actions, demos.actions)


def test_ppo_warm_start_begins_from_the_source_tasks_checkpoint(tmp_path, monkeypatch):
    import irlbench.envs
    import irlbench.experts as experts

    ppo = {"n_steps": 64, "batch_size": 32, "n_epochs": 1, "normalize_obs": True, "net_arch": [8, 8]}
    source = tiny("Pendulum-v1", algo="ppo", steps=128, eval_every=128, eval_episodes=1, ppo=ppo)
    target = dataclasses.replace(tiny("Pendulum-v1", algo="ppo", steps=64, eval_every=64, eval_episodes=1, ppo=ppo,
                                      warm_start="PendulumSource"), name="PendulumTarget", gym_id="Pendulum-v1")
    monkeypatch.setattr(irlbench.envs, "get_task", lambda name: {"PendulumSource": source}[name])
    monkeypatch.setattr(experts, "work_dir_for", lambda task, seed=0, root=None: tmp_path / task.name)
    (tmp_path / "PendulumTarget").mkdir()
    train_expert(source, 0, False, tmp_path / "Pendulum-v1")
    loaded = []
    real_read = experts._read_ppo_state
    monkeypatch.setattr(experts, "_read_ppo_state", lambda folder: loaded.append(folder) or real_read(folder))
    train_expert(target, 0, False, tmp_path / "PendulumTarget")
    assert loaded == [tmp_path / "Pendulum-v1"]
    summary = json.loads((tmp_path / "PendulumTarget" / "training.json").read_text())
    assert [h["env_steps"] for h in summary["history"]] == [64]  # its own budget, counted from 0
