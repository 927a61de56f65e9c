"""The expert pipeline on tiny budgets: SAC and PPO training, resume, export, demos with MuJoCo state."""

import dataclasses
import json
import zipfile

import numpy as np
import pytest
import torch

from irlbench.data.files import load_npz
from irlbench.data.policy_file import load_policy, policy_act_fn
from irlbench.envs import get_task, make_env
from irlbench.experts.pipeline import ensure_expert, train_expert
from irlbench.experts.ppo_expert import _ppo_policy_export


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


def test_a_finished_sac_expert_goes_on_from_its_checkpoint_when_asked_for_more_steps(tmp_path):
    task = tiny("Pendulum-v1", algo="sac", steps=300, eval_every=150, eval_episodes=1,
                sac={"learning_starts": 100, "batch_size": 32, "hidden_sizes": [16, 16]})
    work = tmp_path / "work"
    train_expert(dataclasses.replace(task, expert=dataclasses.replace(task.expert, steps=150)), 0, False, work)
    assert json.loads((work / "training.json").read_text())["steps"] == 150  # finished at its budget
    train_expert(task, 0, False, work)  # `irlbench expert --steps 300` on the same folder
    summary = json.loads((work / "training.json").read_text())
    assert summary["steps"] == 300 and [h["env_steps"] for h in summary["history"]] == [150, 300]
    before = (work / "training.json").stat().st_mtime_ns
    train_expert(dataclasses.replace(task, expert=dataclasses.replace(task.expert, steps=200)), 0, False, work)
    assert (work / "training.json").stat().st_mtime_ns == before  # a shorter budget: the finished one stands


def test_a_confirmed_best_is_the_mean_of_its_confirmation_episodes_and_the_saved_policy_scores_it(tmp_path):
    from irlbench.data.evaluate import evaluate
    from irlbench.experts.sac_expert import CONFIRM_SEED_BASE

    task = tiny("Pendulum-v1", algo="sac", steps=450, eval_every=150, eval_episodes=1, confirm_episodes=3,
                sac={"learning_starts": 100, "batch_size": 32, "hidden_sizes": [16, 16]})
    work = tmp_path / "work"
    train_expert(task, 0, False, work)
    summary = json.loads((work / "training.json").read_text())
    assert summary["selection"] == {"eval_episodes": 1, "confirm_episodes": 3}
    confirmed = [h for h in summary["history"] if "confirm_return_mean" in h]
    assert confirmed and confirmed[0] is summary["history"][0]  # the first evaluation always beats -inf
    # the best is a confirmation's mean (not a one-episode screen), the highest one seen
    assert summary["best_return"] == max(h["confirm_return_mean"] for h in confirmed)
    again = evaluate(policy_act_fn(load_policy(work / "best")), make_env(task), 3, seed_base=CONFIRM_SEED_BASE)
    assert again.return_mean == pytest.approx(summary["best_return"], rel=1e-5)


def test_a_training_resumes_under_the_selection_rule_it_started_with(tmp_path, capsys):
    base = tiny("Pendulum-v1", algo="sac", steps=150, eval_every=150, eval_episodes=1,
                sac={"learning_starts": 100, "batch_size": 32, "hidden_sizes": [16, 16]})
    work = tmp_path / "work"
    train_expert(base, 0, False, work)  # started without confirmation
    (work / "training.json").unlink()  # stopped after its checkpoint
    train_expert(dataclasses.replace(base, expert=dataclasses.replace(base.expert, steps=300, confirm_episodes=3)),
                 0, False, work)
    summary = json.loads((work / "training.json").read_text())
    assert summary["selection"]["confirm_episodes"] == 0
    assert not any("confirm_return_mean" in h for h in summary["history"])
    assert "goes on with confirm_episodes=0" in capsys.readouterr().err


@pytest.mark.parametrize("fields", [{"confirm_episodes": -1}, {"confirm_episodes": 2.5}, {"state_dtype": "float16"},
                                    {"demo_storage": "zip"}, {"demo_storage": "replay", "state_dtype": "float32"},
                                    {"demo_storage": "replay", "algo": "exact"}])
def test_a_bad_expert_selection_or_storage_setting_is_refused_by_name(fields):
    from irlbench.common.errors import UserError
    from irlbench.envs import ExpertSpec

    with pytest.raises(UserError, match=f"expert.{next(iter(fields))}"):
        ExpertSpec(**fields)


