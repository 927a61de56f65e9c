"""Issue 24, part 2: rewards as (s, a, s') tables in the exact solvers, the Boltzmann demonstrator, the transfers
of a recovered reward (far start, slip 0.2) and the grid's recovery table."""

from dataclasses import replace

import numpy as np
import pytest

from irlbench.common.errors import UserError
from irlbench.envs.gridworld import GridWorld
from irlbench.envs.tabular import (
    demonstrator_policy,
    expected_return,
    soft_value_iteration,
    step_reward,
    value_iteration,
)
from irlbench.run.recovery import TRANSFER_SLIP, far_start, grid_recovery_report, transfer_scores


def shaped(mdp, reward, scale=3.0, offset=0.0, seed=0):
    """scale * R(s) + gamma phi(s') - phi(s) + offset as an (S, A, S) table: the same optimal policy in any
    dynamics (Ng et al. 1999)."""
    phi = np.random.default_rng(seed).normal(size=mdp.n_states) * 5
    S, A = mdp.n_states, mdp.n_actions
    table = scale * np.broadcast_to(reward[:, None, None], (S, A, S)) + mdp.gamma * phi[None, None, :] - phi[:, None, None]
    return table + offset


def test_a_state_reward_and_its_broadcast_table_give_the_same_solution():
    mdp = GridWorld(size=4, slip=0.1).mdp
    table = np.broadcast_to(mdp.R[:, None, None], mdp.P.shape).copy()
    assert np.allclose(value_iteration(mdp, mdp.R)[0], value_iteration(mdp, table)[0])
    assert np.allclose(soft_value_iteration(mdp, mdp.R)[2], soft_value_iteration(mdp, table)[2])
    assert np.allclose(step_reward(mdp, table), step_reward(mdp, mdp.R))
    with pytest.raises(ValueError, match="shape"):
        step_reward(mdp, np.zeros((3, 3)))


def test_a_shaped_reward_has_the_truths_optimal_policy_in_other_dynamics_too():
    grid = GridWorld()
    slipped = GridWorld(slip=TRANSFER_SLIP).mdp
    for mdp in (grid.mdp, slipped, replace(grid.mdp, p0=far_start(grid.mdp))):
        scores = transfer_scores(mdp, shaped(mdp, grid.mdp.R), horizon=50)
        assert scores["normalised"] == pytest.approx(1.0, abs=1e-9)
        assert scores["return"] == pytest.approx(scores["optimum"])
    flipped = transfer_scores(grid.mdp, -grid.mdp.R, horizon=50)
    assert flipped["normalised"] < 0  # the opposite reward walks away from the goal: worse than uniform


def test_the_far_start_is_the_cell_farthest_from_the_goal():
    grid = GridWorld()
    p0 = far_start(grid.mdp)
    assert p0.sum() == 1.0 and p0[grid.index(0, 0)] == 1.0  # the goal is (6, 6)


def test_the_boltzmann_demonstrator_is_soft_optimal_and_below_the_optimum():
    mdp = GridWorld().mdp
    greedy, soft = demonstrator_policy(mdp), demonstrator_policy(mdp, 0.75)
    assert np.allclose(greedy, value_iteration(mdp, mdp.R)[1])
    assert np.allclose(soft, soft_value_iteration(mdp, mdp.R, temperature=0.75)[2])
    assert expected_return(mdp, soft, mdp.R, 50) < expected_return(mdp, greedy, mdp.R, 50) - 1.0


def test_a_temperature_needs_the_exact_expert():
    from irlbench.envs import ExpertSpec

    with pytest.raises(UserError, match="temperature"):
        ExpertSpec(algo="sac", temperature=1.0)
    with pytest.raises(UserError, match="temperature"):
        ExpertSpec(algo="exact", temperature=0.0)


class TableReward:
    """A learner whose r(s, a, s') is a given table (the network path of the evaluator)."""

    def __init__(self, grid, table):
        self.grid, self.table = grid, table

    def reward(self, obs, act, next_obs):
        import torch

        from irlbench.envs.gridworld import action_index

        s = [self.grid.decode(o) for o in obs.numpy()]
        n = [self.grid.decode(o) for o in next_obs.numpy()]
        a = [action_index(x) for x in act.numpy()]
        return torch.as_tensor(self.table[s, a, n], dtype=torch.float32)


def test_a_shaped_truth_is_recovered_exactly_and_transfers_where_a_state_correlation_says_it_does_not():
    grid = GridWorld()
    report = grid_recovery_report(TableReward(grid, shaped(grid.mdp, grid.mdp.R)), grid, horizon=50)
    assert report["epic_transitions"] == pytest.approx(0.0, abs=1e-4)
    assert report["pearson"] < 0.9  # the state projection sees the shaping potential, EPIC on (s, a, s') does not
    for prefix in ("", "far_start_", "slip_"):
        assert report[f"{prefix}normalised_optimal_for_learned"] == pytest.approx(1.0, abs=1e-6)
    assert report["return_demonstrator"] == pytest.approx(report["return_expert"])  # the optimal demonstrator


