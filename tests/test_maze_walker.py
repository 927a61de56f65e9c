"""The AntMaze experts' parts: observation rotation, the heading task, the maze planner, the planner expert."""

import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from irlbench.common.errors import UserError
from irlbench.data.policy_file import load_policy, policy_act_fn, save_policy
from irlbench.envs import ExpertSpec, get_task, make_env
from irlbench.envs.maze_walker import MAZE_ANT, MazePlanner, MazeWalkerExpert, rotate_into_heading, yaw_of
from irlbench.sac.networks import GaussianPolicy

angles = st.floats(-np.pi, np.pi, allow_nan=False)


def ant_obs(yaw: float, velocity=(0.0, 0.0), seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    obs = rng.standard_normal(27)
    obs[1:5] = [np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)]
    obs[13:15] = velocity
    return obs


@settings(max_examples=50, deadline=None)
@given(yaw=angles, heading=angles)
def test_rotation_puts_the_heading_on_x(yaw, heading):
    speed = 1.7
    obs = ant_obs(yaw, (speed * np.cos(heading), speed * np.sin(heading)))
    seen = rotate_into_heading(obs, heading)
    assert np.isclose(np.angle(np.exp(1j * (yaw_of(seen) - (yaw - heading)))), 0.0, atol=1e-9)
    assert np.allclose(seen[13:15], [speed, 0.0], atol=1e-9)   # moving along the heading is moving along +x
    assert np.isclose(np.linalg.norm(seen[1:5]), 1.0)
    untouched = np.r_[0, 5:13, 15:27]
    assert np.array_equal(seen[untouched], obs[untouched])   # height, joints, body-frame spin, joint speeds


@settings(max_examples=50, deadline=None)
@given(a=angles, b=angles)
def test_rotations_compose(a, b):
    obs = ant_obs(0.3, (0.4, -1.1))
    assert np.allclose(rotate_into_heading(rotate_into_heading(obs, a), b), rotate_into_heading(obs, a + b))


def test_heading_ant_rewards_tracking_the_commanded_velocity():
    env = make_env(get_task("AntHeading-v0"))
    obs, _ = env.reset(seed=0)
    assert obs.shape == (27,)
    base = env.unwrapped
    for _ in range(5):
        heading = env.get_wrapper_attr("heading")
        speed = env.get_wrapper_attr("speed")
        before = base.get_body_com("torso")[:2].copy()
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        velocity = (base.get_body_com("torso")[:2] - before) / base.dt
        want = speed - np.linalg.norm(velocity - speed * np.array([np.cos(heading), np.sin(heading)])) \
            + info["reward_survive"] + info["reward_ctrl"]
        assert np.isclose(reward, want, rtol=1e-5, atol=1e-5)   # float32 control cost


def test_planner_finds_shortest_free_paths_in_the_medium_maze():
    maze = make_env(get_task("AntMaze_MediumDense-v4")).unwrapped.maze
    planner = MazePlanner(maze)
    free = [(r, c) for r in range(planner.grid.shape[0]) for c in range(planner.grid.shape[1]) if planner.grid[r, c] == 0]
    path = planner.path((1, 1), (6, 6))
    assert path[0] == (1, 1) and path[-1] == (6, 6)
    assert all(planner.grid[c] == 0 for c in path)
    assert all(abs(a[0] - b[0]) + abs(a[1] - b[1]) == 1 for a, b in zip(path, path[1:]))
    assert len(path) - 1 == 10   # the Manhattan distance, a lower bound: no path is shorter
    assert all(planner.path(c, c) == [c] for c in free)
    goal_xy = maze.cell_rowcol_to_xy(np.array([6, 6]))
    assert np.allclose(planner.waypoint(goal_xy + 0.3, goal_xy), goal_xy)   # inside the goal cell: the goal
    start_xy = maze.cell_rowcol_to_xy(np.array([1, 1]))
    assert np.allclose(planner.waypoint(start_xy, goal_xy), maze.cell_rowcol_to_xy(np.array(path[1])))


def small_walker() -> GaussianPolicy:
    torch.manual_seed(0)
    return GaussianPolicy(27, 8, (16, 16), "tanh", squash=False, state_dependent_std=False,
                          action_low=-np.ones(8, np.float32), action_high=np.ones(8, np.float32)).eval()