def test_a_second_training_in_a_folder_in_use_is_refused_before_it_writes(tmp_path):
    from irlbench.common.errors import UserError
    from irlbench.common.files import locked

    task = tiny("Pendulum-v1", algo="sac", steps=150, eval_every=150, eval_episodes=1,
                sac={"learning_starts": 100, "batch_size": 32, "hidden_sizes": [16, 16]})
    work = tmp_path / "work"
    with locked(work, what="expert training folder"):  # another process training here
        with pytest.raises(UserError, match=f"expert training folder {work} is in use by another process"):
            train_expert(task, 0, False, work)
        assert not (work / "checkpoint.pt").exists()
    train_expert(task, 0, False, work)  # once it lets go, the folder trains
    assert (work / "training.json").exists()


def test_cached_demos_of_a_shorter_training_are_not_returned_for_a_longer_recipe(tmp_path, monkeypatch):
    import irlbench.experts.pipeline as experts

    task = tiny("Pendulum-v1", algo="sac", steps=300, eval_every=150, eval_episodes=1, n_demos=1,
                sac={"learning_starts": 100, "batch_size": 32, "hidden_sizes": [16, 16]})
    short = dataclasses.replace(task, expert=dataclasses.replace(task.expert, steps=150))
    out, work = tmp_path / "out", tmp_path / "work"
    first = ensure_expert(short, out=out, work_root=work, progress=False, match_recipe=True)
    assert first.meta["expert_training"]["steps"] == 150
    # a run (no recipe asked) takes the kept demos whatever trained them
    monkeypatch.setattr(experts, "train_expert", lambda *a, **k: pytest.fail("a run must not retrain"))
    assert ensure_expert(task, out=out, work_root=work, progress=False).meta["expert_training"]["steps"] == 150
    monkeypatch.undo()
    # `irlbench expert --steps 300` on the same --out: goes on training, then rolls out again
    longer = ensure_expert(task, out=out, work_root=work, progress=False, match_recipe=True)
    assert longer.meta["expert_training"]["steps"] == 300
    assert json.loads((out / "training.json").read_text())["steps"] == 300


def test_expert_sac_settings_are_the_requests_and_a_checkpoint_goes_on_only_under_its_own(tmp_path):
    from irlbench.common.errors import UserError
    from irlbench.experts.sac_expert import expert_sac_config
    from irlbench.experts.training import with_expert_recipe

    task = tiny("Pendulum-v1", algo="sac", steps=300, eval_every=150, eval_episodes=1,
                sac={"learning_starts": 100, "batch_size": 32, "hidden_sizes": [16, 16]})
    assert expert_sac_config(task).lr == 1e-3  # Pendulum's
    faster = with_expert_recipe(task, sac={"lr": 2e-3})  # `irlbench expert --sac lr=2e-3`
    cfg = expert_sac_config(faster)
    assert (cfg.lr, cfg.batch_size, tuple(cfg.hidden_sizes)) == (2e-3, 32, (16, 16))  # over the task's, not instead
    work = tmp_path / "work"
    train_expert(dataclasses.replace(faster, expert=dataclasses.replace(faster.expert, steps=150)), 0, False, work)
    (work / "training.json").unlink()  # stopped after its first checkpoint
    with pytest.raises(UserError, match=r"other SAC settings \(lr=0.002\) than this request's \(lr=0.001\)"):
        train_expert(task, 0, False, work)
    train_expert(faster, 0, False, work)  # its own settings: goes on
    summary = json.loads((work / "training.json").read_text())
    assert [h["env_steps"] for h in summary["history"]] == [150, 300] and summary["sac"]["lr"] == 2e-3


def test_cached_demos_of_other_sac_settings_are_not_returned_for_a_recipe(tmp_path, monkeypatch):
    import irlbench.experts.pipeline as experts
    from irlbench.experts.training import with_expert_recipe

    task = tiny("Pendulum-v1", algo="sac", steps=150, eval_every=150, eval_episodes=1, n_demos=1,
                sac={"learning_starts": 100, "batch_size": 32, "hidden_sizes": [16, 16]})
    out = tmp_path / "out"
    assert ensure_expert(task, out=out, work_root=tmp_path / "a", progress=False,
                         match_recipe=True).meta["expert_training"]["sac"]["lr"] == 1e-3
    with monkeypatch.context() as m:  # the same recipe again: the kept demos
        m.setattr(experts, "train_expert", lambda *a, **k: pytest.fail("the same recipe must not retrain"))
        ensure_expert(task, out=out, work_root=tmp_path / "a", progress=False, match_recipe=True)
    other = ensure_expert(with_expert_recipe(task, sac={"lr": 2e-3}), out=out, work_root=tmp_path / "b",
                          progress=False, match_recipe=True)
    assert other.meta["expert_training"]["sac"]["lr"] == 2e-3  # trained anew, not the kept demos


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


