import pickle

import numpy as np
import pytest

from irlbench.common.errors import UserError
from irlbench.data.files import load_demos, load_npz
from irlbench.envs import get_task
from tests.conftest import make_demos


def test_save_load_roundtrip(tmp_path, synthetic_demos):
    path = tmp_path / "d.npz"
    synthetic_demos.save(path)
    back = load_demos(path)
    for name in ("observations", "actions", "rewards", "terminations", "truncations", "episode_lengths"):
        assert np.array_equal(getattr(back, name), getattr(synthetic_demos, name))
    assert back.meta["task"] == "Pendulum-v1" and back.meta["format_version"] == 1
    assert not list(tmp_path.glob(".*tmp"))  # no temp file left behind


def test_transitions_pair_each_obs_with_its_successor(synthetic_demos):
    t = synthetic_demos.transitions()
    assert len(t["obs"]) == 15
    # episode 1 starts at observation row 6 (T + 1 = 6 rows per episode)
    assert np.array_equal(t["obs"][5], synthetic_demos.observations[6])
    assert np.array_equal(t["next_obs"][5], synthetic_demos.observations[7])
    assert np.array_equal(t["next_obs"][4], synthetic_demos.observations[5])


def test_next_actions_stay_inside_each_episode(synthetic_demos):
    nxt, has_next = synthetic_demos.next_actions()  # 3 episodes of 5 transitions
    assert has_next.tolist() == ([True] * 4 + [False]) * 3
    assert np.array_equal(nxt[3], synthetic_demos.actions[4])  # a_{t+1} within episode 0
    assert np.array_equal(nxt[5], synthetic_demos.actions[6])  # within episode 1
    assert not nxt[4].any() and not nxt[9].any()  # episode ends: no next action, not the next episode's first
    with pytest.raises(UserError, match="observation-only"):
        synthetic_demos.without_actions().next_actions()


def test_subset_and_returns(synthetic_demos):
    sub = synthetic_demos.subset(2)
    assert sub.n_episodes == 2 and sub.observations.shape[0] == 12
    assert np.allclose(synthetic_demos.episode_returns()[:2], sub.episode_returns())
    with pytest.raises(UserError, match="only 3"):
        synthetic_demos.subset(4)


@pytest.mark.parametrize("mutate,message", [
    (lambda d: setattr(d, "observations", d.observations[:-1]), "observations has shape"),
    (lambda d: d.actions.__setitem__((0, 0), np.nan), "actions contains NaN"),
    (lambda d: setattr(d, "rewards", d.rewards.astype(np.int32)), "rewards must be floating"),
    (lambda d: setattr(d, "terminations", d.terminations.astype(np.float32)), "terminations must be boolean"),
    (lambda d: d.terminations.__setitem__(1, True), "termination flag is set before the end"),
    (lambda d: setattr(d, "episode_lengths", np.array([5, 5, -5])), "episode_lengths must be"),
])
def test_validation_catches(mutate, message):
    demos = make_demos()
    mutate(demos)
    with pytest.raises(UserError, match=message):
        demos.validate()


def test_task_mismatch_and_dims(synthetic_demos):
    with pytest.raises(UserError, match="recorded on task 'Pendulum-v1', not 'Hopper-v4'"):
        synthetic_demos.check_task("Hopper-v4", 11, 3)
    with pytest.raises(UserError, match="observations have dim 3"):
        make_demos(task=None).check_task("Hopper-v4", 11, 3)


def test_missing_truncated_pickled_and_foreign_files(tmp_path, synthetic_demos):
    with pytest.raises(UserError, match="does not exist"):
        load_npz(tmp_path / "nope.npz")
    good = tmp_path / "good.npz"
    synthetic_demos.save(good)
    truncated = tmp_path / "trunc.npz"
    truncated.write_bytes(good.read_bytes()[:200])
    with pytest.raises(UserError, match="corrupt or truncated"):
        load_npz(truncated)
    pickled = tmp_path / "pickled.npz"
    np.savez(pickled, **{k: np.array([{"evil": 1}], dtype=object) for k in
                         ("observations", "actions", "rewards", "terminations", "truncations", "episode_lengths")})
    with pytest.raises(UserError, match="pickled objects"):
        load_npz(pickled)
    raw_pickle = tmp_path / "raw.npz"
    raw_pickle.write_bytes(pickle.dumps({"a": 1}))
    with pytest.raises(UserError, match="holds a pickle"):
        load_npz(raw_pickle)
    foreign = tmp_path / "foreign.npz"
    np.savez(foreign, x=np.zeros(3))
    with pytest.raises(UserError, match="missing arrays"):
        load_npz(foreign)


def test_committed_demos_load_validate_and_match_their_task():
    from irlbench.envs import make_env, task_names
    from irlbench.sac.discrete import action_dim, n_discrete_actions

    found = 0
    for name in task_names():
        task = get_task(name)
        path = task.expert_dir / "demos.npz"
        if not path.exists() or task.expert.algo == "tracks":
            continue  # the zone arena's demos: real tracks without a reward, built on first use (test_arena.py)
        found += 1
        demos = load_npz(path)
        env = make_env(task)
        demos.check_task(name, env.observation_space.shape[0], action_dim(env.action_space),
                         n_actions=n_discrete_actions(env.action_space))
        m = demos.meta
        assert m["task"] == name and m["n_episodes"] == demos.n_episodes
        assert m["expert_return_mean"] == pytest.approx(float(demos.episode_returns().mean()), rel=1e-4)
        assert m["expert_return_mean"] > m["random_return_mean"]
        assert (demos.qpos is not None) == m.get("has_sim_state", m["has_mujoco_state"])
        policy_file = "policy_table.npy" if task.expert.algo == "exact" else "policy.pt"
        assert (task.expert_dir / policy_file).exists()
    assert found >= 1


