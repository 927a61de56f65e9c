"""A planner-led AntMaze expert: a heading-following ant walker steered by shortest paths in the maze grid.

Why: on this machine's CPU budget neither PPO nor SAC trained on AntMaze's dense reward reached the
medium and large mazes' goals (see tasks.yaml). D4RL built its AntMaze data the same way: a low-level
goal-reaching ant policy following waypoints from a planner on the maze map.

- `HeadingAnt` (task AntHeading-v0): Ant-v4 rewarded for tracking a commanded velocity, `speed` m/s along a
  world heading that turns at random times. The walker sees the ant's observation
  *rotated into the heading's frame* (`rotate_into_heading`): the floor is rotation-symmetric about z, so
  "run along +x" in that frame is "run along the heading" in the world, and the 27-dim observation is
  Ant-v4's own, so the Ant-v4 PPO expert is a warm start.
- `MazePlanner`: breadth-first shortest path on the maze's cell grid; the waypoint is the next cell's
  centre on the path, or the goal itself inside the goal cell.
- `MazeWalkerExpert`: obs (the flattened AntMaze observation) -> action, deterministic.
"""

from __future__ import annotations

from collections import deque

import gymnasium as gym
import numpy as np
import torch

# Ant observation layout (Ant-v4 with x, y excluded; AntMaze's "observation" key is the same):
# 0 z, 1:5 torso quaternion (w, x, y, z), 5:13 joint angles, 13:16 torso linear velocity (world frame),
# 16:19 torso angular velocity (body frame), 19:27 joint velocities.
QUAT, LIN_VEL = slice(1, 5), slice(13, 15)
# flattened AntMaze observation (gymnasium.spaces.flatten, sorted keys): achieved_goal, desired_goal, observation
MAZE_XY, MAZE_GOAL, MAZE_ANT = slice(0, 2), slice(2, 4), slice(4, 31)


def _quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2])


def rotate_into_heading(ant_obs: np.ndarray, heading: float) -> np.ndarray:
    """The ant's 27-dim observation as seen from a world frame turned by `heading` about z."""
    out = np.array(ant_obs, dtype=np.float64, copy=True)
    half = -heading / 2
    out[QUAT] = _quat_mul(np.array([np.cos(half), 0.0, 0.0, np.sin(half)]), out[QUAT])
    c, s = np.cos(heading), np.sin(heading)
    vx, vy = out[LIN_VEL]
    out[LIN_VEL] = (c * vx + s * vy, -s * vx + c * vy)
    return out


def yaw_of(ant_obs: np.ndarray) -> float:
    w, x, y, z = ant_obs[QUAT]
    return float(np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)))


class HeadingAnt(gym.Wrapper):
    """Ant-v4 rewarded for tracking `speed` m/s along a commanded heading that turns at random times.

    Observation: Ant-v4's, rotated into the heading's frame. Reward: speed - |v_xy - speed * heading| (a
    velocity-tracking term: running fast or drifting sideways costs, so corners are turned tightly) + Ant-v4's
    healthy reward - its control cost; Ant-v4's termination when unhealthy. The heading starts at the ant's
    yaw plus a uniform angle and, every `turn_every` (uniform range) steps, turns by +-90 degrees (maze
    corners) or by a uniform angle (goal approaches)."""

    def __init__(self, env: gym.Env, speed: float = 1.5, turn_every: tuple[int, int] = (40, 160)):
        super().__init__(env)
        self.speed, self.turn_every = speed, turn_every
        self.heading, self._next_turn, self._t = 0.0, 0, 0
        self._rng = np.random.default_rng()

    def reset(self, *, seed=None, options=None):
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        obs, info = self.env.reset(seed=seed, options=options)
        self.heading = yaw_of(obs) + self._rng.uniform(-np.pi, np.pi)
        self._t, self._next_turn = 0, int(self._rng.integers(*self.turn_every))
        return rotate_into_heading(obs, self.heading), info

    def step(self, action):
        obs, _, terminated, truncated, info = self.env.step(action)
        velocity = np.array([info["x_velocity"], info["y_velocity"]])
        target = self.speed * np.array([np.cos(self.heading), np.sin(self.heading)])
        reward = self.speed - float(np.linalg.norm(velocity - target)) + info["reward_survive"] + info["reward_ctrl"]
        self._t += 1
        if self._t >= self._next_turn:
            turn = self._rng.choice([np.pi / 2, -np.pi / 2]) if self._rng.random() < 0.5 else self._rng.uniform(-np.pi, np.pi)
            self.heading = float(self.heading + turn)
            self._next_turn = self._t + int(self._rng.integers(*self.turn_every))
        return rotate_into_heading(obs, self.heading), reward, terminated, truncated, info