@pytest.mark.parametrize("state_dtype", ["float64", "float32"])
def test_demos_roundtrip_with_mujoco_state_and_cache(tmp_path, monkeypatch, state_dtype):
    import irlbench.experts.pipeline as experts

    task = tiny("InvertedPendulum-v4", n_demos=2, state_dtype=state_dtype)
    out = tmp_path / "out"
    # reuse the committed expert policy instead of training one
    monkeypatch.setattr(experts, "train_expert", lambda *a, **k: load_policy(get_task("InvertedPendulum-v4").expert_dir))
    monkeypatch.setattr(experts, "work_dir_for", lambda t, seed=0, root=None: get_task("InvertedPendulum-v4").expert_dir)
    demos = ensure_expert(task, seed=5, out=out, progress=False)
    assert demos.n_episodes == 2 and demos.qpos.shape == (demos.observations.shape[0], 2)
    stored = load_npz(out / "demos.npz")
    assert stored.qpos.dtype == stored.qvel.dtype == np.dtype(state_dtype) == stored.meta["state_dtype"]
    env = make_env(task)
    env.reset(seed=5 * 100_000)
    # the stored simulator state reproduces the stored observation
    env.unwrapped.set_state(demos.qpos[3], demos.qvel[3])
    assert np.allclose(env.unwrapped._get_obs(), demos.observations[3], atol=1e-5)
    monkeypatch.setattr(experts, "train_expert", lambda *a, **k: pytest.fail("cached demos must not retrain"))
    again = ensure_expert(task, seed=5, out=out, progress=False)
    assert np.array_equal(again.actions, demos.actions)
    # deterministic demos execute the mean: it is stored once and read back as its own array
    assert "mean_actions.npy" not in zipfile.ZipFile(out / "demos.npz").namelist()
    assert np.array_equal(stored.mean_actions, demos.mean_actions) and stored.mean_actions is not stored.actions


def _replay_stored_demos(tmp_path, monkeypatch, task_name="InvertedPendulum-v4", n_demos=2):
    """Replay-stored demos rolled out from the task's committed expert policy (no training)."""
    import irlbench.experts.pipeline as experts

    committed = get_task(task_name).expert_dir
    task = tiny(task_name, n_demos=n_demos, demo_storage="replay")
    monkeypatch.setenv("IRLBENCH_CACHE", str(tmp_path / "cache"))  # each test replays afresh
    monkeypatch.setattr(experts, "train_expert", lambda *a, **k: load_policy(committed))
    monkeypatch.setattr(experts, "work_dir_for", lambda t, seed=0, root=None: committed)
    monkeypatch.setattr("irlbench.data.rollout.get_task", lambda name, overrides=None: task)  # the replay's task
    out = tmp_path / "out"
    return ensure_expert(task, seed=3, out=out, progress=False), out / "demos.npz"


@pytest.mark.parametrize("task_name", ["InvertedPendulum-v4", "Humanoid-v4"])
def test_replay_stored_demos_hold_no_observations_and_load_bit_for_bit(tmp_path, monkeypatch, capsys, task_name):
    assert get_task("Humanoid-v4").expert.demo_storage == "replay"  # 376-dim observations: the task that needs it
    demos, path = _replay_stored_demos(tmp_path, monkeypatch, task_name)
    names = zipfile.ZipFile(path).namelist()
    assert not {"observations.npy", "qpos.npy", "qvel.npy"} & set(names) and "last_observations.npy" in names
    stored = load_npz(path)
    assert stored.meta["storage"] == "replay" and stored.qpos.dtype == np.float64
    for name in ("observations", "qpos", "qvel", "actions", "mean_actions", "sampled_actions", "raw_means", "rewards"):
        assert np.array_equal(getattr(stored, name), getattr(demos, name)), name
    assert f"rebuilt 2 episodes ({demos.n_transitions} steps) of {task_name}" in capsys.readouterr().err


def test_a_verified_replay_is_cached_and_a_broken_cache_is_replayed_again(tmp_path, monkeypatch, capsys):
    import irlbench.experts.pipeline as experts

    demos, path = _replay_stored_demos(tmp_path, monkeypatch)  # its read-back replayed and cached it
    assert "by replay in" in capsys.readouterr().err
    [cached] = (tmp_path / "cache" / "replayed-demos").iterdir()
    real_rollout = experts.rollout_demos
    monkeypatch.setattr(experts, "rollout_demos", lambda *a, **k: pytest.fail("a cached replay must not replay"))
    assert np.array_equal(load_npz(path).observations, demos.observations)
    cached.write_bytes(b"PK\x03\x04 truncated")
    monkeypatch.setattr(experts, "rollout_demos", real_rollout)
    again = load_npz(path)
    assert np.array_equal(again.observations, demos.observations) and np.array_equal(again.qpos, demos.qpos)
    assert "by replay in" in capsys.readouterr().err and np.load(cached)["observations"].shape == demos.observations.shape


