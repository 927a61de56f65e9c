"""CSIL: the coherent reward, its critic pretraining and the cached prior by hand, and a smoke run."""

import json
import math

import numpy as np
import pytest
import torch

from irlbench.core.resolve import resolve_config
from irlbench.run.build import build_algorithm
from irlbench.run.trainer import run_experiment


def test_csil_coherent_reward_and_refinement_by_hand():

    from irlbench.algorithms.csil import MAX_REWARD, coherent_reward, refine_loss
    from irlbench.sac.networks import GaussianPolicy

    torch.manual_seed(0)
    pol = GaussianPolicy(3, 2, (8,), action_low=np.array([-2.0, -1.0]), action_high=np.array([2.0, 1.0]))
    obs, act = torch.randn(4, 3), torch.rand(4, 2) - 0.5
    log_prior = -math.log(4.0) - math.log(2.0)  # uniform on [-2, 2] x [-1, 1]
    r = coherent_reward(pol, obs, act, 0.5, log_prior)
    expected = 0.5 * (pol.log_prob(obs, act) - log_prior).clamp(-40, 2 * MAX_REWARD)
    assert torch.allclose(r, expected)
    re, rp = torch.tensor([1.0, 2.0]), torch.tensor([-7.0, 0.5])
    want = -1.5 + ((torch.exp(torch.tensor([5.0, -0.5])) - 1 + rp).mean())
    assert refine_loss(re, rp, 1.0).item() == pytest.approx(want.item(), rel=1e-6)


def test_csil_critic_pretraining_is_sarsa_on_the_demos_next_actions(tmp_path):
    cfg = resolve_config("csil", "Pendulum-v1", 0, {"bc_steps": 5, "critic_pretrain_steps": 3,
                                                     "sac": {"hidden_sizes": [16, 16]}})
    algo = build_algorithm(cfg).algorithm
    demos = algo.ctx.demos
    # rows ending in a truncation have no next action and are left out; the rest pair a_t with a_{t+1}
    assert len(algo.sarsa["obs"]) == demos.n_transitions - demos.n_episodes
    assert torch.equal(algo.sarsa["next_act"][0], torch.as_tensor(demos.actions[1]))
    assert torch.equal(algo.sarsa["obs"][demos.episode_lengths[0] - 1],
                       torch.as_tensor(demos.observations[demos.episode_lengths[0] + 1]))  # episode 1's first
    batch = {k: v[:8] for k, v in algo.sarsa.items()}
    with torch.no_grad():
        r = algo.alpha_r * (algo.sac.actor.log_prob(batch["obs"], batch["act"]) - algo.log_prior)
        q_next = torch.minimum(*algo.sac.critic_target(batch["next_obs"], batch["next_act"]))
        target = r + 0.99 * q_next  # Pendulum never terminates
        q1, q2 = algo.sac.critic(batch["obs"], batch["act"])
        want_sq = 0.5 * (((q1 - target) ** 2).mean() + ((q2 - target) ** 2).mean())
    penalty = algo._action_grad_norm(batch).detach()
    assert algo.sarsa_loss(batch).item() == pytest.approx((want_sq + penalty).item(), rel=1e-5)
    assert penalty.item() > 0


def test_csil_cached_prior_equals_pi_bc_recomputed_in_every_update(tmp_path):
    """pi_BC's parameters are kept per expert and replay row (filled as the buffer grows, wrapping round):
    they equal the frozen prior's own outputs, and training that reads them takes the steps that the
    recomputing form (pi_BC on every batch's obs and next_obs) takes."""
    cfg = resolve_config("csil", "Pendulum-v1", 0, {
        "bc_steps": 5, "critic_pretrain_steps": 3, "refine_reward": True,
        "sac": {"hidden_sizes": [16, 16], "learning_starts": 40, "batch_size": 16, "buffer_size": 70}})
    def trained(name: str, recompute: bool):  # one after the other: each build seeds the global RNG
        run = build_algorithm(cfg).algorithm
        if recompute:
            bc = run.bc_policy

            def recomputed(data: dict, idx: torch.Tensor) -> dict:
                return {"prior_obs": bc.distribution_params(data["obs"][idx]),
                        "prior_next": bc.distribution_params(data["next_obs"][idx])}

            run.prior.replay_rows = lambda buffer, idx: recomputed({"obs": buffer.obs, "next_obs": buffer.next_obs}, idx)
            run.prior.expert_rows = lambda idx: recomputed(run.expert, idx)
        done = 0
        while done < 150:  # past the buffer's capacity: the cache is refilled where the buffer wrapped round
            done += run.train_iteration(150 - done).steps
        return run

    algo, twin = trained("cached", False), trained("recomputed", True)
    buf = algo.sac.buffer
    assert buf.size == buf.capacity and buf.pos != 0 and algo.sac.n_updates > 100
    every = torch.arange(buf.size)
    for key, obs in (("prior_obs", buf.obs), ("prior_next", buf.next_obs)):
        for got, want in zip(algo.prior.replay_rows(buf, every)[key], algo.bc_policy.distribution_params(obs)):
            torch.testing.assert_close(got, want, rtol=1e-5, atol=1e-6)
    for mine, theirs in zip([*algo.sac.actor.parameters(), *algo.sac.critic.parameters()],
                            [*twin.sac.actor.parameters(), *twin.sac.critic.parameters()]):
        torch.testing.assert_close(mine, theirs, rtol=1e-4, atol=1e-5)