def test_maze_walker_expert_is_the_walker_on_the_rotated_observation(tmp_path):
    env = make_env(get_task("AntMaze_MediumDense-v4"))
    expert = MazeWalkerExpert(small_walker(), env.unwrapped.maze, "AntMaze_MediumDense-v4")
    obs = np.stack([env.reset(seed=s)[0] for s in range(3)])
    batched, _ = expert(torch.as_tensor(obs))
    for row, action in zip(obs, batched):
        single, _ = expert(torch.as_tensor(row))
        with torch.no_grad():
            want, _ = expert.walker(torch.as_tensor(expert.walker_obs(row), dtype=torch.float32), deterministic=True,
                                    with_log_prob=False)
        assert torch.allclose(single, action) and torch.allclose(single, want)
        assert np.allclose(policy_act_fn(expert)(row, True), want.numpy())
    assert np.array_equal(expert.walker_obs(obs[0])[[0, 5, 6]], obs[0][MAZE_ANT][[0, 5, 6]])
    save_policy(expert, tmp_path)
    loaded = load_policy(tmp_path)
    assert isinstance(loaded, MazeWalkerExpert) and loaded.task_name == "AntMaze_MediumDense-v4"
    assert torch.allclose(loaded(torch.as_tensor(obs))[0], batched)


def test_expert_spec_checks_the_walker():
    with pytest.raises(UserError, match="expert.walker"):
        ExpertSpec(algo="maze_walker")
    with pytest.raises(UserError, match="expert.walker"):
        ExpertSpec(algo="ppo", walker="AntHeading-v0")
    with pytest.raises(UserError, match="one of sac, ppo, exact, maze_walker"):
        ExpertSpec(algo="planner")


def test_the_walker_warm_starts_from_ant_ppo_and_without_it_is_a_clear_error(tmp_path, monkeypatch):
    import dataclasses

    import irlbench.envs
    import irlbench.experts.ppo_expert as experts

    real = irlbench.envs.get_task
    ant = real("Ant-v4")
    sac_ant = dataclasses.replace(ant, expert=dataclasses.replace(ant.expert, algo="sac"))
    monkeypatch.setattr(experts, "get_task", lambda name, overrides=None: sac_ant if name == "Ant-v4" else real(name))
    monkeypatch.setattr(experts, "work_dir_for", lambda task, seed=0, root=None: tmp_path / task.name / f"{task.expert.algo}-seed{seed}")
    with pytest.raises(UserError, match=r"ppo-seed0; train it first: `irlbench expert --env Ant-v4 --algo ppo --out"):
        experts._warm_start_dir(get_task("AntHeading-v0"), 0)
    (tmp_path / "Ant-v4" / "ppo-seed0").mkdir(parents=True)
    (tmp_path / "Ant-v4" / "ppo-seed0" / experts.PPO_STATE_FILE).write_bytes(b"")
    assert experts._warm_start_dir(get_task("AntHeading-v0"), 0) == tmp_path / "Ant-v4" / "ppo-seed0"


@pytest.mark.parametrize("name", ["AntMaze_MediumDense-v4", "AntMaze_LargeDense-v4"])
def test_committed_maze_demos_replay_from_the_committed_walker(name):
    from irlbench.data.files import load_npz
    from irlbench.data.rollout import rollout_demos

    task = get_task(name)
    demos = load_npz(task.expert_dir / "demos.npz")
    m = demos.meta
    assert m["task"] == name and m["expert_training"]["algo"] == "maze_walker"
    assert m["expert_return_mean"] > 5 * max(m["random_return_mean"], 1.0)
    act = policy_act_fn(load_policy(task.expert_dir), m["seed"])
    first = int(demos.episode_lengths[0])
    # the walker gives every recorded action at its recorded observation: no simulator involved, so no machine's
    # last bits grow (measured: 3e-7 at most)
    again_actions = np.stack([act(o, m["deterministic"]) for o in demos.observations[:first]])
    assert np.allclose(again_actions, demos.actions[:first], atol=1e-5)
    # and the simulator replays the episode's start. Only its start: the ant's contacts amplify last-bit
    # differences between CPUs (on an AMD EPYC, demos recorded elsewhere part by 1e-3 at steps 31-59)
    again = rollout_demos(act, task, 1, m["seed"], m["deterministic"])
    assert np.allclose(again.observations[:20], demos.observations[:20], atol=1e-3)