def test_minari_dataset_loads_through_the_same_loader(tmp_path, monkeypatch):
    import minari  # a dependency: the test must run, never skip
    from minari.data_collector import EpisodeBuffer

    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path))
    demos = make_demos(n_eps=2, T=4)
    import gymnasium as gym

    env = gym.make("Pendulum-v1")
    buffers = []
    for e in range(2):
        o = demos.observations[e * 5:(e + 1) * 5]
        sl = slice(e * 4, (e + 1) * 4)
        buffers.append(EpisodeBuffer(observations=list(o), actions=list(demos.actions[sl]), rewards=list(demos.rewards[sl]),
                                     terminations=list(demos.terminations[sl]), truncations=list(demos.truncations[sl]),
                                     infos={}))
    minari.create_dataset_from_buffers("irlbench/test/pendulum-v0", buffers, env=env, algorithm_name="test")
    loaded = load_demos("minari:irlbench/test/pendulum-v0")
    assert loaded.n_episodes == 2
    assert np.allclose(loaded.observations, demos.observations[:10])
    assert np.allclose(loaded.actions, demos.actions[:8])
    with pytest.raises(UserError, match="cannot load Minari dataset"):
        load_demos("minari:irlbench/test/absent-v0")


def _minari_from_random(dataset_id: str, env_id: str, n_eps: int = 2, T: int = 4) -> None:
    import gymnasium as gym
    import minari
    from minari.data_collector import EpisodeBuffer

    env = gym.make(env_id)
    rng = np.random.default_rng(0)
    obs_dim, act_dim = env.observation_space.shape[0], env.action_space.shape[0]
    buffers = [EpisodeBuffer(observations=list(rng.normal(size=(T + 1, obs_dim))),
                             actions=list(rng.uniform(-1, 1, size=(T, act_dim)).astype(np.float32)),
                             rewards=list(rng.normal(size=T)), terminations=[False] * T,
                             truncations=[False] * (T - 1) + [True], infos={}) for _ in range(n_eps)]
    minari.create_dataset_from_buffers(dataset_id, buffers, env=env, algorithm_name="test", description="test")


def test_expert_minari_writes_the_demos_as_a_local_dataset_that_runs_load(tmp_path, monkeypatch, capsys):
    """`irlbench expert --minari` (here from the cached Pendulum demos) writes a Minari dataset equal to the
    demos, with their random and expert returns as its reference scores; a run then trains from it."""
    from irlbench.cli import main
    from irlbench.envs import get_task

    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path / "store"))
    assert main(["expert", "--env", "Pendulum-v1", "--minari", "--no-progress"]) == 0
    assert "minari:irlbench/pendulum-v1/expert-v0" in capsys.readouterr().out
    ours = load_demos(get_task("Pendulum-v1").expert_dir / "demos.npz")
    theirs = load_demos("minari:irlbench/pendulum-v1/expert-v0")
    for name in ("observations", "actions", "rewards", "terminations", "truncations", "episode_lengths"):
        assert np.allclose(getattr(theirs, name), getattr(ours, name)), name
    assert theirs.meta["expert_return_mean"] == pytest.approx(ours.meta["expert_return_mean"])
    assert theirs.meta["random_return_mean"] == pytest.approx(ours.meta["random_return_mean"])
    # written again: replaced whole, no scratch folder left in the store
    assert main(["expert", "--env", "Pendulum-v1", "--minari", "--no-progress"]) == 0
    assert sorted(p.name for p in (tmp_path / "store").iterdir()) == ["irlbench"]
    results = tmp_path / "results"
    assert main(["run", "--algo", "bc", "--env", "Pendulum-v1", "--steps", "50", "--set", "updates_per_iteration=50",
                 "--set", "run.eval_every=50", "--set", "run.eval_episodes=1", "--results", str(results),
                 "--set", "run.demos=minari:irlbench/pendulum-v1/expert-v0", "--no-progress"]) == 0
    row = (results / "runs" / "bc" / "Pendulum-v1" / "seed0" / "evals.csv").read_text().splitlines()[-1]
    assert "nan" not in row.split(",")[10]  # normalised by the dataset's reference scores


def test_a_minari_dataset_runs_on_its_own_version_and_is_refused_on_another(tmp_path, monkeypatch, capsys):
    from irlbench.cli import main

    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path / "store"))
    _minari_from_random("mujoco/hopper/test-v0", "Hopper-v5")
    demos = load_demos("minari:mujoco/hopper/test-v0")
    demos.check_task("Hopper-v5", 11, 3, env_id="Hopper-v5", env_kwargs={})  # the matching task: accepted
    argv = ["run", "--algo", "bc", "--env", "Hopper-v4", "--steps", "10", "--results", str(tmp_path / "r"),
            "--set", "run.demos=minari:mujoco/hopper/test-v0"]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0
    assert "recorded on Hopper-v5, task Hopper-v4 runs Hopper-v4" in err and "run it on task Hopper-v5" in err
    assert not (tmp_path / "r").exists()
    _minari_from_random("test/pendulum/plain-v0", "Pendulum-v1")
    with pytest.raises(UserError, match=r"made with \{'g': None\}, task PendulumHeavy-v1 with \{'g': 15.0\}"):
        load_demos("minari:test/pendulum/plain-v0").check_task("PendulumHeavy-v1", 3, 1, env_id="Pendulum-v1",
                                                               env_kwargs={"g": 15.0})