def test_csil_smoke_run(results):
    over = {"sac": {"learning_starts": 50, "batch_size": 16, "hidden_sizes": [16, 16]},
            "run": {"chunk": 100, "eval_every": 100, "eval_episodes": 1}, "bc_steps": 20, "critic_pretrain_steps": 10}
    _, rows = run_experiment("csil", "Pendulum-v1", 0, over, 200, "smoke", results, progress=False)
    assert len(rows) == 3


def test_a_resumed_csil_run_skips_pretraining_and_ends_as_the_uninterrupted_one(results, interrupt, monkeypatch):
    """A resume loads pi_BC and the pretrained critic from its checkpoint: BC and critic pretraining (~5 min a
    run at the cpu scale) are not run again, and the resumed run still writes the uninterrupted run's rows
    and log lines (bc_nll included, recomputed from the restored pi_BC). So does reading a finished run back."""
    from irlbench.algorithms import csil
    from irlbench.run.build import load_run
    from tests.test_resume import assert_same_logs, strip_wall, tiny_overrides

    over, steps = tiny_overrides("csil"), 600
    ref_folder, reference = run_experiment("csil", "Pendulum-v1", 0, over, steps, "ref", results, progress=False)
    interrupt("csil", "Pendulum-v1", over, steps, "crash", results, at=4)

    def refused(self):
        raise AssertionError("pretraining ran again on resume")

    monkeypatch.setattr(csil.CSIL, "_pretrain", refused)
    monkeypatch.setattr(csil.CSIL, "_critic_pretrain", refused)
    folder, resumed = run_experiment("csil", "Pendulum-v1", 0, over, steps, "crash", results, progress=False)
    assert strip_wall(resumed) == strip_wall(reference)
    assert_same_logs(folder, ref_folder)
    logged = json.loads((ref_folder / "metrics.jsonl").read_text().splitlines()[-1])["bc_nll"]
    assert load_run(folder).algorithm.pretrain_metrics["bc_nll"] == logged


def test_a_new_csil_run_pretrains_once_its_folder_shows_it_running(results, monkeypatch):
    """BC and critic pretraining (~5 min at the cpu scale) run after the run folder is written and marked
    running, so `sweep --dry-run` and `status.json` show the run meanwhile; pi_BC and pi_psi are the
    pretrained actor, and a build that is not prepared (a run about to load its checkpoint) pretrains nothing."""
    from irlbench.algorithms import csil
    from irlbench.run.folder import RunFolder

    seen: list[str | None] = []
    pretrain = csil.CSIL._pretrain

    def watched(self, progress=False):
        folders = list(results.rglob("status.json"))
        seen.append(RunFolder(folders[0].parent).status()["status"] if folders else None)
        pretrain(self, progress)

    monkeypatch.setattr(csil.CSIL, "_pretrain", watched)
    over = {"sac": {"learning_starts": 50, "batch_size": 16, "hidden_sizes": [16, 16]},
            "run": {"chunk": 100, "eval_every": 100, "eval_episodes": 1}, "bc_steps": 20, "critic_pretrain_steps": 10}
    run_experiment("csil", "Pendulum-v1", 0, over, 100, "smoke", results, progress=False)
    assert seen == ["running"]
    algo = build_algorithm(resolve_config("csil", "Pendulum-v1", 0, over)).algorithm
    assert seen[-1] is not None and len(seen) == 2
    for copy_of_actor in (algo.bc_policy, algo.reward_policy):
        for mine, actor in zip(copy_of_actor.parameters(), algo.sac.actor.parameters()):
            assert torch.equal(mine, actor)
    unprepared = build_algorithm(resolve_config("csil", "Pendulum-v1", 0, over), prepare=False).algorithm
    assert len(seen) == 2
    assert not all(torch.equal(a, b) for a, b in zip(unprepared.sac.actor.parameters(), algo.sac.actor.parameters()))


def test_csil_pretraining_shows_progress_bars_that_change_nothing(capsys):
    """prepare(progress=True), as the trainer calls it with its bars on, shows the BC and critic pretraining
    as bars on stderr; the bars draw no random numbers, so the pretrained networks are bit-identical."""
    over = {"sac": {"learning_starts": 50, "batch_size": 16, "hidden_sizes": [16, 16]}, "bc_steps": 20,
            "critic_pretrain_steps": 10}
    algos = []
    for progress in (False, True):
        algo = build_algorithm(resolve_config("csil", "Pendulum-v1", 0, over), prepare=False).algorithm
        capsys.readouterr()
        algo.prepare(progress=progress)
        algos.append((algo, capsys.readouterr().err))
    (quiet, quiet_err), (shown, shown_err) = algos
    assert "csil" not in quiet_err
    assert "csil BC pretraining" in shown_err and "csil critic pretraining" in shown_err
    for net in ("actor", "critic"):
        for a, b in zip(getattr(quiet.sac, net).parameters(), getattr(shown.sac, net).parameters()):
            assert torch.equal(a, b)