def test_a_reward_of_the_experts_choices_imitates_exactly_but_is_far_from_the_truth():
    """r(s, a) = 0 on the greedy expert's action, -1 elsewhere: its optimal policy is the expert's, so the
    return metric cannot tell it from the truth; EPIC on (s, a, s') can."""
    grid = GridWorld()
    expert = demonstrator_policy(grid.mdp)
    table = np.broadcast_to(expert[:, :, None] - 1.0, grid.mdp.P.shape).copy()
    report = grid_recovery_report(TableReward(grid, table), grid, horizon=50)
    assert report["normalised_optimal_for_learned"] == pytest.approx(1.0, abs=1e-6)
    assert report["epic_transitions"] > 0.3


def test_the_recovery_table_from_a_sweep_of_tabular_learners(tmp_path, monkeypatch):
    """End to end as a user runs it: a grid suite of two tabular learners on both demonstrators, `irlbench table`
    writes the recovery table (EPIC first) and figure, with every run's final recovery line as its cells."""
    import json

    import irlbench.suite.specs as specs
    from irlbench.cli import main

    (tmp_path / "g.yaml").write_text("algos: [maxent_irl, ml_irl_tabular, bc]\ntasks: [GridWorld-v0, GridWorldNoisy-v0]\n"
                                     "seeds: [0, 1]\nsteps: {default: 20}\n")
    monkeypatch.setattr(specs, "TABLES_DIR", tmp_path)
    root, out = tmp_path / "res", tmp_path / "out" / "g"
    assert main(["sweep", "--workers", "1", "--suite", "g", "--results", str(root)]) == 0
    assert main(["table", "g", "--results", str(root), "--out", str(out)]) == 0
    md = (tmp_path / "out" / "g_recovery.md").read_text()
    header = next(line for line in md.splitlines() if line.startswith("| task"))
    assert header.split(" | ")[1:3] == ["algo", "EPIC"]
    assert "demonstrator -2" in md  # the Boltzmann demonstrator's exact return is in the caption
    assert (tmp_path / "out" / "g_recovery.png").exists() and (tmp_path / "out" / "g_recovery.pdf").exists()
    import pandas as pd

    table = pd.read_csv(tmp_path / "out" / "g_recovery.csv", index_col=[0, 1])
    assert set(table.index) == {(t, a) for t in ("GridWorld-v0", "GridWorldNoisy-v0") for a in ("maxent_irl", "ml_irl_tabular")}
    lines = [json.loads(x) for x in (root / "g" / "maxent_irl" / "GridWorldNoisy-v0" / "seed1" / "recovery.jsonl").read_text().splitlines()]
    seeds = [json.loads((root / "g" / "maxent_irl" / "GridWorldNoisy-v0" / f"seed{s}" / "recovery.jsonl").read_text().splitlines()[-1])
             for s in (0, 1)]
    mean = np.mean([r["epic_transitions"] for r in seeds])
    assert table.loc[("GridWorldNoisy-v0", "maxent_irl"), "EPIC"].startswith(f"{mean:.2f} ±")
    assert lines[-1]["return_demonstrator"] < lines[-1]["return_expert"]