class MazePlanner:
    """Shortest paths on a gymnasium-robotics maze's cell grid (4-connected, walls are 1)."""

    def __init__(self, maze):
        self.maze = maze
        self.grid = np.array([[1 if c == 1 else 0 for c in row] for row in maze.maze_map])

    def cell(self, xy: np.ndarray) -> tuple[int, int]:
        row, col = (int(v) for v in self.maze.cell_xy_to_rowcol(np.asarray(xy)))
        return row, col

    def path(self, start: tuple[int, int], goal: tuple[int, int]) -> list[tuple[int, int]]:
        previous: dict[tuple[int, int], tuple[int, int] | None] = {start: None}
        queue = deque([start])
        while queue:
            here = queue.popleft()
            if here == goal:
                break
            for dr, dc in ((1, 0), (-1, 0), (0, 1), (0, -1)):
                nxt = (here[0] + dr, here[1] + dc)
                if self.grid[nxt] == 0 and nxt not in previous:
                    previous[nxt] = here
                    queue.append(nxt)
        if goal not in previous:
            return [start]
        cells = [goal]
        while (before := previous[cells[-1]]) is not None:
            cells.append(before)
        return cells[::-1]

    def waypoint(self, xy: np.ndarray, goal: np.ndarray) -> np.ndarray:
        cells = self.path(self.cell(xy), self.cell(goal))
        return np.asarray(goal, dtype=np.float64) if len(cells) == 1 else self.maze.cell_rowcol_to_xy(np.array(cells[1]))


def make_heading_ant(speed: float = 1.5, max_episode_steps: int = 1000, **kwargs) -> gym.Env:
    return HeadingAnt(gym.make("Ant-v4", max_episode_steps=max_episode_steps, **kwargs), speed=speed)


class MazeWalkerExpert:
    """The AntMaze expert: waypoint from the planner, heading towards it, the walker's mean action.

    Called like a GaussianPolicy (batched obs tensor -> (actions, None)) so DAgger and the rank-game's
    offline rankings can query it; it has no distribution, so sampled actions are the walker's own."""

    def __init__(self, walker, maze, task_name: str):
        self.walker, self.planner, self.task_name = walker, MazePlanner(maze), task_name

    def heading(self, obs: np.ndarray) -> float:
        """Straight towards the planner's waypoint."""
        xy, goal = obs[MAZE_XY], obs[MAZE_GOAL]
        waypoint = self.planner.waypoint(xy, goal)
        return float(np.arctan2(waypoint[1] - xy[1], waypoint[0] - xy[0]))

    def walker_obs(self, obs: np.ndarray) -> np.ndarray:
        return rotate_into_heading(obs[MAZE_ANT], self.heading(obs))

    def __call__(self, obs, deterministic: bool = True, with_log_prob: bool = False):

        rows = np.atleast_2d(np.asarray(obs, dtype=np.float64))
        walker_in = torch.as_tensor(np.stack([self.walker_obs(o) for o in rows]), dtype=torch.float32)
        with torch.no_grad():
            actions, _ = self.walker(walker_in, deterministic=deterministic, with_log_prob=False)
        return (actions if np.ndim(obs) > 1 else actions[0]), None

    def eval(self) -> MazeWalkerExpert:
        return self


gym.register("irlbench/AntHeading-v0", entry_point="irlbench.envs.maze_walker:make_heading_ant")