def _replay_stored_committed_tasks():
    from irlbench.data.files import demo_meta
    from irlbench.envs import task_names

    return [n for n in task_names() if (demo_meta(get_task(n)) or {}).get("storage") == "replay"]


@pytest.mark.parametrize("task_name", _replay_stored_committed_tasks())
def test_committed_replay_stored_demos_rebuild_on_this_machine(tmp_path, monkeypatch, task_name):
    """The committed files replay bit for bit here too (load_npz refuses them otherwise), not only where they
    were rolled out."""
    monkeypatch.setenv("IRLBENCH_CACHE", str(tmp_path / "cache"))  # no earlier replay to lean on
    task = get_task(task_name)
    demos = load_npz(task.expert_dir / "demos.npz")
    assert demos.observations.shape == (demos.n_transitions + demos.n_episodes, make_env(task).observation_space.shape[0])
    assert float(demos.episode_returns().mean()) == pytest.approx(demos.meta["expert_return_mean"], rel=1e-6)


def _rewrite(path, target, **changes):
    with np.load(path, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    arrays.update(changes)
    for name in [k for k, v in changes.items() if v is None]:
        del arrays[name]
    np.savez_compressed(target, **arrays)
    return target


@pytest.mark.parametrize("edit", ["reward", "last_observation", "action", "no_last_observations", "action_width",
                                  "one_action_short"])
def test_a_replay_stored_file_that_does_not_replay_to_itself_is_refused(tmp_path, monkeypatch, edit):
    from irlbench.common.errors import UserError

    _, path = _replay_stored_demos(tmp_path, monkeypatch)
    with np.load(path, allow_pickle=False) as z:
        rewards, last, actions = z["rewards"].copy(), z["last_observations"].copy(), z["actions"].copy()
    rewards[5] += 1e-3
    last[1, 0] += 1e-6
    actions[10] *= -1
    changes = {"reward": {"rewards": rewards}, "last_observation": {"last_observations": last},
               "action": {"actions": actions}, "no_last_observations": {"last_observations": None},
               "action_width": {"actions": np.concatenate([actions, actions], axis=1)},
               "one_action_short": {"actions": actions[:-1]}}[edit]
    bad = _rewrite(path, tmp_path / "bad.npz", **changes)
    match = {"no_last_observations": "missing arrays last_observations",
             "action_width": r"actions of shape \(\d+, 2\), but InvertedPendulum-v4's episodes .* need \(\d+, 1\)",
             "one_action_short": r"actions of shape \(\d+, 1\), but .* need"}.get(edit, "does not reproduce|ran past")
    with pytest.raises(UserError, match=match):
        load_npz(bad)


def test_ppo_warm_start_begins_from_the_source_tasks_checkpoint(tmp_path, monkeypatch):
    import irlbench.experts.ppo_expert as experts

    ppo = {"n_steps": 64, "batch_size": 32, "n_epochs": 1, "normalize_obs": True, "net_arch": [8, 8]}
    source = tiny("Pendulum-v1", algo="ppo", steps=128, eval_every=128, eval_episodes=1, ppo=ppo)
    target = dataclasses.replace(tiny("Pendulum-v1", algo="ppo", steps=64, eval_every=64, eval_episodes=1, ppo=ppo,
                                      warm_start="PendulumSource"), name="PendulumTarget", gym_id="Pendulum-v1")
    monkeypatch.setattr(experts, "get_task", lambda name: {"PendulumSource": source}[name])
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


# -- the demos' action records (executed, mean, sampled, raw mean) and the task's selection rule ------------
def _squashed_policy(task):
    from irlbench.sac.networks import GaussianPolicy

    env = make_env(task)
    torch.manual_seed(0)
    return GaussianPolicy(env.observation_space.shape[0], env.action_space.shape[0], (8, 8),
                          action_low=env.action_space.low, action_high=env.action_space.high).eval()


@pytest.mark.parametrize("deterministic", [True, False])
def test_demos_hold_the_mean_a_sample_and_the_raw_mean_beside_the_executed_action(tmp_path, deterministic):
    from irlbench.data.policy_file import policy_step_fn
    from irlbench.data.rollout import rollout_demos
    from irlbench.experts.pipeline import _finish_demos

    task = get_task("Pendulum-v1")
    policy = _squashed_policy(task)
    demos = rollout_demos(policy_step_fn(policy, seed=3), task, 2, 3, deterministic)
    _finish_demos(demos, task, 3, 2, deterministic, {"algo": "sac", "steps": 0, "seed": 3, "best_return": None,
                                                     "wall_s": 0.0, "target_return": None}, policy)
    demos.save(tmp_path / "demos.npz")
    back = load_npz(tmp_path / "demos.npz")
    executed = back.mean_actions if deterministic else back.sampled_actions
    assert np.array_equal(back.actions, executed)
    assert not np.allclose(back.mean_actions, back.sampled_actions)  # a sample is not the mean
    # the raw mean is the tanh preimage of the mean action, in the policy's normalised units
    assert back.meta["raw_means"] == "tanh_preimage" and back.meta["executed_actions"] == ("mean" if deterministic else "sampled")
    assert np.allclose(np.tanh(back.raw_means) * 2.0, back.mean_actions, atol=1e-5)
    obs = torch.as_tensor(back.transitions()["obs"][:5])
    with torch.no_grad():
        mean, _ = policy.distribution_params(obs)
    assert np.allclose(back.raw_means[:5], mean.numpy(), atol=1e-6)
    assert (back.raw_actions() is not None) == deterministic  # exact preimages of mean actions only


def test_run_demo_actions_hands_the_chosen_actions_at_the_same_states():
    from irlbench.common.errors import UserError
    from irlbench.data.policy_file import policy_step_fn
    from irlbench.data.rollout import rollout_demos

    task = get_task("Pendulum-v1")
    demos = rollout_demos(policy_step_fn(_squashed_policy(task), 0), task, 1, 0, True)
    demos.meta = {"executed_actions": "mean", "raw_means": "tanh_preimage"}
    sampled = demos.with_actions("sampled")
    assert np.array_equal(sampled.actions, demos.sampled_actions)
    assert np.array_equal(sampled.observations, demos.observations)
    assert sampled.raw_actions() is None  # the raw mean is not a sampled action's preimage
    assert demos.with_actions("executed") is demos and demos.with_actions("mean").raw_actions() is not None
    with pytest.raises(UserError, match="run.demo_actions must be one of executed, mean, sampled"):
        demos.with_actions("noisy")
    plain = dataclasses.replace(demos, mean_actions=None, sampled_actions=None, raw_means=None)
    with pytest.raises(UserError, match="needs demos that store the expert's sampled actions"):
        plain.with_actions("sampled")


def _episodes(lengths, returns, terminated):
    from irlbench.data.demos import ExpertDemos

    t = sum(lengths)
    rewards = np.concatenate([np.full(n, r / n, np.float32) for n, r in zip(lengths, returns)])
    term = np.zeros(t, bool)
    ends = np.cumsum(lengths) - 1
    term[ends[np.asarray(terminated)]] = True
    obs = np.arange(t + len(lengths), dtype=np.float32)[:, None]
    return ExpertDemos(obs, np.zeros((t, 1), np.float32), rewards, term, ~term & np.isin(np.arange(t), ends),
                       np.asarray(lengths), meta={"task": "X"})


def test_demo_selection_hands_only_full_length_episodes_above_the_return_floor_and_says_which():
    from irlbench.common.errors import UserError
    from irlbench.data.demos import select_episodes

    demos = _episodes([5, 3, 5, 5], [10.0, 2.0, 4.0, 9.0], [False, True, False, False])
    assert select_episodes(demos, {}) is demos
    kept = select_episodes(demos, {"full_length": True, "min_return": 5.0})
    assert kept.meta["selected_episodes"] == [0, 3] and kept.meta["episodes_in_file"] == 4
    assert np.allclose(kept.episode_returns(), [10.0, 9.0])
    assert np.array_equal(kept.observations[:, 0], np.r_[np.arange(0, 6), np.arange(16, 22)])  # episodes 0 and 3
    kept.validate("selected")
    assert select_episodes(demos, {"full_length": True}).meta["selected_episodes"] == [0, 2, 3]
    with pytest.raises(UserError, match=r"hold only 2 .*demo_selection .* \(of 4 recorded\)"):
        kept.subset(3)
    with pytest.raises(UserError, match="unknown key.*min_length.*accepted: full_length, min_return"):
        select_episodes(demos, {"min_length": 3})
    with pytest.raises(UserError, match="no episode passes"):
        select_episodes(demos, {"min_return": 100.0})


def test_runs_are_normalised_by_the_pool_their_demos_are_handed_from_whatever_their_number():
    from irlbench.data.demos import normaliser_return, select_episodes

    demos = _episodes([5, 3, 5, 5], [10.0, 2.0, 4.0, 9.0], [False, True, False, False])
    demos.meta["expert_return_mean"] = 6.25  # the file's mean, the short episode included
    assert normaliser_return(select_episodes(demos, {}).meta) == 6.25
    pool = select_episodes(demos, {"full_length": True})  # episodes 0, 2, 3
    assert normaliser_return(pool.meta) == pytest.approx(23.0 / 3)
    assert normaliser_return(pool.subset(1).meta) == pytest.approx(23.0 / 3)  # one demo handed, same normaliser
    everything = select_episodes(demos, {"min_return": 1.0})  # drops none: the file's own expert return
    assert normaliser_return(everything.meta) == 6.25


def test_the_committed_hopper_runs_are_normalised_by_its_full_length_demos():
    from irlbench.data.demos import normaliser_return, select_episodes
    from irlbench.data.files import load_demos

    task = get_task("Hopper-v4")
    demos = load_demos(task.expert_dir / "demos.npz")
    pool = select_episodes(demos, task.demo_selection)
    assert len(pool.episode_lengths) < demos.n_episodes  # 5 of its 25 end in a fall (one at step 1000)
    assert normaliser_return(pool.meta) == pytest.approx(float(pool.episode_returns().mean()))
    assert normaliser_return(pool.meta) > demos.meta["expert_return_mean"]


def test_a_task_spec_with_an_unknown_selection_key_is_refused():
    from irlbench.common.errors import UserError

    with pytest.raises(UserError, match="demo_selection has unknown key"):
        get_task("Pendulum-v1", {"demo_selection": {"best": 3}})


def test_a_run_records_the_demo_episodes_and_actions_it_was_handed(tmp_path):
    from irlbench.core.resolve import resolve_config
    from irlbench.data.policy_file import policy_step_fn
    from irlbench.data.rollout import rollout_demos
    from irlbench.experts.pipeline import _finish_demos
    from irlbench.run.trainer import Trainer

    task = get_task("Pendulum-v1")
    policy = _squashed_policy(task)
    demos = rollout_demos(policy_step_fn(policy, 0), task, 4, 0, True)
    _finish_demos(demos, task, 0, 4, True, {"algo": "sac", "steps": 0, "seed": 0, "best_return": None, "wall_s": 0.0,
                                            "target_return": None}, policy)
    floor = float(np.sort(demos.episode_returns())[1])  # drops exactly the worst episode
    demos.save(tmp_path / "demos.npz")
    fast = {"run": {"demos": str(tmp_path / "demos.npz"), "n_expert_trajs": 2, "eval_every": 100,
                    "eval_episodes": 1, "demo_actions": "sampled"}}
    cfg = resolve_config("bc", "Pendulum-v1", 0, fast, 100)
    cfg = dataclasses.replace(cfg, task=dataclasses.replace(cfg.task, demo_selection={"min_return": floor}))
    Trainer(cfg, tmp_path / "run", progress=False).run()
    handed = json.loads((tmp_path / "run" / "meta.json").read_text())["demos"]
    kept = [i for i, r in enumerate(demos.episode_returns()) if r >= floor]
    assert handed["episodes"] == kept[:2] and handed["selection"] == {"min_return": floor}
    assert handed["actions"] == "sampled"
    assert handed["return_mean"] == pytest.approx(float(demos.episode_returns()[kept[:2]].mean()), rel=1e-5)
    # the normaliser of the run's scores and which expert it is, for tables built after the expert is replaced
    assert handed["expert_return_mean"] == pytest.approx(demos.meta["expert_return_mean"])
    assert handed["random_return_mean"] == pytest.approx(demos.meta["random_return_mean"])
    assert handed["expert"] == {"algo": "sac", "seed": 0, "steps": 0}


def test_the_committed_expert_is_replaced_only_when_asked(monkeypatch):
    import irlbench.experts.pipeline as experts
    from irlbench.common.errors import UserError

    monkeypatch.setattr(experts, "train_expert", lambda *a, **k: pytest.fail("refused before any training"))
    task = get_task("InvertedPendulum-v4")
    before = (task.expert_dir / "demos.npz").read_bytes()
    with pytest.raises(UserError, match="committed expert .* pass --force"):
        ensure_expert(task, n_demos=3, progress=False)  # another demo count than the committed 25
    with pytest.raises(UserError, match="pass --force"):
        ensure_expert(task, progress=False, rollout_only=True)
    assert (task.expert_dir / "demos.npz").read_bytes() == before
    assert ensure_expert(task, progress=False).n_episodes == 25  # the committed demos, as cached


def test_an_unfinished_sac_expert_goes_on_from_its_committed_warm_start_on_a_fresh_machine(tmp_path, monkeypatch):
    import irlbench.envs
    import irlbench.experts.sac_expert as experts

    monkeypatch.setattr(irlbench.envs, "EXPERTS_DIR", tmp_path / "experts")  # the committed experts' folder
    task = tiny("Pendulum-v1", algo="sac", steps=150, eval_every=150, eval_episodes=1,
                sac={"learning_starts": 100, "batch_size": 32, "hidden_sizes": [16, 16]})
    first = tmp_path / "machine1"
    train_expert(task, 0, False, first)
    (first / "training.json").unlink()  # stopped after its first checkpoint
    monkeypatch.setattr(experts, "work_dir_for", lambda t, seed=0, root=None: first)
    path = experts.export_warm_start(task, 0)
    assert path == tmp_path / "experts" / "Pendulum-v1" / experts.WARM_START_FILE
    small = torch.load(path, weights_only=True)
    assert "buffer" not in small["agent"] and small["total_steps"] == 150
    longer = dataclasses.replace(task, expert=dataclasses.replace(task.expert, steps=300))
    second = tmp_path / "machine2"  # no checkpoint there: the warm start is read
    train_expert(longer, 0, False, second)
    summary = json.loads((second / "training.json").read_text())
    assert [h["env_steps"] for h in summary["history"]] == [150, 300]
    [warm] = summary["warm_starts"]
    assert warm["from_steps"] == 150 and "without the replay buffer" in warm["note"]
    assert summary["sac"]["hidden_sizes"] == [16, 16]
    # a warm start of other SAC settings is refused, not silently mixed in
    other = dataclasses.replace(longer, expert=dataclasses.replace(longer.expert, sac={**longer.expert.sac, "lr": 1e-4}))
    from irlbench.common.errors import UserError

    with pytest.raises(UserError, match="other SAC settings"):
        train_expert(other, 0, False, tmp_path / "machine3")
    # another seed's training does not start from this seed's weights: it trains from scratch
    train_expert(longer, 1, False, tmp_path / "machine4")
    other_seed = json.loads((tmp_path / "machine4" / "training.json").read_text())
    assert "warm_starts" not in other_seed and [h["env_steps"] for h in other_seed["history"]] == [150, 300]
    assert experts.warm_start_seed(path) == 0


def test_a_training_warm_started_twice_records_both_warm_starts(tmp_path, monkeypatch):
    """A training moved to a fresh machine twice lost its buffer twice: its summary names both warm starts."""
    import irlbench.envs
    import irlbench.experts.sac_expert as experts

    monkeypatch.setattr(irlbench.envs, "EXPERTS_DIR", tmp_path / "experts")
    task = tiny("Pendulum-v1", algo="sac", steps=150, eval_every=150, eval_episodes=1,
                sac={"learning_starts": 100, "batch_size": 32, "hidden_sizes": [16, 16]})
    machines = [tmp_path / f"machine{i}" for i in range(3)]
    for i, work in enumerate(machines):
        longer = dataclasses.replace(task, expert=dataclasses.replace(task.expert, steps=150 * (i + 1)))
        train_expert(longer, 0, False, work)  # goes on from the warm start the last machine exported
        monkeypatch.setattr(experts, "work_dir_for", lambda t, seed=0, root=None, work=work: work)
        experts.export_warm_start(longer, 0)
    summary = json.loads((machines[2] / "training.json").read_text())
    assert [w["from_steps"] for w in summary["warm_starts"]] == [150, 300]
    assert [h["env_steps"] for h in summary["history"]] == [150, 300, 450]


def test_a_warm_start_over_the_size_budget_leaves_out_the_adam_moments_and_says_so(tmp_path, monkeypatch):
    """Humanoid's whole warm start is 8.1 MB: above the budget the actor's and critics' optimiser state is left
    out (weights, temperature and its optimiser kept), and the training goes on with new Adam moments, recorded."""
    import irlbench.envs
    import irlbench.experts.sac_expert as experts

    monkeypatch.setattr(irlbench.envs, "EXPERTS_DIR", tmp_path / "experts")
    task = tiny("Pendulum-v1", algo="sac", steps=150, eval_every=150, eval_episodes=1,
                sac={"learning_starts": 100, "batch_size": 32, "hidden_sizes": [16, 16]})
    first = tmp_path / "machine1"
    train_expert(task, 0, False, first)
    monkeypatch.setattr(experts, "work_dir_for", lambda t, seed=0, root=None: first)
    whole = torch.load(experts.export_warm_start(task, 0), weights_only=True)
    assert "optimisers_left_out" not in whole and {"actor_opt", "critic_opt"} <= set(whole["agent"])
    budget = experts._tensor_bytes(whole) - 1  # this tiny one is just over it
    monkeypatch.setattr(experts, "WARM_START_BUDGET_BYTES", budget)
    path = experts.export_warm_start(task, 0)
    small = torch.load(path, weights_only=True)
    assert small["optimisers_left_out"] == ["actor_opt", "critic_opt"]
    assert not {"actor_opt", "critic_opt", "buffer"} & set(small["agent"]) and "alpha_opt" in small["agent"]
    assert experts._tensor_bytes(small) <= budget
    assert all(torch.equal(small["agent"]["modules"][k], v) for k, v in whole["agent"]["modules"].items())
    longer = dataclasses.replace(task, expert=dataclasses.replace(task.expert, steps=300))
    second = tmp_path / "machine2"
    train_expert(longer, 0, False, second)
    summary = json.loads((second / "training.json").read_text())
    assert [h["env_steps"] for h in summary["history"]] == [150, 300]
    [warm] = summary["warm_starts"]
    assert "new Adam moments for actor_opt, critic_opt" in warm["note"]


def test_a_checkpoint_of_the_single_warm_start_record_reads_as_a_list():
    """Checkpoints and summaries written before the list (one `warm_started` record) keep their record."""
    from irlbench.experts.sac_expert import _stored_warm_starts

    record = {"from_steps": 790000, "file": "sac_warm_start.pt", "note": "resumed without the replay buffer"}
    assert _stored_warm_starts({"warm_started": json.dumps(record)}) == [record]
    assert _stored_warm_starts({"warm_started": json.dumps(None)}) == []
    assert _stored_warm_starts({}) == []
    assert _stored_warm_starts({"warm_starts": json.dumps([record, record])}) == [record, record]


def test_an_expert_training_without_a_bar_logs_each_evaluation_with_rate_and_eta(tmp_path, capsys):
    """`irlbench expert --no-progress` in the background: one line per evaluation, so a log shows how far it is."""
    task = tiny("Pendulum-v1", algo="sac", steps=300, eval_every=150, eval_episodes=1, n_demos=1,
                sac={"learning_starts": 100, "batch_size": 32, "hidden_sizes": [16, 16]})
    train_expert(task, 0, False, tmp_path / "work")
    lines = [line for line in capsys.readouterr().err.splitlines() if line.startswith("expert Pendulum-v1: ")]
    assert len(lines) == 2
    assert lines[0].startswith("expert Pendulum-v1: 150/300 steps, recent ") and "best " in lines[0]
    assert "steps/s, ETA " in lines[0] and "ETA" not in lines[1]


def test_an_expert_training_goes_on_under_another_precision_and_records_when(tmp_path):
    """sac.precision changes how the update is computed, not what: a bf16 training may go on in fp32 (a CPU
    that emulates bf16), recorded with the step it changed at; any other setting is still refused."""
    from irlbench.common.errors import UserError
    from irlbench.experts.training import with_expert_recipe

    task = tiny("Pendulum-v1", algo="sac", steps=300, eval_every=150, eval_episodes=1,
                sac={"learning_starts": 100, "batch_size": 32, "hidden_sizes": [16, 16]})
    bf16 = with_expert_recipe(task, sac={"precision": "bf16"})
    work = tmp_path / "work"
    train_expert(dataclasses.replace(bf16, expert=dataclasses.replace(bf16.expert, steps=150)), 0, False, work)
    (work / "training.json").unlink()  # stopped after its first checkpoint
    with pytest.raises(UserError, match=r"other SAC settings \(lr=0.001\) than this request's \(lr=0.002\)"):
        train_expert(with_expert_recipe(task, sac={"lr": 2e-3}), 0, False, work)
    train_expert(task, 0, False, work)  # the task's own fp32
    summary = json.loads((work / "training.json").read_text())
    assert [h["env_steps"] for h in summary["history"]] == [150, 300] and summary["sac"]["precision"] == "fp32"
    assert summary["precision_changes"] == [{"env_steps": 150, "precision": "fp32", "was": {"precision": "bf16"}}]


def test_native_bf16_is_read_off_the_cpu_flags():
    from irlbench.sac.runtime import cpu_has_native_bf16

    assert cpu_has_native_bf16("processor : 0\nflags\t\t: fpu sse2 avx2 fma\n") is False
    assert cpu_has_native_bf16("flags\t: fpu avx2 avx512f avx512_bf16\n") is True
    assert cpu_has_native_bf16("flags\t: fpu amx_tile amx_bf16\n") is True
    assert cpu_has_native_bf16("processor : 0\nFeatures : fp asimd\n") is None  # not x86 Linux: cannot tell