def test_a_grid_run_prints_its_recovery_and_leaves_its_reward_map_beside_the_truth(tmp_path, capsys):
    from irlbench.cli import main

    assert main(["run", "--algo", "maxent_irl", "--env", "GridWorld-v0", "--steps", "20", "--results", str(tmp_path),
                 "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert "reward recovery: Pearson" in out and "EPIC" in out and "far start" in out
    folder = tmp_path / "runs" / "maxent_irl" / "GridWorld-v0" / "seed0"
    assert (folder / "reward_map.png").stat().st_size > 1000 and (folder / "reward_map.pdf").exists()


def test_the_support_check_finds_shaping_where_it_is_and_fits_anything_on_a_one_action_support():
    """tools/grid_support_check.py's residual: 0 for the truth scaled and shaped (any coverage), > 0 for noise
    under the uniform coverage, and 0 for noise on the optimal demonstrator's support (one transition per state:
    the demos there say nothing of the reward's values, issue 52)."""
    import importlib.util
    from pathlib import Path

    from irlbench.envs import get_task, make_env
    from irlbench.envs.tabular import demonstrator_policy, occupancy

    spec = importlib.util.spec_from_file_location(
        "grid_support_check", Path(__file__).resolve().parent.parent / "tools" / "grid_support_check.py")
    check = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(check)
    mdp = make_env(get_task("GridWorld-v0")).unwrapped.mdp
    S, A = mdp.n_states, mdp.n_actions
    phi = np.random.default_rng(1).normal(size=S)
    shaped = 2.0 * mdp.R[:, None, None] + 0.5 + mdp.gamma * phi[None, None, :] - phi[:, None, None]
    shaped = np.broadcast_to(shaped, (S, A, S))
    noise = np.random.default_rng(2).normal(size=(S, A, S))
    uniform = mdp.P / (S * A)
    support = occupancy(mdp, demonstrator_policy(mdp))[:, :, None] * mdp.P
    assert check.shaping_residual(shaped, uniform, mdp.R, mdp.gamma) < 1e-8
    assert check.shaping_residual(noise, uniform, mdp.R, mdp.gamma) > 0.5
    assert check.shaping_residual(noise, support, mdp.R, mdp.gamma) < 1e-8
    truth = np.broadcast_to(mdp.R[:, None, None], (S, A, S)).astype(float)
    assert check.epic(shaped, truth, uniform, mdp.gamma) < 1e-6


class TableRewardWithTermination(TableReward):
    """A learner with absorbing states: moving into the goal leads to s_abs, whose every step pays `at_goal`; the
    move into it pays what the table pays on leaving the cell."""

    def __init__(self, grid, table, at_goal):
        super().__init__(grid, table)
        self.at_goal = at_goal

    def termination_reward(self, obs, act):
        return self.reward(obs, act, obs), self.at_goal


def test_a_learned_absorbing_reward_decides_what_reaching_the_goal_is_worth_to_the_plan():
    """The truth + 10, positive on every live cell: planned with the goal worth 0 after it (a done mask), the best
    plan waits beside the goal (9 a step) and scores below the optimum; the same reward with a learned absorbing
    state paying 10 a step is the truth + 10 everywhere, goal included: the truth's plan, the optimum exactly. An
    absorbing state paying 5 a step is worth less than waiting: the plan waits again."""
    grid = GridWorld()
    offset = np.broadcast_to(grid.mdp.R[:, None, None], grid.mdp.P.shape) + 10.0
    hovering = grid_recovery_report(TableReward(grid, offset), grid, horizon=50)
    assert hovering["normalised_optimal_for_learned"] < 0.9
    reaching = grid_recovery_report(TableRewardWithTermination(grid, offset, at_goal=10.0), grid, horizon=50)
    for prefix in ("", "far_start_", "slip_"):
        assert reaching[f"{prefix}normalised_optimal_for_learned"] == pytest.approx(1.0, abs=1e-6)
    below = grid_recovery_report(TableRewardWithTermination(grid, offset, at_goal=5.0), grid, horizon=50)
    assert below["normalised_optimal_for_learned"] < 0.9


def test_the_goals_value_in_the_solvers_is_its_per_step_reward_over_one_minus_gamma():
    from irlbench.envs.tabular import terminal_value

    mdp = GridWorld(size=3).mdp
    goal = int(np.flatnonzero(mdp.terminal)[0])
    Q, V, _ = soft_value_iteration(mdp, np.zeros(mdp.n_states), terminal_reward=2.0)
    assert V[goal] == pytest.approx(terminal_value(mdp, 2.0)) == pytest.approx(2.0 / (1 - mdp.gamma))
    Qh, _ = value_iteration(mdp, np.zeros(mdp.n_states), terminal_reward=2.0)
    into = int(np.flatnonzero(mdp.P[:, 2, goal] > 0.5)[0])  # the cell above the goal, moving down
    assert Qh[into, 2] == pytest.approx(mdp.gamma * 2.0 / (1 - mdp.gamma))


def test_iq_learns_moves_into_the_goal_are_read_as_its_q_and_the_goal_pays_nothing_after():
    """IQ-Learn's target has no next value where an episode ends, so its recovered reward for a move into the grid's
    goal is Q(s, a), not Q(s, a) - gamma V(goal) with a V the objective never trains; the goal pays 0 after it."""
    import torch

    from irlbench.core.resolve import resolve_config
    from irlbench.run.build import build_algorithm
    from irlbench.run.recovery import learned_termination, learned_transition_reward

    algo = build_algorithm(resolve_config("iq_learn", "GridWorld-v0", 0)).algorithm
    grid = algo.ctx.eval_env.unwrapped
    into, after = learned_termination(algo, grid)
    S, A = grid.mdp.n_states, grid.mdp.n_actions
    with torch.no_grad():
        q = algo.sac.q_taken(torch.as_tensor(grid.all_observations()).repeat_interleave(A, dim=0),
                             torch.arange(A, dtype=torch.float32).repeat(S)[:, None]).mean(0)
    np.testing.assert_allclose(into, q.reshape(S, A).numpy(), rtol=1e-6)
    assert after == 0.0
    goal = np.flatnonzero(grid.mdp.terminal)
    assert not np.allclose(learned_transition_reward(algo, grid)[:, :, goal[0]], into)  # what the plan read before
