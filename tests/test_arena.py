"""Issue 24, part 3: the zone arena of real trajectories, its demos and the regional visitation metric."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from irlbench.common.errors import UserError
from irlbench.envs.arena import (
    ZoneArena,
    policy_visitation,
    read_track_csv,
    table_visitation,
    visitation_error,
    zone_paths,
)


def write_csv(path, tracks):
    import pandas as pd

    rows = [{"track": i, "frame": t, "x": x, "y": y} for i, track in enumerate(tracks) for t, (x, y) in enumerate(track)]
    pd.DataFrame(rows).sample(frac=1.0, random_state=0).to_csv(path, index=False)  # rows in any order
    return path


def random_tracks(n=4, frames=200, seed=0):
    rng = np.random.default_rng(seed)
    return [np.cumsum(rng.normal(size=(frames, 2)), 0) for _ in range(n)]


def test_a_path_moves_at_most_one_zone_per_step_and_a_gap_splits_it():
    bounds = np.array([[0.0, 0.0], [4.0, 4.0]])
    track = np.array([[0.5, 0.5], [3.5, 0.5], [3.5, 3.5], [np.nan, np.nan], [0.5, 3.5], [0.5, 2.5]])
    paths = zone_paths([track], bounds, zones=4, frame_step=1)
    assert [list(p) for p in paths] == [[0, 1, 5], [12, 8]]  # x -> column, y -> row; one cell per step


def test_the_arena_from_a_users_csv_replays_its_episodes_exactly(tmp_path):
    path = write_csv(tmp_path / "tracks.csv", random_tracks())
    arena = ZoneArena(source=f"csv:{path}", zones=4, frame_step=2, horizon=20)
    assert len(arena.episodes) == 4 * (100 // 21) and all(len(e) == 21 for e in arena.episodes)
    for episode, moves in zip(arena.episodes, arena.demo_moves()):
        s = int(episode[0])
        for a, expected in zip(moves, episode[1:]):
            s = int(np.flatnonzero(arena.mdp.P[s, a])[0])
            assert s == expected  # every demo is feasible in the MDP
    assert arena.real_visitation().sum() == pytest.approx(1.0)
    assert arena.mdp.p0[np.unique([e[0] for e in arena.episodes])].sum() == pytest.approx(1.0)  # starts: the real ones


def test_bad_sources_are_named_in_one_line(tmp_path):
    (tmp_path / "bad.csv").write_text("id,x,y\n0,1,2\n")
    with pytest.raises(UserError, match="lacks column.*track, frame"):
        read_track_csv(tmp_path / "bad.csv")
    with pytest.raises(UserError, match="unknown trajectory source .*accepted"):
        ZoneArena(source="meerkats")
    with pytest.raises(UserError, match="cannot read"):
        read_track_csv(tmp_path / "missing.csv")


@settings(max_examples=50, deadline=None)
@given(st.lists(st.floats(0, 1), min_size=4, max_size=4), st.lists(st.floats(0.01, 1), min_size=4, max_size=4))
def test_the_weighted_mean_error_is_the_l1_distance_over_visited_zones(model, real):
    model, real = np.array(model), np.array(real)
    real = real / real.sum()
    error = visitation_error(model, real)
    assert error == pytest.approx(np.abs(model - real).sum())
    assert visitation_error(real, real) == 0.0


def test_monte_carlo_visitation_agrees_with_the_exact_one(tmp_path):
    arena = ZoneArena(source=f"csv:{write_csv(tmp_path / 't.csv', random_tracks())}", zones=4, frame_step=2, horizon=20)
    pi = np.random.default_rng(1).dirichlet(np.ones(5), size=arena.mdp.n_states)
    rng = np.random.default_rng(2)

    def act(obs, deterministic):
        return np.array(rng.choice(5, p=pi[arena.decode(obs)]))

    exact, sampled = table_visitation(pi, arena), policy_visitation(act, arena, episodes=2000, seed=0)
    assert np.abs(exact - sampled).sum() < 0.05


def test_the_visitation_report_leaves_the_training_rng_alone(tmp_path):
    import torch

    from irlbench.run.recovery import visitation_report

    arena = ZoneArena(source=f"csv:{write_csv(tmp_path / 't.csv', random_tracks())}", zones=4, frame_step=2, horizon=20)

    class Noisy:  # a network policy: samples with the global torch RNG
        def act(self, obs, deterministic):
            return np.array(int(torch.randint(5, ())))

    torch.manual_seed(0)
    expected = torch.rand(3)
    torch.manual_seed(0)
    report = visitation_report(Noisy(), arena)
    assert torch.equal(torch.rand(3), expected)
    assert sum(report["visitation"]) == pytest.approx(1.0, abs=1e-4) and 0 <= report["visitation_error"] <= 2


def test_the_fish_arena_end_to_end(tmp_path, monkeypatch):
    """As a user runs it: the packaged zebrafish (trajectorytools), demos built on first use, a tabular reward
    learner and BC swept, `irlbench table` writes the visitation table (reference rows included) and figure."""
    pytest.importorskip("trajectorytools")
    import irlbench.suite.specs as specs
    from irlbench.cli import main
    from irlbench.envs import get_task

    monkeypatch.setattr(get_task("FishArena-v0").__class__, "expert_dir", property(lambda self: tmp_path / "experts" / self.name))
    (tmp_path / "a.yaml").write_text("algos: [maxent_irl, bc]\ntasks: [FishArena-v0]\nseeds: [0]\n"
                                     "steps: {maxent_irl: 20, bc: 200}\n")
    monkeypatch.setattr(specs, "TABLES_DIR", tmp_path)
    root = tmp_path / "res"
    assert main(["sweep", "--workers", "1", "--suite", "a", "--results", str(root)]) == 0
    assert (tmp_path / "experts" / "FishArena-v0" / "demos.npz").exists()
    assert main(["table", "a", "--results", str(root), "--out", str(tmp_path / "out" / "a")]) == 0
    md = (tmp_path / "out" / "a_visitation.md").read_text()
    assert "(empirical policy)" in md and "(uniform policy)" in md and "maxent_irl" in md and "| bc |" in md
    assert (tmp_path / "out" / "a_visitation_FishArena-v0.png").exists()


def test_the_arena_policy_check_reads_the_fish_and_a_uniform_policy_exactly():
    """tools/arena_policy_check.py: the fish's own per-zone moves are at KL 0 from themselves, with the entropy and
    staying rate of their counts; the uniform policy has log 5 nats, stays 1/5 of steps, and a positive KL."""
    pytest.importorskip("trajectorytools")
    import importlib.util
    from pathlib import Path

    from irlbench.envs import get_task, make_env

    spec = importlib.util.spec_from_file_location(
        "arena_policy_check", Path(__file__).resolve().parent.parent / "tools" / "arena_policy_check.py")
    check = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(check)
    arena = make_env(get_task("FishArena-v0")).unwrapped
    empirical, weights = check.empirical_policy(arena)
    assert weights.sum() == pytest.approx(1.0) and np.allclose(empirical[weights > 0].sum(1), 1.0)
    moves = np.concatenate(arena.demo_moves())
    fish = check.policy_stats(empirical, empirical, weights)
    assert fish["kl"] == pytest.approx(0.0, abs=1e-9)
    assert fish["stay"] == pytest.approx(float((moves == 0).mean()))  # visit-weighted = the share of all steps
    assert 0.0 < fish["entropy"] < np.log(5)
    uniform = check.policy_stats(np.full_like(empirical, 0.2), empirical, weights)
    assert uniform["entropy"] == pytest.approx(np.log(5)) and uniform["stay"] == pytest.approx(0.2)
    assert uniform["kl"] == pytest.approx(np.log(5) - fish["entropy"])  # KL to uniform = log|A| - H


def test_dagger_refuses_the_arena_in_one_line_before_a_run_folder(tmp_path, capsys):
    """DAgger labels with an expert policy; the arena's demonstrators are recorded fish, so it says so and stops."""
    pytest.importorskip("trajectorytools")
    from irlbench.cli import main

    code = main(["run", "--algo", "dagger", "--env", "FishArena-v0", "--steps", "100", "--results", str(tmp_path / "r"),
                 "--no-progress"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code != 0 and len(err) == 1 and "recorded tracks" in err[0] and "no policy to query" in err[0]
    assert not (tmp_path / "r").exists()
